"""The study's analysis of CPG setpoints (amphibot.studies.switching) on the MCU's models: the locked
wave's phase lag, smooth gait switches in the head MCU, and the yardstick of a switched sine.

Across packages (cpg_node's models, measured by amphibot's analysis), so here and not in
cpg_node's tests: cpg_node declaring amphibot would make a dependency cycle for colcon.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from amphibot.studies.fitting import BEST_FLAT_GAIT
from amphibot.studies.switching import (
    JUMP_INTERVAL_S,
    JUMP_SCHEDULE,
    TimeIndexedSine,
    measured_phase_lag,
    segment_amplitude_ratios,
    setpoint_steps,
    switch_excess,
)
from cpg_node.mcu import HeadMcu
from cpg_node.model import FloatCpg
from cpg_node.oscillators import MODELS, OscillatorCpg
from lab_core.robot import N_JOINTS, TICK_NS

GAIT = BEST_FLAT_GAIT
JOINT_LIMIT_RAD = math.pi / 2  # sim_bridge's RobotSpec.joint_limit_rad: the setpoint clamp
NAMES = list(MODELS)


@pytest.mark.parametrize("phase_lag", [0.75, -1.0, 1.5])
@pytest.mark.parametrize("name", NAMES)
def test_the_locked_wave_has_the_gaits_phase_lag(name: str, phase_lag: float) -> None:
    gait = GAIT.with_changes(phase_lag_cycles=phase_lag)
    cpg = OscillatorCpg(gait, name)
    rows = []
    for _ in range(800):
        cpg.step()
        rows.append(cpg.setpoints_rad)
    measured = measured_phase_lag(np.array(rows[-300:]), gait.frequency_hz)
    # the rotation is a time shift on sinusoidal cycles only: Matsuoka's relaxed cycle locks off by up to 0.25
    assert measured == pytest.approx(phase_lag, abs=0.25 if name == "matsuoka" else 0.02)



SWITCH_EXCESS_BOUND_RAD = math.radians(12.0)
"""Largest rise of the per-tick setpoint change at a gait switch of 40 s of ``JUMP_SCHEDULE`` (see
``switch_excess``) for every CPG, with the defaults. The phase model's largest is at the switch from
the last gait back to the first (the tail's A_L drops by 20° and A_R rises by 20°, and seed eq. 3
moves r by ΔR/4 in the first tick); a time-indexed sine switched at once rises by far more."""


@pytest.mark.parametrize("name", NAMES)
def test_head_mcu_runs_each_model_within_the_joint_limits_and_switches_smoothly(name: str) -> None:
    mcu, single = HeadMcu(JUMP_SCHEDULE[0], oscillator=name), HeadMcu(JUMP_SCHEDULE[0], oscillator=name)
    assert mcu.integrator_name == "float64" and isinstance(mcu.cpg, OscillatorCpg)
    ticks_per_gait = round(JUMP_INTERVAL_S * 1e9 / TICK_NS)
    for k, gait in enumerate(JUMP_SCHEDULE):
        for m in (mcu, single):
            m.receive(gait, k * ticks_per_gait * TICK_NS)
    rows = mcu.step_ticks(0, len(JUMP_SCHEDULE) * ticks_per_gait)
    assert rows.shape == (len(JUMP_SCHEDULE) * ticks_per_gait, N_JOINTS)
    assert np.all(np.isfinite(rows)) and np.abs(rows).max() < JOINT_LIMIT_RAD
    np.testing.assert_array_equal(rows[:250], [single.step(t * TICK_NS) for t in range(250)])
    assert mcu.gait == JUMP_SCHEDULE[-1]
    excess = switch_excess(np.abs(np.diff(rows, axis=0, prepend=0.0)), ticks_per_gait)
    assert excess.size == len(JUMP_SCHEDULE) - 1 and excess.max() <= SWITCH_EXCESS_BOUND_RAD
    # Smooth, but the limit-cycle models without a forcing lose their wave in the big Φ jump (gait 4:
    # Φ = −1 → −2): the mismatched dissipative coupling damps faster (≈ (k/2)(1 − cos 51°) per link)
    # than Van der Pol/Rayleigh grow back (a p²/2 = 0.5 /s), so the tail ends gait 4 far below A.
    ratios = segment_amplitude_ratios(rows, JUMP_SCHEDULE, ticks_per_gait)
    if name in ("van_der_pol", "rayleigh"):
        assert ratios[4] < 0.3 and ratios[:4].min() > 0.9
    else:
        assert ratios.min() > 0.85


def test_switch_excess_sees_the_jumps_of_a_switched_sine_and_not_the_phase_models() -> None:
    ticks_per_gait = round(JUMP_INTERVAL_S * 1e9 / TICK_NS)
    sine = switch_excess(setpoint_steps(TimeIndexedSine(JUMP_SCHEDULE[0]), JUMP_SCHEDULE, JUMP_INTERVAL_S, 40.0),
                         ticks_per_gait)
    phase = switch_excess(setpoint_steps(FloatCpg(JUMP_SCHEDULE[0]), JUMP_SCHEDULE, JUMP_INTERVAL_S, 40.0),
                          ticks_per_gait)
    assert sine.max() > math.radians(30.0)
    assert phase.max() <= SWITCH_EXCESS_BOUND_RAD
