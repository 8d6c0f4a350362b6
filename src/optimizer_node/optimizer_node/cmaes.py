"""CMA-ES (the ``cma`` library's ``CMAEvolutionStrategy``) as an ask/tell maximizer in a box.

The covariance matrix adaptation evolution strategy (Hansen) samples a population of
points from a multivariate normal distribution, ranks them by value and moves the
mean, the step size and the covariance towards the better ones. It needs no
gradient, tolerates noise in the values, and learns the correlation between the
parameters (the amplitude and the phase lag of a gait are coupled).

It works in the unit cube of :class:`~optimizer_node.space.UnitBox`, so that one step
size fits every parameter, with ``cma``'s bounds ``[0, 1]`` (its
default ``BoundTransform``: the sampled points are folded into the box, so no trial
is wasted outside it). ``cma`` minimizes: it is told ``-value``.

``cma`` asks a whole population at once; here its points are queued and asked one
by one, and ``cma`` is told when the last one has its value. When ``cma`` stops by
its own criteria (``es.stop()``: e.g. ``tolfun``, all values of a generation within
1e-11 of each other, as when no gait moves the robot) the run ends ``CONVERGED``
with the criterion in the message.

Determinism: ``cma``'s ``seed`` option reseeds numpy's *global* generator, which any
other code (another optimizer in the same process, a replay beside the live run)
draws from too, and seed 0 stands there for a time-based seed. Instead ``cma`` gets
its normal draws from this optimizer's own ``Generator(PCG64(seed))`` (option
``randn``) and its ``seed`` option is off; mirrored sampling (``cma``'s default
below a population of 6), the one default feature that draws from the global
generator, is off too. Every seed, 0 included, is
deterministic, and nothing else in the process can change the asked points.
Display and log files are off (``verbose``, ``verb_disp``, ``verb_log``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from optimizer_node import validate
from optimizer_node.ask_tell import AskTellOptimizer, Status
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, UnitBox


@dataclass(frozen=True)
class CmaesSettings:
    """Settings of :class:`CmaesOptimizer`.

    Bounds and start point are in physical units, ordered as the point
    (A [rad], Phi [cycles], alpha_1 [1] for gaits; any dimension works).

    - ``x0``: the initial mean, the seed's start point (the centre of the box).
    - ``sigma0``: initial step size [fraction of each parameter's range]; 0.25, the
      quarter of the search range that ``cma``'s documentation recommends: from the
      centre, two standard deviations reach the bounds. At most 0.5: a larger one
      folds most samples onto the bounds.
    - ``popsize``: points per generation, at least 3 (``cma`` refuses fewer); 4,
      against ``cma``'s default of 7 for three parameters, so that the budget of 40
      holds ten full generations (ten updates of the distribution) instead of five
      (6 did no better on the test quadratics and worse on a peaked speed landscape).
    - ``seed``: seed of the random generator (any integer >= 0).
    - ``max_evaluations``: hard budget; 40 is the issue's limit.

    An optimum on a face is approached more slowly than an interior one: the bound
    transform folds the samples that would cross the bound back into the box.
    """

    lower: tuple[float, ...] = DEFAULT_LOWER
    upper: tuple[float, ...] = DEFAULT_UPPER
    x0: tuple[float, ...] = SEED_START
    sigma0: float = 0.25
    popsize: int = 4
    seed: int = 0
    max_evaluations: int = 40

    def __post_init__(self) -> None:
        validate.box_and_start(self)
        sigma0 = validate.number("sigma0", self.sigma0, 0.0, 0.5)
        if sigma0 == 0.0:
            raise ValueError("sigma0 must be in (0, 0.5], got 0")
        object.__setattr__(self, "sigma0", sigma0)
        validate.integer("popsize", self.popsize, 3)
        validate.integer("seed", self.seed, 0)
        validate.integer("max_evaluations", self.max_evaluations, 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form; ``CmaesSettings(**d)`` rebuilds it exactly."""
        return validate.settings_dict(self)


class CmaesOptimizer(AskTellOptimizer):
    """CMA-ES maximizer of a told value inside box bounds (see module doc)."""

    name = "cmaes"

    def __init__(self, settings: CmaesSettings | None = None) -> None:
        self._settings = settings if settings is not None else CmaesSettings()
        super().__init__(self._settings.max_evaluations)
        self._box = UnitBox(self._settings.lower, self._settings.upper)
        import cma  # here, not at module level: cma is slow to import (matplotlib, scipy.stats)

        rng = np.random.Generator(np.random.PCG64(self._settings.seed))
        self._es = cma.CMAEvolutionStrategy(
            self._box.to_unit(self._settings.x0).tolist(),
            self._settings.sigma0,
            {
                "bounds": [0.0, 1.0],
                "popsize": self._settings.popsize,
                "randn": lambda count, dimension: rng.standard_normal((count, dimension)),
                "seed": np.nan,  # off: cma would reseed numpy's global generator
                "CMA_mirrors": 0,  # mirrored sampling draws from numpy's global generator
                "verbose": -9,
                "verb_disp": 0,
                "verb_log": 0,
            },
        )
        self._candidates: list[np.ndarray] = []  # cma's current population, as it returned it
        self._values: list[float] = []  # the told values of its first candidates, negated
        self._start()

    def settings(self) -> dict[str, Any]:
        """JSON-able settings (``CmaesOptimizer(CmaesSettings(**settings))`` rebuilds it)."""
        return self._settings.to_dict()

    @property
    def generation(self) -> int:
        """The generation being evaluated, 1 for the first."""
        return self._es.countiter + 1

    def _first_point(self) -> np.ndarray | None:
        self._candidates = self._es.ask()
        return self._box.from_unit(self._candidates[0])

    def _next_point(self, value: float) -> np.ndarray | None:
        self._values.append(-value)
        if len(self._values) == len(self._candidates):
            self._es.tell(self._candidates, self._values)
            stop = self._es.stop()
            if stop:
                criteria = ", ".join(f"{key} = {limit}" for key, limit in stop.items())
                self._finish(Status.CONVERGED, f"converged: CMA-ES stopped on {criteria}")
                return None
            self._candidates = self._es.ask()
            self._values = []
        return self._box.from_unit(self._candidates[len(self._values)])
