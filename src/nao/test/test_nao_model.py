"""The built model: table 4.1's parts, table 4.3's joints and gears, the motors as actuators."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from nao.model import (
    DEFAULT_PHYSICAL,
    JOINT_NAMES,
    JOINT_POSITIONS_M,
    TABLE_4_1,
    NaoPhysical,
    build_spec,
    joint_motor,
    to_mujoco,
)
from nao.motor import M1


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return build_spec().compile()


def _geom_world(model: mujoco.MjModel, name: str) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    g = model.geom(name)
    trunk = data.body("trunk").xpos
    return data.geom(name).xpos - trunk, g.size * 2


def test_table_4_1_masses_positions_and_sizes(model: mujoco.MjModel) -> None:
    for part in TABLE_4_1:
        for right in (False, True) if part.name.startswith("left") else (False,):
            name = part.name.replace("left", "right") if right else part.name
            g = model.geom(name)
            position, size = _geom_world(model, name)
            expected_mass = part.mass_kg
            expected_pos = np.array(to_mujoco(part.position_m, right))
            if part.name == "head":  # appendix A: 0.1 kg (table 4.1: 0.2)
                expected_mass = 0.1
            if part.name == "trunk":
                expected_mass = 1.2171
            if part.name == "left_shank":  # appendix A: z -0.255 (table 4.1: -0.280)
                expected_pos[2] = -0.255
            body_mass = model.body_mass[g.bodyid[0]] if part.name not in ("trunk", "head") else None
            if body_mass is not None:
                assert body_mass == pytest.approx(expected_mass)
            assert position.tolist() == pytest.approx(expected_pos.tolist(), abs=1e-9), name
            sx, sy, sz = part.size_m
            assert size.tolist() == pytest.approx([sy, sx, sz]), name
    assert model.body("trunk").mass[0] == pytest.approx(1.2171 + 0.1)
    assert float(np.sum(model.body_mass)) == pytest.approx(3.9051)
    assert NaoPhysical(head_mass_kg=0.2).total_mass_kg == pytest.approx(4.0051)


def test_table_4_3_joints_gears_and_motors(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    trunk = data.body("trunk").xpos
    where = {"hip_pitch": "hip", "hip_roll": "hip", "knee_pitch": "knee", "ankle_pitch": "ankle", "ankle_roll": "ankle",
             "shoulder_pitch": "shoulder", "elbow_pitch": "elbow"}
    gears = {"hip_pitch": 130.85, "hip_roll": 201.3, "knee_pitch": 130.85, "ankle_pitch": 130.85, "ankle_roll": 201.3,
             "shoulder_pitch": 150.85, "elbow_pitch": 150.85}
    assert model.nu == len(JOINT_NAMES) == 14
    for name in JOINT_NAMES:
        side, _, base = name.partition("_")
        anchor = data.joint(name).xanchor - trunk
        assert anchor.tolist() == pytest.approx(list(to_mujoco(JOINT_POSITIONS_M[where[base]], side == "right")), abs=1e-9)
        motor = joint_motor(name)
        assert motor.gear_ratio == gears[base]
        act = model.actuator(name)
        assert act.gainprm[0] == pytest.approx(motor.gear_ratio * motor.torque_constant_nm_per_a / motor.resistance_ohm)
        assert act.forcerange.tolist() == pytest.approx([-motor.max_torque_nm, motor.max_torque_nm])
        assert act.ctrlrange[1] == motor.max_voltage_v
    assert joint_motor("left_knee_pitch").resistance_ohm == M1.resistance_ohm
    assert joint_motor("right_elbow_pitch").resistance_ohm == 23.1


def test_actuator_force_equals_the_motor_model() -> None:
    model = build_spec().compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    i = model.actuator("left_knee_pitch").id
    dof = model.jnt_dofadr[model.joint("left_knee_pitch").id]
    motor = joint_motor("left_knee_pitch")
    for volts, speed in ((5.0, 0.0), (18.0, 3.0), (30.0, 0.0), (-4.0, -1.0)):
        data.ctrl[:] = 0.0
        data.ctrl[i] = volts
        data.qvel[dof] = speed
        mujoco.mj_forward(model, data)
        assert data.actuator_force[i] == pytest.approx(float(motor.joint_torque_nm(volts, speed)))


def test_physical_is_validated() -> None:
    with pytest.raises(ValueError, match="head_mass_kg"):
        NaoPhysical(head_mass_kg=-1.0)
    with pytest.raises(ValueError, match="shank_centre_z_m"):
        NaoPhysical(shank_centre_z_m=0.1)
    assert DEFAULT_PHYSICAL.total_mass_kg == pytest.approx(3.9051)
