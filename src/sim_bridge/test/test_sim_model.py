"""The generated model: names, geometry, mass, joint convention, camera, LED; spec and world validation."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from lab_core.robot import CAMERA_NAME, JOINT_NAMES, LED_SITE
from lab_core.worlds import WORLDS, FluidModel, World, get_world
from sim_bridge.mjcf import CAMERA_ASPECT, LED_GEOM, build_mjcf
from sim_bridge.robot import BODY_NAMES, SERVO_NAMES, RobotSpec


def _compiled(world: str = "flat", spec: RobotSpec | None = None) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(build_mjcf(spec or RobotSpec(), WORLDS[world]))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("start").id)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.mark.parametrize("world", sorted(WORLDS))
def test_every_world_compiles_with_the_named_bodies_joints_and_servos(world: str) -> None:
    model, _ = _compiled(world)
    assert BODY_NAMES == ("head",) + tuple(f"element_{i}" for i in range(1, 8))
    assert JOINT_NAMES == tuple(f"joint_{i}" for i in range(1, 8))
    for name in BODY_NAMES:
        model.body(name)
    for i, (joint, servo) in enumerate(zip(JOINT_NAMES, SERVO_NAMES, strict=True)):
        j = model.joint(joint)
        assert j.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(j.axis, [0, 0, 1])
        # joint_i joins element i-1 and element i; the tree runs tail -> head.
        assert model.body(j.bodyid[0]).name == BODY_NAMES[i]
        assert model.body(model.body(j.bodyid[0]).parentid[0]).name == BODY_NAMES[i + 1]
        assert model.actuator(servo).id == i and model.actuator(servo).trnid[0] == j.id
    model.camera(CAMERA_NAME)
    model.site(LED_SITE)


def test_the_robot_is_077_m_long_head_first_facing_plus_x() -> None:
    model, data = _compiled()
    spec = RobotSpec()
    x = data.xpos[[model.body(b).id for b in BODY_NAMES], 0]
    assert np.all(np.diff(x) < 0), "head at the +x end, elements behind it"
    assert x[0] - x[-1] + spec.element_length_m == pytest.approx(0.77)
    assert data.xmat[model.body("head").id].reshape(3, 3)[:, 0] == pytest.approx([1, 0, 0])


def test_mass_follows_the_density_just_below_water() -> None:
    model, _ = _compiled()
    spec = RobotSpec()
    masses = [model.body(b).mass[0] for b in BODY_NAMES]
    assert masses == pytest.approx([spec.element_mass_kg] * 8)
    volume = spec.total_length_m * spec.element_width_m * spec.element_height_m
    assert sum(masses) / volume == pytest.approx(980.0)
    assert sum(masses) == pytest.approx(spec.robot_mass_kg)


def test_positive_joint_angles_bend_the_body_to_the_left() -> None:
    model, data = _compiled()

    def yaw(body: str) -> float:
        r = data.xmat[model.body(body).id]
        return math.atan2(r[3], r[0])

    data.qpos[model.jnt_qposadr[model.joint("joint_3").id]] = 0.3
    mujoco.mj_kinematics(model, data)
    assert yaw("element_2") - yaw("element_3") == pytest.approx(0.3), "head side turns counter-clockwise"
    for name in JOINT_NAMES:
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = 0.2
    mujoco.mj_kinematics(model, data)
    xy = data.xpos[[model.body(b).id for b in BODY_NAMES], :2]
    # Concave on the left: the middle of the body bulges to the right of the head-tail chord.
    chord = xy[0] - xy[-1]
    mid = xy[4] - xy[-1]
    assert chord[0] * mid[1] - chord[1] * mid[0] < 0.0


def test_led_sits_on_top_of_the_head_and_glows() -> None:
    model, data = _compiled()
    head = model.body("head").id
    led = data.site_xpos[model.site(LED_SITE).id]
    assert led[:2] == pytest.approx(data.xpos[head][:2])
    assert led[2] > data.xpos[head][2] + RobotSpec().element_height_m / 2
    mat = model.geom(LED_GEOM).matid[0]
    assert model.mat_emission[mat] == pytest.approx(1.0)


@pytest.mark.parametrize("world", sorted(WORLDS))
def test_overhead_camera_looks_straight_down_and_sees_the_whole_arena(world: str) -> None:
    model, data = _compiled(world)
    cam = model.camera(CAMERA_NAME).id
    assert model.cam_mode[cam] == mujoco.mjtCamLight.mjCAMLIGHT_FIXED
    assert model.cam_bodyid[cam] == 0
    np.testing.assert_allclose(data.cam_xmat[cam].reshape(3, 3)[:, 2], [0, 0, 1], atol=1e-12)
    w = WORLDS[world]
    tan_half = math.tan(math.radians(model.cam_fovy[cam]) / 2)
    pos = data.cam_xpos[cam]
    for x in w.arena_x_m:
        assert abs(x - pos[0]) <= pos[2] * tan_half * CAMERA_ASPECT
    for y in w.arena_y_m:
        assert abs(y - pos[1]) <= pos[2] * tan_half


def test_slopes_tilt_gravity_about_y() -> None:
    up, down = WORLDS["slope_up"], WORLDS["slope_down"]
    g = 9.81
    assert up.gravity_m_s2 == pytest.approx((-g * math.sin(math.radians(15)), 0.0, -g * math.cos(math.radians(15))))
    assert down.gravity_m_s2[0] == pytest.approx(-up.gravity_m_s2[0])
    model, _ = _compiled("slope_up")
    assert tuple(model.opt.gravity) == pytest.approx(up.gravity_m_s2)


def test_water_worlds_use_the_ellipsoid_fluid_model_and_dry_worlds_none() -> None:
    model, _ = _compiled("water")
    assert model.opt.density == 1000.0 and model.opt.viscosity == pytest.approx(0.0009)
    for body in BODY_NAMES:
        assert model.geom_fluid[model.geom(f"{body}_casing").id, 0] == 1.0
    assert WORLDS["water"].floor_contact is False and model.nu == 7, "wheels removed for swimming"
    dry, _ = _compiled("flat")
    assert dry.opt.density == 0.0 and dry.opt.viscosity == 0.0


def test_worlds_registry() -> None:
    assert set(WORLDS) == {"flat", "slope_up", "slope_down", "water", "ground_to_water", "friction_change"}
    assert get_world("flat") is WORLDS["flat"]
    assert get_world(WORLDS["water"]) is WORLDS["water"]
    with pytest.raises(ValueError, match="allowed: flat, friction_change, ground_to_water, slope_down, slope_up, water"):
        get_world("lava")
    aquarium = WORLDS["water"]
    assert aquarium.arena_x_m[1] - aquarium.arena_x_m[0] == pytest.approx(2.5)
    assert aquarium.arena_y_m[1] - aquarium.arena_y_m[0] == pytest.approx(0.8)
    assert aquarium.end_line_x_m == pytest.approx(2.5 - 0.15)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"slope_deg": 60.0}, "slope_deg"),
        ({"arena_x_m": (1.0, 0.0)}, "arena_x_m"),
        ({"start_pose": (19.0, 0.0, 0.0)}, "start_pose"),
        ({"fluid": FluidModel()}, "fluid"),
        ({"end_line_x_m": 99.0}, "end_line_x_m"),
    ],
)
def test_world_validation_names_the_field(change: dict[str, object], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(WORLDS["flat"], **change)


def test_world_in_arena() -> None:
    w: World = WORLDS["water"]
    assert w.in_arena(1.0, 0.0) and not w.in_arena(2.6, 0.0) and not w.in_arena(1.0, 0.5)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"total_length_m": 0.0}, "total_length_m"),
        ({"density_kg_m3": float("nan")}, "density_kg_m3"),
        ({"mu_parallel": -0.1}, "mu_parallel"),
        ({"torque_limit_nm": 0.0}, "torque_limit_nm"),
        ({"kp_nm_per_rad": (1.0,) * 6}, "kp_nm_per_rad"),
        ({"kd_nm_s_per_rad": (1.0,) * 6 + (-1.0,)}, "kd_nm_s_per_rad"),
        ({"com_drop_m": 0.1}, "com_drop_m"),
    ],
)
def test_spec_validation_names_the_field_and_range(change: dict[str, object], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        RobotSpec(**change)


def test_spec_defaults_follow_the_seed() -> None:
    spec = RobotSpec()
    assert spec.torque_limit_nm == pytest.approx(0.525)
    assert (spec.mu_parallel, spec.mu_perpendicular) == (0.05, 1.0)
    kp = spec.kp_nm_per_rad
    assert kp[3] == max(kp) > kp[0] and kp == kp[::-1], "middle elements need larger gains (seed sec. IV)"
    model, _ = _compiled("flat", dataclasses.replace(spec, mu_parallel=0.1))
    kv = model.actuator("head_wheel_along").gainprm[2]
    assert kv == pytest.approx(-0.1 * spec.element_mass_kg * 9.81 / 0.02), "friction coefficients reach the model"
