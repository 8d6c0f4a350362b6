"""Efficient global optimization (EGO): expected improvement on the kriging model, as ask/tell.

Jones, Schonlau and Welch (1998): the same DACE model (:mod:`optimizer_node.dace`)
and the same loop and initial design (:mod:`optimizer_node.surrogate`: the start
point and each parameter moved by 10 % of its range) as :mod:`optimizer_node.kriging`,
then each next point maximizes the expected improvement

    EI(u) = (mu - f_best - xi) Phi(z) + s phi(z),   z = (mu - f_best - xi) / s,

``mu`` the kriging predictor, ``s`` the square root of its MSE, ``Phi``/``phi`` the
standard normal distribution and density. EI trades a high prediction against a
large uncertainty in one number, so no separate exploration step (the seed's MSE
switch, ``epsilon``) is needed.

Choices for a noisy measured speed: ``f_best`` is the largest *predicted* value at
the evaluated points (the "plug-in" EI), not the largest measured one: with a nugget
the model smooths, and one lucky measurement would otherwise set a bar that the
model believes nowhere and EI would turn to pure exploration. EI is computed on the
standardized values, so ``xi`` is in standard deviations of the told values (unit-
free). It is maximized with the same multistart SLSQP in the unit cube as the
kriging predictor (starts: the best evaluated points and the seeded set), with its
analytic gradient ``Phi(z) grad mu + phi(z) grad s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from optimizer_node import validate
from optimizer_node.dace import DaceModel
from optimizer_node.surrogate import SurrogateOptimizer, SurrogateSettings, maximize_in_box

_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)

_MIN_STD = 1e-12
"""Below this predicted standard deviation (standardized) EI is the plain improvement ``max(mu - f_best - xi, 0)``."""


def expected_improvement(model: DaceModel, u: np.ndarray, best: float, xi: float) -> tuple[float, np.ndarray]:
    """EI at the normalized point ``u`` over ``best`` + ``xi``, and its gradient.

    ``best`` and ``xi`` and the result are standardized (units of the told values'
    standard deviation, offset by their mean for ``best``).
    """
    mean, mean_gradient = model.mean(u)
    mu = (mean - model.value_mean) / model.value_scale
    mu_gradient = mean_gradient / model.value_scale
    factor, factor_gradient = model.mse_factor(u)
    variance = max(factor, 0.0) * model.sigma2
    improvement = mu - best - xi
    if variance <= _MIN_STD * _MIN_STD:
        # At a basis point of an (almost) noise-free model: no uncertainty left.
        return max(improvement, 0.0), mu_gradient if improvement > 0.0 else np.zeros_like(mu_gradient)
    std = math.sqrt(variance)
    std_gradient = model.sigma2 * factor_gradient / (2.0 * std)
    z = improvement / std
    cdf = float(ndtr(z))
    pdf = _INV_SQRT_2PI * math.exp(-0.5 * z * z)
    return improvement * cdf + std * pdf, cdf * mu_gradient + pdf * std_gradient


@dataclass(frozen=True)
class BayesSettings(SurrogateSettings):
    """Settings of :class:`BayesOptimizer` (see :class:`~optimizer_node.surrogate.SurrogateSettings` for the others).

    - ``xi``: the improvement EI asks for beyond ``f_best``, in standard deviations
      of the told values [1]; 0.01 is the customary small margin (Lizotte 2008):
      enough to stop EI from piling points on the current best where the noise
      hides any gain, small enough to keep exploiting.
    - ``transform``: ``symlog`` (see :class:`~optimizer_node.surrogate.SurrogateSettings`):
      ``amphibot tune``'s choice on the 0.7 Hz conditions no study judges. Fitted to the
      signed speeds, EGO's median run reached 0.891 of the grid up the slope, where slides
      of -40 m/s dwarf the 0.1 m/s that tell the climbing gaits apart; symlog 1.025, rank
      1.061 (but 12 evaluations to 95 % against symlog's 10), clip 0.398 (every slide is 0:
      the model is flat where the design lies).
    """

    xi: float = 0.01
    transform: str = "symlog"

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "xi", validate.number("xi", self.xi, 0.0, 10.0))


class BayesOptimizer(SurrogateOptimizer):
    """EGO maximizer of a told value in a box (see module doc); :attr:`last_step` is ``"design"`` or ``"ei"``."""

    name = "bayes"

    def __init__(self, settings: BayesSettings | None = None) -> None:
        super().__init__(settings if settings is not None else BayesSettings())

    def _propose(self, model: DaceModel, points: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, str]:
        assert isinstance(self._settings, BayesSettings)
        xi = self._settings.xi
        best = max((model.mean(p)[0] - model.value_mean) / model.value_scale for p in points)
        return maximize_in_box(lambda u: expected_improvement(model, u, best, xi), starts), "ei"
