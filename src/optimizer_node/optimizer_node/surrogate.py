"""The sequential surrogate loop shared by kriging (seed 002) and EGO: design, fit, propose, as ask/tell.

Seed 002's Algorithm 1 without its choice of the next point (steps 3 to 5, which
:mod:`~optimizer_node.kriging` and :mod:`~optimizer_node.bayes` make differently):

1. evaluate a start point and its neighbours, each parameter moved on its own by
   ``design_step`` of its range (2d + 1 points, :func:`initial_design`);
2. fit the DACE model (:mod:`~optimizer_node.dace`) to all evaluations so far, in the
   unit cube of :class:`~optimizer_node.space.UnitBox`;
3. let the subclass propose the next point from the model (:meth:`SurrogateOptimizer._propose`),
   which it finds with the multistart SQP :func:`maximize_in_box`;
4. evaluate it, add it to the basis points, refit (go to 2) until ``max_evaluations``
   is used up (BUDGET_EXHAUSTED: the seed states no stopping rule).

Unlike the other optimizers of the package, whose ``tell`` is arithmetic, ``tell``
here fits a model and runs a multistart SQP (``ask`` stays free): negligible beside
a gait trial, but a caller that must not block its executor for a fraction of a
second hands ``tell`` to a worker.

Everything is a pure function of the told values: the fit draws nothing and the
SQP's extra starts are drawn once, at construction, from
``numpy.random.default_rng(seed)``; so a fresh optimizer built from
:meth:`~SurrogateOptimizer.settings` and fed the log by
:func:`~optimizer_node.ask_tell.replay` asks the same next point, bit for bit with
the same numpy/scipy/BLAS build (another build may round differently, and then
``replay`` reports the divergence rather than continuing silently).
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize

from optimizer_node import validate
from optimizer_node.ask_tell import AskTellOptimizer, Status
from optimizer_node.dace import DaceModel, fit_dace
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, UnitBox
from optimizer_node.transforms import TRANSFORMS, transformed

BEST_STARTS = 3
"""The best evaluated points (by told value) that start the predictor's SQP besides the seeded set."""

_SNAP = 1e-9
"""A normalized coordinate this close to 0 or 1 is put on the bound (1e-9 of a range is no physical difference)."""

_SQP_OPTIONS = {"ftol": 1e-10, "maxiter": 100}
"""SLSQP stopping rule; the maximized functions are of order 1 (standardized values)."""


def maximize_in_box(function: Callable[[np.ndarray], tuple[float, np.ndarray]], starts: np.ndarray) -> np.ndarray:
    """The best of SLSQP local maxima of ``function`` in ``[0, 1]^d`` from each start.

    ``function(u)`` returns the value and its gradient. A start that SLSQP cannot
    improve counts as its own result, the first of equal values wins, so the
    answer is a deterministic function of ``function`` and ``starts``.
    """
    dimension = starts.shape[1]
    best_u, best_value = starts[0], -math.inf

    def negative(u: np.ndarray) -> tuple[float, np.ndarray]:
        value, gradient = function(u)
        return -value, -gradient

    for start in starts:
        result = minimize(negative, start, jac=True, method="SLSQP", bounds=[(0.0, 1.0)] * dimension,
                          options=_SQP_OPTIONS)
        for candidate in (UnitBox.clip(result.x), start):
            value = function(candidate)[0]
            if value > best_value:
                best_u, best_value = candidate, value
    return best_u


def initial_design(x0: np.ndarray, box: UnitBox, step: float) -> list[np.ndarray]:
    """The seed's initial experiments: ``x0``, then ``x0`` with one parameter moved by ``+/- step`` of its range.

    Physical units; order ``x0``, ``x0 + step span_1 e_1``, ``x0 - step span_1 e_1``,
    ``x0 + step span_2 e_2``, ... (``span`` the box's ``upper - lower``). A move that
    would leave the box goes the other way; as that is where the dimension's other
    move already is, it goes twice as far (``x0 -/+ 2 step span``), so the 2d + 1
    points stay distinct and each dimension still gets two neighbours for its
    length scale. With ``step <= 0.25`` both moves always fit in the box.
    """
    lower, upper, span = box.lower, box.upper, box.span
    design = [x0.copy()]
    for i in range(x0.size):
        for sign in (1.0, -1.0):
            moved = x0[i] + sign * step * span[i]
            if not lower[i] <= moved <= upper[i]:
                moved = x0[i] - 2.0 * sign * step * span[i]
            point = x0.copy()
            point[i] = moved
            design.append(point)
    return design


