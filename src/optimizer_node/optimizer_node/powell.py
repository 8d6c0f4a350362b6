"""Powell's direction-set method with Brent line searches in a box, as ask/tell.

The seed (sec. VI) optimizes the gait with Powell's method: line minimizations along
a set of directions (first the unit vectors), each by Brent's method (bracketing, then
golden section mixed with parabolic interpolation); after each iteration the
direction of largest decrease is replaced by the iteration's net move when that helps
(the test of Numerical Recipes ``powell``).

The algorithm is written as a generator that yields the points it wants evaluated and
receives their values, so ``ask``/``tell`` never block, no thread is involved, and the
state is a pure function of the told values (replay = resume). It works in the
unit cube of :class:`~optimizer_node.space.UnitBox`, so that the step and the
tolerances are unit-free fractions of each parameter's range, and it minimizes
``-value``.

It differs from scipy's bounded Powell, whose line searches (``fminbound``) do not
reuse the current point and never evaluate a bound, so that an optimum on a bound
costs it many evaluations (the README's measured section compares the two on the
tests' quadratic). The line search here brackets from the current point, walks out
to a bound while the function keeps improving and then tests the bound with one
point next to it, so an active bound costs a few evaluations. Points evaluated
already (an extrapolation clipped back onto the current point, a bracket point met
again) are answered from a cache, not asked again.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator
from dataclasses import dataclass
from typing import Any

import numpy as np

from optimizer_node import validate
from optimizer_node.ask_tell import AskTellOptimizer, Status
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, UnitBox
from optimizer_node.transforms import check_pointwise, transformed_value

_GOLDEN_GROWTH = 1.618034
"""Bracket expansion factor (golden ratio), as Numerical Recipes ``mnbrak``."""

_GOLDEN_SECTION = 0.381966
"""Fraction of the larger sub-interval probed by a golden-section step, (3 - sqrt 5) / 2."""

_TINY = 1e-20
"""Keeps the relative ``ftol`` test meaningful when the values are zero."""

# A generator that yields normalized points, receives their (minimized) values and
# returns what it found.
_Search = Generator[np.ndarray, float, tuple[np.ndarray, float]]


@dataclass(frozen=True)
class PowellSettings:
    """Settings of :class:`PowellOptimizer`.

    Bounds and start point are in physical units, ordered as the point
    (A [rad], Phi [cycles], alpha_1 [1] for gaits; any dimension works).

    - ``xtol``: a line search stops when its minimizer is bracketed to within
      +/- ``xtol`` [fraction of each parameter's range]; 0.18 is 10.8 deg of A, 0.27
      of Phi and 0.18 of alpha_1: Brent's parabolic steps land well inside that, and
      a measured speed scatters by a few percent, which a finer line search cannot
      resolve (the seed: "our relatively large tolerance parameters").
    - ``ftol``: Powell stops after an iteration whose relative improvement
      ``2 (f0 - f1) / (|f0| + |f1|)`` is at most ``ftol``; 0.2 stops after the
      second iteration unless it still gained a fifth, as the seed's runs stopped
      ("always two iterations", one in water).
    - ``initial_step``: first trial step of each line search [fraction of the range];
      0.5 brackets the whole line from the box centre (the start point), as Numerical
      Recipes' ``linmin`` brackets from (0, 1) along a direction of the problem's
      scale: so the first line along A sees the straight body at A = 0 that slides
      down the slope (sim_down_0.4: 41.3 m/s at 0 deg, 12.9 m/s at 6 deg, 0.0 to 0.1
      m/s from 12 to 48 deg), which a 0.15 step from 30 deg never reaches.
    - ``adaptive_step``: after a direction's first line search, its next one starts
      with the step that direction last moved (at least ``xtol``, at most
      ``initial_step``), and the iteration's new direction with the length of the
      iteration's move, as the unnormalized directions of Numerical Recipes' ``powell``
      carry their scale into ``linmin``'s bracket: the wide first bracket explores
      the line once, the later ones confirm a point near their optimum in two or
      three evaluations. False: every line search starts with ``initial_step``.

    - ``transform``: what the search minimizes the negative of (:data:`~optimizer_node.transforms.POINTWISE`):
      ``signed``, the told value as it is (the seed's); ``symlog``, sign and order kept, logarithmic beyond
      1 cm/s, so that a slide down a slope is not the iteration's "largest decrease" (whose direction the
      iteration's move replaces), Brent's parabolas are fitted to walks rather than to slides, and ``ftol``
      compares the transformed values (:mod:`~optimizer_node.transforms`). ``amphibot tune`` at 0.25, 0.7
      and 1.2 Hz measured both (the README's tuning section); the default stays ``signed``.
    - ``max_evaluations``: hard budget; 40 is the issue's limit (the seed used 9 to
      32 evaluations per run).

    The defaults are ``amphibot tune``'s choice on the 0.7 Hz conditions that no study judges
    (before: xtol 0.07, ftol 0.02, initial_step 0.15, no adaptive step; median 31 evaluations
    per run there, now 18, every tuning condition's median run still >= 95 % of its grid).
    """

    lower: tuple[float, ...] = DEFAULT_LOWER
    upper: tuple[float, ...] = DEFAULT_UPPER
    x0: tuple[float, ...] = SEED_START
    xtol: float = 0.18
    ftol: float = 0.2
    initial_step: float = 0.5
    adaptive_step: bool = True
    transform: str = "signed"
    max_evaluations: int = 40

    def __post_init__(self) -> None:
        validate.box_and_start(self)
        object.__setattr__(self, "transform", check_pointwise(self.transform))
        object.__setattr__(self, "xtol", validate.number("xtol", self.xtol, 0.0, 0.5))
        if self.xtol == 0.0:
            raise ValueError("xtol must be in (0, 0.5], got 0")
        object.__setattr__(self, "ftol", validate.number("ftol", self.ftol, 0.0, 1.0))
        step = validate.number("initial_step", self.initial_step, 0.0, 1.0)
        if step <= self.xtol:
            raise ValueError(f"initial_step must be in (xtol = {self.xtol}, 1], got {step}")
        object.__setattr__(self, "initial_step", step)
        if not isinstance(self.adaptive_step, bool):
            raise ValueError(f"adaptive_step must be true or false, got {self.adaptive_step!r}")
        validate.integer("max_evaluations", self.max_evaluations, 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form; ``PowellSettings(**d)`` rebuilds it exactly."""
        return validate.settings_dict(self)


class PowellOptimizer(AskTellOptimizer):
    """Powell + Brent maximizer of a told value inside box bounds (see module doc)."""

    name = "powell"

    def __init__(self, settings: PowellSettings | None = None) -> None:
        self._settings = settings if settings is not None else PowellSettings()
        super().__init__(self._settings.max_evaluations)
        self._box = UnitBox(self._settings.lower, self._settings.upper)
        self._iterations = [0]  # advanced by the search generator as it starts each iteration
        self._search = _powell(
            self._box.to_unit(self._settings.x0), self._settings.xtol, self._settings.ftol,
            self._settings.initial_step, self._iterations, self._settings.adaptive_step,
        )
        self._cache: dict[bytes, float] = {}
        self._pending_u: np.ndarray | None = None
        self._start()

    def settings(self) -> dict[str, Any]:
        """JSON-able settings (``make_optimizer("powell", **settings)`` rebuilds it)."""
        return self._settings.to_dict()

    @property
    def iterations(self) -> int:
        """Powell iterations begun so far (one = a line search along every direction; the seed counts them)."""
        return self._iterations[0]

    def _first_point(self) -> np.ndarray | None:
        return self._resume(lambda: next(self._search))

    def _next_point(self, value: float) -> np.ndarray | None:
        assert self._pending_u is not None
        minimized = -transformed_value(value, self._settings.transform)
        self._cache[self._pending_u.tobytes()] = minimized
        return self._resume(lambda: self._search.send(minimized))

    def _resume(self, step: Callable[[], np.ndarray]) -> np.ndarray | None:
        """Run the search to its next uncached point; map it to physical units."""
        try:
            u = step()
            while u.tobytes() in self._cache:
                u = self._search.send(self._cache[u.tobytes()])
        except StopIteration:
            self._finish(
                Status.CONVERGED,
                f"converged: a Powell iteration improved the value by at most ftol = {self._settings.ftol} (relative)",
            )
            self._pending_u = None
            return None
        self._pending_u = u
        return self._box.from_unit(u)


def _powell(u0: np.ndarray, xtol: float, ftol: float, step: float, iterations: list[int],
            adaptive: bool = False) -> _Search:
    """Powell's method minimizing over ``[0, 1]^d``; yields points, receives values; counts ``iterations[0]``.

    ``adaptive``: each direction's line search after its first starts with the step it last moved, clamped to
    ``[xtol, step]`` (``PowellSettings.adaptive_step``)."""
    dimension = u0.size
    directions = list(np.eye(dimension))
    steps = [step] * dimension

    def scaled(length: float) -> float:
        return min(max(length, xtol), step) if adaptive else step

    u = u0.copy()
    fu = yield u.copy()
    while True:
        iterations[0] += 1
        u_start, f_start = u.copy(), fu
        largest_drop, largest_index = 0.0, 0
        for i, direction in enumerate(directions):
            f_before, u_before = fu, u
            u, fu = yield from _line_search(u, fu, direction, xtol, steps[i])
            steps[i] = scaled(float(np.linalg.norm(u - u_before)))
            if f_before - fu > largest_drop:
                largest_drop, largest_index = f_before - fu, i
        if 2.0 * (f_start - fu) <= ftol * (abs(f_start) + abs(fu)) + _TINY:
            return u, fu
        move = u - u_start
        # Extrapolate the iteration's move (2u - u_start), shortened to stay in the box.
        reach = _alpha_range(u, move)[1]
        f_extrapolated = yield _point(u, move, min(reach, 1.0))
        # Numerical Recipes' test: adopt the move as a direction only if the function
        # keeps decreasing along it and the largest single drop was not all of it.
        if f_extrapolated < f_start:
            t = 2.0 * (f_start - 2.0 * fu + f_extrapolated) * (f_start - fu - largest_drop) ** 2
            if t - largest_drop * (f_start - f_extrapolated) ** 2 < 0.0:
                new_direction = move / np.linalg.norm(move)
                u_before = u
                u, fu = yield from _line_search(u, fu, new_direction, xtol, scaled(float(np.linalg.norm(move))))
                directions[largest_index] = directions[-1]
                steps[largest_index] = steps[-1]
                directions[-1] = new_direction
                steps[-1] = scaled(float(np.linalg.norm(u - u_before)))


def _alpha_range(u: np.ndarray, direction: np.ndarray) -> tuple[float, float]:
    """The interval of ``alpha`` with ``u + alpha * direction`` inside ``[0, 1]^d``."""
    low, high = -math.inf, math.inf
    for ui, di in zip(u, direction, strict=True):
        if di > 0.0:
            low, high = max(low, -ui / di), min(high, (1.0 - ui) / di)
        elif di < 0.0:
            low, high = max(low, (1.0 - ui) / di), min(high, -ui / di)
    return min(low, 0.0), max(high, 0.0)


def _point(u: np.ndarray, direction: np.ndarray, alpha: float) -> np.ndarray:
    # Clipping only removes rounding: alpha is always inside _alpha_range.
    return UnitBox.clip(u + alpha * direction)


def _line_search(u: np.ndarray, fu: float, direction: np.ndarray, xtol: float, step: float) -> _Search:
    """Minimize along ``u + alpha * direction`` in the box: bracket, then Brent.

    ``direction`` has unit length, so ``alpha`` is in normalized units. Returns the
    best point found and its value; never worse than ``(u, fu)``.
    """
    low, high = _alpha_range(u, direction)
    if high - low <= xtol:
        return u, fu

    def evaluate(alpha: float) -> Generator[np.ndarray, float, float]:
        return (yield _point(u, direction, alpha))

    def finish(
        search: Generator[np.ndarray, float, tuple[float, float]],
    ) -> _Search:
        alpha, f_alpha = yield from search
        return _point(u, direction, alpha), f_alpha

    # Bracketing: step forward (backward if there is no room), turn round if worse.
    a, fa = 0.0, fu
    forward = high > 0.0
    b = min(step, high) if forward else max(-step, low)
    fb = yield from evaluate(b)
    if fb >= fa:
        back = max(-step, low) if forward else min(step, high)
        if back == 0.0:
            # No room behind: the current point is on a bound and b is worse.
            return (yield from finish(_near_bound(evaluate, a, fa, b, fb, xtol)))
        fback = yield from evaluate(back)
        if fback >= fa:
            better, worse = sorted(((b, fb), (back, fback)), key=lambda p: p[1])
            interval = (min(b, back), max(b, back))
            return (yield from finish(_brent(evaluate, interval, (a, fa), better, worse, xtol)))
        # Improving backwards: expand from (0, back); the worse b lies behind.
        b, fb = back, fback
    # Expansion: b improves on a; walk on by the golden ratio until worse or at a bound.
    while True:
        edge = high if b > a else low
        if b == edge:
            return (yield from finish(_near_bound(evaluate, b, fb, a, fa, xtol)))
        c = b + _GOLDEN_GROWTH * (b - a)
        c = min(c, high) if b > a else max(c, low)
        fc = yield from evaluate(c)
        if fc > fb:
            better, worse = sorted(((a, fa), (c, fc)), key=lambda p: p[1])
            interval = (min(a, c), max(a, c))
            return (yield from finish(_brent(evaluate, interval, (b, fb), better, worse, xtol)))
        a, fa, b, fb = b, fb, c, fc


def _near_bound(
    evaluate: Callable[[float], Generator[np.ndarray, float, float]],
    edge: float,
    f_edge: float,
    other: float,
    f_other: float,
    xtol: float,
) -> Generator[np.ndarray, float, tuple[float, float]]:
    """The line's best point is the bound ``edge`` or lies between it and ``other``.

    One point ``xtol`` inside the bound decides: no better, and the bound is the
    minimizer to within ``xtol`` (an active constraint, found without creeping up to
    it); better, and Brent searches the interval.
    """
    inner = edge + math.copysign(min(xtol, abs(other - edge) / 2.0), other - edge)
    f_inner = yield from evaluate(inner)
    if f_inner >= f_edge:
        return edge, f_edge
    interval = (min(edge, other), max(edge, other))
    return (yield from _brent(evaluate, interval, (inner, f_inner), (edge, f_edge), (other, f_other), xtol))


def _brent(
    evaluate: Callable[[float], Generator[np.ndarray, float, float]],
    interval: tuple[float, float],
    best: tuple[float, float],
    second: tuple[float, float],
    third: tuple[float, float],
    xtol: float,
) -> Generator[np.ndarray, float, tuple[float, float]]:
    """Brent's minimization on ``interval`` from three evaluated points.

    ``best`` has the lowest value of the three and lies in the interval; the others
    seed the parabolic interpolation, so a bracket found by the line search costs
    nothing again. Stops when the minimizer is known to within ``xtol``
    (``tol1 = xtol / 2`` in Brent's test ``|x - m| <= 2 tol1 - (b - a) / 2``).
    Returns ``(alpha, value)``.
    """
    a, b = interval
    (x, fx), (w, fw), (v, fv) = best, second, third
    tol1 = 0.5 * xtol
    tol2 = 2.0 * tol1
    # Allow a parabolic step at once: the bracket's three points are already known.
    e = b - a
    d = 0.0
    while True:
        middle = 0.5 * (a + b)
        if abs(x - middle) <= tol2 - 0.5 * (b - a):
            return x, fx
        golden = True
        if abs(e) > tol1:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            e_before = e
            e = d
            if abs(p) < abs(0.5 * q * e_before) and q * (a - x) < p < q * (b - x):
                d = p / q
                golden = False
                if (x + d) - a < tol2 or b - (x + d) < tol2:
                    d = math.copysign(tol1, middle - x)
        if golden:
            e = (a - x) if x >= middle else (b - x)
            d = _GOLDEN_SECTION * e
        trial = x + d if abs(d) >= tol1 else x + math.copysign(tol1, d)
        f_trial = yield from evaluate(trial)
        if f_trial <= fx:
            if trial >= x:
                a = x
            else:
                b = x
            v, fv, w, fw, x, fx = w, fw, x, fx, trial, f_trial
        else:
            if trial < x:
                a = trial
            else:
                b = trial
            if f_trial <= fw or w == x:
                v, fv, w, fw = w, fw, trial, f_trial
            elif f_trial <= fv or v == x or v == w:
                v, fv = trial, f_trial
