"""The MuJoCo model: structure, the seed's dimensions and masses, names, the start keyframe."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hr18.model import (
    CAMERA_NAME,
    DEFAULT_PHYSICAL,
    JOINT_NAMES,
    MARKER_SITE,
    START_KEY,
    Hr18Physical,
    build_spec,
    joint_range_rad,
    start_pose_rad,
)
from hr18.walking import COM_HEIGHT_M


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return build_spec().compile()


def test_joints_actuators_and_names(model: mujoco.MjModel) -> None:
    assert len(JOINT_NAMES) == 22
    hinge_names = [model.joint(j).name for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert hinge_names == list(JOINT_NAMES)
    assert [model.actuator(a).name for a in range(model.nu)] == list(JOINT_NAMES)
    for name in ("pelvis", "torso", "left_foot", "right_foot"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, MARKER_SITE) >= 0
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA_NAME) >= 0
    assert {model.sensor(i).name for i in range(model.nsensor)} == {"gyro", "accel"}


def test_servos_are_dx117_like(model: mujoco.MjModel) -> None:
    assert np.allclose(model.actuator_gainprm[:, 0], DEFAULT_PHYSICAL.servo_kp_nm_per_rad)
    assert np.allclose(model.actuator_biasprm[:, 2], -DEFAULT_PHYSICAL.servo_kv_nm_s_per_rad)
    assert np.allclose(model.actuator_forcerange, [[-3.28, 3.28]] * 22)
    # 434.78 deg/s (60 deg per 0.138 s) in rad/s
    assert DEFAULT_PHYSICAL.servo_max_speed_rad_s == pytest.approx(math.radians(60.0 / 0.138), rel=1e-4)


def test_mass_height_and_feet(model: mujoco.MjModel) -> None:
    total = float(model.body_subtreemass[model.body("pelvis").id])
    assert 3.5 <= total < 4.0
    assert total == pytest.approx(DEFAULT_PHYSICAL.total_mass_kg)
    data = mujoco.MjData(model)
    data.qpos[2] = DEFAULT_PHYSICAL.thigh_length_m + DEFAULT_PHYSICAL.shank_length_m + DEFAULT_PHYSICAL.ankle_height_m
    data.qpos[3] = 1.0  # all joints at zero: standing straight, soles on the floor
    mujoco.mj_forward(model, data)
    top = max(data.geom_xpos[g][2] + model.geom_size[g][2] for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX)
    assert top == pytest.approx(0.55, abs=0.005)
    for side in ("left", "right"):
        foot = model.body(f"{side}_foot")
        size = model.geom_size[foot.geomadr[0]]
        assert 2 * size[0] == pytest.approx(0.125) and 2 * size[1] == pytest.approx(0.090)
        sole = data.geom_xpos[foot.geomadr[0]][2] - size[2]
        assert sole == pytest.approx(0.0, abs=1e-12)


def test_start_keyframe_stands_on_flat_feet_with_the_assumed_com_height(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(START_KEY).id)
    mujoco.mj_forward(model, data)
    for side, sign in (("left", 1.0), ("right", -1.0)):
        foot = model.body(f"{side}_foot")
        assert np.allclose(data.xmat[foot.id].reshape(3, 3), np.eye(3), atol=1e-9)
        assert data.xpos[foot.id][1] == pytest.approx(sign * 0.075)
        assert data.geom_xpos[foot.geomadr[0]][2] - model.geom_size[foot.geomadr[0]][2] == pytest.approx(0.0, abs=1e-9)
    assert data.subtree_com[model.body("pelvis").id][2] == pytest.approx(COM_HEIGHT_M, abs=0.01)
    assert np.allclose(data.ctrl, start_pose_rad())
    for name, angle in zip(JOINT_NAMES, start_pose_rad(), strict=True):
        low, high = joint_range_rad(name)
        assert low <= angle <= high, name


def test_physical_parameters_validate_and_reach_the_model() -> None:
    with pytest.raises(ValueError, match=r"thigh_mass_kg = -1.0 must be a positive finite number"):
        Hr18Physical(thigh_mass_kg=-1.0)
    heavy = build_spec(Hr18Physical(torso_mass_kg=1.2, floor_friction=0.5)).compile()
    assert float(heavy.body_subtreemass[1]) == pytest.approx(DEFAULT_PHYSICAL.total_mass_kg + 0.25)
    assert heavy.geom_friction[heavy.geom("floor").id][0] == pytest.approx(0.5)


def test_build_spec_takes_single_overrides() -> None:
    slippery = build_spec(floor_friction=0.4).compile()
    assert slippery.geom_friction[slippery.geom("floor").id][0] == pytest.approx(0.4)
    with pytest.raises(ValueError, match=r"\['floor_fiction'\] are not fields of Hr18Physical"):
        build_spec(floor_fiction=0.4)
    with pytest.raises(ValueError, match="floor_friction = -0.4 must be a positive finite number"):
        build_spec(floor_friction=-0.4)
