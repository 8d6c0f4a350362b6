"""GaitParams: conventions, bounds and validation messages."""

import dataclasses
import math

import numpy as np
import pytest

from lab_core.gait import (
    AMPLITUDE_GAIN_MAX,
    AMPLITUDE_SIDE_MAX_RAD,
    FREQUENCY_MAX_HZ,
    PHASE_LAG_MAX_CYCLES,
    GaitParams,
)

VALID = GaitParams(1.0, 0.3, 0.2, 0.75, 0.5)


def test_straight_splits_the_tail_amplitude_equally() -> None:
    gait = GaitParams.straight(1.0, math.radians(40.0), 0.75, 1.0)
    assert gait.amplitude_left_rad == gait.amplitude_right_rad == math.radians(20.0)
    assert gait.amplitude_rad == pytest.approx(math.radians(40.0))


def test_alphas_are_linear_from_head_gain_to_one_at_the_tail() -> None:
    alphas = GaitParams.straight(1.0, 0.5, 0.75, 0.2).alphas(7)
    assert alphas[0] == 0.2 and alphas[-1] == 1.0
    np.testing.assert_allclose(np.diff(alphas), 0.8 / 6, rtol=1e-12)
    with pytest.raises(ValueError, match="n_joints"):
        VALID.alphas(1)


def test_with_changes_returns_a_validated_copy() -> None:
    changed = VALID.with_changes(frequency_hz=2.0)
    assert changed.frequency_hz == 2.0 and VALID.frequency_hz == 1.0
    with pytest.raises(ValueError, match="frequency_hz"):
        VALID.with_changes(frequency_hz=-1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        VALID.frequency_hz = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("frequency_hz", FREQUENCY_MAX_HZ),
        ("amplitude_left_rad", 0.0),
        ("amplitude_right_rad", AMPLITUDE_SIDE_MAX_RAD),
        ("phase_lag_cycles", -PHASE_LAG_MAX_CYCLES),
        ("phase_lag_cycles", PHASE_LAG_MAX_CYCLES),
        ("amplitude_gain", 0.0),
        ("amplitude_gain", AMPLITUDE_GAIN_MAX),
    ],
)
def test_bounds_are_inclusive(field: str, value: float) -> None:
    assert getattr(VALID.with_changes(**{field: value}), field) == value


@pytest.mark.parametrize(
    ("field", "value", "allowed"),
    [
        ("frequency_hz", 0.0, "0.0 < frequency_hz <= 3.0 Hz"),
        ("frequency_hz", 3.01, "0.0 < frequency_hz <= 3.0 Hz"),
        ("frequency_hz", math.nan, "0.0 < frequency_hz <= 3.0 Hz"),
        ("amplitude_left_rad", -0.01, "0.0 <= amplitude_left_rad <= 0.7 rad"),
        ("amplitude_left_rad", math.inf, "0.0 <= amplitude_left_rad <= 0.7 rad"),
        ("amplitude_right_rad", 0.71, "0.0 <= amplitude_right_rad <= 0.7 rad"),
        ("phase_lag_cycles", -2.5, "-2.0 <= phase_lag_cycles <= 2.0 cycles"),
        ("phase_lag_cycles", -math.inf, "-2.0 <= phase_lag_cycles <= 2.0 cycles"),
        ("amplitude_gain", 1.6, "0.0 <= amplitude_gain <= 1.5"),
        ("amplitude_gain", "1", "0.0 <= amplitude_gain <= 1.5"),
        ("amplitude_gain", True, "0.0 <= amplitude_gain <= 1.5"),
    ],
)
def test_invalid_values_are_rejected_naming_field_and_range(field: str, value: object, allowed: str) -> None:
    with pytest.raises(ValueError) as error:
        VALID.with_changes(**{field: value})
    assert str(error.value).startswith(f"{field} = ")
    assert allowed in str(error.value)
