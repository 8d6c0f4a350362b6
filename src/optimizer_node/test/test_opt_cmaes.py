"""CMA-ES ask/tell on concave quadratics, contract, cma's stop criteria, determinism and replay."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from optimizer_node.ask_tell import Status, replay
from optimizer_node.cmaes import CmaesOptimizer, CmaesSettings
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START

LOWER = np.array(DEFAULT_LOWER)
UPPER = np.array(DEFAULT_UPPER)
SPAN = UPPER - LOWER
# Positive definite, not diagonal: the parameters are coupled, as A and Phi of a gait.
HESSIAN = np.array([[2.0, 0.6, 0.2], [0.6, 1.5, 0.3], [0.2, 0.3, 1.0]])
INTERIOR = np.array([0.7, 0.3, 0.6])
BEYOND_UPPER_A = np.array([1.3, 0.2, 0.5])  # maximum of the box on the face u0 = 1
SEEDS = range(5)


def quadratic(centre_u: np.ndarray):
    """A concave quadratic in normalized coordinates, maximal (1) at ``centre_u``."""

    def value(x: np.ndarray) -> float:
        d = (np.asarray(x) - LOWER) / SPAN - centre_u
        return float(1.0 - d @ HESSIAN @ d)

    return value


def face_optimum(centre_u: np.ndarray) -> float:
    """Maximum of ``quadratic(centre_u)`` on the box, for a centre beyond the face u0 = 1 (KKT)."""
    rest = centre_u[1:] - np.linalg.solve(HESSIAN[1:, 1:], HESSIAN[1:, 0] * (1.0 - centre_u[0]))
    assert np.all((rest > 0.0) & (rest < 1.0))
    return quadratic(centre_u)(LOWER + np.concatenate(([1.0], rest)) * SPAN)


def run(optimizer, objective):
    while not optimizer.done:
        x = optimizer.ask()
        optimizer.tell(x, objective(x))
    return optimizer.result()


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
    optimum = face_optimum(BEYOND_UPPER_A)
    results = [run(CmaesOptimizer(CmaesSettings(seed=seed)), quadratic(BEYOND_UPPER_A)) for seed in SEEDS]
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


def test_same_seed_gives_the_same_points_and_another_seed_other_points():
    objective = quadratic(INTERIOR)
    first = run(CmaesOptimizer(CmaesSettings(seed=0)), objective)
    second = run(CmaesOptimizer(CmaesSettings(seed=0)), objective)
    other = run(CmaesOptimizer(CmaesSettings(seed=1)), objective)
    assert first == second  # seed 0 is a seed like any other, not cma's "random"
    assert first.history[0].x != other.history[0].x


def test_interleaved_optimizers_and_numpys_global_generator_do_not_disturb_each_other():
    objective = quadratic(INTERIOR)
    alone = run(CmaesOptimizer(), objective)
    state = np.random.get_state()
    a, b = CmaesOptimizer(), CmaesOptimizer()
    while not a.done:
        for optimizer in (a, b):
            x = optimizer.ask()
            optimizer.tell(x, objective(x))
    after = np.random.get_state()
    assert a.result() == b.result() == alone
    # cma's own seeding would have reseeded the global generator: it is left alone.
    assert after[0] == state[0] and np.array_equal(after[1], state[1]) and after[2:] == state[2:]


def test_nothing_is_printed(capsys):
    run(CmaesOptimizer(), quadratic(INTERIOR))
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


@pytest.mark.parametrize("k", [1, 3, 4, 5, 20])
def test_replay_of_k_evaluations_asks_the_same_next_point_and_finishes_the_same(k):
    objective = quadratic(INTERIOR)
    original = CmaesOptimizer(CmaesSettings(seed=2))
    for _ in range(k):
        x = original.ask()
        original.tell(x, objective(x))
    resumed = replay(CmaesOptimizer(CmaesSettings(**original.settings())), original.result().history)
    assert resumed.generation == original.generation
    assert np.array_equal(resumed.ask(), original.ask())
    assert run(resumed, objective) == run(original, objective)


def test_replay_rejects_a_log_of_another_seed():
    history = run(CmaesOptimizer(CmaesSettings(seed=1)), quadratic(INTERIOR)).history
    with pytest.raises(ValueError, match="diverges at evaluation 0"):
        replay(CmaesOptimizer(CmaesSettings(seed=2)), history)


def test_budget_caps_the_evaluations_mid_generation():
    optimizer = CmaesOptimizer(CmaesSettings(max_evaluations=9))
    result = run(optimizer, quadratic(INTERIOR))
    assert result.status is Status.BUDGET_EXHAUSTED
    assert result.evaluations == 9
    assert "9" in result.message
    with pytest.raises(RuntimeError, match="done"):
        optimizer.ask()


def test_settings_round_trip_through_json():
    optimizer = CmaesOptimizer(CmaesSettings(sigma0=0.2, popsize=4, seed=7, max_evaluations=30))
    settings = json.loads(json.dumps(optimizer.settings()))
    rebuilt = CmaesOptimizer(CmaesSettings(**settings))
    assert rebuilt.settings() == optimizer.settings()
    assert CmaesSettings(**settings) == CmaesSettings(sigma0=0.2, popsize=4, seed=7, max_evaluations=30)
    assert np.array_equal(rebuilt.ask(), optimizer.ask())
    assert optimizer.name == "cmaes"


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
