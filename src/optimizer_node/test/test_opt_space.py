"""The unit box every optimizer searches: the map [lower, upper] <-> [0, 1]^d, its bounds and its checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, START_SPREAD, UnitBox, start_point

# Bounds whose span rounds: 0.3 + (0.9 - 0.3) is one ulp above 0.9, -0.7 + (0.2 + 0.7) one ulp below 0.2.
ROUNDING = UnitBox((0.3, -0.7), (0.9, 0.2))


def test_the_seed_start_is_the_centre_of_the_default_box():
    box = UnitBox(DEFAULT_LOWER, DEFAULT_UPPER)
    assert box.to_unit(SEED_START).tolist() == [0.5, 0.5, 0.5]
    assert tuple(box.from_unit([0.5, 0.5, 0.5])) == SEED_START
    assert box.dimension == 3


@pytest.mark.parametrize("u", [[0.0, 0.0], [0.25, 0.75], [0.6, 0.1]])
def test_to_unit_inverts_from_unit(u):
    assert ROUNDING.to_unit(ROUNDING.from_unit(u)) == pytest.approx(u, abs=1e-15)


def test_the_corners_map_onto_the_bounds_exactly_even_where_the_span_rounds():
    assert ROUNDING.from_unit([0.0, 0.0]).tolist() == [0.3, -0.7]
    assert ROUNDING.from_unit([1.0, 1.0]).tolist() == [0.9, 0.2]


def test_points_outside_are_clipped_onto_the_box():
    assert ROUNDING.to_unit([0.0, 5.0]).tolist() == [0.0, 1.0]
    assert ROUNDING.from_unit([-0.5, 1.5]).tolist() == [0.3, 0.2]
    assert UnitBox.clip(np.array([-1e-17, 0.5, 1.0 + 1e-16])).tolist() == [0.0, 0.5, 1.0]
    for u in np.random.default_rng(0).random((200, 2)) ** 0.01:  # crowded next to the upper bounds
        x = ROUNDING.from_unit(u)
        assert np.all(x >= ROUNDING.lower) and np.all(x <= ROUNDING.upper)


def test_lists_and_integers_are_stored_as_tuples_of_floats():
    box = UnitBox([0, 1], [2, 3])
    assert box.lower == (0.0, 1.0) and box.upper == (2.0, 3.0)
    assert box == UnitBox((0.0, 1.0), (2.0, 3.0))
    assert box.span.tolist() == [2.0, 2.0]


@pytest.mark.parametrize(
    ("lower", "upper", "message"),
    [
        ((0.0, 0.0), (1.0,), "same length"),
        ((0.0, 1.0), (1.0, 1.0), r"lower\[1\] = 1.0 must be < upper\[1\]"),
        ((0.0, math.nan), (1.0, 1.0), r"lower\[1\]"),
        ((), (), "lower must be a non-empty list"),
        ((0.0,), ("high",), r"upper\[0\]"),
    ],
)
def test_an_invalid_box_is_refused_naming_the_field(lower, upper, message):
    with pytest.raises(ValueError, match=message):
        UnitBox(lower, upper)


def test_run_0_starts_at_the_seed_start_and_later_runs_within_the_spread_around_it():
    box = UnitBox(DEFAULT_LOWER, DEFAULT_UPPER)
    assert start_point(0, 7) == SEED_START
    assert start_point(3, 3, spread=0.0) == SEED_START
    starts = [start_point(k, k) for k in range(1, 6)]
    assert len(set(starts)) == 5  # repeated runs are repeated experiments
    for s in starts:
        assert np.all(np.abs(box.to_unit(s) - 0.5) <= START_SPREAD)
    assert start_point(2, 2) == start_point(2, 2)  # a pure function of the run's seed
    with pytest.raises(ValueError, match="start spread"):
        start_point(1, 1, spread=0.7)
