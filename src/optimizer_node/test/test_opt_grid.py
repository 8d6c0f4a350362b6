"""The seed's systematic grid: its points and settings (the ask/tell contract: test_opt_contract)."""

from __future__ import annotations

import math

import pytest

from optimizer_node.ask_tell import Status
from optimizer_node.optimizers import make_optimizer
from optimizer_node.space import describe


def test_grid_asks_exactly_the_36_seed_points_in_amplitude_major_order():
    grid = make_optimizer("grid")
    asked = []
    while not grid.done:
        x = grid.ask()
        asked.append(tuple(x))
        grid.tell(x, float(len(asked)))
    expected = [
        (math.radians(a_deg), phi, 1.0)
        for a_deg in (10, 20, 30, 40, 50, 60)
        for phi in (0.25, 0.5, 0.75, 1.0, 1.25, 1.5)
    ]
    assert len(asked) == 36
    assert asked == expected
    result = grid.result()
    assert result.status is Status.COMPLETED
    assert result.best_x == expected[-1]


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"phase_lags": []}, "phase_lags"),
        ({"amplitudes_rad": "ten"}, "amplitudes_rad"),
        ({"max_evaluations": 0}, "max_evaluations"),
    ],
)
def test_grid_settings_validated(settings, field):
    with pytest.raises(ValueError, match=field):
        make_optimizer("grid", **settings)


def test_describe_shows_the_amplitude_in_degrees():
    assert describe((math.radians(52.8), 1.24, 0.81)) == "A = 52.8 deg, Phi = 1.240, alpha_1 = 0.810"
