"""Seed 001's comparison of oscillator models (its sec. 4.3.1, table 4.4), on this robot.

The thesis fits each model's parameters with a genetic algorithm so that the CPG's
outputs approximate reference joint signals, and compares the best fitness:

    fitness = √Σ_i (X_i − X̄_i)²        (eq. 4.2; X the CPG's output, X̄ the reference)

with every reference signal normalized "to be centred around 0 and have an amplitude
between −1 and 1", a population of 15 × the number of parameters, roulette selection,
crossover ratio 0.65, mutation probability 0.05 and 50 generations.

Here (see :mod:`cpg_node.oscillators` for the models and how the gait drives them):

- *The CPG output* X is the 7 joint setpoints of the model, run as the MCU runs it
  (float64 Euler with the model's substeps, 10 ms ticks) at the reference's gait, from
  its start state near the cycle with ρ = R, after ``SETTLE_S`` seconds, over a window
  of ``WINDOW_S`` seconds (two cycles at 1 Hz): n = 7 × 200 points.
- *Normalization*: each joint's reference is divided by its peak |X̄_j| (so X̄_j spans
  [−1, 1]; the straight references are centred already), and the model's joint j by the
  same factor, so the fit is in the reference's units and the fitted model reproduces
  the reference in rad.
- *Phase*: a limit cycle has no preferred start phase, so X is compared at the best
  common time shift of all joints (circular over the window: the reference is periodic
  in it). Joint-to-joint lags are not shifted: they are part of the fit.
- *GA*: the genetic optimizer's operators (:func:`~optimizer_node.genetic.roulette_select`,
  :func:`~optimizer_node.genetic.blend_crossover`, :func:`~optimizer_node.genetic.uniform_mutation`),
  applied to a whole vectorized population, with the thesis' settings: real genes in [0, 1]
  per parameter (log scale for rates and gains), the initial population uniform in the
  model's box plus the model's defaults as one individual ("generated around areas in
  which the optimal solution is most likely", sec. 3.1.2); roulette weights 1/f, the
  selection probability of a minimized error (a diverged individual weighs 0). The
  project's GA maximizes a signed speed and shifts it by the population's worst instead
  (:func:`~optimizer_node.genetic.shifted_fitness`); for an error that can be huge but
  finite, such a shift makes the wheel nearly uniform and the fit stalls, so 1/f is used
  here. The best individual is kept (elitism); pairs are recombined with probability 0.65
  by blend crossover BLX-0.5, else copied; each gene is redrawn uniformly with
  probability 0.05. One ``numpy`` ``Generator(PCG64(seed))`` draws everything in a fixed
  order: a fit is a pure function of its seed.

References (:data:`REFERENCES`), both at the best flat 1 Hz gait of the main job
(:data:`BEST_FLAT_GAIT`: A = 33.4°, Φ = 0.75, α_1 = 0.88):

- ``phase``: the phase-oscillator CPG's joint trajectories (seed 000's model, float64).
- ``square``: a square-ish travelling wave, α_i A · tanh(κ cos θ_i)/tanh κ with κ = 3 and
  θ_i the same wave's phases. Why: the thesis' reference (interpolated hip trajectories)
  is not a sine, and a square-ish wave separates the models: relaxation oscillators
  (Van der Pol at large a p²/w, Matsuoka) can flatten their tops, near-harmonic ones
  cannot; it has the half-wave symmetry φ(t + T/2) = −φ(t) that anti-phase left/right
  chains produce (a sawtooth lacks it, so no left-minus-right output could reach it,
  which would compare nothing); and its smooth edges (10-90 % rise in 0.14 of a period)
  stay within what the servos follow.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from cpg_node.model import FloatCpg
from cpg_node.oscillators import MODELS, OscillatorConfig, euler_tick, initial_batch
from lab_core.gait import GaitParams
from lab_core.robot import CONTROL_PERIOD_S, N_JOINTS
from optimizer_node.genetic import blend_crossover, roulette_select, uniform_mutation

BEST_FLAT_GAIT: GaitParams = GaitParams.straight(1.0, math.radians(33.4), 0.75, 0.88)
"""The main job's best crawl on flat ground at 1 Hz (README): A = 33.4°, Φ = 0.75, α_1 = 0.88."""

