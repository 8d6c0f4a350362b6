"""The head MCU's bound on a gait's apply time (cpg_node.mcu.check_apply_time)."""

from __future__ import annotations

import pytest

from cpg_node.mcu import check_apply_time

S = 1_000_000_000
LEAD = 60 * S


@pytest.mark.parametrize("stamp_ns", [0, 5 * S, 100 * S, 100 * S + LEAD])
def test_past_present_and_near_future_stamps_pass(stamp_ns):
    check_apply_time(stamp_ns, stamp_ns % S, 100 * S, LEAD)


@pytest.mark.parametrize("stamp_ns, nanosec, match", [
    (100 * S + LEAD + 1, 1, "ahead of the MCU's clock"),
    (10**18, 0, "max_gait_lead_s"),
    (-S, 0, "allowed >= 0"),
    (0, S, "nanosec"),
])
def test_future_negative_and_malformed_stamps_are_refused(stamp_ns, nanosec, match):
    with pytest.raises(ValueError, match=match):
        check_apply_time(stamp_ns, nanosec, 100 * S, LEAD)
