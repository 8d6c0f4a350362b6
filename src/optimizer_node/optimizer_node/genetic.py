"""The genetic algorithm of seed 001 (a GA for humanoid gaits) as an ask/tell maximizer.

Seed 001 (sec. 3.1.2, 4.2 and 4.3) evolves gait parameters with a generational GA:
roulette-wheel selection, crossover ratio 0.7 (0.65 in one study) and mutation
probability 0.05, run for 45 to 50 generations of 15 x (number of parameters) to
2500 individuals. Here the
same operators work on a budget of about 40 robot trials, so the population and the
number of generations are far smaller (see :class:`GeneticSettings`).

One generation:

1. *Evaluation*: every individual not evaluated before is asked; a point asked
   already (the elite, above all) is answered from a cache, never asked again: one
   trial on the robot costs seconds, and a repeat of a gait measures, noise aside,
   the same speed again.
2. *Fitness*: roulette-wheel selection needs non-negative weights, but a speed can
   be negative (a gait that slides backwards). The weight is the value shifted by
   the population's worst, plus a tenth of the population's spread:
   ``fitness = value - min + 0.1 (max - min)``; the worst individual keeps a weight
   of 1/11 of the best's, so less fit individuals are still chosen now and then (the
   seed's argument for diversity), and the selection does not change when a
   constant is added to every value. Equal values give equal weights.
3. *Elitism*: the best individual (the first on ties) passes unchanged into the next
   generation; with its cached value the best told value never gets lost.
4. *Breeding*: the other places are filled by pairs of children. Two parents are
   drawn by independent roulette spins; with probability ``crossover_probability``
   they are recombined by blend crossover, else copied; then every gene of a child
   is replaced, with probability ``mutation_probability``, by a uniform draw in its
   range (uniform mutation, the real-coded analogue of a bit flip). A child equal to
   an evaluated point or to a sibling is drawn again (duplicate elimination, Mauldin
   1984): a copy would be answered from the cache and give no new information, and
   a population this small fills with copies (without the elimination a default
   run ends early, many of its children answered from the cache).

Encoding: real-coded genes, one per parameter, in the unit cube of
:class:`~optimizer_node.space.UnitBox`, so that the operators are unit-free and every
child lies in the box by clipping. The seed names no encoding; a binary code would
quantize each parameter, and its Hamming cliffs make neighbouring gaits distant. With
three genes, the seed's one- and two-point crossover only swaps whole parameters, so
every new value would have to come from the 5 % mutation; blend crossover BLX-0.5
(Eshelman and Schaffer 1993) draws each child gene uniformly in the parents' interval
widened by half its length on both sides, which keeps the population's spread from
collapsing, and clipping the widened interval puts genes exactly on a bound where the
optimum is there.

The operators are functions of this module, for every GA of the project:
:func:`shifted_fitness` (step 2), :func:`roulette_select`, :func:`blend_crossover` and
:func:`uniform_mutation` (step 4), each on genes in ``[0, 1]`` and drawing from the
``numpy`` ``Generator`` it is given, in a documented order.

All random draws come from one ``numpy`` ``Generator(PCG64(seed))`` in a fixed
order, and breeding starts only when a generation's last value is told: the asked
points are a pure function of the seed and the told values (replay = resume).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from optimizer_node import validate
from optimizer_node.ask_tell import AskTellOptimizer, Status
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, UnitBox

FITNESS_FLOOR = 0.1
"""Weight of the population's worst individual in :func:`shifted_fitness`, as a fraction of the value spread."""

BLX_ALPHA = 0.5
"""Widening of the parents' interval on each side in :func:`blend_crossover`, as a fraction of its length."""

_DRAWS_PER_CHILD = 50
"""Draws per place before duplicate elimination gives up and accepts a copy (see :meth:`GeneticOptimizer._breed`)."""


def shifted_fitness(values: np.ndarray, floor: float = FITNESS_FLOOR) -> np.ndarray:
    """Roulette weights of maximized values of any sign: ``value - min + floor * (max - min)``.

    ``values``: one per individual, in the objective's unit (a speed, m/s, may be
    negative); ``floor`` [1] is the worst individual's weight as a fraction of the
    spread, so it is still chosen now and then. Adding a constant to every value
    changes no weight; equal values give equal weights (all 1).
    """
    values = np.asarray(values, dtype=float)
    spread = np.ptp(values)
    if spread > 0.0:
        return values - values.min() + floor * spread
    return np.ones(values.size)


