"""The camera source on an inline MJCF: projection, calibration, rendered tracking.

Needs an offscreen GL backend (MUJOCO_GL=osmesa with Debian's libosmesa6, or
egl) set before mujoco is imported.
"""

import math
import os

# Run alone, this file picks the software backend; a caller's choice wins.
os.environ.setdefault("MUJOCO_GL", "osmesa")

import mujoco
import numpy as np
import pytest

from lab_core.worlds import Rect
from tracker_node.camera import CameraTracker, rgb_to_grey
from tracker_node.homography import apply_homography
from tracker_node.projection import Plane, camera_model, view_reference_points
from tracker_node.spot import led_spot

LED_HEIGHT_M = 0.05
LED_RADIUS_M = 0.01

# A dark floor, a small emissive white sphere on a mocap body (the LED, moved
# by mocap_pos) and four static cameras: straight down and rotated about the
# vertical, oblique, with sensor intrinsics and a shifted principal point, and
# orthographic. The offscreen buffer is left at MuJoCo's 640x480 default on
# purpose: the tracker must cope without changing the caller's model.
MJCF = f"""
<mujoco>
  <asset>
    <material name="led" rgba="1 1 1 1" emission="1"/>
    <material name="floor" rgba="0.15 0.15 0.15 1" specular="0"/>
  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="4 4 0.1" material="floor"/>
    <camera name="overhead" pos="0.1 0.2 2.5" xyaxes="0.866 0.5 0 -0.5 0.866 0" fovy="45"/>
    <camera name="oblique" pos="0 -1.5 2.0" xyaxes="1 0 0 0 0.8 0.6" fovy="50"/>
    <camera name="intrinsic" pos="-0.2 0 2.2" xyaxes="1 0 0 0 1 0" sensorsize="0.008 0.006"
            focal="0.005 0.005" principal="0.0004 -0.0003" resolution="800 600"/>
    <camera name="ortho" pos="0 0 2.5" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="2"/>
    <camera name="tracking" pos="0 0 2.5" mode="trackcom"/>
    <body name="led_body" mocap="true" pos="0 0 {LED_HEIGHT_M}">
      <geom name="led" type="sphere" size="{LED_RADIUS_M}" material="led"
            contype="0" conaffinity="0"/>
      <site name="led" size="0.03" rgba="1 1 1 1"/>
      <camera name="on_mocap" pos="0 0 1" xyaxes="1 0 0 0 1 0"/>
    </body>
  </worldbody>
</mujoco>
"""
CAMERAS = ["overhead", "oblique", "intrinsic", "ortho"]
PLANE = Plane.horizontal(LED_HEIGHT_M)


@pytest.fixture(scope="module")
def world() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(MJCF)
    return model, mujoco.MjData(model)


@pytest.fixture(scope="module")
def trackers(world):
    model, _ = world
    made = {name: CameraTracker(model, camera=name, plane=PLANE) for name in CAMERAS}
    yield made
    for tracker in made.values():
        tracker.close()


def _place_led(model: mujoco.MjModel, data: mujoco.MjData, x_m: float, y_m: float) -> None:
    data.mocap_pos[0] = [x_m, y_m, LED_HEIGHT_M]
    mujoco.mj_forward(model, data)


def _positions_in_view(tracker: CameraTracker) -> np.ndarray:
    # Plane points under a spread of image locations, edges included.
    fractions = np.array([[0.5, 0.5], [0.1, 0.12], [0.9, 0.1], [0.88, 0.9], [0.12, 0.85], [0.3, 0.7]])
    pixels = fractions * [tracker.camera_model.width_px, tracker.camera_model.height_px]
    return tracker.camera_model.intersect(pixels, PLANE)


@pytest.mark.parametrize("camera", CAMERAS)
def test_led_recovered_within_5_mm(world, trackers, camera: str) -> None:
    model, data = world
    tracker = trackers[camera]
    errors_m = []
    for x_m, y_m in _positions_in_view(tracker):
        _place_led(model, data, x_m, y_m)
        obs = tracker.observe(data)
        assert obs.visible and obs.source == "camera"
        errors_m.append(math.hypot(obs.x_m - x_m, obs.y_m - y_m))
    assert max(errors_m) < 5e-3, errors_m


