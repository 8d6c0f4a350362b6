"""WalkParams: table 2's box, its messages, the vector view, the timing constants."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hr18.params import (
    CANDIDATE_1,
    CANDIDATE_2,
    INITIAL,
    LOWER,
    PARAM_NAMES,
    PARAM_UNITS,
    RAMP_N_LENGTHS,
    RAMP_N_STEPS,
    STEP_PERIOD_S,
    TICKS_PER_STEP,
    UPPER,
    WalkParams,
)


def test_table_2_sets_lie_in_the_box() -> None:
    for values in (INITIAL, CANDIDATE_1, CANDIDATE_2, LOWER, UPPER):
        WalkParams(*values)
    assert all(lo < hi for lo, hi in zip(LOWER, UPPER, strict=True))
    assert len(PARAM_NAMES) == len(PARAM_UNITS) == 5


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("backward_forward_ratio", 3.1, "backward_forward_ratio = 3.1 is outside [-2.0, -0.5] (table 2)"),
        ("step_height_mm", -1.0, "step_height_mm = -1.0 is outside [0.0, 50.0] (table 2)"),
        ("lateral_position_mm", 120.0, "lateral_position_mm = 120.0 is outside [50.0, 100.0] (table 2)"),
        ("swing_roll_deg", 0.5, "swing_roll_deg = 0.5 is outside [-8.0, 0.0] (table 2)"),
        ("body_pitch_deg", 25.0, "body_pitch_deg = 25.0 is outside [0.0, 20.0] (table 2)"),
    ],
)
def test_out_of_box_names_the_field_and_the_bounds(name: str, value: float, message: str) -> None:
    fields = dict(zip(PARAM_NAMES, INITIAL, strict=True))
    fields[name] = value
    with pytest.raises(ValueError) as error:
        WalkParams(**fields)
    assert str(error.value) == message


@pytest.mark.parametrize("bad", [math.nan, math.inf, "75", True, None])
def test_non_numbers_are_refused(bad: object) -> None:
    fields = dict(zip(PARAM_NAMES, INITIAL, strict=True))
    fields["lateral_position_mm"] = bad
    with pytest.raises(ValueError, match=r"lateral_position_mm = .* is not a finite number; allowed \[50.0, 100.0\]"):
        WalkParams(**fields)


def test_vector_round_trip_and_length_check() -> None:
    p = WalkParams(*CANDIDATE_1)
    vector = p.as_vector()
    assert vector.dtype == np.float64 and vector.shape == (5,)
    assert WalkParams.from_vector(vector) == p
    with pytest.raises(ValueError, match="vector has 4 entries; WalkParams needs 5"):
        WalkParams.from_vector(vector[:4])
    with pytest.raises(ValueError, match="step_height_mm = 60.0 is outside"):
        WalkParams.from_vector([-1.0, 60.0, 75.0, -4.0, 15.0])


def test_units_conversions() -> None:
    p = WalkParams(*INITIAL)
    assert p.step_height_m == pytest.approx(0.025)
    assert p.lateral_position_m == pytest.approx(0.075)
    assert p.swing_roll_rad == pytest.approx(math.radians(-4.0))
    assert p.body_pitch_rad == pytest.approx(math.radians(15.0))


def test_step_timing_and_ramp_counts() -> None:
    # 1 / 2.85 s = 35.09 ticks of 10 ms, rounded to the nearest whole tick
    assert TICKS_PER_STEP == 35
    assert STEP_PERIOD_S == pytest.approx(0.35)
    assert RAMP_N_LENGTHS == 27 and RAMP_N_STEPS == 54