def roulette_select(
    weights: np.ndarray, rng: np.random.Generator, size: int | tuple[int, ...] | None = None
) -> np.integer | np.ndarray:
    """Indices of individuals drawn by independent roulette-wheel spins, with replacement.

    ``weights`` (one per individual, >= 0, any unit) are made probabilities by their
    sum; all zero stands for all equal. ``size`` as numpy's: ``None`` for one index,
    else an array of that shape. One ``rng.random`` draw per index, in order, so
    ``size=(k, 2)`` draws what ``2 k`` single spins draw.
    """
    weights = np.asarray(weights, dtype=float)
    if not weights.any():
        weights = np.ones(weights.size)
    return rng.choice(weights.size, size=size, p=weights / weights.sum())


def blend_crossover(
    first: np.ndarray, second: np.ndarray, rng: np.random.Generator, alpha: float = BLX_ALPHA
) -> np.ndarray:
    """BLX-alpha (Eshelman and Schaffer 1993): two children of each pair of parents, genes in ``[0, 1]``.

    ``first`` and ``second`` are genes in ``[0, 1]`` (fractions of each parameter's
    range), one pair of parents or a stack of pairs (same shape). Each child gene is
    uniform in the parents' interval widened by ``alpha`` [fraction of its length] on
    both sides, then clipped into ``[0, 1]`` (so a gene can land exactly on a bound).
    Returns shape ``(2, *first.shape)``: the first children, then the second ones,
    from one ``rng.uniform`` call of that shape.
    """
    low, high = np.minimum(first, second), np.maximum(first, second)
    reach = alpha * (high - low)
    return UnitBox.clip(rng.uniform(low - reach, high + reach, size=(2, *low.shape)))


def uniform_mutation(genes: np.ndarray, probability: float, rng: np.random.Generator) -> np.ndarray:
    """A copy of ``genes`` (in ``[0, 1]``, any shape) with each gene redrawn uniformly with ``probability``.

    The real-coded analogue of a bit flip: ``probability`` [1] per gene. Draws
    ``rng.random(genes.shape)`` to choose the genes, then one ``rng.random`` per chosen
    gene, in C order, for its new value in ``[0, 1)``.
    """
    mutated_genes = np.array(genes, dtype=float)
    mutated = rng.random(mutated_genes.shape) < probability
    mutated_genes[mutated] = rng.random(int(np.count_nonzero(mutated)))
    return mutated_genes


