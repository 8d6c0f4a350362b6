"""Genetic algorithm: its operators, and ask/tell on concave quadratics, negative speeds, selection and elite (the contract: test_opt_contract)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from box_problems import BEYOND_UPPER_0, GAIT, INTERIOR, run

from optimizer_node.ask_tell import Status
from optimizer_node.genetic import (
    BLX_ALPHA,
    FITNESS_FLOOR,
    GeneticOptimizer,
    GeneticSettings,
    blend_crossover,
    roulette_select,
    shifted_fitness,
    uniform_mutation,
)
from optimizer_node.space import SEED_START

LOWER, UPPER = GAIT.lower, GAIT.upper
quadratic, face_optimum = GAIT.quadratic, GAIT.face_value

# The Hessian (box_problems) is positive definite, not diagonal: the parameters are coupled, as A and Phi of a gait.
SEEDS = range(5)


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(seed))


def test_shifted_fitness_weighs_the_worst_by_the_floor_and_ignores_an_offset():
    values = np.array([-0.3, 0.1, 0.5, -0.1])
    weights = shifted_fitness(values)
    assert weights == pytest.approx(values + 0.3 + FITNESS_FLOOR * 0.8)
    assert weights.min() == pytest.approx(FITNESS_FLOOR * 0.8)
    assert shifted_fitness(values - 10.0) == pytest.approx(weights)
    assert shifted_fitness(np.full(3, -2.0)).tolist() == [1.0, 1.0, 1.0]


def test_roulette_never_picks_a_zero_weight_and_spins_alike_one_by_one_or_at_once():
    weights = np.array([0.0, 1.0, 3.0, 0.0])
    picks = roulette_select(weights, rng(), size=4000)
    assert set(picks.tolist()) == {1, 2}
    assert np.mean(picks == 2) == pytest.approx(0.75, abs=0.03)
    generator = rng(5)
    one_by_one = [int(roulette_select(weights, generator)) for _ in range(6)]
    assert roulette_select(weights, rng(5), size=(3, 2)).ravel().tolist() == one_by_one
    assert set(roulette_select(np.zeros(3), rng(), size=300).tolist()) == {0, 1, 2}  # all zero: uniform


def test_blend_crossover_draws_in_the_widened_interval_clipped_to_the_unit_cube():
    first, second = np.array([[0.2, 0.95, 0.5]] * 500), np.array([[0.4, 0.75, 0.5]] * 500)
    children = blend_crossover(first, second, rng())
    assert children.shape == (2, 500, 3)
    reach = BLX_ALPHA * 0.2
    assert np.all(children[..., 0] >= 0.2 - reach) and np.all(children[..., 0] <= 0.4 + reach)
    assert children[..., 0].min() < 0.2 and children[..., 0].max() > 0.4  # beyond the parents
    assert children[..., 1].max() == 1.0  # 0.95 + 0.1 reaches past the bound: clipped onto it
    assert np.all(children[..., 2] == 0.5)  # equal parents, equal children
    narrow = blend_crossover(first, second, rng(), alpha=0.0)
    assert np.all((narrow[..., 0] >= 0.2) & (narrow[..., 0] <= 0.4))


def test_uniform_mutation_redraws_each_gene_with_its_probability_and_leaves_the_input():
    genes = np.full((400, 3), 0.5)
    assert np.array_equal(uniform_mutation(genes, 0.0, rng()), genes)
    generator = rng(7)
    generator.random(genes.shape)  # the choice of the mutated genes comes first
    assert np.array_equal(uniform_mutation(genes, 1.0, rng(7)), generator.random(genes.size).reshape(genes.shape))
    mutated = uniform_mutation(genes, 0.05, rng())
    assert np.mean(mutated != 0.5) == pytest.approx(0.05, abs=0.015)
    assert np.all(genes == 0.5)


def test_default_run_completes_five_generations_in_36_evaluations_starting_at_the_seed_start():
    optimizer = GeneticOptimizer()
    result = run(optimizer, quadratic(INTERIOR))
    assert result.status is Status.COMPLETED
    assert optimizer.generation == 5
    # 8 + 4 x 7: the elite of each generation is not asked again.
    assert result.evaluations == 36 <= GeneticSettings().max_evaluations == 40
    assert result.history[0].x == SEED_START


def test_interior_maximum_is_approached_within_the_budget():
    bests = [run(GeneticOptimizer(GeneticSettings(seed=seed)), quadratic(INTERIOR)).best_value for seed in SEEDS]
    start = quadratic(INTERIOR)(np.array(SEED_START))
    # Tolerances of 40 trials: the median within 5 % of the optimum 1, every seed within 10 %.
    assert np.median(bests) >= 0.95
    assert min(bests) >= 0.90
    assert all(best > start for best in bests)


def test_maximum_on_a_bound_is_approached_and_genes_reach_the_bound_exactly():
    optimum = face_optimum(BEYOND_UPPER_0)
    results = [run(GeneticOptimizer(GeneticSettings(seed=seed)), quadratic(BEYOND_UPPER_0)) for seed in SEEDS]
    # A GA is slow on the last percent: every seed within 10 % of the face's maximum.
    assert min(r.best_value for r in results) >= 0.90 * optimum
    assert all(r.best_value <= optimum + 1e-12 for r in results)
    # Blend crossover widens past the parents and clipping lands on the bound itself.
    assert any(e.x[0] == UPPER[0] for r in results for e in r.history)


def test_every_asked_point_is_inside_the_bounds_and_none_is_asked_twice():
    for seed in SEEDS:
        result = run(GeneticOptimizer(GeneticSettings(seed=seed)), quadratic(np.array([1.5, -0.5, 0.5])))
        points = np.array([e.x for e in result.history])
        assert np.all(points >= LOWER) and np.all(points <= UPPER)
        assert len({e.x for e in result.history}) == len(result.history)


def test_negative_speeds_are_selected_like_the_same_speeds_shifted_up():
    # Every value negative (a robot sliding backwards): the roulette weights are
    # shifted by the population's worst, so a constant offset changes nothing.
    positive = run(GeneticOptimizer(), quadratic(INTERIOR))
    negative = run(GeneticOptimizer(), quadratic(INTERIOR, offset=-10.0))
    assert all(e.value < 0.0 for e in negative.history)
    assert [e.x for e in negative.history] == [e.x for e in positive.history]
    assert negative.status is Status.COMPLETED
    assert negative.best_x == positive.best_x


def test_equal_values_everywhere_select_uniformly_and_complete():
    # A robot that moves for no gait: no weight is zero, the run still explores.
    result = run(GeneticOptimizer(), lambda x: 0.0)
    assert result.status is Status.COMPLETED
    assert result.evaluations == 36
    assert len({e.x for e in result.history}) == 36


def test_without_crossover_and_mutation_every_child_is_a_copy_and_nothing_is_asked_again():
    settings = GeneticSettings(crossover_probability=0.0, mutation_probability=0.0)
    result = run(GeneticOptimizer(settings), quadratic(INTERIOR))
    assert result.status is Status.COMPLETED
    assert result.evaluations == settings.population


def test_the_elite_survives_so_the_best_value_never_drops_between_generations():
    optimizer = GeneticOptimizer()
    objective = quadratic(INTERIOR)
    best_by_generation: dict[int, float] = {}
    while not optimizer.done:
        generation = optimizer.generation
        x = optimizer.ask()
        optimizer.tell(x, objective(x))
        best_by_generation[generation] = optimizer.result().best_value
    values = [best_by_generation[g] for g in sorted(best_by_generation)]
    assert values == sorted(values)
    assert optimizer.result().best_value == max(e.value for e in optimizer.result().history)


def test_the_default_budget_population_times_generations_is_written_out_in_the_settings():
    optimizer = GeneticOptimizer(GeneticSettings(population=6, generations=3, seed=9, mutation_probability=0.1))
    settings = json.loads(json.dumps(optimizer.settings()))
    assert settings["max_evaluations"] == 18
    assert GeneticSettings(**settings) == GeneticSettings(population=6, generations=3, seed=9, mutation_probability=0.1)


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"population": 1}, "population"),
        ({"population": 8.0}, "population"),
        ({"generations": 0}, "generations"),
        ({"crossover_probability": 1.5}, "crossover_probability"),
        ({"crossover_probability": "high"}, "crossover_probability"),
        ({"mutation_probability": -0.01}, "mutation_probability"),
        ({"mutation_probability": math.nan}, "mutation_probability"),
        ({"seed": -1}, "seed"),
        ({"seed": True}, "seed"),
        ({"max_evaluations": 0}, "max_evaluations"),
        ({"x0": (2.0, 0.75, 0.5)}, "x0"),
        ({"lower": (0.0, 0.0)}, "same length"),
        ({"upper": (0.0, 1.5, 1.0)}, "lower"),
    ],
)
def test_invalid_settings_are_rejected_naming_the_field(settings, field):
    with pytest.raises(ValueError, match=field):
        GeneticSettings(**settings)
