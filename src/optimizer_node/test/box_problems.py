"""Test problems shared by the optimizer tests: concave quadratics on a box, with oracles.

A quadratic is written in normalized coordinates u = (x - lower) / span with a
Hessian that is not diagonal, so every optimizer meets axes of very different
scales and coupled ones. Its maximum is 1 (+ offset) at ``centre_u``; a centre
beyond a face puts the box's maximum on that face (the KKT oracle below).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER

HESSIAN = np.array([[2.0, 0.6, 0.2], [0.6, 1.5, 0.3], [0.2, 0.3, 1.0]])
INTERIOR = np.array([0.7, 0.3, 0.6])
BEYOND_UPPER_0 = np.array([1.3, 0.2, 0.5])
"""A centre beyond the face u0 = 1: the box's maximum lies on that face."""


class Box:
    """A box [lower, upper] and the quadratics on it."""

    def __init__(self, lower, upper) -> None:
        self.lower = np.array(lower, dtype=float)
        self.upper = np.array(upper, dtype=float)
        self.span = self.upper - self.lower

    def normalized(self, x) -> np.ndarray:
        return (np.asarray(x) - self.lower) / self.span

    def quadratic(self, centre_u: np.ndarray, offset: float = 0.0) -> Callable[[np.ndarray], float]:
        """A concave quadratic, maximal (1 + offset) at ``centre_u`` (normalized coordinates)."""

        def value(x: np.ndarray) -> float:
            d = self.normalized(x) - centre_u
            return float(1.0 + offset - d @ HESSIAN @ d)

        return value

    def face_point(self, centre_u: np.ndarray) -> np.ndarray:
        """KKT oracle for ``centre_u[0] > 1``: u_0 = 1 is active, the rest maximize on that face (normalized)."""
        rest = centre_u[1:] - np.linalg.solve(HESSIAN[1:, 1:], HESSIAN[1:, 0] * (1.0 - centre_u[0]))
        assert np.all((rest > 0.0) & (rest < 1.0))
        return np.concatenate(([1.0], rest))

    def face_value(self, centre_u: np.ndarray) -> float:
        """The box's maximum of ``quadratic(centre_u)`` for a centre beyond the face u0 = 1."""
        return self.quadratic(centre_u)(self.lower + self.face_point(centre_u) * self.span)


SCALED = Box([-1.0, 0.0, 10.0], [3.0, 0.5, 20.0])
"""Very different scales per axis."""
GAIT = Box(DEFAULT_LOWER, DEFAULT_UPPER)
"""The default gait box (A [rad], Φ [cycles], α_1 [1])."""


def dace_data(n: int = 25, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """``n`` seeded points in [0, 1]^3 and smooth values with 1 % noise: data for the DACE model's tests."""
    rng = np.random.default_rng(seed)
    points = rng.random((n, 3))
    values = np.sin(3.0 * points[:, 0]) + points[:, 1] ** 2 - 0.5 * points[:, 2] + 0.01 * rng.standard_normal(n)
    return points, values


def first_within(result, optimum: float, fraction: float = 0.05) -> int:
    """The first evaluation (1-based) of ``result`` whose value is within ``fraction`` of ``optimum``."""
    values = [e.value for e in result.history]
    return values.index(next(v for v in values if v >= optimum - fraction * abs(optimum))) + 1


def run(optimizer, objective):
    """Ask/tell ``optimizer`` on ``objective`` until done; its result."""
    while not optimizer.done:
        x = optimizer.ask()
        optimizer.tell(x, objective(x))
    return optimizer.result()
