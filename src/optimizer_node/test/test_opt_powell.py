"""Powell + Brent ask/tell on analytic functions with known optima, contract, replay."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optimizer_node.ask_tell import Status, replay
from optimizer_node.grid import GridOptimizer
from optimizer_node.optimizers import make_optimizer
from optimizer_node.powell import PowellOptimizer, PowellSettings
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START

# A box with very different scales per axis: the optimizer must be unit-free.
LOWER = np.array([-1.0, 0.0, 10.0])
UPPER = np.array([3.0, 0.5, 20.0])
SPAN = UPPER - LOWER
# Positive definite, not diagonal: the directions have to be updated (conjugacy).
HESSIAN = np.array([[2.0, 0.6, 0.2], [0.6, 1.5, 0.3], [0.2, 0.3, 1.0]])


def quadratic(centre_u: np.ndarray):
    """A concave quadratic in normalized coordinates, maximal at ``centre_u``."""

    def value(x: np.ndarray) -> float:
        d = (np.asarray(x) - LOWER) / SPAN - centre_u
        return float(1.0 - d @ HESSIAN @ d)

    return value


def run(optimizer, objective):
    while not optimizer.done:
        x = optimizer.ask()
        optimizer.tell(x, objective(x))
    return optimizer.result()


def box_settings(**overrides) -> PowellSettings:
    return PowellSettings(lower=tuple(LOWER), upper=tuple(UPPER), x0=tuple(LOWER + 0.5 * SPAN), **overrides)


def test_quadratic_with_interior_optimum_is_found_within_tolerance_in_at_most_40_evaluations():
    centre = np.array([0.7, 0.3, 0.6])
    result = run(PowellOptimizer(box_settings()), quadratic(centre))
    assert result.status is Status.CONVERGED
    assert result.evaluations <= 40
    found_u = (np.array(result.best_x) - LOWER) / SPAN
    assert np.max(np.abs(found_u - centre)) <= PowellSettings().xtol
    assert result.best_value == pytest.approx(1.0, abs=2e-3)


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


def test_every_asked_point_is_inside_the_bounds():
    optimizer = PowellOptimizer(box_settings())
    objective = quadratic(np.array([1.5, -0.5, 0.5]))
    while not optimizer.done:
        x = optimizer.ask()
        assert np.all(x >= LOWER) and np.all(x <= UPPER)
        optimizer.tell(x, objective(x))


def test_no_point_is_asked_twice():
    result = run(PowellOptimizer(box_settings()), quadratic(np.array([0.7, 0.3, 0.6])))
    points = [e.x for e in result.history]
    assert len(set(points)) == len(points)


def test_ask_twice_without_tell_returns_the_same_point_and_a_copy():
    optimizer = make_optimizer("powell")
    first = optimizer.ask()
    first[0] = 123.0  # mutating the copy must not move the pending point
    second = optimizer.ask()
    assert np.array_equal(second, np.array(SEED_START))
    assert np.array_equal(optimizer.ask(), second)


def test_tell_with_another_point_is_rejected_and_changes_nothing():
    optimizer = make_optimizer("powell")
    x = optimizer.ask()
    with pytest.raises(ValueError, match="not the pending point"):
        optimizer.tell(x + 1e-12, 0.1)
    with pytest.raises(ValueError, match="not the pending point"):
        optimizer.tell(x[:2], 0.1)
    with pytest.raises(ValueError, match="finite"):
        optimizer.tell(x, math.nan)
    assert optimizer.result().evaluations == 0
    optimizer.tell(x, 0.1)
    assert optimizer.result().evaluations == 1


def test_budget_caps_the_evaluations_and_ask_after_done_raises():
    optimizer = PowellOptimizer(box_settings(max_evaluations=5))
    result = run(optimizer, quadratic(np.array([0.7, 0.3, 0.6])))
    assert result.status is Status.BUDGET_EXHAUSTED
    assert result.evaluations == 5
    assert "5" in result.message
    with pytest.raises(RuntimeError, match="done"):
        optimizer.ask()
    with pytest.raises(RuntimeError, match="done"):
        optimizer.tell(result.history[-1].x, 0.0)


def test_result_is_frozen_and_reports_the_best_told_value():
    optimizer = make_optimizer("powell")
    values = iter([0.1, 0.3, 0.2])
    for _ in range(3):
        optimizer.tell(optimizer.ask(), next(values))
    result = optimizer.result()
    assert result.best_value == 0.3
    assert result.best_x == result.history[1].x
    with pytest.raises(AttributeError):
        result.best_value = 1.0  # type: ignore[misc]


def test_replay_of_half_a_run_continues_exactly_like_the_uninterrupted_run():
    objective = quadratic(np.array([0.65, 0.8, 0.2]))
    full = run(PowellOptimizer(box_settings()), objective)
    half = full.history[: full.evaluations // 2]
    resumed = replay(PowellOptimizer(box_settings()), half)
    assert resumed.result().history == half
    assert run(resumed, objective) == full


def test_replay_rejects_a_log_that_does_not_match_the_settings():
    history = run(make_optimizer("powell"), seed_like_speed).history
    with pytest.raises(ValueError, match="diverges at evaluation 0"):
        replay(make_optimizer("powell", x0=(0.6, 0.75, 0.5)), history)
    with pytest.raises(ValueError, match="more evaluations"):
        replay(make_optimizer("powell", max_evaluations=3), history)


def test_settings_round_trip_through_the_factory_and_json():
    import json

    optimizer = make_optimizer("powell", xtol=0.1, max_evaluations=30)
    settings = json.loads(json.dumps(optimizer.settings()))
    rebuilt = make_optimizer(optimizer.name, **settings)
    assert rebuilt.settings() == optimizer.settings()
    assert np.array_equal(rebuilt.ask(), optimizer.ask())


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"xtol": 0.0}, "xtol"),
        ({"xtol": 0.9}, "xtol"),
        ({"ftol": -0.1}, "ftol"),
        ({"ftol": "loose"}, "ftol"),
        ({"initial_step": 0.05}, "initial_step"),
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