SETTLE_S: float = 2.0
"""Sim time before the compared window [s]: the chain's locking transient (rate ≈ k/2 = 4 /s)."""

WINDOW_S: float = 2.0
"""Length of the compared window [s]: two cycles of the 1 Hz references."""

SQUARE_SHARPNESS: float = 3.0
"""κ of the square-ish reference tanh(κ cos θ)/tanh κ."""

_FITNESS_EPSILON = 1e-9
"""Smallest fitness in a roulette weight 1/f (an exact fit would weigh infinitely)."""

_DIVERGED = 1e6
"""|state| beyond which an individual counts as diverged (its fitness is +inf)."""


@dataclasses.dataclass(frozen=True)
class GaSettings:
    """The thesis' GA settings (sec. 4.3.1).

    Attributes:
        population_per_parameter: population = this × number of parameters (15).
        generations: including the initial one (50).
        crossover_probability: a pair of parents is recombined, else copied (0.65).
        mutation_probability: per gene (0.05).
        seed: of the random generator.
    """

    population_per_parameter: int = 15
    generations: int = 50
    crossover_probability: float = 0.65
    mutation_probability: float = 0.05
    seed: int = 0

    def __post_init__(self) -> None:
        for name, low in (("population_per_parameter", 1), ("generations", 1), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{name} = {value!r} must be an integer >= {low}")
        for name in ("crossover_probability", "mutation_probability"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0.0 <= value <= 1.0):
                raise ValueError(f"{name} = {value!r} must be a number in [0, 1]")


@dataclasses.dataclass(frozen=True)
class GaResult:
    """Outcome of :func:`genetic_minimize`.

    Attributes:
        best: the best point found (physical units), shape (n,).
        best_fitness: its fitness.
        history: best fitness after each generation.
        evaluations: fitness evaluations made (population × generations).
    """

    best: np.ndarray
    best_fitness: float
    history: tuple[float, ...]
    evaluations: int


class _Genes:
    """Genes u in [0, 1]^n <-> physical values, linear or log per dimension."""

    def __init__(self, lower: Sequence[float], upper: Sequence[float], log: Sequence[bool]) -> None:
        self.lower, self.upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        self.log = np.asarray(log, dtype=bool)
        if self.lower.shape != self.upper.shape or self.lower.shape != self.log.shape or self.lower.ndim != 1:
            raise ValueError("lower, upper and log must be sequences of the same length")
        if np.any(self.upper < self.lower) or np.any(self.log & (self.lower <= 0.0)):
            raise ValueError("need lower <= upper, and lower > 0 where log")
        safe = np.where(self.log, self.lower, 1.0), np.where(self.log, self.upper, 1.0)
        self._lo = np.where(self.log, np.log(safe[0]), self.lower)
        self._hi = np.where(self.log, np.log(safe[1]), self.upper)

    def physical(self, u: np.ndarray) -> np.ndarray:
        y = self._lo + np.clip(u, 0.0, 1.0) * (self._hi - self._lo)
        return np.clip(np.where(self.log, np.exp(y), y), self.lower, self.upper)

    def genes(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(x, dtype=float), self.lower, self.upper)
        y = np.where(self.log, np.log(np.where(self.log, x, 1.0)), x)
        span = self._hi - self._lo
        return np.where(span > 0, (y - self._lo) / np.where(span > 0, span, 1.0), 0.0)


def genetic_minimize(fitness: Callable[[np.ndarray], np.ndarray], lower: Sequence[float], upper: Sequence[float],
                     log: Sequence[bool] | None = None, settings: GaSettings | None = None,
                     x0: Sequence[float] | None = None) -> GaResult:
    """Minimize ``fitness`` (population (P, n) -> (P,), vectorized) in the box with the thesis' GA.

    See the module docstring for the operators. ``x0`` (physical) is the first
    individual of the initial population; non-finite fitness values count as diverged.
    """
    settings = settings or GaSettings()
    genes = _Genes(lower, upper, log if log is not None else [False] * len(lower))
    n = genes.lower.size
    size = max(2, settings.population_per_parameter * n)
    rng = np.random.Generator(np.random.PCG64(settings.seed))
    population = rng.random((size, n))
    if x0 is not None:
        population[0] = genes.genes(np.asarray(x0, dtype=float))
    history: list[float] = []
    best_u, best_f = population[0], math.inf
    for generation in range(settings.generations):
        values = np.asarray(fitness(genes.physical(population)), dtype=float)
        if values.shape != (size,):
            raise ValueError(f"fitness returned shape {values.shape}, expected ({size},)")
        values = np.where(np.isfinite(values), values, np.inf)
        k = int(np.argmin(values))
        if values[k] < best_f:
            best_u, best_f = population[k].copy(), float(values[k])
        history.append(best_f)
        if generation + 1 < settings.generations:
            population = _breed(population, values, best_u, settings, rng)
    return GaResult(genes.physical(best_u), best_f, tuple(history), size * settings.generations)


def _breed(population: np.ndarray, values: np.ndarray, elite: np.ndarray, settings: GaSettings,
           rng: np.random.Generator) -> np.ndarray:
    """The next population: the elite, then children of roulette-selected pairs (weights 1/f, a diverged one 0).

    ``size // 2`` pairs, i.e. ⌈(size − 1)/2⌉, fill the size − 1 places after the elite.
    """
    size, n = population.shape
    finite = np.isfinite(values)
    weights = np.where(finite, 1.0 / np.maximum(np.where(finite, values, 1.0), _FITNESS_EPSILON), 0.0)
    pairs = size // 2
    parents = roulette_select(weights, rng, size=(pairs, 2))
    first, second = population[parents[:, 0]], population[parents[:, 1]]
    cross = rng.random(pairs) < settings.crossover_probability
    children = np.where(cross[None, :, None], blend_crossover(first, second, rng), np.stack([first, second]))
    children = uniform_mutation(children.reshape(2 * pairs, n)[: size - 1], settings.mutation_probability, rng)
    return np.vstack([elite, children])


# --- references -------------------------------------------------------------------------


def _window_ticks() -> tuple[int, int]:
    return round(SETTLE_S / CONTROL_PERIOD_S), round(WINDOW_S / CONTROL_PERIOD_S)


def phase_reference(gait: GaitParams = BEST_FLAT_GAIT) -> np.ndarray:
    """The phase-oscillator CPG's setpoints over the window [rad], shape (window ticks, N)."""
    settle, window = _window_ticks()
    cpg = FloatCpg(gait)
    rows = []
    for _ in range(settle + window):
        cpg.step()
        rows.append(cpg.setpoints_rad)
    return np.array(rows[settle:])


def square_reference(gait: GaitParams = BEST_FLAT_GAIT, sharpness: float = SQUARE_SHARPNESS) -> np.ndarray:
    """α_i (A_L + A_R) tanh(κ cos θ_i)/tanh κ over the window [rad], shape (window ticks, N).

    θ_i = 2πν t − (i−1)Δφ at the window's ticks (the phase model's wave), plus the turning offset α_i (A_L − A_R).
    """
    settle, window = _window_ticks()
    t = CONTROL_PERIOD_S * np.arange(settle + 1, settle + window + 1)
    dphi = 2.0 * math.pi * gait.phase_lag_cycles / N_JOINTS
    theta = 2.0 * math.pi * gait.frequency_hz * t[:, None] - dphi * np.arange(N_JOINTS)
    alphas = gait.alphas(N_JOINTS)
    wave = np.tanh(sharpness * np.cos(theta)) / math.tanh(sharpness)
    return alphas * (gait.amplitude_left_rad - gait.amplitude_right_rad) + alphas * gait.amplitude_rad * wave


REFERENCES: dict[str, Callable[[], np.ndarray]] = {"phase": phase_reference, "square": square_reference}
"""The two references of the comparison by name (see the module docstring)."""


# --- fitness --------------------------------------------------------------------------------


def simulate(config_values: np.ndarray, model_name: str, gait: GaitParams = BEST_FLAT_GAIT) -> np.ndarray:
    """Setpoints [rad] of a population of configurations over the window, shape (P, window ticks, N).

    Each individual runs as the MCU runs it (float64 Euler, the model's substeps) from its
    start state with ρ = R; a diverged individual's rows are NaN.
    """
    model = MODELS[model_name]
    par = model.prepare(np.atleast_2d(config_values))
    settle, window = _window_ticks()
    with np.errstate(all="ignore"):
        state = initial_batch(model, par, gait, converged=True)
        size = state.x.shape[0]
        diverged = np.zeros(size, dtype=bool)
        out = np.empty((size, window, N_JOINTS))
        for k in range(settle + window):
            euler_tick(model, state, par, gait)
            if k % 10 == 9:
                bad = ~(np.all(np.abs(state.x) < _DIVERGED, axis=1) & np.all(np.abs(state.v) < _DIVERGED, axis=1))
                if bad.any():
                    diverged |= bad
                    state.x[bad], state.v[bad] = 0.0, 0.0
            if k >= settle:
                out[:, k - settle] = model.output(state.x, state.v, par, state.rho)
    out[diverged | ~np.all(np.isfinite(out), axis=(1, 2))] = np.nan
    return out


def normalize(reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(reference / scale, scale) with scale_j = max_t |reference_j| [rad] (the thesis' [−1, 1])."""
    scale = np.abs(reference).max(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    return reference / scale, scale


def aligned_errors(outputs: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(fitness, shift) per individual: eq. 4.2 at the best circular time shift of the window.

    ``outputs`` (P, W, N) and ``reference`` (W, N) in the same (normalized) units;
    fitness_p = min_s √Σ_{t,j} (X_p[(t + s) mod W, j] − X̄[t, j])², shift_p the minimizing s [ticks].
    """
    outputs = np.asarray(outputs, dtype=float)
    w = outputs.shape[1]
    with np.errstate(all="ignore"):
        spectrum = np.fft.rfft(outputs, axis=1) * np.conj(np.fft.rfft(reference, axis=0))[None]
        correlation = np.fft.irfft(spectrum, n=w, axis=1).sum(axis=2)  # (P, W): Σ_t Σ_j X[t + s] X̄[t]
        sse = (outputs**2).sum(axis=(1, 2))[:, None] + (reference**2).sum() - 2.0 * correlation
        shift = np.argmin(np.where(np.isfinite(sse), sse, np.inf), axis=1)
        best = np.take_along_axis(sse, shift[:, None], axis=1)[:, 0]
        fitness = np.sqrt(np.maximum(best, 0.0))
    return np.where(np.isfinite(fitness), fitness, np.inf), shift


def fitness_of(model_name: str, reference: np.ndarray, gait: GaitParams = BEST_FLAT_GAIT) -> Callable[[np.ndarray], np.ndarray]:
    """The vectorized fitness of a population (P, n) of ``model_name`` configurations against ``reference`` [rad]."""
    target, scale = normalize(reference)

    def fitness(population: np.ndarray) -> np.ndarray:
        return aligned_errors(simulate(population, model_name, gait) / scale, target)[0]

    return fitness


@dataclasses.dataclass(frozen=True)
class FitResult:
    """One model fitted to one reference.

    Attributes:
        config: the fitted model.
        fitness: eq. 4.2 in normalized units over n = window ticks × N points.
        rms: fitness / √n, the RMS error per point [fraction of each joint's peak].
        points: n.
        history: best fitness per generation.
        evaluations: fitness evaluations.
        wall_s: wall time of the fit [s].
        output: the fitted model's setpoints over the window, aligned to the reference [rad], (W, N).
    """

    config: OscillatorConfig
    fitness: float
    rms: float
    points: int
    history: tuple[float, ...]
    evaluations: int
    wall_s: float
    output: np.ndarray


def fit(model_name: str, reference: np.ndarray, settings: GaSettings | None = None,
        gait: GaitParams = BEST_FLAT_GAIT) -> FitResult:
    """Fit ``model_name``'s parameters to ``reference`` [rad] (W, N) with the thesis' GA."""
    model = MODELS[model_name]
    t0 = time.perf_counter()
    ps = model.parameters
    result = genetic_minimize(fitness_of(model_name, reference, gait), [p.lower for p in ps], [p.upper for p in ps],
                              [p.log for p in ps], settings, x0=[p.default for p in ps])
    wall = time.perf_counter() - t0
    config = OscillatorConfig(model_name, tuple(float(v) for v in result.best))
    output = simulate(np.array([config.values]), model_name, gait)
    target, scale = normalize(reference)
    fitness, shift = aligned_errors(output / scale, target)
    points = reference.size
    return FitResult(config, float(fitness[0]), float(fitness[0]) / math.sqrt(points), points, result.history,
                     result.evaluations, wall, np.roll(output[0], -int(shift[0]), axis=0))

