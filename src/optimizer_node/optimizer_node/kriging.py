"""Sequential kriging (DACE) surrogate optimization, as ask/tell (seed 002, Algorithm 1).

Seed 002 (sec. 5) optimizes a walking gait on the real robot with a surrogate:

1. evaluate a start point and its neighbours, each parameter moved on its own by
   10 % of its range (2d + 1 points: eleven for the seed's five parameters);
2. fit a DACE model (ordinary kriging) to all evaluations so far;
3. maximize the model's predictor in the box with SQP (the seed uses SNOPT);
4. if that maximizer lies within ``epsilon`` of an evaluated point, instead
5. maximize the model's mean squared error (MSE), the exploration step;
6. evaluate the point found, add it to the basis points, refit (go to 2).

Steps 1, 2 and 6 are the loop :class:`~optimizer_node.surrogate.SurrogateOptimizer`
shares with EGO, the model is :mod:`~optimizer_node.dace`; this module makes steps 3
to 5 (:func:`kriging_step`).

What the OCR text of the seed leaves open or garbles, and what is done here:

- Step 3 reads "Search the *minimum* of f^"; the text around it, step 5 and the
  results ("identified during maximizing the surrogate") say maximum, and the
  objective (walking speed) is maximized: the predictor is maximized.
- Step 6 reads "stop or go to step 1"; step 1 is the initial design, evaluated once,
  and the text says "after a new point is added, a new surrogate function is
  generated": the loop re-enters at the fit (step 2). The seed states no stopping
  rule; this optimizer stops when ``max_evaluations`` is used up (BUDGET_EXHAUSTED).
- The correlation reads ``R_j = exp(-theta |p_j - p'_j|^q)`` with one ``theta`` and
  "0 < q < 2" although q = 2 is called a special case of it: q = 2 (Gaussian) as
  stated, and one ``theta_j`` per dimension, as in the DACE toolbox the seed uses
  (Lophaven et al. 2002) and as the product form ``R = prod_j R_j`` implies; the
  parameters have different units, so one length scale would not fit them all.
- The size of ``epsilon`` and the norm of ``|p - p_i| <= epsilon`` are not given:
  the Euclidean distance in the unit cube, ``epsilon`` a setting (0.02, i.e.
  2 % of the box side, 1.2 deg of A, 0.03 of Phi).
- The seed's initial point is an interior expert guess and says nothing about
  bounds; here a move that would leave the box goes the other way (see
  :func:`~optimizer_node.surrogate.initial_design`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimizer_node import validate
from optimizer_node.dace import DaceModel
from optimizer_node.surrogate import SurrogateOptimizer, SurrogateSettings, maximize_in_box


@dataclass(frozen=True)
class KrigingSettings(SurrogateSettings):
    """Settings of :class:`KrigingOptimizer` (see :class:`~optimizer_node.surrogate.SurrogateSettings` for the others).

    - ``epsilon``: when the predictor's maximizer is within this Euclidean distance
      of an evaluated point (unit cube, [fraction of a side]) the MSE is
      maximized instead (the seed's exploration step); 0.02 is a fifth of the design
      step: closer than that, a second measurement mostly re-measures the noise.
    - ``transform``: ``signed``, the seed's model of the told values as they are:
      ``amphibot tune`` on the 0.7 Hz conditions kept it (the only candidate whose median run
      reached 95 % of the grid everywhere; up the slope signed 0.982, symlog 0.934, clip
      0.877, rank 0.858).
    """

    epsilon: float = 0.02

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "epsilon", validate.number("epsilon", self.epsilon, 0.0, 1.0))


def kriging_step(
    model: DaceModel, points: np.ndarray, starts: np.ndarray, seeded: np.ndarray, epsilon: float
) -> tuple[np.ndarray, str]:
    """Steps 3 to 5 of the seed's Algorithm 1: the predictor's maximizer, or the MSE's.

    Returns ``(u, "predictor")``, or ``(u, "mse")`` when the predictor's maximizer is
    within ``epsilon`` of an evaluated point. The MSE is maximized from the seeded
    starts only: the evaluated points are its local minima.
    """
    u_star = maximize_in_box(model.mean, starts)
    if np.min(np.linalg.norm(points - u_star, axis=1)) <= epsilon:
        return maximize_in_box(model.mse_factor, seeded), "mse"
    return u_star, "predictor"


class KrigingOptimizer(SurrogateOptimizer):
    """Seed 002's sequential DACE surrogate maximizer in a box (see module doc).

    :attr:`last_step` is ``"design"``, ``"predictor"`` (the model's maximum) or
    ``"mse"`` (the exploration step).
    """

    name = "kriging"

    def __init__(self, settings: KrigingSettings | None = None) -> None:
        super().__init__(settings if settings is not None else KrigingSettings())

    def _propose(self, model: DaceModel, points: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, str]:
        assert isinstance(self._settings, KrigingSettings)
        return kriging_step(model, points, starts, self._seeded_starts, self._settings.epsilon)
