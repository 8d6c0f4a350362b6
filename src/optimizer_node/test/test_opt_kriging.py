"""Sequential kriging (seed 002, Algorithm 1): design, steps, analytic optima (the model: test_opt_dace; the contract: test_opt_contract)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from box_problems import BEYOND_UPPER_0, INTERIOR, SCALED, dace_data, first_within, run

from optimizer_node.ask_tell import Status
from optimizer_node.dace import fit_dace
from optimizer_node.kriging import KrigingOptimizer, KrigingSettings, kriging_step
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, UnitBox
from optimizer_node.surrogate import initial_design, maximize_in_box, transformed

LOWER, UPPER, SPAN = SCALED.lower, SCALED.upper, SCALED.span
quadratic, normalized, face_optimum = SCALED.quadratic, SCALED.normalized, SCALED.face_point


def box_settings(**overrides) -> KrigingSettings:
    return KrigingSettings(lower=tuple(LOWER), upper=tuple(UPPER), x0=tuple(LOWER + 0.5 * SPAN), **overrides)


def test_initial_design_is_x0_then_x0_plus_minus_ten_percent_of_each_range():
    optimizer = KrigingOptimizer()
    x0, span = np.array(SEED_START), np.array(DEFAULT_UPPER) - np.array(DEFAULT_LOWER)
    expected = [x0]
    for i in range(3):
        for sign in (1.0, -1.0):
            point = x0.copy()
            point[i] = x0[i] + sign * 0.1 * span[i]
            expected.append(point)
    asked = []
    for k in range(7):
        asked.append(optimizer.ask())
        assert optimizer.last_step == "design"
        assert optimizer.model is None
        optimizer.tell(asked[-1], 0.1 + 0.01 * k)
    assert tuple(asked[0]) == SEED_START  # exactly the start point
    assert all(np.array_equal(a, e) for a, e in zip(asked, expected, strict=True))
    assert all(np.array_equal(a, d) for a, d in zip(asked, optimizer.design, strict=True))
    assert np.allclose(asked[1], (math.radians(36.0), 0.75, 0.5), rtol=0.0, atol=1e-15)  # +6 deg of A
    assert optimizer.last_step in ("predictor", "mse")  # the eighth point comes from the model


def test_a_design_move_that_would_leave_the_box_goes_the_other_way_twice_as_far():
    lower, upper = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0, 1.0])
    design = initial_design(np.array([2.0, 0.0, 0.95]), UnitBox(tuple(lower), tuple(upper)), 0.1)
    moved = [(i, float(p[i])) for p in design[1:] for i in range(3) if p[i] != design[0][i]]
    # Order +, - per dimension: a + that would leave goes to -2 steps, a - to +2 steps.
    expected = [(0, 1.6), (0, 1.8), (1, 0.1), (1, 0.2), (2, 0.75), (2, 0.85)]
    assert [i for i, _ in moved] == [i for i, _ in expected]
    assert [c for _, c in moved] == pytest.approx([c for _, c in expected], abs=1e-15)
    assert all(np.sum(p != design[0]) == 1 for p in design[1:])
    assert all(np.all(p >= lower) and np.all(p <= upper) for p in design)


def test_all_equal_values_give_a_flat_model_whose_mse_still_explores():
    optimizer = KrigingOptimizer()
    while optimizer.last_step == "design":
        optimizer.tell(optimizer.ask(), 0.0)  # e.g. every design gait failed to move
    model = optimizer.model
    assert model is not None and model.sigma2 == 1.0
    assert model.mean(np.array([0.1, 0.9, 0.4]))[0] == pytest.approx(0.0, abs=1e-12)
    assert optimizer.last_step == "mse"
    evaluated = np.array([normalized_default(e.x) for e in optimizer.result().history])
    assert np.min(np.linalg.norm(evaluated - normalized_default(optimizer.ask()), axis=1)) > 0.3


def normalized_default(x) -> np.ndarray:
    return (np.asarray(x) - np.array(DEFAULT_LOWER)) / (np.array(DEFAULT_UPPER) - np.array(DEFAULT_LOWER))


def tell_design(optimizer, objective) -> None:
    while optimizer.last_step == "design":
        x = optimizer.ask()
        optimizer.tell(x, objective(normalized(x)))


def test_mse_exploration_step_when_the_predictor_maximum_is_an_evaluated_point():
    # A symmetric peak at the start point: the predictor's maximum is x0 itself.
    optimizer = KrigingOptimizer(box_settings())
    tell_design(optimizer, lambda u: 1.0 - 4.0 * float(np.sum((u - 0.5) ** 2)))
    model = optimizer.model
    evaluated = np.array([normalized(e.x) for e in optimizer.result().history])
    seeded = np.random.default_rng(0).random((16, 3))
    u_star = maximize_in_box(model.mean, np.vstack((evaluated, seeded)))
    assert np.linalg.norm(u_star - 0.5) <= KrigingSettings().epsilon
    assert optimizer.last_step == "mse"
    asked = normalized(optimizer.ask())
    assert np.min(np.linalg.norm(evaluated - asked, axis=1)) > 0.3
    probes = np.random.default_rng(6).random((2000, 3))
    assert model.mse_factor(asked)[0] >= max(model.mse_factor(p)[0] for p in probes)


def test_predictor_step_when_the_model_maximum_is_away_from_the_evaluated_points():
    optimizer = KrigingOptimizer(box_settings())
    tell_design(optimizer, lambda u: float(u @ np.array([1.0, 0.5, -0.3])))  # rising towards a corner
    assert optimizer.last_step == "predictor"
    model = optimizer.model
    evaluated = np.array([normalized(e.x) for e in optimizer.result().history])
    asked = normalized(optimizer.ask())
    assert np.min(np.linalg.norm(evaluated - asked, axis=1)) > KrigingSettings().epsilon
    assert model.mean(asked)[0] > max(model.mean(p)[0] for p in evaluated)


def test_kriging_step_switches_on_epsilon():
    points, values = dace_data()
    model = fit_dace(points, values, 1e-4)
    seeded = np.random.default_rng(0).random((16, 3))
    starts = np.vstack((points[np.argsort(-values)[:3]], seeded))
    u, step = kriging_step(model, points, starts, seeded, 0.0)
    distance = float(np.min(np.linalg.norm(points - u, axis=1)))
    assert step == "predictor" and distance > 0.0
    assert kriging_step(model, points, starts, seeded, distance)[1] == "mse"


def test_quadratic_with_interior_maximum_is_found_within_tolerance_in_the_budget():
    result = run(KrigingOptimizer(box_settings()), quadratic(INTERIOR))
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
    optimizer = KrigingOptimizer(box_settings())
    while not optimizer.done:
        x = optimizer.ask()
        assert np.all(x >= LOWER) and np.all(x <= UPPER)
        optimizer.tell(x, objective(x))
    result = optimizer.result()
    assert result.evaluations == 40
    assert result.best_x[0] == UPPER[0]  # the SQP stops on the bound, the map back keeps it there
    assert np.max(np.abs(normalized(result.best_x) - optimum_u)) <= 0.02
    assert result.best_value == pytest.approx(optimum, abs=5e-4)
    assert first_within(result, optimum) <= result.evaluations // 2


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"design_step": 0.0}, "design_step"),
        ({"design_step": 0.3}, "design_step"),
        ({"epsilon": -0.1}, "epsilon"),
        ({"epsilon": "near"}, "epsilon"),
        ({"nugget": 0.0}, "nugget"),
        ({"nugget": 2.0}, "nugget"),
        ({"starts": 0}, "starts"),
        ({"transform": "log"}, "transform"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"max_evaluations": 0}, "max_evaluations"),
        ({"max_evaluations": True}, "max_evaluations"),
        ({"x0": (2.0, 0.75, 0.5)}, "x0"),
        ({"x0": (0.5, math.nan, 0.5)}, "x0"),
        ({"lower": (0.0, 0.0)}, "same length"),
        ({"upper": (0.0, 1.5, 1.0)}, "lower"),
    ],
)
def test_invalid_settings_are_rejected_naming_the_field(settings, field):
    with pytest.raises(ValueError, match=field):
        KrigingSettings(**settings)


def test_the_objective_transforms_clip_slides_to_zero_or_keep_only_the_order():
    values = np.array([-3.0, 0.2, -0.5, 0.1, 0.2])
    assert transformed(values, "signed") is values
    assert transformed(values, "clip").tolist() == [0.0, 0.2, 0.0, 0.1, 0.2]
    assert transformed(values, "rank").tolist() == [0.0, 0.875, 0.25, 0.5, 0.875]  # ties share their mean rank
    assert transformed(np.array([4.0]), "rank").tolist() == [0.0]
    symlog = transformed(np.array([-40.0, -0.01, 0.0, 0.01, 0.1]), "symlog")
    assert symlog.tolist() == pytest.approx([-math.log(4001.0), -math.log(2.0), 0.0, math.log(2.0), math.log(11.0)])


@pytest.mark.parametrize("transform", ["clip", "rank", "symlog"])
def test_a_transformed_objective_still_finds_the_quadratic_maximum(transform):
    # The quadratic's values shifted so that most of the box is negative (a slope's slides):
    # clipped, the model sees only the positive cap; ranked, only the order.
    objective = quadratic(INTERIOR)
    result = run(KrigingOptimizer(box_settings(transform=transform)), lambda x: objective(x) - 0.5)
    assert np.max(np.abs(normalized(result.best_x) - INTERIOR)) <= 0.05
    assert first_within(result, 0.5) <= result.evaluations // 2


def test_the_transform_changes_what_the_model_is_fitted_to_not_what_is_told():
    objective = quadratic(INTERIOR)
    for transform in ("signed", "rank"):
        optimizer = KrigingOptimizer(box_settings(transform=transform))
        for _ in range(len(optimizer.design) + 1):
            x = optimizer.ask()
            optimizer.tell(x, objective(x) - 0.5)
        told = np.array([e.value for e in optimizer.result().history])
        assert told.tolist() == [objective(p) - 0.5 for p in optimizer.design] + [told[-1]]
        assert optimizer.model is not None  # fitted to every told value, transformed
        assert optimizer.model.value_mean == pytest.approx(float(np.mean(transformed(told, transform))))
