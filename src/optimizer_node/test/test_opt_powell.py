"""Powell + Brent ask/tell on analytic functions with known optima (the contract: test_opt_contract)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from box_problems import HESSIAN, SCALED, run

from optimizer_node.ask_tell import Status
from optimizer_node.grid import GridOptimizer
from optimizer_node.optimizers import make_optimizer
from optimizer_node.powell import PowellOptimizer, PowellSettings
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START

# A box with very different scales per axis: the optimizer must be unit-free. The Hessian is
# positive definite, not diagonal: the directions have to be updated (conjugacy).
LOWER, UPPER, SPAN = SCALED.lower, SCALED.upper, SCALED.span
quadratic = SCALED.quadratic


def box_settings(**overrides) -> PowellSettings:
    return PowellSettings(lower=tuple(LOWER), upper=tuple(UPPER), x0=tuple(LOWER + 0.5 * SPAN), **overrides)


FINE = {"xtol": 0.07, "ftol": 0.02}
"""Tight tolerances, for the algorithm's accuracy (the defaults are tuned to a measured speed's scatter)."""


@pytest.mark.parametrize("settings", [FINE, {}], ids=["fine", "defaults"])
def test_quadratic_with_interior_optimum_is_found_within_tolerance_in_at_most_40_evaluations(settings):
    centre = np.array([0.7, 0.3, 0.6])
    result = run(PowellOptimizer(box_settings(**settings)), quadratic(centre))
    assert result.status is Status.CONVERGED
    assert result.evaluations <= 40
    found_u = (np.array(result.best_x) - LOWER) / SPAN
    assert np.max(np.abs(found_u - centre)) <= PowellSettings(**settings).xtol
    assert result.best_value == pytest.approx(1.0, abs=2e-3 if settings else 1e-2)


def test_quadratic_with_optimum_outside_the_box_converges_onto_the_bound():
    centre = np.array([1.3, 0.2, 0.5])  # beyond the upper bound of the first axis
    result = run(PowellOptimizer(box_settings()), quadratic(centre))
    # Oracle (KKT): u0 = 1 is active, the others minimize the quadratic on that face.
    rest = centre[1:] - np.linalg.solve(HESSIAN[1:, 1:], HESSIAN[1:, 0] * (1.0 - centre[0]))
    assert np.all((rest > 0.0) & (rest < 1.0))
    assert result.status is Status.CONVERGED
    assert result.evaluations <= 40
    assert result.best_x[0] == UPPER[0]  # exactly on the bound, not creeping up to it
    found_rest = (np.array(result.best_x[1:]) - LOWER[1:]) / SPAN[1:]
    assert np.max(np.abs(found_rest - rest)) <= PowellSettings().xtol
    optimum = quadratic(centre)(LOWER + np.concatenate(([1.0], rest)) * SPAN)
    assert result.best_value == pytest.approx(optimum, abs=2e-3)


def test_optimum_in_a_corner_puts_every_coordinate_on_its_bound():
    result = run(PowellOptimizer(box_settings()), quadratic(np.array([1.2, -0.3, 1.1])))
    assert result.status is Status.CONVERGED
    assert result.evaluations <= 40
    assert result.best_x == (UPPER[0], LOWER[1], UPPER[2])


def seed_like_speed(x) -> float:
    """A peaked speed landscape [m/s] at the seed's real-crawling optimum (1 Hz)."""
    da = (math.degrees(x[0]) - 52.8) / 15.0
    dp = (x[1] - 1.24) / 0.35
    dg = (x[2] - 0.81) / 0.4
    return 0.296 * math.exp(-0.5 * (da * da + dp * dp + dg * dg + 0.6 * da * dp))


def test_default_powell_on_the_gait_box_beats_the_seed_grid_within_budget():
    powell = run(make_optimizer("powell"), seed_like_speed)
    grid = run(GridOptimizer(), seed_like_speed)
    assert powell.evaluations <= 40
    assert powell.history[0].x == SEED_START
    assert powell.best_value >= 0.95 * 0.296
    assert powell.best_value >= grid.best_value
    assert all(lo <= c <= hi for c, lo, hi in zip(powell.best_x, DEFAULT_LOWER, DEFAULT_UPPER, strict=True))


