"""The DACE surrogate model: ordinary kriging fitted by maximum likelihood (fit, predictor, MSE).

The model (DACE, Sacks et al. 1989; Lophaven et al. 2002), the surrogate of the
kriging optimizer (seed 002) and of EGO (:mod:`~optimizer_node.kriging`,
:mod:`~optimizer_node.bayes`): constant mean ``beta`` (ordinary kriging),
correlation ``R(u, v) = exp(-sum_j theta_j (u_j - v_j)^2)`` in the unit cube of
:class:`~optimizer_node.space.UnitBox` (Gaussian, one ``theta_j`` per dimension: the
parameters have different units, so one length scale would not fit them all),
``beta``, the process variance ``sigma^2`` and ``theta`` by maximum likelihood, and a
nugget on the diagonal of the correlation matrix, ``R + nugget I``: the told value is
a noisy measured speed, so the model smooths rather than interpolates (``nugget`` is
the noise variance as a fraction of ``sigma^2``; it also keeps ``R`` positive
definite, so its Cholesky factorization cannot fail). The told values are
standardized (mean 0, standard deviation 1) before the fit: the kriging predictor and
the likelihood's maximizer do not change under that affine map, but the numbers
(``sigma^2``, the SQP's stopping tolerance, the EI's ``xi``) become independent of
the speed's scale.

Why not smt's ``KRG``: with ``poly='constant', corr='squar_exp'`` it is this model
(``test_opt_dace`` checks that both predict the same mean and MSE at the same
``theta``) and, built afresh for each fit, deterministic (its multistart draws from
``seed``, default 41), but its Python overhead per fit and per predictor call is
too large for one fit and a multistart SQP (a few hundred predictor calls) per
told gait (the README's measured section has the timings). This module does the
same linear algebra with numpy/scipy and analytic gradients (likelihood, predictor,
MSE). The likelihood is maximized by L-BFGS-B over ``ln theta`` from three fixed
starts, so a fit draws no random number: the model is a pure function of the points
and values, bit for bit with the same numpy/scipy/BLAS build.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import minimize

LOG_THETA_BOUNDS: tuple[float, float] = (math.log(1e-2), math.log(1e3))
"""Bounds of ``ln theta_j`` in the likelihood fit (``theta_j`` per unit of the normalized box squared).

Correlation lengths ``1 / sqrt(theta_j)`` from 10 box sides (a nearly flat, almost
quadratic trend) to 0.03 of a side (a point barely informs its 10 %-neighbour).
"""

_LOG_THETA_STARTS: tuple[float, ...] = (math.log(1.0), math.log(10.0), math.log(100.0))
"""Fixed, isotropic starts of the likelihood fit: long, medium and short correlation lengths."""

FLAT_THETA = 10.0
"""``theta_j`` used when all told values are equal and no length scale can be estimated."""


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
