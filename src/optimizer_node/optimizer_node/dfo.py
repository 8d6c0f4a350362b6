"""Powell's BOBYQA and NEWUOA (the ``pdfo`` package's Fortran) as ask/tell maximizers in a box.

Both methods are Powell's later derivative-free trust-region methods: they keep a
quadratic model of the objective that interpolates ``npt`` evaluated points (2n + 1 = 7
for three parameters, Powell's recommendation; the rest of the Hessian's freedom is
fixed by the least change in its Frobenius norm), step to the model's minimum inside
a trust region of radius rho, and replace one interpolation point per evaluation.
rho starts at ``rhobeg`` and shrinks to ``rhoend``; the solver returns when the model
can no longer improve at ``rhoend``. BOBYQA (2009) handles the box bounds itself and
never evaluates outside them. NEWUOA (2004) is unconstrained: it searches
``y in R^n`` and the unit cube is reached through the smooth periodic map
``u = (1 - cos(pi y)) / 2`` per coordinate (a fold of the whole line onto ``[0, 1]``
with zero slope at the faces, so the folded objective stays smooth there and an
optimum on a face is a smooth stationary point in ``y``). Its largest slope is
``pi / 2``, at the centre, so NEWUOA gets the radii ``2 rhobeg / pi`` and ``2 rhoend / pi``
in ``y``: a step of the trust region moves ``u`` by at most ``rhobeg`` (``rhoend``).

Both work in the unit cube of :class:`~optimizer_node.space.UnitBox`, so the radii
are fractions of each parameter's range, and minimize ``-value``.

Deterministic replay. ``pdfo``'s solvers are Fortran routines that call the objective
back; ``ask``/``tell`` must not block and no thread may run the solver. So for each
new point the solver runs from the start with an objective that answers the points told so far
with their values, in order, checking that the solver asks exactly those points again
(bit for bit: ``RuntimeError`` otherwise), and that stops the solver at the first point
not told yet: that point is the next ask. When the solver returns without asking a new
point, it has stopped by its own criteria: the run ends ``CONVERGED`` with the solver's
reason (``FAILED`` for a NaN in its iterates or model). The state is a pure function of
the told values, so :func:`~optimizer_node.ask_tell.replay` of a log restores a run and
a replay of a store resumes it. The solver runs in ``tell`` (the first time in the
constructor); ``ask`` returns the pending point. A run of ``k`` evaluations costs ``k``
solver runs of up to ``k`` evaluations each, O(k^2) solver steps in all: measured (3
parameters, the Fortran called directly, a 2-core machine shared with other work)
0.08 ms per tell after 1 evaluation, 0.14 ms at 20 and 0.24 ms at 40 evaluations,
7-10 ms for a whole 40-evaluation run: nothing beside a 30 s gait trial.

pdfo's Python entry point ``pdfo.pdfo`` costs about 25 ms per call, most of it in the
``inspect.stack()`` calls of its argument checking, and warns that ``bobyqa`` and
``newuoa`` are deprecated at every call: the Fortran gateways that it ends in,
``pdfo.fbobyqa.mbobyqa`` and ``pdfo.fnewuoa.mnewuoa``, are called here directly with
the arguments it would pass (pdfo 2.2.0, pinned). pdfo's PyPI wheel is built against
NumPy 1 and does not import with numpy 2; ``ros_ws/bootstrap.sh`` builds it from its
sdist against the venv's numpy (gfortran, meson).

Stopping the Fortran without an exception. An exception raised by the objective does
reach Python (f2py's callback wrapper ``longjmp``s out of the Fortran frames, and
pdfo's gateway frees its work arrays at its next call), but f2py writes "capi_return is
NULL / Call-back cb_fun_in_calfun__user__routines failed." to the C stderr at every
such unwinding, and skipping Fortran frames with ``longjmp`` is outside what the
Fortran standard guarantees. Instead the first untold point gets the value ``-2^100``
(minus pdfo's ``HUGEFUN``) and the solver's target ``ftarget = -2^99``: every
evaluation in pdfo's BOBYQA (prelim, bobyqb, rescue) and NEWUOA (newuob) is followed
by the test ``F <= FTARGET``, which returns at once, before the next evaluation. No
told value can reach that target: the values given to the solver are ``-value``
clipped to ``[-2^98, 2^98]`` (the Fortran clips values above 2^100 anyway). The solver
is called under a lock, as pdfo's gateways keep module-level state (the evaluation
count, the history arrays).

BOBYQA moves a start point that lies inside the box but within ``rhobeg`` of a bound
to ``rhobeg`` from that bound (Powell's rule, so that its first interpolation points
``x0 +/- rhobeg`` are in the box; a start on a bound stays there, its points on one
side); the first ask is that point. NEWUOA's first ask is ``x0`` to within a
rounding of the fold. Determinism holds for one build of ``pdfo``: a log written with
another compiler's ``pdfo`` may diverge (the replay says where).
"""