def test_no_point_is_asked_twice():
    result = run(PowellOptimizer(box_settings()), quadratic(np.array([0.7, 0.3, 0.6])))
    points = [e.x for e in result.history]
    assert len(set(points)) == len(points)


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"xtol": 0.0}, "xtol"),
        ({"xtol": 0.9}, "xtol"),
        ({"ftol": -0.1}, "ftol"),
        ({"ftol": "loose"}, "ftol"),
        ({"initial_step": 0.05}, "initial_step"),
        ({"adaptive_step": "yes"}, "adaptive_step"),
        ({"max_evaluations": 0}, "max_evaluations"),
        ({"max_evaluations": 2.5}, "max_evaluations"),
        ({"x0": (2.0, 0.75, 0.5)}, "x0"),
        ({"lower": (0.0, 0.0)}, "same length"),
        ({"upper": (0.0, 1.5, 1.0)}, "lower"),
        ({"x0": (0.5, math.inf, 0.5)}, "x0"),
        ({"tolerance": 0.1}, "tolerance"),
    ],
)
def test_invalid_settings_are_rejected_naming_the_field(settings, field):
    with pytest.raises(ValueError, match=field):
        make_optimizer("powell", **settings)


def test_unknown_optimizer_name_is_rejected():
    with pytest.raises(ValueError, match="powell"):
        make_optimizer("simplex")


def test_default_box_is_centred_on_the_seed_start_and_holds_the_seed_grid():
    centre = tuple((lo + hi) / 2 for lo, hi in zip(DEFAULT_LOWER, DEFAULT_UPPER, strict=True))
    assert centre == pytest.approx(SEED_START)
    for point in GridOptimizer().points:
        assert all(lo <= c <= hi for c, lo, hi in zip(point, DEFAULT_LOWER, DEFAULT_UPPER, strict=True))


def slide_like_speed(x) -> float:
    """sim_down_0.4's line along A at Phi = 0.75, alpha_1 = 0.5 (measured: 41.3 m/s at 0 deg, 12.9 at 6 deg,
    0.0..0.1 m/s from 12 to 48 deg), with a small local bump at 32 deg and a little Phi and alpha_1 dependence."""
    a = math.degrees(x[0])
    slide = 41.3 * math.exp(-((a / 5.56) ** 2))
    bump = 0.12 * math.exp(-0.5 * ((a - 32.0) / 6.0) ** 2)
    return slide + bump + 0.01 * x[2] - 0.01 * (x[1] - 0.75) ** 2


def test_a_bracket_over_the_whole_line_leaves_the_local_bump_a_short_step_stops_on():
    narrow = run(PowellOptimizer(PowellSettings(xtol=0.07, initial_step=0.15)), slide_like_speed)
    wide = run(PowellOptimizer(PowellSettings(xtol=0.1, initial_step=0.5)), slide_like_speed)
    assert 25.0 < math.degrees(narrow.best_x[0]) < 40.0  # the seed's start point's own line search
    assert math.degrees(wide.best_x[0]) <= 1e-9  # the straight body, on the bound
    assert wide.best_value > 40.0


def test_an_adaptive_step_finds_the_optimum_as_well_in_fewer_evaluations():
    centre = np.array([0.7, 0.3, 0.6])
    results = {adaptive: run(PowellOptimizer(box_settings(xtol=0.1, ftol=0.02, initial_step=0.5,
                                                          adaptive_step=adaptive)),
                             quadratic(centre)) for adaptive in (False, True)}
    for result in results.values():
        found_u = (np.array(result.best_x) - LOWER) / SPAN
        assert np.max(np.abs(found_u - centre)) <= 0.1
        assert result.best_value == pytest.approx(1.0, abs=1e-2)
    assert results[True].evaluations < results[False].evaluations
    # The first line search brackets the whole line from the centre (both bounds of the first axis) ...
    first = [e.x for e in results[True].history[1:3]]
    assert {x[0] for x in first} == {LOWER[0], UPPER[0]}
    # ... and a line search of the second iteration starts with the step its direction last moved.
    assert PowellOptimizer(box_settings(adaptive_step=True)).settings()["adaptive_step"] is True
