"""The MCU waits for its radio (issue 23): held still until the first gait, unchanged when a gait came first."""

from __future__ import annotations

import numpy as np
import pytest

from cpg_node.mcu import HeadMcu, held
from lab_core.gait import OPERATOR_GAIT, GaitParams
from lab_core.robot import TICK_NS

STUDY_GAIT = GaitParams.straight(1.0, np.radians(33.0), 0.6, 0.7)


@pytest.mark.parametrize("oscillator", ["phase", "matsuoka"])
@pytest.mark.parametrize("integrator", ["fixed_point", "float64"])
def test_nothing_received_holds_every_setpoint_at_zero_and_reports_the_held_gait(integrator, oscillator):
    mcu = HeadMcu(OPERATOR_GAIT, integrator, oscillator, hold_until_gait=True)
    reports = []
    mcu.on_apply = lambda t, g, r: reports.append((t, g, r))
    assert mcu.next_change(0, 10).gait == held(OPERATOR_GAIT)
    assert not np.any(mcu.step_ticks(0, 600))
    assert reports == [(0, held(OPERATOR_GAIT), True)]
    # the first gait grows from zero, no jump: at most the ordinary per-tick change of a start
    mcu.receive(OPERATOR_GAIT, 600 * TICK_NS)
    rows = mcu.step_ticks(600, 300)
    assert reports[-1] == (600 * TICK_NS, OPERATOR_GAIT, False)
    assert abs(rows[0]).max() < np.radians(1.0) and abs(rows).max() > np.radians(30.0)


@pytest.mark.parametrize("integrator", ["fixed_point", "float64"])
def test_a_gait_received_before_the_first_tick_powers_on_bit_for_bit_as_without_the_hold(integrator):
    """What every study does (its first gait goes out at the frame of tick 0): no result changes."""
    runs = []
    for hold in (False, True):
        mcu = HeadMcu(OPERATOR_GAIT, integrator, hold_until_gait=hold)
        reports = []
        mcu.on_apply = lambda t, g, r, reports=reports: reports.append((t, g, r))
        mcu.receive(STUDY_GAIT, TICK_NS)
        runs.append((mcu.step_ticks(0, 400).tobytes(), reports))
    assert runs[0] == runs[1]
    assert runs[1][1][0] == (0, OPERATOR_GAIT, True)


def test_without_the_hold_the_power_on_gait_runs_at_once():
    mcu = HeadMcu(OPERATOR_GAIT)
    assert abs(mcu.step_ticks(0, 300)).max() > np.radians(30.0)
