"""The camera source: the seed's video tracking on images rendered by MuJoCo.

Pipeline per frame (seed sec. III-C): render the overhead camera offscreen at
800 x 600, convert to 8-bit grey, take the mean pixel coordinate of the pixels
brighter than 192 as the LED spot, map it to the plane with the homography
calibrated from four reference points.

Rendering needs an offscreen OpenGL backend chosen before mujoco is first
imported: ``MUJOCO_GL=osmesa`` (Debian package ``libosmesa6``) or
``MUJOCO_GL=egl``.

The LED must render brighter than the threshold in grey, i.e. with BT.601
luma above 192: an emissive white (or pale) geom qualifies, a saturated pure
green (0, 255, 0) does not (luma 149). Everything else in view must stay at or
below the threshold, e.g. no strong specular highlights on the body.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lab_core.robot import CAMERA_NAME, TRACKER_RATE_HZ
from lab_core.worlds import Rect
from tracker_node.frame_clock import FrameClock
from tracker_node.homography import apply_homography, solve_homography
from tracker_node.observation import Observation
from tracker_node.projection import (
    CameraModel,
    Plane,
    camera_id,
    camera_model,
    view_reference_points,
)
from tracker_node.spot import DEFAULT_THRESHOLD, led_spot

# ITU-R BT.601 luma weights in 8-bit fixed point (sum 256), the usual
# RGB -> grey conversion; exact integer arithmetic, no float pass over the frame.
_LUMA_R = np.uint16(77)
_LUMA_G = np.uint16(150)
_LUMA_B = np.uint16(29)


def rgb_to_grey(rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """8-bit grey image from an (H, W, 3) uint8 RGB image.

    Grey = BT.601 luma in 8-bit fixed point, ``(77 R + 150 G + 29 B + 128) >> 8``:
    within one grey level of 0.299 R + 0.587 G + 0.114 B, white stays 255 and
    black 0.
    """
    if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError("rgb must be an (H, W, 3) uint8 numpy array")
    acc = rgb[..., 0] * _LUMA_R
    acc += rgb[..., 1] * _LUMA_G
    acc += rgb[..., 2] * _LUMA_B
    acc += np.uint16(128)
    acc >>= np.uint16(8)
    return acc.astype(np.uint8)


class CameraTracker:
    """Tracks the bright LED geom with a rendered, static MuJoCo camera.

    Calibration happens once, at construction, as in the seed: the plane
    coordinates of the reference points are known, their pixels are measured
    (here: projected exactly through the camera model, see
    :mod:`tracker_node.projection`) and the homography is solved by SVD.
    Hence the camera must be static: fixed mode on the world body or a body
    welded to it.

    The tracker renders from a private copy of the model, with an offscreen
    buffer large enough for the image; the caller's model is not modified.
    Sites are hidden (a real camera does not see them); shadows and
    reflections are off for speed.

    Not thread-safe: the OpenGL context belongs to this object; use it from
    one thread.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: int | str = CAMERA_NAME,
        width: int = 800,
        height: int = 600,
        threshold: int = DEFAULT_THRESHOLD,
        fps: float = TRACKER_RATE_HZ,
        plane: Plane | None = None,
        reference_points_m: ArrayLike | None = None,
        arena_bounds: Rect | None = None,
    ) -> None:
        """Calibrate and open the offscreen renderer.

        Args:
            model: the world's MjModel; must hold ``camera`` and a bright LED geom.
            camera: camera name or id (the lab models': ``lab_core.robot.CAMERA_NAME``).
            width, height: image size, pixels (seed: 800 x 600).
            threshold: grey level (0..255) the spot's pixels must exceed (seed: 192).
            fps: frame rate, Hz of sim time (seed: 15, ``lab_core.robot.TRACKER_RATE_HZ``).
            plane: the tracked plane (the LED's height above the surface); the
                world's z = 0 plane by default. Positions are reported in its
                2D frame, m.
            reference_points_m: (n >= 4, 2) plane points used for calibration
                (e.g. arena corners), m; by default four points seen near the
                image corners (:func:`tracker_node.projection.view_reference_points`).
            arena_bounds: when given, a spot that maps outside is not visible.
        """
        if isinstance(threshold, bool) or not isinstance(threshold, (int, np.integer)):
            raise ValueError(f"threshold must be an int, got {threshold!r}")
        if not 0 <= threshold <= 255:
            raise ValueError(f"threshold must be in 0..255, got {threshold}")
        if width <= 0 or height <= 0:
            raise ValueError(f"image size must be positive, got {width}x{height} pixels")
        cam = camera_id(model, camera)
        if model.cam_mode[cam] != mujoco.mjtCamLight.mjCAMLIGHT_FIXED or (
            model.body_weldid[model.cam_bodyid[cam]] != 0
        ):
            raise ValueError(f"camera {camera!r} must be static (fixed mode on the world or a body welded to it)")
        self._cam = cam
        self._width = int(width)
        self._height = int(height)
        self._threshold = int(threshold)
        self._plane = plane if plane is not None else Plane()
        self._arena_bounds = arena_bounds
        self._clock = FrameClock(fps)

        # A static camera's pose does not depend on the state: any MjData works.
        scratch = mujoco.MjData(model)
        mujoco.mj_kinematics(model, scratch)
        mujoco.mj_comPos(model, scratch)
        mujoco.mj_camlight(model, scratch)
        self._camera_model = camera_model(model, scratch, cam, self._width, self._height)
        if reference_points_m is None:
            ref = view_reference_points(self._camera_model, self._plane)
        else:
            ref = np.array(reference_points_m, dtype=np.float64)
            if ref.ndim != 2 or ref.shape[1] != 2 or len(ref) < 4:
                raise ValueError(f"reference_points_m must have shape (n >= 4, 2), got {ref.shape}")
        self._reference_points_m = ref
        self._reference_pixels = self._camera_model.project(self._plane.to_world(ref))
        self._homography = solve_homography(self._reference_pixels, ref)

        render_model = copy.deepcopy(model)
        render_model.vis.global_.offwidth = max(render_model.vis.global_.offwidth, self._width)
        render_model.vis.global_.offheight = max(render_model.vis.global_.offheight, self._height)
        try:
            self._renderer = mujoco.Renderer(render_model, self._height, self._width)
        except Exception as exc:
            # Without a working backend PyOpenGL fails deep inside with an
            # unrelated-looking error; say what is missing.
            raise RuntimeError(
                "offscreen rendering failed: set MUJOCO_GL=osmesa (Debian package libosmesa6) "
                "or MUJOCO_GL=egl before mujoco is imported"
            ) from exc
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0
        self._rgb = np.empty((self._height, self._width, 3), dtype=np.uint8)

    @property
    def clock(self) -> FrameClock:
        """The frame clock (fps of sim time)."""
        return self._clock

    @property
    def homography(self) -> NDArray[np.float64]:
        """Calibrated 3x3 homography, pixels -> plane m (a copy)."""
        return self._homography.copy()

    @property
    def camera_model(self) -> CameraModel:
        """Pinhole model of the camera used for calibration."""
        return self._camera_model

    @property
    def plane(self) -> Plane:
        """The tracked plane; observations are in its 2D frame, m."""
        return self._plane

    @property
    def reference_points_m(self) -> NDArray[np.float64]:
        """(n, 2) calibration points on the plane, m (a copy)."""
        return self._reference_points_m.copy()

    @property
    def reference_pixels(self) -> NDArray[np.float64]:
        """(n, 2) pixel coordinates of the calibration points (a copy)."""
        return self._reference_pixels.copy()

    def due(self, t_s: float) -> bool:
        """True once per frame period at sim time ``t_s`` (s); see :class:`FrameClock`."""
        return self._clock.due(t_s)

    def grey_image(self, data: mujoco.MjData) -> NDArray[np.uint8]:
        """Render the camera for the state in ``data``: (height, width) uint8 grey.

        ``data`` must have current kinematics (``mj_forward`` or
        ``mj_kinematics`` after the last change of qpos / mocap_pos).
        """
        self._renderer.update_scene(data, camera=self._cam, scene_option=self._option)
        return rgb_to_grey(self._renderer.render(out=self._rgb))

    def observe(self, data: mujoco.MjData, stamp_s: float | None = None) -> Observation:
        """Take one frame now: render, find the spot, map it to the plane.

        Args:
            data: the world's state, with current kinematics.
            stamp_s: sim time of the frame, s; ``data.time`` by default.

        Returns:
            A camera Observation; not visible when no pixel exceeds the
            threshold (LED out of view or hidden) or, with arena bounds, when
            the spot maps outside them.
        """
        stamp = float(data.time if stamp_s is None else stamp_s)
        spot = led_spot(self.grey_image(data), self._threshold)
        if spot is None:
            return Observation.void(stamp, "camera")
        x_m, y_m = (float(c) for c in apply_homography(self._homography, spot))
        if self._arena_bounds is not None and not self._arena_bounds.contains(x_m, y_m):
            return Observation.void(stamp, "camera")
        return Observation(stamp, x_m, y_m, True, "camera")

    def sample(self, data: mujoco.MjData) -> Observation | None:
        """An observation if a frame is due at ``data.time``, else None."""
        if not self._clock.due(float(data.time)):
            return None
        return self.observe(data)

    def close(self) -> None:
        """Free the OpenGL context; idempotent."""
        self._renderer.close()

    def __enter__(self) -> CameraTracker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