@dataclass(frozen=True)
class GeneticSettings:
    """Settings of :class:`GeneticOptimizer`.

    Bounds and start point are in physical units, ordered as the point
    (A [rad], Phi [cycles], alpha_1 [1] for gaits; any dimension works).

    - ``x0``: the first individual of the initial population, the seed's start point
      (the centre of the box); the other individuals are uniform in the box.
    - ``population``: individuals per generation; 8 is 2.7 per parameter where the
      seed had 15, but with 5 generations it fits the 40-trial budget (10 x 4 did
      no better on the test quadratics).
    - ``generations``: generations including the initial one; 5.
      With the elite cached a run makes ``population + (generations - 1) *
      (population - 1)`` evaluations: 36 with the defaults.
    - ``crossover_probability``: probability that a pair of parents is recombined
      (else copied) [1]; 0.7, the seed's crossover ratio.
    - ``mutation_probability``: probability that a child's gene is redrawn [1];
      0.05, the seed's value.
    - ``seed``: seed of the random generator (any integer >= 0).
    - ``max_evaluations``: hard budget; ``None`` (the default) stands for
      ``population * generations`` (40), more than a run needs, so a run ends
      ``COMPLETED``; a smaller one ends it ``BUDGET_EXHAUSTED``.

    A GA needs far more trials than 40 (on the test quadratics it does little better
    than as many uniform random points; the README's measured section has the
    rates): it is here as the seed's method to compare.
    """

    lower: tuple[float, ...] = DEFAULT_LOWER
    upper: tuple[float, ...] = DEFAULT_UPPER
    x0: tuple[float, ...] = SEED_START
    population: int = 8
    generations: int = 5
    crossover_probability: float = 0.7
    mutation_probability: float = 0.05
    seed: int = 0
    max_evaluations: int | None = None

    def __post_init__(self) -> None:
        validate.box_and_start(self)
        # Two places at least: the elite and one child.
        validate.integer("population", self.population, 2)
        validate.integer("generations", self.generations, 1)
        for field in ("crossover_probability", "mutation_probability"):
            object.__setattr__(self, field, validate.number(field, getattr(self, field), 0.0, 1.0))
        validate.integer("seed", self.seed, 0)
        if self.max_evaluations is None:
            object.__setattr__(self, "max_evaluations", self.population * self.generations)
        validate.integer("max_evaluations", self.max_evaluations, 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form; ``GeneticSettings(**d)`` rebuilds it exactly."""
        return validate.settings_dict(self)


class GeneticOptimizer(AskTellOptimizer):
    """Generational GA maximizer of a told value inside box bounds (see module doc)."""

    name = "genetic"

    def __init__(self, settings: GeneticSettings | None = None) -> None:
        self._settings = settings if settings is not None else GeneticSettings()
        super().__init__(self._settings.max_evaluations)
        self._box = UnitBox(self._settings.lower, self._settings.upper)
        self._rng = np.random.Generator(np.random.PCG64(self._settings.seed))
        u0 = self._box.to_unit(self._settings.x0)
        others = self._rng.random((self._settings.population - 1, u0.size))
        self._population = np.vstack([u0, others])
        self._values = np.full(self._settings.population, np.nan)
        self._index = 0  # the individual of the population being evaluated
        self._generation = 1
        self._cache: dict[bytes, float] = {}  # told value by the bytes of the physical point
        self._start()

    def settings(self) -> dict[str, Any]:
        """JSON-able settings (``GeneticOptimizer(GeneticSettings(**settings))`` rebuilds it)."""
        return self._settings.to_dict()

    @property
    def generation(self) -> int:
        """The generation being evaluated, 1 for the initial population."""
        return self._generation

    def _first_point(self) -> np.ndarray | None:
        return self._advance()

    def _next_point(self, value: float) -> np.ndarray | None:
        x = self._box.from_unit(self._population[self._index])
        self._cache[x.tobytes()] = value
        self._values[self._index] = value
        self._index += 1
        return self._advance()

    def _advance(self) -> np.ndarray | None:
        """The next individual not evaluated yet, breeding generations as they fill."""
        while True:
            while self._index < self._settings.population:
                x = self._box.from_unit(self._population[self._index])
                cached = self._cache.get(x.tobytes())
                if cached is None:
                    return x
                self._values[self._index] = cached
                self._index += 1
            if self._generation == self._settings.generations:
                self._finish(
                    Status.COMPLETED,
                    f"completed: {self._settings.generations} generations of {self._settings.population} "
                    f"individuals evaluated",
                )
                return None
            self._population = self._breed()
            self._values = np.full(self._settings.population, np.nan)
            self._index = 0
            self._generation += 1

    def _breed(self) -> np.ndarray:
        """The next population: the elite, then children of roulette-selected parents."""
        size = self._settings.population
        fitness = shifted_fitness(self._values)
        elite = self._population[int(np.argmax(self._values))]
        children = [elite]
        seen = set(self._cache) | {self._box.from_unit(elite).tobytes()}
        # After this many draws a copy is accepted: with both probabilities 0 every
        # child is a copy, and the elimination must not loop for ever.
        draws_left = _DRAWS_PER_CHILD * size
        while len(children) < size:
            for child in self._offspring(fitness):
                key = self._box.from_unit(child).tobytes()
                draws_left -= 1
                if len(children) < size and (key not in seen or draws_left < 0):
                    children.append(child)
                    seen.add(key)
        return np.array(children)

    def _offspring(self, fitness: np.ndarray) -> np.ndarray:
        """Two children: roulette-wheel parents, blend crossover or copy, uniform mutation."""
        first = self._population[roulette_select(fitness, self._rng)]
        second = self._population[roulette_select(fitness, self._rng)]
        if self._rng.random() < self._settings.crossover_probability:
            children = blend_crossover(first, second, self._rng)
        else:
            children = np.array([first, second])
        return uniform_mutation(children, self._settings.mutation_probability, self._rng)
