"""The gait search space of the seed's optimization (sec. VI-VII).

A point is a vector ``x = (A, Phi, alpha_1)`` at a fixed CPG frequency:

- ``A`` [rad]: oscillation amplitude of the CPG (the seed quotes it in degrees);
- ``Phi`` [cycles]: total head-to-tail phase lag, ``Phi = N * dphi``;
- ``alpha_1`` [1]: amplitude gain of the head joint, rising linearly to 1.0 at the tail.

The default box is ``A in [0, 60] deg``, ``Phi in [0, 1.5]``, ``alpha_1 in [0, 1]``.
The seed starts every run "at the center of the parameter space" ``(30 deg, 0.75,
0.5)`` and that box is the one whose centre is exactly this point; its upper edges are
the upper edges of the seed's systematic grid (A = 60 deg, Phi = 1.5, alpha_1 = 1.0),
so every grid point lies in the box and Powell's best can be compared to the grid's
best cell, and every optimum the seed reports (A from 0.2 to 57.4 deg, Phi from 0.45
to 1.41, alpha_1 from 0.11 to 0.90, flat ground, slopes and water) lies inside it.

Every optimizer searches the unit cube ``[0, 1]^d`` of :class:`UnitBox` rather than the
physical box, so that steps, tolerances and genetic operators are unit-free fractions
of each parameter's range; :class:`UnitBox` is the one definition of that map (as
optuna's ``_SearchSpaceTransform`` is the one transform of its samplers).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from optimizer_node import validate

PARAMETER_NAMES: tuple[str, str, str] = ("amplitude_rad", "phase_lag_cycles", "amplitude_gain")
"""Names of the components of a search-space point, in order."""

SEED_START: tuple[float, float, float] = (math.radians(30.0), 0.75, 0.5)
"""The seed's start point: A = 30 deg [rad], Phi = 0.75 [cycles], alpha_1 = 0.5."""

DEFAULT_LOWER: tuple[float, float, float] = (0.0, 0.0, 0.0)
"""Lower corner of the default search box: A [rad], Phi [cycles], alpha_1 [1]."""

DEFAULT_UPPER: tuple[float, float, float] = (math.radians(60.0), 1.5, 1.0)
"""Upper corner of the default search box: A = 60 deg [rad], Phi = 1.5 [cycles], alpha_1 = 1."""


START_SPREAD = 0.1
"""Half-width of the box around the seed's start point from which repeated runs draw theirs [fraction of each
parameter's range]: 6 deg of A, 0.15 of Phi, 0.1 of alpha_1 (the size of seed 002's design step)."""


def start_point(run: int, seed: int, spread: float = START_SPREAD,
                center: Sequence[float] = SEED_START) -> tuple[float, ...]:
    """Where run ``run`` of a study starts: run 0 at ``center`` (the seed's start point), run k > 0 at a point drawn
    uniformly within +/- ``spread`` of each range of the default box around it (``numpy.random.default_rng(seed)``),
    clipped into the box. ``spread`` 0 starts every run at ``center``.

    The simulated conditions' physics is deterministic after the full reset, so runs from one start point differ
    only by the tracker's noise; drawn starts make repeated runs repeated experiments.
    """
    spread = validate.number("start spread", spread, 0.0, 0.5)
    if run == 0 or spread == 0.0:
        return tuple(float(c) for c in center)
    box = UnitBox(DEFAULT_LOWER, DEFAULT_UPPER)
    u = box.to_unit(center) + np.random.default_rng(seed).uniform(-spread, spread, box.dimension)
    return tuple(float(c) for c in box.from_unit(u))


def describe(x: Sequence[float]) -> str:
    """Human-readable form of a point ``(A rad, Phi cycles, alpha_1)``, A in degrees."""
    amplitude_rad, phase_lag, gain = (float(c) for c in x)
    return f"A = {math.degrees(amplitude_rad):.1f} deg, Phi = {phase_lag:.3f}, alpha_1 = {gain:.3f}"


@dataclass(frozen=True)
class UnitBox:
    """The search box ``[lower, upper]`` (physical units) and its linear map onto ``[0, 1]^d``.

    ``u = (x - lower) / (upper - lower)``: ``u_i`` is the fraction of parameter i's
    range, so one step size or tolerance fits every parameter whatever its unit
    (rad, cycles, 1). ``lower`` and ``upper`` have one length and ``lower[i] < upper[i]``
    (``ValueError`` naming the field otherwise); lists and ints are accepted and
    stored as tuples of floats.
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    _lower: np.ndarray = field(init=False, repr=False, compare=False)
    _upper: np.ndarray = field(init=False, repr=False, compare=False)
    _span: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lower, upper = validate.vector("lower", self.lower), validate.vector("upper", self.upper)
        if len(lower) != len(upper):
            raise ValueError(f"lower and upper must have the same length, got {len(lower)} and {len(upper)}")
        for i, (lo, hi) in enumerate(zip(lower, upper, strict=True)):
            if not lo < hi:
                raise ValueError(f"lower[{i}] = {lo} must be < upper[{i}] = {hi}")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "_lower", np.array(lower))
        object.__setattr__(self, "_upper", np.array(upper))
        object.__setattr__(self, "_span", self._upper - self._lower)

    @property
    def dimension(self) -> int:
        """Number of parameters d."""
        return len(self.lower)

    @property
    def span(self) -> np.ndarray:
        """``upper - lower`` per parameter, physical units (a copy)."""
        return self._span.copy()

    def to_unit(self, x: Sequence[float] | np.ndarray) -> np.ndarray:
        """The physical point ``x`` as fractions of each range, clipped into ``[0, 1]^d``."""
        return np.clip((np.asarray(x, dtype=float) - self._lower) / self._span, 0.0, 1.0)

    def from_unit(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        """The physical point of ``u`` (clipped into ``[0, 1]^d`` first), always inside ``[lower, upper]``.

        A coordinate of 1 gives ``upper`` itself and the result is clipped to the box:
        ``lower + span`` may round one ulp away from ``upper``, and an optimizer that
        puts a gene on a bound must ask that bound exactly, never a point outside it.
        """
        u = self.clip(np.asarray(u, dtype=float))
        return np.where(u == 1.0, self._upper, np.clip(self._lower + u * self._span, self._lower, self._upper))

    @staticmethod
    def clip(u: np.ndarray) -> np.ndarray:
        """``u`` clipped into the unit cube ``[0, 1]^d``."""
        return np.clip(u, 0.0, 1.0)
