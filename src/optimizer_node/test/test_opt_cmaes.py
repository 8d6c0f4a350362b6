"""CMA-ES ask/tell on concave quadratics, bounds and cma's stop criteria (the contract: test_opt_contract)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from box_problems import BEYOND_UPPER_0, GAIT, INTERIOR, run

from optimizer_node.ask_tell import Status
from optimizer_node.cmaes import CmaesOptimizer, CmaesSettings
from optimizer_node.space import SEED_START

LOWER, UPPER, SPAN = GAIT.lower, GAIT.upper, GAIT.span
quadratic, face_optimum = GAIT.quadratic, GAIT.face_value

# The Hessian (box_problems) is positive definite, not diagonal: the parameters are coupled, as A and Phi of a gait.
SEEDS = range(5)


def test_default_run_uses_the_budget_of_40_in_ten_generations_of_4_around_the_seed_start():
    optimizer = CmaesOptimizer()
    result = run(optimizer, quadratic(INTERIOR))
    assert result.status is Status.BUDGET_EXHAUSTED
    assert result.evaluations == 40
    assert optimizer.generation == 11  # ten full generations: the eleventh is never asked
    # The first generation is sampled around x0 with sigma0 = a quarter of each range.
    first = (np.array([e.x for e in result.history[:4]]) - LOWER) / SPAN
    centre = (np.array(SEED_START) - LOWER) / SPAN
    assert np.all(np.abs(first - centre) <= 4 * CmaesSettings().sigma0)
    assert not np.any(np.all(first == centre, axis=1))


def test_interior_maximum_is_found_within_the_budget():
    bests = []
    for seed in SEEDS:
        result = run(CmaesOptimizer(CmaesSettings(seed=seed)), quadratic(INTERIOR))
        assert result.best_value >= 0.975  # within 2.5 % of the optimum 1, every seed
        bests.append(result.best_value)
        found_u = (np.array(result.best_x) - LOWER) / SPAN
        assert np.max(np.abs(found_u - INTERIOR)) <= 0.15
    assert np.median(bests) >= 0.99  # the median within 1 %


def test_maximum_on_a_bound_is_approached_within_the_budget():
    optimum = face_optimum(BEYOND_UPPER_0)
    results = [run(CmaesOptimizer(CmaesSettings(seed=seed)), quadratic(BEYOND_UPPER_0)) for seed in SEEDS]
    # The bound transform slows the last step onto the face: every seed within 5 %,
    # the median within 2.5 %, and A within 2 % of its range from the bound.
    bests = [r.best_value for r in results]
    assert min(bests) >= 0.95 * optimum
    assert np.median(bests) >= 0.975 * optimum
    assert max(bests) <= optimum + 1e-12
    assert min(r.best_x[0] for r in results) >= UPPER[0] - 0.02 * SPAN[0]


def test_every_asked_point_is_inside_the_bounds():
    for seed in SEEDS:
        # Optimum in a far corner: cma's samples press against three bounds.
        result = run(CmaesOptimizer(CmaesSettings(seed=seed, sigma0=0.5)), quadratic(np.array([1.5, -0.5, 1.5])))
        points = np.array([e.x for e in result.history])
        assert np.all(points >= LOWER) and np.all(points <= UPPER)


def test_flat_values_stop_as_converged_with_cmas_criterion():
    # A robot that moves for no gait: cma's tolfun stops after the first generation.
    result = run(CmaesOptimizer(), lambda x: 0.0)
    assert result.status is Status.CONVERGED
    assert result.evaluations == CmaesSettings().popsize
    assert "tolfun" in result.message


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"sigma0": 0.0}, "sigma0"),
        ({"sigma0": 0.8}, "sigma0"),
        ({"sigma0": "wide"}, "sigma0"),
        ({"popsize": 2}, "popsize"),
        ({"popsize": 6.5}, "popsize"),
        ({"seed": -1}, "seed"),
        ({"max_evaluations": 0}, "max_evaluations"),
        ({"x0": (2.0, 0.75, 0.5)}, "x0"),
        ({"x0": (0.5, math.inf, 0.5)}, "x0"),
        ({"lower": (0.0, 0.0)}, "same length"),
        ({"upper": (0.0, 1.5, 1.0)}, "lower"),
    ],
)
def test_invalid_settings_are_rejected_naming_the_field(settings, field):
    with pytest.raises(ValueError, match=field):
        CmaesSettings(**settings)
