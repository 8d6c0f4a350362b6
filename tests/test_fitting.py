"""Seed 001's genetic algorithm and fitness (sec. 4.3.1): known fits, the references, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from amphibot.studies.fitting import (
    BEST_FLAT_GAIT,
    GaSettings,
    aligned_errors,
    fit,
    fitness_of,
    genetic_minimize,
    normalize,
    phase_reference,
    simulate,
    square_reference,
)
from cpg_node.oscillators import OscillatorConfig
from lab_core.robot import N_JOINTS

T = 0.01 * np.arange(200)


def _sine_fitness(target: tuple[float, float]):
    reference = target[0] * np.sin(2 * np.pi * target[1] * T)

    def fitness(population: np.ndarray) -> np.ndarray:
        outputs = population[:, :1] * np.sin(2 * np.pi * population[:, 1:] * T)
        return np.sqrt(((outputs - reference) ** 2).sum(axis=1))

    return fitness


def test_ga_recovers_a_sines_amplitude_and_frequency() -> None:
    result = genetic_minimize(_sine_fitness((0.7, 1.3)), [0.1, 0.5], [2.0, 2.0], [True, False], GaSettings(seed=1))
    assert result.evaluations == 30 * 50
    np.testing.assert_allclose(result.best, [0.7, 1.3], rtol=0.02)
    assert list(result.history) == sorted(result.history, reverse=True)  # elitism: never worse


def test_ga_is_a_function_of_its_seed() -> None:
    runs = [genetic_minimize(_sine_fitness((0.7, 1.3)), [0.1, 0.5], [2.0, 2.0], None, GaSettings(generations=5, seed=s))
            for s in (3, 3, 4)]
    np.testing.assert_array_equal(runs[0].best, runs[1].best)
    assert runs[0].history == runs[1].history and not np.array_equal(runs[0].best, runs[2].best)


def test_ga_settings_are_the_theses_and_validated() -> None:
    s = GaSettings()
    assert (s.population_per_parameter, s.generations, s.crossover_probability, s.mutation_probability) == (
        15, 50, 0.65, 0.05)
    for bad in ({"generations": 0}, {"crossover_probability": 1.5}, {"seed": -1}, {"population_per_parameter": 2.5}):
        with pytest.raises(ValueError):
            GaSettings(**bad)


def test_ga_treats_diverged_individuals_as_unfit() -> None:
    def fitness(population: np.ndarray) -> np.ndarray:
        f = np.abs(population[:, 0] - 0.3)
        return np.where(population[:, 0] > 0.8, np.nan, f)

    result = genetic_minimize(fitness, [0.0], [1.0], settings=GaSettings(generations=20))
    assert math.isfinite(result.best_fitness) and abs(result.best[0] - 0.3) < 0.01


def test_aligned_errors_find_the_time_shift_and_nothing_else() -> None:
    reference, _ = normalize(phase_reference())
    shifted = np.roll(reference, 37, axis=0)
    fitness, shift = aligned_errors(np.stack([shifted, 0.5 * shifted]), reference)
    assert fitness[0] == pytest.approx(0.0, abs=1e-9) and shift[0] % 100 == 37  # the reference's period: 100 ticks
    # half the amplitude: the error is the other half, whatever the shift
    assert fitness[1] == pytest.approx(0.5 * math.sqrt((reference**2).sum()), rel=1e-9)


def test_references_are_the_best_flat_gaits_waves() -> None:
    phase, square = phase_reference(), square_reference()
    assert phase.shape == square.shape == (200, N_JOINTS)
    amplitude = BEST_FLAT_GAIT.alphas() * BEST_FLAT_GAIT.amplitude_rad
    np.testing.assert_allclose(np.abs(phase).max(axis=0), amplitude, rtol=1e-3)  # seed eq. 5
    np.testing.assert_allclose(np.abs(square).max(axis=0), amplitude, rtol=1e-3)
    # half-wave symmetry φ(t + T/2) = −φ(t), which left-minus-right outputs have
    np.testing.assert_allclose(np.roll(square, 50, axis=0), -square, atol=1e-12)
    target, scale = normalize(square)
    assert np.abs(target).max() == 1.0 and np.allclose(scale, amplitude, rtol=1e-3)
    # the square-ish wave is far from its best sine: a flat top
    assert np.mean(np.abs(target) > 0.9) > 0.4 > np.mean(np.abs(normalize(phase)[0]) > 0.9)


def test_a_model_fitted_to_its_own_output_comes_back_close() -> None:
    truth = OscillatorConfig.from_dict("duffing", {"p": 6.0, "q": 60.0, "beta": 0.0, "r": 30.0, "s": 40.0,
                                                   "k_chain": 8.0, "k_contra": 8.0, "gain": 1.5})
    reference = simulate(np.array([truth.values]), "duffing")[0]
    start = fitness_of("duffing", reference)(np.array([OscillatorConfig.default("duffing").values]))[0]
    result = fit("duffing", reference, GaSettings(generations=8, seed=2))
    assert result.fitness < 0.2 * start
    assert result.points == 200 * N_JOINTS and result.rms == pytest.approx(result.fitness / math.sqrt(1400))
    assert len(result.history) == 8 and result.evaluations == 8 * 15 * 8


def test_fitted_outputs_are_aligned_to_the_reference() -> None:
    reference = phase_reference()
    result = fit("van_der_pol", reference, GaSettings(generations=2, population_per_parameter=3))
    target, scale = normalize(reference)
    assert math.sqrt(((result.output / scale - target) ** 2).sum()) == pytest.approx(result.fitness, rel=1e-9)
