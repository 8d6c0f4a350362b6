"""Sequential kriging (DACE) surrogate optimization, as ask/tell (seed 002, Algorithm 1).

Seed 002 (sec. 5) optimizes a walking gait on the real robot with a surrogate:

1. evaluate a start point and its neighbours, each parameter moved on its own by
   10 % of its range (2d + 1 points: eleven for the seed's five parameters);
2. fit a DACE model (ordinary kriging) to all evaluations so far;
3. maximize the model's predictor in the box with SQP (the seed uses SNOPT);
4. if that maximizer lies within ``epsilon`` of an evaluated point, instead
5. maximize the model's mean squared error (MSE), the exploration step;
6. evaluate the point found, add it to the basis points, refit (go to 2).

What the OCR text of the seed leaves open or garbles, and what this module does:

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
  the Euclidean distance in the normalized box, ``epsilon`` a setting (0.02, i.e.
  2 % of the box side, 1.2 deg of A, 0.03 of Phi).
- The seed's initial point is an interior expert guess and says nothing about
  bounds; here a move that would leave the box goes the other way (see
  :func:`initial_design`).

The model (DACE, Sacks et al. 1989; Lophaven et al. 2002): constant mean ``beta``
(ordinary kriging), correlation ``R(u, v) = exp(-sum_j theta_j (u_j - v_j)^2)`` in the
normalized box ``u = (x - lower) / (upper - lower)`` in ``[0, 1]^d``, ``beta``, the
process variance ``sigma^2`` and ``theta`` by maximum likelihood, and a nugget on the
diagonal of the correlation matrix, ``R + nugget I``: the told value is a noisy
measured speed, so the model smooths rather than interpolates (``nugget`` is the
noise variance as a fraction of ``sigma^2``; it also keeps ``R`` positive definite,
so its Cholesky factorization cannot fail). The told values are standardized (mean
0, standard deviation 1) before the fit: the kriging predictor and the likelihood's
maximizer do not change under that affine map, but the numbers (``sigma^2``, the
SQP's stopping tolerance, the EI's ``xi``) become independent of the speed's scale.

Why not smt's ``KRG``: with ``poly='constant', corr='squar_exp'`` it is this model
(``test_opt_kriging`` checks that both predict the same mean and MSE at the same
``theta``) and, built afresh for each fit, deterministic (its multistart draws from
``seed``, default 41),
but it is too slow for one ask/tell per gait: one fit of 40 points in 3-D took
2.8 s with its default ``n_start=10`` and 0.44 s with one start, and each call of
the predictor with its variance costs 2.7 ms, each gradient component 1.8 ms, of
Python overhead; a multistart SQP makes a few hundred such calls, seconds more.
This implementation does the same linear algebra with numpy/scipy and analytic
gradients (likelihood, predictor, MSE, EI): a fit of 40 points takes 0.045 s, a
predictor and MSE with their gradients 0.1 ms, and one whole ask/tell at 40 points
(fit + every SQP start) took 0.16 to 0.25 s for the kriging optimizer (its MSE step
runs a second multistart) and 0.05 to 0.19 s for :mod:`~optimizer_node.bayes`
(one core of the development machine, five landscapes, two runs). The likelihood is
maximized by L-BFGS-B over ``ln theta`` from three fixed starts, so a fit draws no
random number.

Unlike the other optimizers of the package, whose ``tell`` is arithmetic in
microseconds, ``tell`` here fits and optimizes for those 0.1 to 0.3 s (``ask`` stays
free): negligible beside a gait trial, but a caller that must not block its
executor that long hands ``tell`` to a worker.

Everything is a pure function of the told values: the fit's starts are constants
and the predictor's extra starts are drawn once, at construction, from
``numpy.random.default_rng(seed)``; so a fresh optimizer built from
:meth:`~KrigingOptimizer.settings` and fed the log by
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
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import minimize

from optimizer_node import validate
from optimizer_node.ask_tell import AskTellOptimizer, Status
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, UnitBox

LOG_THETA_BOUNDS: tuple[float, float] = (math.log(1e-2), math.log(1e3))
"""Bounds of ``ln theta_j`` in the likelihood fit (``theta_j`` per unit of the normalized box squared).

