"""The lockstep pacer (issue 23: `amphibot drive --mode lockstep` ran ~10x real time, too fast to steer)."""

from __future__ import annotations

import pytest

from lab_core.robot import TICK_NS
from sim_bridge.pacing import LockstepPacer

MS = 1_000_000


def test_ticks_are_announced_at_the_wall_clock_times_of_their_sim_times():
    pacer = LockstepPacer(1.0)
    assert pacer.due_ns(0, 5 * MS) == 5 * MS  # the first announcement sets the origin
    # a frame of 7 ticks computed in 4 ms: the next announcement waits until 70 ms after the origin
    assert pacer.due_ns(7, 9 * MS) == 5 * MS + 7 * TICK_NS
    assert pacer.due_ns(700, 5 * MS + 7 * TICK_NS) == 5 * MS + 700 * TICK_NS  # 7 s of sim: 7 s of wall


def test_a_factor_runs_that_many_times_the_wall_clock():
    pacer = LockstepPacer(2.0)
    pacer.due_ns(0, 0)
    assert pacer.due_ns(100, 0) == 100 * TICK_NS // 2


def test_a_bridge_that_fell_behind_does_not_race_and_a_sim_restart_starts_again():
    pacer = LockstepPacer(1.0)
    pacer.due_ns(0, 0)
    late = 10 * TICK_NS + 500 * MS  # tick 10 answered half a second late
    assert pacer.due_ns(10, late) == late
    assert pacer.due_ns(20, late) == late + 10 * TICK_NS, "paced from where it is"
    assert pacer.due_ns(0, late + 1) == late + 1, "tick 0 again (a restarted sim): a new origin"


def test_the_factor_must_be_positive():
    with pytest.raises(ValueError, match="factor = 0"):
        LockstepPacer(0)