@pytest.mark.parametrize("camera", CAMERAS)
def test_projection_matches_rendered_spot(world, trackers, camera: str) -> None:
    # The rendered LED's centroid lands where the pinhole model projects the
    # LED centre: the projection is MuJoCo's, for every camera kind.
    model, data = world
    tracker = trackers[camera]
    x_m, y_m = _positions_in_view(tracker)[5]
    _place_led(model, data, x_m, y_m)
    spot = np.array(led_spot(tracker.grey_image(data)))
    predicted = tracker.camera_model.project([[x_m, y_m, LED_HEIGHT_M]])[0]
    assert np.linalg.norm(spot - predicted) < 0.5


def test_led_out_of_view_is_not_visible(world, trackers) -> None:
    model, data = world
    _place_led(model, data, 20.0, 20.0)
    for tracker in trackers.values():
        obs = tracker.observe(data, stamp_s=3.0)
        assert not obs.visible and math.isnan(obs.x_m) and obs.stamp_s == 3.0


def test_arena_bounds_void_the_spot(world) -> None:
    model, data = world
    bounds = Rect(-0.5, 0.5, -0.4, 0.4)
    with CameraTracker(model, camera="ortho", plane=PLANE, arena_bounds=bounds) as tracker:
        _place_led(model, data, 0.2, 0.1)
        assert tracker.observe(data).visible
        _place_led(model, data, 0.7, 0.1)  # in view, outside the arena
        assert not tracker.observe(data).visible


def test_sample_follows_15_fps_of_sim_time(world) -> None:
    model, data = world
    _place_led(model, data, 0.0, 0.0)
    with CameraTracker(model, camera="ortho", plane=PLANE, width=160, height=120) as tracker:
        stamps = []
        for k in range(100):
            data.time = 0.01 * k
            obs = tracker.sample(data)
            if obs is not None:
                stamps.append(obs.stamp_s)
    assert len(stamps) == 15
    assert stamps[:3] == pytest.approx([0.0, 0.07, 0.14])


def test_reference_points_are_projected_exactly(trackers) -> None:
    tracker = trackers["oblique"]
    np.testing.assert_allclose(
        apply_homography(tracker.homography, tracker.reference_pixels),
        tracker.reference_points_m,
        atol=1e-9,
    )
    # Intersect and project are inverse: image point -> plane -> image point.
    pixels = np.array([[0.0, 0.0], [799.0, 599.0], [412.3, 87.9]])
    world_pts = PLANE.to_world(tracker.camera_model.intersect(pixels, PLANE))
    np.testing.assert_allclose(tracker.camera_model.project(world_pts), pixels, atol=1e-6)


def test_user_reference_points_give_the_same_calibration(world, trackers) -> None:
    # Calibrating on a rectangle of "arena corners" (two parallel lines, as
    # in the seed) gives the same map as the default in-view points.
    model, _ = world
    corners = [[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]]
    with CameraTracker(model, camera="overhead", plane=PLANE, reference_points_m=corners) as tracker:
        probe = np.array([[100.0, 100.0], [400.0, 300.0], [700.0, 520.0]])
        np.testing.assert_allclose(
            apply_homography(tracker.homography, probe),
            apply_homography(trackers["overhead"].homography, probe),
            atol=1e-9,
        )


def test_floor_calibration_shows_parallax(world) -> None:
    # Why the plane must be at the LED's height: calibrated on the floor, the
    # raised LED is seen displaced away from the point below the camera.
    model, data = world
    with CameraTracker(model, camera="intrinsic", plane=Plane()) as floor_tracker:
        _place_led(model, data, 0.8, 0.0)
        obs = floor_tracker.observe(data)
        expected_x = -0.2 + (0.8 + 0.2) * 2.2 / (2.2 - LED_HEIGHT_M)
        assert obs.x_m == pytest.approx(expected_x, abs=3e-3)
        assert obs.x_m - 0.8 > 0.02