from __future__ import annotations

import importlib
import math
import threading
from abc import abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from optimizer_node import validate
from optimizer_node.ask_tell import AskTellOptimizer, Status
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, UnitBox
from optimizer_node.transforms import check_pointwise, transformed_value

_HUGE = 2.0**100
"""pdfo's HUGEFUN (``pdfo.gethuge.gethuge("fun")``): its Fortran treats larger values as infinite."""
_STOP_VALUE = -_HUGE
"""The value of the first untold point: it meets the solver's target, so the solver returns."""
_FTARGET = -(2.0**99)
"""The solver's ``ftarget``: only :data:`_STOP_VALUE` reaches it."""
_VALUE_LIMIT = 2.0**98
"""Told values are clipped to +/- this before the solver sees them (never reached by a speed)."""

_SOLVER_LOCK = threading.Lock()
"""pdfo's Fortran gateways keep module state (evaluation count, histories): one solver run at a time."""

# pdfo's exit statuses (its ``ExitStatus``) that a run can end with, and their reasons.
_REASONS = {
    0: "the trust-region radius reached rhoend",
    2: "a trust-region step failed to reduce the quadratic model",
    4: "much cancellation in a denominator",
    7: "rounding errors are becoming damaging",
    8: "rounding errors prevent reasonable changes to x",
    9: "the denominator of the updating formula is zero",
    -1: "NaN in x",
    -3: "NaN in the model",
}
_CONVERGED = frozenset({0, 2, 4, 7, 8, 9})
"""Statuses of a solver that stopped by its own criteria (every other one is a failure)."""


