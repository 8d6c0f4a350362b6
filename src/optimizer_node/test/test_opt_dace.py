"""The DACE model (ordinary kriging): smt's KRG as oracle, likelihood optimum, gradients, standardization, MSE."""

from __future__ import annotations

import numpy as np
import pytest
from box_problems import dace_data

from optimizer_node.dace import dace_model, fit_dace


def test_dace_model_matches_smt_krg_at_the_same_theta_and_fits_a_likelihood_at_least_as_high():
    import smt.surrogate_models as smt  # pinned in ros_ws/requirements.txt as this test's oracle

    points, values = dace_data()
    model = fit_dace(points, values, 1e-4)
    # smt standardizes the inputs (std with ddof=1): its theta is ours times the std squared.
    scale2 = points.std(axis=0, ddof=1) ** 2
    reference = smt.KRG(
        poly="constant",
        corr="squar_exp",
        nugget=1e-4,
        hyper_opt="NoOp",
        theta0=list(model.theta * scale2),
        theta_bounds=[1e-8, 1e8],
        print_global=False,
    )
    reference.set_training_values(points, values)
    reference.train()
    probes = np.random.default_rng(4).random((20, 3))
    ours_mean = np.array([model.mean(u)[0] for u in probes])
    ours_mse = np.array([model.mse(u)[0] for u in probes])
    assert ours_mean == pytest.approx(reference.predict_values(probes).ravel(), rel=1e-7, abs=1e-9)
    assert ours_mse == pytest.approx(reference.predict_variances(probes).ravel(), rel=1e-6, abs=1e-12)
    # smt's own maximum-likelihood fit (TNC, one start): ours is no worse at ours' likelihood.
    fitted = smt.KRG(poly="constant", corr="squar_exp", nugget=1e-4, n_start=1, print_global=False)
    fitted.set_training_values(points, values)
    fitted.train()
    smt_theta = np.clip(fitted.optimal_theta / scale2, 1e-2, 1e3)
    at_smt = fit_dace_at(points, values, smt_theta)
    assert model.neg_log_likelihood <= at_smt + 1e-6


def fit_dace_at(points, values, theta) -> float:
    """Our fit's objective ``n ln sigma2 + ln det R`` at a given theta."""
    return dace_model(points, values, 1e-4, theta).neg_log_likelihood


def test_likelihood_fit_is_a_local_optimum_inside_the_theta_bounds():
    points, values = dace_data()
    model = fit_dace(points, values, 1e-4)
    for k in range(3):
        for factor in (0.9, 1.1):
            theta = model.theta.copy()
            theta[k] = np.clip(theta[k] * factor, 1e-2, 1e3)
            assert model.neg_log_likelihood <= fit_dace_at(points, values, theta) + 1e-9


def test_model_gradients_match_finite_differences():
    # A larger nugget keeps R well conditioned, so the differences themselves are accurate.
    points, values = dace_data()
    model = fit_dace(points, values, 1e-2)
    for u in np.random.default_rng(5).random((5, 3)):
        for function in (model.mean, model.mse_factor, model.mse):
            gradient = function(u)[1]
            numeric = [(function(u + 1e-5 * e)[0] - function(u - 1e-5 * e)[0]) / 2e-5 for e in np.eye(3)]
            assert gradient == pytest.approx(numeric, rel=1e-5, abs=1e-9)


def test_standardizing_the_values_makes_the_model_independent_of_their_scale_and_offset():
    points, values = dace_data()
    model = fit_dace(points, values, 1e-4)
    scaled = fit_dace(points, 0.05 * values + 0.3, 1e-4)
    assert scaled.theta == pytest.approx(model.theta, rel=1e-4)
    u = np.array([0.3, 0.6, 0.2])
    assert scaled.mean(u)[0] == pytest.approx(0.05 * model.mean(u)[0] + 0.3, rel=1e-5)


def test_mse_is_about_the_nugget_at_a_basis_point_and_largest_far_from_them():
    points, values = dace_data()
    model = fit_dace(points, values, 1e-4)
    at_points = [model.mse_factor(p)[0] for p in points]
    assert max(at_points) < 1e-4  # the nugget
    assert model.mse_factor(np.array([1.0, 1.0, 1.0]))[0] > 50 * max(at_points)
