"""The seed's experiment on the model: table 2's initial set walks; the score's rules."""

from __future__ import annotations

import math

import pytest

from hr18.experiment import READING_ERROR_M, constant_step_speed_mps, ramp_score_m, run_ramp, walk
from hr18.params import INITIAL_PARAMS, RAMP_N_STEPS, STEP_PERIOD_S


@pytest.fixture(scope="module")
def initial_ramp():
    return run_ramp(INITIAL_PARAMS, seed=3)


def test_initial_set_walks_forward_on_the_ramp(initial_ramp) -> None:
    assert initial_ramp.distance_m > 1.0
    assert initial_ramp.steps_walked > 10
    assert abs(initial_ramp.score_m - initial_ramp.distance_m) <= READING_ERROR_M
    # the whole ramp is 54 steps at 0.35 s, plus start, stop and 1 s at rest; a fall ends it early
    assert initial_ramp.steps_walked <= RAMP_N_STEPS
    assert initial_ramp.sim_time_s <= 0.3 + 54 * 0.35 + 1.5 or initial_ramp.fell


def test_the_score_is_reproducible_per_seed(initial_ramp) -> None:
    assert run_ramp(INITIAL_PARAMS, seed=3) == initial_ramp
    assert ramp_score_m(initial_ramp.distance_m, initial_ramp.steps_walked, 4) != initial_ramp.score_m


def test_initial_set_walks_a_metre_at_constant_step_length() -> None:
    result = walk(INITIAL_PARAMS, [0.21] * 14)
    assert not result.fell
    assert result.distance_m >= 1.0
    # 0.21 m strides at 2.857 steps/s: 0.105 m per step, 0.30 m/s (the seed's adapted gait)
    assert result.steady_speed_mps == pytest.approx(0.30, rel=0.15)


def test_score_rules() -> None:
    readings = [ramp_score_m(2.0, 10, seed) - 2.0 for seed in range(200)]
    assert all(-READING_ERROR_M <= r <= READING_ERROR_M for r in readings)
    assert min(readings) < -0.04 and max(readings) > 0.04  # uniform over ±5 cm
    assert ramp_score_m(0.5, 0, 1) == 0.0  # fell before completing a step
    assert ramp_score_m(-0.2, 5, 1) == 0.0  # walked backward
    assert ramp_score_m(0.01, 3, 1) >= 0.0
    assert not math.isnan(ramp_score_m(3.0, 54, 0))


def test_constant_step_speed_after_speeding_up() -> None:
    # a 0.15 m stride is 0.075 m per 0.35 s step: 0.214 m/s planned
    speed = constant_step_speed_mps(INITIAL_PARAMS, step_length_m=0.15, duration_s=5.0)
    assert speed == pytest.approx(0.15 / 2.0 / STEP_PERIOD_S, rel=0.15)