def test_callers_model_is_not_modified(world, trackers) -> None:
    model, _ = world
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (640, 480)
    assert trackers["overhead"].grey_image(world[1]).shape == (600, 800)


def test_sites_are_not_rendered(world, trackers) -> None:
    # The 3 cm white site around the LED would triple the spot's area if drawn.
    model, data = world
    _place_led(model, data, 0.0, 0.0)
    bright = int(np.count_nonzero(trackers["ortho"].grey_image(data) > 192))
    pixel_m = 2.0 / 600
    disk_px = math.pi * (LED_RADIUS_M / pixel_m) ** 2
    assert 0.5 * disk_px < bright < 1.5 * disk_px


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"camera": "nope"}, "no camera"),
        ({"camera": 99}, "out of range"),
        ({"camera": "tracking"}, "static"),
        ({"camera": "on_mocap"}, "static"),
        ({"camera": "overhead", "threshold": 300}, "threshold"),
        ({"camera": "overhead", "width": 0}, "image size"),
        ({"camera": "overhead", "fps": 0.0}, "rate_hz"),
        ({"camera": "overhead", "reference_points_m": [[0, 0], [1, 0], [1, 1]]}, "reference_points_m"),
        ({"camera": "overhead", "reference_points_m": [[0, 0], [1, 0], [2, 0], [3, 0]]}, "collinear"),
    ],
)
def test_bad_configuration_raises(world, kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        CameraTracker(world[0], **kwargs)


def test_plane_validation_and_frames() -> None:
    with pytest.raises(ValueError, match="unit"):
        Plane(x_axis=[2.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="orthogonal"):
        Plane(x_axis=[1.0, 0.0, 0.0], y_axis=[0.6, 0.8, 0.0])
    c, s = math.cos(math.radians(15)), math.sin(math.radians(15))
    slope = Plane(origin_m=[0.0, 0.0, 0.1], x_axis=[c, 0.0, s], y_axis=[0.0, 1.0, 0.0])
    pts = np.array([[0.3, -0.2], [1.0, 0.5]])
    np.testing.assert_allclose(slope.from_world(slope.to_world(pts)), pts, atol=1e-12)


def test_tilted_plane_tracking(world) -> None:
    # A slope world: the plane is the 15-degree surface raised to the LED.
    # Positions come out in the slope's own frame.
    model, data = world
    c, s = math.cos(math.radians(15)), math.sin(math.radians(15))
    slope = Plane(origin_m=[0.0, 0.0, LED_HEIGHT_M], x_axis=[c, 0.0, s], y_axis=[0.0, 1.0, 0.0])
    with CameraTracker(model, camera="overhead", plane=slope) as tracker:
        for x_m, y_m in [(0.3, 0.2), (0.6, -0.4), (0.0, 0.3)]:  # all above the floor
            data.mocap_pos[0] = slope.to_world([[x_m, y_m]])[0]
            mujoco.mj_forward(model, data)
            obs = tracker.observe(data)
            assert math.hypot(obs.x_m - x_m, obs.y_m - y_m) < 5e-3


def test_view_reference_points_need_the_plane_in_front(world) -> None:
    model, data = world
    mujoco.mj_forward(model, data)
    cam = camera_model(model, data, "overhead", 800, 600)
    with pytest.raises(ValueError, match="behind"):
        view_reference_points(cam, Plane.horizontal(5.0))


def test_rgb_to_grey_is_bt601_luma() -> None:
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, size=(60, 80, 3), dtype=np.uint8)
    expected = np.rint(rgb.astype(float) @ [0.299, 0.587, 0.114])
    assert np.abs(rgb_to_grey(rgb).astype(float) - expected).max() <= 1.0
    corners = np.array([[[255, 255, 255], [0, 0, 0], [0, 255, 0], [255, 0, 0]]], dtype=np.uint8)
    assert rgb_to_grey(corners).tolist() == [[255, 0, 149, 77]]
    with pytest.raises(ValueError):
        rgb_to_grey(rgb[..., 0])
