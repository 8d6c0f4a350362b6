"""The operator's gait parameters are refused in the units typed (issue 23: `ros2 param set /cpg_node
amplitude_deg 500`, an integer the descriptor's floating-point range does not check, was refused as
`amplitude_left_rad = 4.36 ... <= 0.7 rad`)."""

from __future__ import annotations

import pytest

from cpg_node.node import gait_from_values

BASE = {"frequency_hz": 1.0, "amplitude_deg": 40.0, "turn": 0.0, "phase_lag_cycles": 0.75, "amplitude_gain": 1.0}


@pytest.mark.parametrize("value", [500, 500.0, -1])
def test_an_amplitude_out_of_range_is_named_in_degrees(value):
    with pytest.raises(ValueError) as err:
        gait_from_values({**BASE, "amplitude_deg": value})
    text = str(err.value)
    assert text.startswith(f"amplitude_deg = {value!r} is out of range") and text.endswith("80.2141 deg"), text
    assert "rad" not in text


def test_a_turn_that_pushes_one_side_past_its_bound_is_named_in_degrees_with_the_limit_at_that_turn():
    with pytest.raises(ValueError) as err:
        gait_from_values({**BASE, "amplitude_deg": 70, "turn": 0.5})
    assert str(err.value) == ("amplitude_deg = 70 with turn = 0.5 puts one side at 52.5 deg, allowed at most "
                              "40.107 deg a side: amplitude_deg <= 53.4761 deg at this turn")
    assert gait_from_values({**BASE, "amplitude_deg": 53.47, "turn": 0.5}).amplitude_left_rad <= 0.7
