"""NaoSim: one 5 ms controller period per step, the P controller's voltage, readings."""

from __future__ import annotations

import numpy as np
import pytest

from nao.model import JOINT_INDEX, JOINT_NAMES
from nao.sim import CONTROL_PERIOD_S, NaoSim


def test_a_period_is_five_physics_steps_and_the_voltage_is_the_clipped_p_law() -> None:
    sim = NaoSim()
    assert sim.n_substeps == 5 and CONTROL_PERIOD_S == 0.005
    goals = np.zeros(len(JOINT_NAMES))
    goals[JOINT_INDEX["left_knee_pitch"]] = 0.05  # 150 V/rad · 0.05 = 7.5 V
    goals[JOINT_INDEX["right_knee_pitch"]] = 1.0  # 150 V: clipped to 18 V
    before = sim.joint_positions_rad()
    sim.step(goals)
    v = sim.voltages_v()
    assert v[JOINT_INDEX["left_knee_pitch"]] == pytest.approx(150.0 * (0.05 - before[JOINT_INDEX["left_knee_pitch"]]))
    assert v[JOINT_INDEX["right_knee_pitch"]] == pytest.approx(18.0)
    assert sim.tick == 1 and sim.time_s == pytest.approx(0.005)
    assert sim.model.opt.timestep * sim.n_substeps == pytest.approx(CONTROL_PERIOD_S)
    for _ in range(99):
        sim.step(goals)
    assert sim.joint_positions_rad()[JOINT_INDEX["right_knee_pitch"]] > 0.5  # the knee bends towards its goal
    assert sim.time_s == pytest.approx(0.5)


def test_standing_still_and_input_checks() -> None:
    sim = NaoSim()
    for _ in range(200):  # 1 s holding the straight pose
        sim.step(np.zeros(len(JOINT_NAMES)))
    assert sim.trunk_tilt_rad() < 0.01
    assert sim.trunk_position()[2] == pytest.approx(0.35, abs=0.005)
    assert sim.marker_position()[2] == pytest.approx(sim.trunk_position()[2] + 0.09, abs=1e-6)
    with pytest.raises(ValueError, match="shape"):
        sim.step(np.zeros(3))
    with pytest.raises(ValueError, match="non-finite"):
        sim.step(np.full(len(JOINT_NAMES), np.nan))
    sim.reset()
    assert sim.tick == 0 and np.all(sim.joint_positions_rad() == 0.0)
