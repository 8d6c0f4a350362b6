"""first_tick_of_frame agrees with due() on a 10 ms control-tick grid (the lockstep barrier relies on it)."""

import pytest

from tracker_node.frame_clock import FrameClock


@pytest.mark.parametrize("rate_hz", [15.0, 10.0, 7.5, 30.0])
def test_first_tick_of_frame_matches_due(rate_hz):
    clock = FrameClock(rate_hz)
    due_ticks = [k for k in range(3000) if clock.due(k * 0.01)]
    predicted = [FrameClock(rate_hz).first_tick_of_frame(i, 10_000_000) for i in range(len(due_ticks))]
    assert due_ticks == predicted


@pytest.mark.parametrize("rate_hz", [15.0, 7.0, 30.0, 1.0 / 60.0, 12.5])
def test_first_ticks_of_frames_is_first_tick_of_frame_for_each(rate_hz):
    clock = FrameClock(rate_hz)
    assert clock.first_ticks_of_frames(3, 40, 10_000_000) == [clock.first_tick_of_frame(i, 10_000_000)
                                                               for i in range(3, 43)]