@dataclass(frozen=True)
class SurrogateSettings:
    """Settings shared by the kriging surrogate optimizers.

    Bounds and start point are in physical units, ordered as the point
    (A [rad], Phi [cycles], alpha_1 [1] for gaits; any dimension works).

    - ``design_step``: the initial design moves each parameter by this fraction of
      its range (0.1 = the seed's 10 %: 6 deg of A, 0.15 of Phi, 0.1 of alpha_1);
      at most 0.25, so both moves of every dimension fit in the box.
    - ``nugget``: added to the diagonal of the correlation matrix, the measurement
      noise variance as a fraction of the process variance ``sigma^2`` [1]; at
      least 1e-10, so ``R`` stays positive definite. 1e-4 is a sound value, not a
      tuned optimum: on peaked speed landscapes with a few percent of measurement
      noise, 1e-3 and 1e-2 did about as well and 1e-5 and 1e-6 worse, differences
      small beside the scatter between runs (the README's measured section).
    - ``starts``: number of seeded start points of the multistart SQP (the best
      evaluated points start it too); 16 found the same next points as 64
      (predictor, MSE and EI) on those landscapes, at a quarter of the cost.
    - ``seed``: seed of ``numpy.random.default_rng`` that draws those start points
      once, uniformly in the box; the optimizer draws nothing else.
    - ``transform``: what the model is fitted to (:data:`TRANSFORMS`, :func:`transformed`):
      ``signed``, the told values as they are; ``clip``, a value below 0 counted as 0,
      as seed 002 scores a failed walk (a gait that slides back down a slope is no
      walk, and its depth says nothing about where the walks are); ``rank``, the
      values' ranks scaled to [0, 1] (only their order counts); ``symlog``, sign and
      order kept, the magnitude logarithmic beyond 1 cm/s (``SYMLOG_SCALE``).
    - ``max_evaluations``: hard budget; 40 is the issue's limit.
    """

    lower: tuple[float, ...] = DEFAULT_LOWER
    upper: tuple[float, ...] = DEFAULT_UPPER
    x0: tuple[float, ...] = SEED_START
    design_step: float = 0.1
    nugget: float = 1e-4
    starts: int = 16
    seed: int = 0
    transform: str = "signed"
    max_evaluations: int = 40

    def __post_init__(self) -> None:
        validate.box_and_start(self)
        step = validate.number("design_step", self.design_step, 0.0, 0.25)
        if step == 0.0:
            raise ValueError("design_step must be in (0, 0.25], got 0")
        object.__setattr__(self, "design_step", step)
        object.__setattr__(self, "nugget", validate.number("nugget", self.nugget, 1e-10, 1.0))
        validate.integer("starts", self.starts, 1)
        validate.integer("seed", self.seed, 0)
        if self.transform not in TRANSFORMS:
            raise ValueError(f"transform must be one of {list(TRANSFORMS)}, got {self.transform!r}")
        validate.integer("max_evaluations", self.max_evaluations, 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form; ``type(self)(**d)`` rebuilds it exactly."""
        return validate.settings_dict(self)


class SurrogateOptimizer(AskTellOptimizer):
    """Initial design, then one kriging fit and one proposed point per told value.

    Subclasses choose the point from the fitted model (:meth:`_propose`); this
    class keeps the unit box, the design, the seeded SQP starts and the budget.
    """

    def __init__(self, settings: SurrogateSettings) -> None:
        self._settings = settings
        super().__init__(settings.max_evaluations)
        self._box = UnitBox(settings.lower, settings.upper)
        self._design = initial_design(np.array(settings.x0), self._box, settings.design_step)
        self._seeded_starts = np.random.default_rng(settings.seed).random((settings.starts, self._box.dimension))
        self._model: DaceModel | None = None
        self._last_step = "design"
        self._start()

    def settings(self) -> dict[str, Any]:
        """JSON-able settings; ``type(self)(SettingsType(**settings))`` rebuilds it."""
        return self._settings.to_dict()

    @property
    def design(self) -> tuple[np.ndarray, ...]:
        """The initial design in physical units, in the order it is asked."""
        return tuple(point.copy() for point in self._design)

    @property
    def model(self) -> DaceModel | None:
        """The kriging model that chose the pending point (``None`` during the design)."""
        return self._model

    @property
    def last_step(self) -> str:
        """How the pending (or last) point was chosen: ``"design"`` or the subclass's step name."""
        return self._last_step

    def _to_physical(self, u: np.ndarray) -> np.ndarray:
        """Map a normalized point to physical units; a coordinate within ``_SNAP`` of a bound is on it.

        SLSQP returns an active bound only to rounding (1 - 3e-16): snapped, the bound
        is asked exactly, as the seed's optima on a bound (Table 2) are reported.
        """
        return self._box.from_unit(np.where(u >= 1.0 - _SNAP, 1.0, np.where(u <= _SNAP, 0.0, u)))

    def _first_point(self) -> np.ndarray | None:
        return self._design[0]

    def _next_point(self, value: float) -> np.ndarray | None:
        told = len(self._history)
        if told >= self._settings.max_evaluations:
            # Skip the fit whose point could not be asked any more.
            self._finish(
                Status.BUDGET_EXHAUSTED, f"stopped: the evaluation budget of {self._settings.max_evaluations} is used up"
            )
            return None
        if told < len(self._design):
            return self._design[told]
        points = np.array([self._box.to_unit(e.x) for e in self._history])
        values = transformed(np.array([e.value for e in self._history]), self._settings.transform)
        self._model = fit_dace(points, values, self._settings.nugget)
        order = np.argsort(-values, kind="stable")[:BEST_STARTS]
        starts = np.vstack((points[order], self._seeded_starts))
        u, self._last_step = self._propose(self._model, points, starts)
        return self._to_physical(u)

    @abstractmethod
    def _propose(self, model: DaceModel, points: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, str]:
        """The next normalized point and the name of the step that chose it.

        ``points`` are the evaluated points (normalized), ``starts`` the SQP starts:
        the best evaluated points, then the seeded set.
        """
