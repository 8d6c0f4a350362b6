"""EGO (expected improvement on the kriging model): EI, shared model and design, optima (the contract: test_opt_contract)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from box_problems import BEYOND_UPPER_0, INTERIOR, SCALED, dace_data, first_within, run
from scipy.integrate import quad
from scipy.stats import norm

from optimizer_node.ask_tell import Status
from optimizer_node.bayes import BayesOptimizer, BayesSettings, expected_improvement
from optimizer_node.dace import fit_dace
from optimizer_node.kriging import KrigingOptimizer, KrigingSettings
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START

LOWER, UPPER, SPAN = SCALED.lower, SCALED.upper, SCALED.span
quadratic, normalized, face_optimum = SCALED.quadratic, SCALED.normalized, SCALED.face_point


def box_settings(**overrides) -> BayesSettings:
    """EGO on the test box, fitted to the told values as they are (the quadratics have no slides for symlog to
    compress; the default transform has its own test below)."""
    return BayesSettings(lower=tuple(LOWER), upper=tuple(UPPER), x0=tuple(LOWER + 0.5 * SPAN),
                         **{"transform": "signed", **overrides})


def test_expected_improvement_is_the_mean_excess_of_the_predictive_normal():
    points, values = dace_data()
    model = fit_dace(points, values, 1e-4)
    best, xi = 0.8, 0.05
    for u in np.random.default_rng(8).random((4, 3)):
        mu = (model.mean(u)[0] - model.value_mean) / model.value_scale
        s = math.sqrt(model.mse_factor(u)[0] * model.sigma2)
        excess = quad(lambda y, mu=mu, s=s: (y - best - xi) * norm.pdf(y, mu, s), best + xi, mu + 12 * s)[0]
        assert expected_improvement(model, u, best, xi)[0] == pytest.approx(excess, rel=1e-6, abs=1e-12)


def test_expected_improvement_gradient_matches_finite_differences():
    points, values = dace_data()
    model = fit_dace(points, values, 1e-2)  # well conditioned, so the differences are accurate
    best = max((model.mean(p)[0] - model.value_mean) / model.value_scale for p in points)
    for u in np.random.default_rng(9).random((5, 3)):
        gradient = expected_improvement(model, u, best, 0.01)[1]
        numeric = [
            (
                expected_improvement(model, u + 1e-5 * e, best, 0.01)[0]
                - expected_improvement(model, u - 1e-5 * e, best, 0.01)[0]
            )
            / 2e-5
            for e in np.eye(3)
        ]
        assert gradient == pytest.approx(numeric, rel=1e-5, abs=1e-9)


def test_without_uncertainty_expected_improvement_is_the_plain_improvement():
    points, values = dace_data()
    model = fit_dace(points, values, 1e-10)  # interpolates: no uncertainty at a basis point
    u = points[0]
    mu = (model.mean(u)[0] - model.value_mean) / model.value_scale
    assert expected_improvement(model, u, mu - 0.3, 0.1)[0] == pytest.approx(0.2, abs=1e-5)
    assert expected_improvement(model, u, mu + 0.3, 0.1)[0] == pytest.approx(0.0, abs=1e-12)


def test_design_and_model_are_those_of_the_kriging_optimizer():
    assert BayesSettings().transform == "symlog" and KrigingSettings().transform == "signed"  # (amphibot tune's)
    bayes = BayesOptimizer(BayesSettings(transform="signed"))  # fitted to the same values, the same model
    kriging = KrigingOptimizer()
    assert tuple(bayes.ask()) == SEED_START
    assert all(np.array_equal(b, k) for b, k in zip(bayes.design, kriging.design, strict=True))
    values = [0.10, 0.12, 0.08, 0.11, 0.09, 0.13, 0.07]
    for value in values:
        bayes.tell(bayes.ask(), value)
        kriging.tell(kriging.ask(), value)
    assert bayes.last_step == "ei"
    assert np.array_equal(bayes.model.theta, kriging.model.theta)
    evaluated = np.array([normalized_default(e.x) for e in bayes.result().history])
    assert np.array_equal(bayes.model.points, evaluated)


def normalized_default(x) -> np.ndarray:
    return (np.asarray(x) - np.array(DEFAULT_LOWER)) / (np.array(DEFAULT_UPPER) - np.array(DEFAULT_LOWER))


def test_the_asked_point_maximizes_expected_improvement():
    optimizer = BayesOptimizer(box_settings())
    objective = quadratic(INTERIOR)
    for _ in range(9):
        optimizer.tell(optimizer.ask(), objective(optimizer.ask()))
    model = optimizer.model
    best = max((model.mean(p)[0] - model.value_mean) / model.value_scale for p in model.points)
    asked = normalized(optimizer.ask())
    probes = np.random.default_rng(10).random((2000, 3))
    ei_asked = expected_improvement(model, asked, best, BayesSettings().xi)[0]
    assert ei_asked >= max(expected_improvement(model, p, best, BayesSettings().xi)[0] for p in probes)


def test_quadratic_with_interior_maximum_is_found_within_tolerance_in_the_budget():
    result = run(BayesOptimizer(box_settings()), quadratic(INTERIOR))
    assert result.status is Status.BUDGET_EXHAUSTED
    assert result.evaluations == 40
    assert np.max(np.abs(normalized(result.best_x) - INTERIOR)) <= 0.02
    assert result.best_value == pytest.approx(1.0, abs=5e-4)
    # Sample efficiency, the reason for a surrogate: within 5 % of the optimum in half the budget.
    assert first_within(result, 1.0) <= result.evaluations // 2


def test_quadratic_with_maximum_on_a_bound_is_found_on_that_bound():
    objective = quadratic(BEYOND_UPPER_0)
    optimum_u = face_optimum(BEYOND_UPPER_0)
    optimum = objective(LOWER + optimum_u * SPAN)
    optimizer = BayesOptimizer(box_settings())
    while not optimizer.done:
        x = optimizer.ask()
        assert np.all(x >= LOWER) and np.all(x <= UPPER)
        optimizer.tell(x, objective(x))
    result = optimizer.result()
    assert result.best_x[0] == UPPER[0]
    assert np.max(np.abs(normalized(result.best_x) - optimum_u)) <= 0.02
    assert result.best_value == pytest.approx(optimum, abs=5e-4)
    assert first_within(result, optimum) <= result.evaluations // 2


def test_settings_are_not_those_of_kriging():
    # The JSON round trip of every optimizer is in test_opt_contract; EGO has xi, not kriging's epsilon.
    settings = json.loads(json.dumps(BayesOptimizer(BayesSettings(xi=0.1, starts=8, seed=3)).settings()))
    assert settings["xi"] == 0.1 and "epsilon" not in settings
    with pytest.raises(TypeError, match="epsilon"):
        BayesSettings(**KrigingSettings().to_dict())


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"xi": -0.01}, "xi"),
        ({"xi": math.inf}, "xi"),
        ({"nugget": 1e-12}, "nugget"),
        ({"design_step": 0.5}, "design_step"),
        ({"starts": 2.0}, "starts"),
        ({"max_evaluations": 0}, "max_evaluations"),
        ({"x0": (0.5, 0.75)}, "same length"),
    ],
)
def test_invalid_settings_are_rejected_naming_the_field(settings, field):
    with pytest.raises(ValueError, match=field):
        BayesSettings(**settings)


def test_the_default_symlog_transform_still_finds_the_quadratic_maximum():
    result = run(BayesOptimizer(box_settings(transform="symlog")), quadratic(INTERIOR))
    assert np.max(np.abs(normalized(result.best_x) - INTERIOR)) <= 0.05
    assert first_within(result, 1.0) <= result.evaluations // 2
