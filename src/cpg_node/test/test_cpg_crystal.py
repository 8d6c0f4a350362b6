"""The MCU's crystal: the C firmware's own 10 ms timer thread (Firmware.start_clock), without Python's lock."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from cpg_node.mcu import HeadMcu
from lab_core.gait import OPERATOR_GAIT
from lab_core.robot import TICK_NS

pytestmark = pytest.mark.serial


def take(crystal, n: int) -> list:
    got: list = []
    deadline = time.monotonic() + 30.0
    while len(got) < n and time.monotonic() < deadline:
        ticks, dropped = crystal.take_ticks(0.1)
        assert dropped == 0
        got += ticks
    return got


def test_the_crystal_ticks_every_10_ms_with_the_setpoints_of_the_mcu_s_own_steps():
    mcu, reference = HeadMcu(OPERATOR_GAIT), HeadMcu(OPERATOR_GAIT)
    crystal = mcu.crystal()
    mcu.prepare(0)
    assert crystal.start_clock(TICK_NS, 0, 1000) == "normal scheduling (realtime_priority = 0)"
    try:
        got = take(crystal, 100)
    finally:
        crystal.stop_clock()
    wake = np.array([w for w, _, _, _ in got])
    assert len(got) >= 100
    assert np.diff(wake).mean() == pytest.approx(TICK_NS, rel=0.05), "absolute deadlines: no drift"
    rows = reference.step_ticks(0, len(got))
    assert [sp for _, _, _, sp in got] == [tuple(row) for row in rows], "the firmware's steps, bit for bit"


def test_a_gait_applied_between_two_ticks_runs_from_the_next_and_python_s_lock_does_not_stop_the_crystal():
    mcu = HeadMcu(OPERATOR_GAIT)
    crystal = mcu.crystal()
    mcu.prepare(0)
    crystal.start_clock(TICK_NS, 0, 1000)
    try:
        before = take(crystal, 20)
        # hold Python's lock in one C call (the regex engine backtracking never lets go of it), as a long
        # callback or a GC pass in the node would: the crystal keeps its deadlines meanwhile
        t0 = time.monotonic_ns()
        assert re.match(r"(a+)+$", "a" * 22 + "b") is None
        held_ns = time.monotonic_ns() - t0
        during, _ = crystal.take_ticks(0.0)
        mcu.receive(OPERATOR_GAIT.with_changes(amplitude_left_rad=0.0, amplitude_right_rad=0.0))
        mcu.prepare(10**18)  # due: it runs from the crystal's next tick
        after = take(crystal, 80)
    finally:
        crystal.stop_clock()
    assert all(missed == 0 for _, _, missed, _ in before + during + after)
    assert held_ns > 5 * TICK_NS and len(during) >= 0.8 * held_ns / TICK_NS, (held_ns, len(during))
    assert max(error for _, error, _, _ in during) < TICK_NS, "no tick waited for Python's lock"
    assert max(abs(v) for v in after[-1][3]) < max(abs(v) for v in before[-1][3]), "the zero-amplitude gait runs"


def test_the_crystal_refuses_what_it_cannot_do():
    crystal = HeadMcu(OPERATOR_GAIT).crystal()
    with pytest.raises(RuntimeError, match="not running"):
        crystal.take_ticks(0.0)
    with pytest.raises(ValueError, match="period_ns"):
        crystal.start_clock(10, 0, 10)
    crystal.start_clock(TICK_NS, 0, 10)
    try:
        with pytest.raises(RuntimeError, match="runs already"):
            crystal.start_clock(TICK_NS, 0, 10)
        time.sleep(0.3)  # 30 ticks into a queue of 10: the oldest are dropped, and said so
        ticks, dropped = crystal.take_ticks(0.0)
        assert len(ticks) == 10 and dropped >= 15
    finally:
        crystal.stop_clock()
    crystal.stop_clock()  # twice: nothing


def test_models_without_the_c_program_have_no_crystal():
    assert HeadMcu(OPERATOR_GAIT, "float64").crystal() is None
    assert HeadMcu(OPERATOR_GAIT, oscillator="van_der_pol").crystal() is None
