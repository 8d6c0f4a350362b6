"""The MCU's fixed-point integrator against float64 under the study's jump schedule
(amphibot.studies.fixed_point_error), and the golden digest of its state after the schedule.

Here and not in cpg_node's tests: the schedule is the study's (amphibot.studies.switching), and
cpg_node declaring amphibot would make a dependency cycle for colcon.
"""

import hashlib

import numpy as np
import pytest

from amphibot.studies.fixed_point_error import fixed_point_max_error_deg, setpoint_difference_rad
from amphibot.studies.switching import JUMP_INTERVAL_S, JUMP_SCHEDULE, schedule_setpoints
from cpg_node.fixed_point import BACKENDS, FixedPointCpg

GOLDEN_SHA256 = "deea653e943f019661494516fd82dac78cdf00c5c371204b26c00987086486a1"
"""sha256 of the raw state after 20 s of JUMP_SCHEDULE: any machine, numpy version or refactoring
that changes a single bit of the MCU's arithmetic fails here. Regenerate (only for an intended change
of the arithmetic) with, from tests/:
``python -c "import test_fixed_point_error as t; print(t.state_digest(t.run_schedule(20.0)))"``."""


def run_schedule(seconds: float, backend: str = "c") -> FixedPointCpg:
    cpg = FixedPointCpg(JUMP_SCHEDULE[0], backend=backend)
    schedule_setpoints(cpg, JUMP_SCHEDULE, JUMP_INTERVAL_S, seconds)
    return cpg


def state_digest(cpg: FixedPointCpg) -> str:
    state = cpg.state
    raw = b"".join(array.astype("<i8").tobytes() for array in (state.theta, state.r, state.v))
    return hashlib.sha256(raw).hexdigest()


def test_max_difference_to_float64_over_60_s_of_jumps() -> None:
    error_deg = fixed_point_max_error_deg(60.0)
    assert error_deg < 0.5, "issue goal"
    # The Q formats leave orders of magnitude below the goal, so a rounding slip shows here first.
    assert error_deg < 1e-3


def test_difference_does_not_grow_over_time() -> None:
    difference = setpoint_difference_rad(40.0).max(axis=1)
    first, second = difference[:2000].max(), difference[2000:].max()
    assert second < 5.0 * first


def test_two_runs_are_bit_identical() -> None:
    first, second = run_schedule(12.0), run_schedule(12.0)
    for a, b in zip(
        (first.state.theta, first.state.r, first.state.v),
        (second.state.theta, second.state.r, second.state.v),
        strict=True,
    ):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(first.setpoints_raw, second.setpoints_raw)


@pytest.mark.parametrize("backend", BACKENDS)
def test_golden_state_digest(backend: str) -> None:
    assert state_digest(run_schedule(20.0, backend)) == GOLDEN_SHA256