Correlation lengths ``1 / sqrt(theta_j)`` from 10 box sides (a nearly flat, almost
quadratic trend) to 0.03 of a side (a point barely informs its 10 %-neighbour).
"""

_LOG_THETA_STARTS: tuple[float, ...] = (math.log(1.0), math.log(10.0), math.log(100.0))
"""Fixed, isotropic starts of the likelihood fit: long, medium and short correlation lengths."""

FLAT_THETA = 10.0
"""``theta_j`` used when all told values are equal and no length scale can be estimated."""

BEST_STARTS = 3
"""The best evaluated points (by told value) that start the predictor's SQP besides the seeded set."""

_SNAP = 1e-9
"""A normalized coordinate this close to 0 or 1 is put on the bound (1e-9 of a range is no physical difference)."""

_SQP_OPTIONS = {"ftol": 1e-10, "maxiter": 100}
"""SLSQP stopping rule; the maximized functions are of order 1 (standardized values)."""


@dataclass(frozen=True, eq=False)
class DaceModel:
    """An ordinary kriging model fitted to points in ``[0, 1]^d`` and their told values.

    Built by :func:`fit_dace`. Predictions are in the told value's units (speed,
    m/s), the MSE in its square; every method returns the value and its gradient
    with respect to the normalized point ``u``.
    """

    points: np.ndarray
    """Basis points, shape (n, d), normalized."""
    theta: np.ndarray
    """Correlation parameters per dimension [1 / (normalized unit)^2]."""
    nugget: float
    """Added to the diagonal of the correlation matrix [fraction of ``sigma2``]."""
    value_mean: float
    """Mean of the told values [m/s] (standardization offset)."""
    value_scale: float
    """Standard deviation of the told values [m/s] (1 when they are all equal)."""
    beta: float
    """Constant mean of the process, standardized."""
    sigma2: float
    """Process variance, standardized (times ``value_scale^2`` in (m/s)^2)."""
    alpha: np.ndarray
    """``R^-1 (z - beta)``, z the standardized told values."""
    r_inv_ones: np.ndarray
    """``R^-1 1``."""
    r_inv: np.ndarray
    """``R^-1`` (n x n; n <= a few dozen, so the explicit inverse is cheap and simple)."""
    neg_log_likelihood: float
    """``n ln sigma2 + ln det R`` at ``theta`` (twice the negative log-likelihood, up to a constant)."""

    def _correlation(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Correlations ``r_i`` of ``u`` with the basis points and their gradients (n, d)."""
        offset = u - self.points
        r = np.exp(-(offset * offset) @ self.theta)
        return r, -2.0 * self.theta * offset * r[:, None]

    def mean(self, u: np.ndarray) -> tuple[float, np.ndarray]:
        """Kriging predictor at ``u`` [m/s] and its gradient [m/s per normalized unit]."""
        r, dr = self._correlation(np.asarray(u, dtype=float))
        value = self.beta + r @ self.alpha
        return self.value_mean + self.value_scale * value, self.value_scale * (self.alpha @ dr)

    def mse_factor(self, u: np.ndarray) -> tuple[float, np.ndarray]:
        """The MSE at ``u`` divided by ``sigma^2`` [1], and its gradient.

        DACE's ``1 + v^2 / (1' R^-1 1) - r' R^-1 r`` with ``v = 1' R^-1 r - 1``: the
        uncertainty of the latent (noise-free) function, about ``nugget`` at a basis
        point, ``1 + 1 / (1' R^-1 1)`` far from all of them.
        """
        r, dr = self._correlation(np.asarray(u, dtype=float))
        r_inv_r = self.r_inv @ r
        ones_total = float(self.r_inv_ones.sum())
        v = float(self.r_inv_ones @ r) - 1.0
        value = 1.0 + v * v / ones_total - float(r @ r_inv_r)
        gradient = (2.0 * v / ones_total) * (self.r_inv_ones @ dr) - 2.0 * (r_inv_r @ dr)
        return value, gradient

    def mse(self, u: np.ndarray) -> tuple[float, np.ndarray]:
        """Kriging MSE (predicted variance) at ``u`` [(m/s)^2] and its gradient."""
        factor, gradient = self.mse_factor(u)
        scale = self.sigma2 * self.value_scale**2
        return max(factor, 0.0) * scale, gradient * scale


class _Data:
    """Basis points, their standardized values and the squared offsets of all pairs, shared by every ``theta``."""

    def __init__(self, points: np.ndarray, values: np.ndarray) -> None:
        self.points = np.asarray(points, dtype=float)
        values = np.asarray(values, dtype=float)
        self.value_mean = float(values.mean())
        self.spread = float(values.std())
        self.value_scale = self.spread if self.spread > 0.0 else 1.0
        self.z = (values - self.value_mean) / self.value_scale
        offsets = self.points[:, None, :] - self.points[None, :, :]
        self.squared = offsets * offsets  # (n, n, d)

    def model(self, theta: np.ndarray, nugget: float, sigma2: float | None = None) -> DaceModel:
        """The model at ``theta`` (``sigma2`` by maximum likelihood unless given)."""
        return _dace_at(
            self.points, self.z, np.exp(-(self.squared @ theta)), theta, nugget, self.value_mean, self.value_scale,
            sigma2,
        )


def dace_model(points: np.ndarray, values: np.ndarray, nugget: float, theta: np.ndarray) -> DaceModel:
    """The DACE model of ``values`` at ``points`` (normalized) for a given ``theta`` (no fit of ``theta``).

    ``beta`` and ``sigma2`` are the maximum-likelihood estimates at that ``theta``;
    its ``neg_log_likelihood`` is what :func:`fit_dace` minimizes.
    """
    return _Data(points, values).model(np.asarray(theta, dtype=float), nugget)


def fit_dace(points: np.ndarray, values: np.ndarray, nugget: float) -> DaceModel:
    """Fit ordinary kriging with a Gaussian correlation to ``values`` at ``points`` (normalized).

    ``theta`` maximizes the concentrated likelihood, i.e. minimizes
    ``n ln sigma2(theta) + ln det R(theta)``, by L-BFGS-B over ``ln theta`` in
    :data:`LOG_THETA_BOUNDS` from the fixed starts (analytic gradient); the best
    local optimum wins (the first on ties). When all values are equal the
    likelihood has no optimum (``sigma2 = 0``): the model is then flat with
    ``theta_j = FLAT_THETA`` and ``sigma2 = 1``, so its MSE still tells where
    nothing has been evaluated.
    """
    data = _Data(points, values)
    dimension = data.points.shape[1]
    if data.spread == 0.0:
        return data.model(np.full(dimension, FLAT_THETA), nugget, sigma2=1.0)
    squared = data.squared

    def objective(log_theta: np.ndarray) -> tuple[float, np.ndarray]:
        theta = np.exp(log_theta)
        kernel = np.exp(-(squared @ theta))
        model = _dace_at(data.points, data.z, kernel, theta, nugget, data.value_mean, data.value_scale, None)
        # d/d theta_k of n ln sigma2 + ln det R, with dR/d theta_k = -D_k o K (D_k the squared
        # offsets along k) and no term from beta, which is optimal for every theta.
        weighted = squared * kernel[:, :, None]
        quadratic = np.einsum("i,ijk,j->k", model.alpha, weighted, model.alpha) / model.sigma2
        trace = np.einsum("ij,ijk->k", model.r_inv, weighted)
        return model.neg_log_likelihood, theta * (quadratic - trace)

    best: tuple[float, np.ndarray] | None = None
    for start in _LOG_THETA_STARTS:
        result = minimize(
            objective, np.full(dimension, start), jac=True, method="L-BFGS-B", bounds=[LOG_THETA_BOUNDS] * dimension
        )
        if best is None or result.fun < best[0]:
            best = (float(result.fun), result.x)
    assert best is not None
    return data.model(np.exp(best[1]), nugget)


def _dace_at(
    points: np.ndarray,
    z: np.ndarray,
    kernel: np.ndarray,
    theta: np.ndarray,
    nugget: float,
    value_mean: float,
    value_scale: float,
    sigma2: float | None,
) -> DaceModel:
    """The DACE model at fixed ``theta`` (``kernel`` its correlations of all basis pairs, no nugget).

    ``sigma2`` is the maximum-likelihood estimate unless given; ``neg_log_likelihood``
    is ``-inf`` when the values are all equal (``sigma2`` estimate 0).
    """
    n = z.size
    factor = cho_factor(kernel + nugget * np.eye(n), lower=True)
    r_inv = cho_solve(factor, np.eye(n))
    r_inv_ones = r_inv.sum(axis=1)
    beta = float(r_inv_ones @ z / r_inv_ones.sum())
    residual = z - beta
    alpha = r_inv @ residual
    likelihood_sigma2 = float(residual @ alpha) / n
    log_det = 2.0 * float(np.log(np.diag(factor[0])).sum())
    return DaceModel(
        points=points,
        theta=theta,
        nugget=nugget,
        value_mean=value_mean,
        value_scale=value_scale,
        beta=beta,
        sigma2=likelihood_sigma2 if sigma2 is None else sigma2,
        alpha=alpha,
        r_inv_ones=r_inv_ones,
        r_inv=r_inv,
        neg_log_likelihood=n * math.log(likelihood_sigma2) + log_det if likelihood_sigma2 > 0.0 else -math.inf,
    )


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
      least 1e-10, so ``R`` stays positive definite. On five peaked 3-D speed
      landscapes (the seed's 1 Hz optimum and four random ones) with 3 % measurement
      noise, three noise draws each, 40 evaluations, the best measured gait reached
      on average 96.7 % (kriging) and 97.3 % (bayes) of the optimum with 1e-4,
      95.7 %/96.9 % with 1e-3 and 95.7 %/97.1 % with 1e-2; on one draw 1e-5 and 1e-6
      did worse (92 %/97 %, 90 %/89 %). The differences are small beside the scatter
      between runs: 1e-4 is a sound value, not a tuned optimum.
    - ``starts``: number of seeded start points of the multistart SQP (the best
      evaluated points start it too); with 40 points on the five landscapes above,
      16 found the same next point as 64 (predictor, MSE and EI) at a quarter of the
      cost.
    - ``seed``: seed of ``numpy.random.default_rng`` that draws those start points
      once, uniformly in the box; the optimizer draws nothing else.
    - ``max_evaluations``: hard budget; 40 is the issue's limit.
    """

    lower: tuple[float, ...] = DEFAULT_LOWER
    upper: tuple[float, ...] = DEFAULT_UPPER
    x0: tuple[float, ...] = SEED_START
    design_step: float = 0.1
    nugget: float = 1e-4
    starts: int = 16
    seed: int = 0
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
        validate.integer("max_evaluations", self.max_evaluations, 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form; ``type(self)(**d)`` rebuilds it exactly."""
        return validate.settings_dict(self)


@dataclass(frozen=True)
class KrigingSettings(SurrogateSettings):
    """Settings of :class:`KrigingOptimizer` (see :class:`SurrogateSettings` for the others).

    - ``epsilon``: when the predictor's maximizer is within this Euclidean distance
      of an evaluated point (normalized box, [fraction of a side]) the MSE is
      maximized instead (the seed's exploration step); 0.02 is a fifth of the design
      step: closer than that, a second measurement mostly re-measures the noise.
    """

    epsilon: float = 0.02

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "epsilon", validate.number("epsilon", self.epsilon, 0.0, 1.0))


class SurrogateOptimizer(AskTellOptimizer):
    """Initial design, then one kriging fit and one proposed point per told value.

    Subclasses choose the point from the fitted model (:meth:`_propose`); this
    class keeps the normalized box, the design, the seeded SQP starts and the budget.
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
        values = np.array([e.value for e in self._history])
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