@dataclass(frozen=True)
class DfoSettings:
    """Settings shared by :class:`BobyqaSettings` and :class:`NewuoaSettings`.

    Bounds and start point are in physical units, ordered as the point
    (A [rad], Phi [cycles], alpha_1 [1] for gaits; any dimension from 2 on: Powell's
    codes need n >= 2).

    - ``x0``: the start point, the seed's (the centre of the box), as Powell's.
    - ``rhobeg``: initial trust-region radius [fraction of each parameter's range],
      in (0, 0.5] (BOBYQA needs the box at least ``2 rhobeg`` wide); 0.2 (12 deg of A,
      0.3 of Phi, 0.2 of alpha_1): the first model interpolates x0 +/- 0.2 along each
      axis, the middle 40 % of every range, so that the speed differences it is fitted
      to are large beside the few percent a measured speed scatters (rho, the model's
      resolution, only decreases from there). Powell advises a tenth of the greatest expected change
      of the variables; the seed's optima lie anywhere in the box, up to 0.5 from its
      centre, so 0.2 rather than 0.05, which would spend the budget of 40 creeping.
      (As ``cma``'s ``sigma0`` of 0.25 and Powell's ``initial_step`` of 0.15.)
    - ``rhoend``: final radius, in (0, ``rhobeg``]; 0.05 (3 deg of A, 0.075 of Phi,
      0.05 of alpha_1): near a peak a step that small changes the speed by less than
      the few percent a measured speed scatters, so a finer search cannot resolve
      it (Powell's ``xtol`` is 0.07 for the same reason).
    - ``npt``: interpolation points, in [n + 2, (n + 1)(n + 2) / 2]; ``None`` (the
      default) stands for 2n + 1 = 7 for three parameters, Powell's recommendation,
      and is written out resolved.
    - ``transform``: what the solver's quadratic model is fitted to (the negative of;
      :data:`~optimizer_node.transforms.POINTWISE`): ``signed``, the told value as it is; ``symlog``, sign and
      order kept, logarithmic beyond 1 cm/s, so that slides down a slope do not shape the model
      (:mod:`~optimizer_node.transforms`).
    - ``max_evaluations``: hard budget; 40 is the issue's limit.
    """

    lower: tuple[float, ...] = DEFAULT_LOWER
    upper: tuple[float, ...] = DEFAULT_UPPER
    x0: tuple[float, ...] = SEED_START
    rhobeg: float = 0.2
    rhoend: float = 0.05
    npt: int | None = None
    transform: str = "signed"
    max_evaluations: int = 40

    def __post_init__(self) -> None:
        validate.box_and_start(self)
        object.__setattr__(self, "transform", check_pointwise(self.transform))
        n = len(self.lower)
        if n < 2:
            raise ValueError(f"lower, upper and x0 must have at least 2 parameters (BOBYQA and NEWUOA need n >= 2), got {n}")
        rhobeg = validate.number("rhobeg", self.rhobeg, 0.0, 0.5)
        if rhobeg == 0.0:
            raise ValueError("rhobeg must be in (0, 0.5], got 0")
        object.__setattr__(self, "rhobeg", rhobeg)
        rhoend = validate.number("rhoend", self.rhoend, 0.0, rhobeg)
        if rhoend == 0.0:
            raise ValueError(f"rhoend must be in (0, rhobeg = {rhobeg}], got 0")
        object.__setattr__(self, "rhoend", rhoend)
        npt = 2 * n + 1 if self.npt is None else self.npt
        most = (n + 1) * (n + 2) // 2
        if isinstance(npt, bool) or not isinstance(npt, int) or not n + 2 <= npt <= most:
            raise ValueError(f"npt must be an integer in [n + 2, (n + 1)(n + 2)/2] = [{n + 2}, {most}] for n = {n}, got {npt!r}")
        object.__setattr__(self, "npt", npt)
        validate.integer("max_evaluations", self.max_evaluations, 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form; ``type(self)(**d)`` rebuilds it exactly."""
        return validate.settings_dict(self)


@dataclass(frozen=True)
class BobyqaSettings(DfoSettings):
    """Settings of :class:`BobyqaOptimizer` (the fields of :class:`DfoSettings`)."""


@dataclass(frozen=True)
class NewuoaSettings(DfoSettings):
    """Settings of :class:`NewuoaOptimizer` (the fields of :class:`DfoSettings`)."""


class _PdfoOptimizer(AskTellOptimizer):
    """A pdfo solver driven by deterministic replay (see module doc)."""

    solver: ClassVar[str]
    """The solver's name in messages."""
    _settings_type: ClassVar[type[DfoSettings]]
    _gateway: ClassVar[tuple[str, str]]
    """pdfo's compiled module and its Fortran gateway routine."""

    def __init__(self, settings: DfoSettings | None = None) -> None:
        self._settings = settings if settings is not None else self._settings_type()
        if type(self._settings) is not self._settings_type:
            raise TypeError(f"{self.name} needs {self._settings_type.__name__}, got {type(self._settings).__name__}")
        super().__init__(self._settings.max_evaluations)
        self._box = UnitBox(self._settings.lower, self._settings.upper)
        # Beyond the budget, so that the solver never stops on its own evaluation limit
        # (which changes no point it asks before it); Powell's codes need npt + 1 at least.
        self._maxfun = max(self._settings.max_evaluations, self._settings.npt) + 1
        self._told: list[float] = []  # the told values as the solver minimizes them
        self._asked: list[np.ndarray] = []  # the solver's points (its own space), one per ask
        # Here, not at module level: importing pdfo imports scipy.optimize (0.6 s).
        module, routine = self._gateway
        self._fortran = getattr(importlib.import_module(f"pdfo.{module}"), routine)
        self._start()

    def settings(self) -> dict[str, Any]:
        """JSON-able settings (``make_optimizer(name, **settings)`` rebuilds it)."""
        return self._settings.to_dict()

    def _first_point(self) -> np.ndarray | None:
        return self._advance()

    def _next_point(self, value: float) -> np.ndarray | None:
        minimized = -transformed_value(value, self._settings.transform)
        self._told.append(min(max(minimized, -_VALUE_LIMIT), _VALUE_LIMIT))
        return self._advance()

    def _advance(self) -> np.ndarray | None:
        """Replay the solver to its first untold point: the next ask (``None`` when it returned)."""
        told, asked = self._told, self._asked
        calls = 0
        diverged: tuple[int, np.ndarray] | None = None
        new: np.ndarray | None = None

        def objective(point: np.ndarray) -> float:
            # Called by the Fortran: it must not raise (see the module doc).
            nonlocal calls, diverged, new
            k, calls = calls, calls + 1
            if k < len(told):
                if diverged is None and np.array_equal(point, asked[k]):
                    return told[k]
                if diverged is None:
                    diverged = (k, np.array(point, dtype=float))
            elif new is None and diverged is None:
                new = np.array(point, dtype=float)  # a copy: ``point`` is the Fortran's memory
            return _STOP_VALUE

        with _SOLVER_LOCK:
            status = self._solve(objective)
        if diverged is not None:
            k, point = diverged
            raise RuntimeError(
                f"{self.name}: on replay {self.solver} asked {point.tolist()} at evaluation {k}, not the "
                f"{asked[k].tolist()} it asked before: the solver is not deterministic here, and its told "
                "values cannot be replayed"
            )
        if new is None:
            if calls != len(told):
                raise RuntimeError(
                    f"{self.name}: on replay {self.solver} returned after {calls} of the {len(told)} told "
                    "evaluations: the solver is not deterministic here"
                )
            reason = _REASONS.get(status, f"pdfo exit status {status}")
            if status == 0:
                reason = f"{reason} = {self._settings.rhoend}"
            if status in _CONVERGED:
                self._finish(Status.CONVERGED, f"converged: {self.solver} returned: {reason} (pdfo status {status})")
            else:
                self._finish(Status.FAILED, f"failed: {self.solver} returned: {reason} (pdfo status {status})")
            return None
        asked.append(new)
        return self._box.from_unit(self._to_unit(new))

    @abstractmethod
    def _solve(self, objective: Callable[[np.ndarray], float]) -> int:
        """Run the solver from the start with ``objective``; its exit status."""

    @abstractmethod
    def _to_unit(self, point: np.ndarray) -> np.ndarray:
        """A point of the solver's space in the unit cube."""


class BobyqaOptimizer(_PdfoOptimizer):
    """BOBYQA maximizer of a told value inside box bounds (see module doc)."""

    name = "bobyqa"
    solver = "BOBYQA"
    _settings_type = BobyqaSettings
    _gateway = ("fbobyqa", "mbobyqa")

    def _solve(self, objective: Callable[[np.ndarray], float]) -> int:
        s = self._settings
        n = len(s.lower)
        # pdfo's bobyqa: fbobyqa.mbobyqa(npt, x0, lb, ub, rhobeg, rhoend, iprint, maxfev, ftarget, fun).
        result = self._fortran(
            s.npt, self._box.to_unit(s.x0), np.zeros(n), np.ones(n), s.rhobeg, s.rhoend, 0, self._maxfun,
            _FTARGET, objective,
        )
        return int(result[2])

    def _to_unit(self, point: np.ndarray) -> np.ndarray:
        return UnitBox.clip(point)  # BOBYQA's points are in the box: the clip changes nothing


class NewuoaOptimizer(_PdfoOptimizer):
    """NEWUOA maximizer of a told value, folded into box bounds (see module doc)."""

    name = "newuoa"
    solver = "NEWUOA"
    _settings_type = NewuoaSettings
    _gateway = ("fnewuoa", "mnewuoa")

    def _solve(self, objective: Callable[[np.ndarray], float]) -> int:
        s = self._settings
        scale = 2.0 / math.pi  # the fold's largest slope is pi / 2
        y0 = np.arccos(1.0 - 2.0 * self._box.to_unit(s.x0)) / math.pi
        # pdfo's newuoa: fnewuoa.mnewuoa(npt, x0, rhobeg, rhoend, iprint, maxfev, ftarget, fun).
        result = self._fortran(s.npt, y0, scale * s.rhobeg, scale * s.rhoend, 0, self._maxfun, _FTARGET, objective)
        return int(result[2])

    def _to_unit(self, point: np.ndarray) -> np.ndarray:
        return _fold(point)


def _fold(y: np.ndarray) -> np.ndarray:
    """NEWUOA's ``y`` in the unit cube: ``(1 - cos(pi y)) / 2``, smooth and periodic (period 2)."""
    return UnitBox.clip(0.5 - 0.5 * np.cos(math.pi * np.asarray(y, dtype=float)))
