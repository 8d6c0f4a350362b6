"""Hr18Sim: substeps, the tick clock, readings, standing, falling, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hr18.controller import Hr18Board, StabilizerGains
from hr18.experiment import FALL_TILT_RAD, standing_check
from hr18.model import JOINT_NAMES, start_pose_rad
from hr18.params import INITIAL_PARAMS
from hr18.sim import Hr18Sim, substeps_per_tick


def test_substeps_must_divide_the_tick() -> None:
    assert substeps_per_tick(0.002) == 5
    assert substeps_per_tick(0.001) == 10
    for bad in (0.003, 0.0, -0.001, math.nan, 0.02):
        with pytest.raises(ValueError, match="physics_dt_s"):
            substeps_per_tick(bad)
    with pytest.raises(ValueError, match="physics_dt_s = 0.003"):
        Hr18Sim(physics_dt_s=0.003)


def test_reset_readings_and_tick_clock() -> None:
    sim = Hr18Sim()
    assert sim.tick == 0 and sim.time_s == 0.0
    assert np.allclose(sim.joint_positions_rad(), start_pose_rad())
    for _ in range(50):
        sim.step(start_pose_rad())
    assert sim.tick == 50 and sim.time_s == 0.5
    assert sim.gyro_rad_s().shape == (3,) and sim.accel_m_s2().shape == (3,)
    # at rest the accelerometer feels gravity along the pelvis's z
    assert sim.accel_m_s2()[2] == pytest.approx(9.81, abs=0.1)
    assert np.all(np.abs(sim.gyro_rad_s()) < 0.05)
    assert sim.trunk_tilt_rad() < math.radians(2.0)
    assert sim.marker_position()[2] > 0.25
    assert np.all(np.abs(sim.joint_torques_nm()) <= 3.28 + 1e-9)
    assert sim.joint_velocities_rad_s().shape == (len(JOINT_NAMES),)
    sim.reset()
    assert sim.tick == 0 and np.allclose(sim.joint_positions_rad(), start_pose_rad())


def test_setpoints_are_checked() -> None:
    sim = Hr18Sim()
    with pytest.raises(ValueError, match=r"shape \(21,\)"):
        sim.step(np.zeros(21))
    bad = start_pose_rad()
    bad[3] = math.nan
    with pytest.raises(ValueError, match="non-finite entries at \\[3\\]"):
        sim.step(bad)


def test_standing_robot_stays_up_for_3_s() -> None:
    result = standing_check(3.0)
    assert not result.fell and not result.board_fallen
    assert result.max_tilt_rad < math.radians(2.0)


def test_a_pushed_robot_is_detected_as_fallen() -> None:
    result = standing_check(2.0, push_n=30.0)  # 3 N·s into the upper body
    assert result.fell and result.max_tilt_rad > FALL_TILT_RAD
    assert result.board_fallen  # the board's accelerometer saw it too


def test_servo_torque_follows_the_motor_line() -> None:
    sim = Hr18Sim()
    target = start_pose_rad()
    knee = JOINT_NAMES.index("left_knee")
    target[knee] += 1.0  # far off: the servo saturates
    for _ in range(8):
        sim.step(target)
        speed = sim.joint_velocities_rad_s()[knee]
        limit = 3.28 * min(1.0, max(0.0, 1.0 - speed / sim.physical.servo_max_speed_rad_s))
        assert sim.joint_torques_nm()[knee] <= limit + 0.05


def _trajectory() -> bytes:
    sim = Hr18Sim()
    board = Hr18Board(INITIAL_PARAMS)
    board.start_walking([0.15] * 3)
    chunks = []
    for _ in range(150):
        setpoints = board.step(sim.tick, sim.gyro_rad_s(), sim.accel_m_s2())
        sim.step(setpoints)
        chunks += [setpoints.tobytes(), sim.data.qpos.tobytes(), sim.data.qvel.tobytes()]
    return b"".join(chunks)


def test_sim_and_board_are_deterministic_bit_for_bit() -> None:
    assert _trajectory() == _trajectory()


def test_the_gyro_stabilizer_catches_a_push_the_bare_servos_do_not() -> None:
    off = StabilizerGains(**{name: 0.0 for name in StabilizerGains.__dataclass_fields__})
    assert not standing_check(3.0, push_n=10.0).fell  # 1 N·s forward into the upper body
    assert standing_check(3.0, push_n=10.0, gains=off).fell
