"""The ask/tell contract, checked for every optimizer of the registry.

One table, :data:`CASES`, gives each optimizer a short run (small budgets, so the
model-based optimizers stay within a second or two per run) and what is particular to
it: where a replay is cut, the state a replay must restore, the budgets that cap it,
settings whose log it must refuse. The tests below are the same for every row; what
only one optimizer does (closed-form optima, the design, the MSE step, the GA's
fitness shift, ...) stays in that optimizer's own test module.
"""

from __future__ import annotations

import functools
import json
import math
import re
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import pytest

from optimizer_node.ask_tell import Result, Status, replay
from optimizer_node.bayes import BayesSettings
from optimizer_node.cmaes import CmaesSettings
from optimizer_node.dfo import BobyqaSettings, NewuoaSettings
from optimizer_node.genetic import GeneticSettings
from optimizer_node.grid import GridSettings
from optimizer_node.kriging import KrigingSettings
from optimizer_node.optimizers import OPTIMIZER_NAMES, SEEDED_OPTIMIZERS, STARTED_OPTIMIZERS, make_optimizer
from optimizer_node.powell import PowellSettings
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START

# A box with very different scales per axis (that of test_opt_powell): an optimizer must be unit-free.
ODD_BOX = {"lower": (-1.0, 0.0, 10.0), "upper": (3.0, 0.5, 20.0), "x0": (1.0, 0.25, 15.0)}
ODD_OTHER_X0 = (0.0, 0.125, 12.5)  # a quarter of each range: another start in the odd box
DEFAULT_OTHER_X0 = (0.6, 0.75, 0.5)  # another start in the default box
# Positive definite, not diagonal: the parameters are coupled, as A and Phi of a gait.
HESSIAN = np.array([[2.0, 0.6, 0.2], [0.6, 1.5, 0.3], [0.2, 0.3, 1.0]])
CENTRE = np.array([0.2, 0.8, 0.4])  # maximum inside the box (normalized coordinates)
CORNER = np.array([1.5, -0.5, 1.5])  # maximum beyond three bounds: the samples press against them


@dataclass(frozen=True)
class Case:
    """What the contract tests need to know of one optimizer."""

    settings_type: type[Any]
    settings: dict[str, Any]
    """A short run: replay, determinism, the box and the output are checked on it."""
    ends: Status
    """How that run, on the quadratic maximal at :data:`CENTRE`, ends."""
    replay_at: tuple[int | None, ...]
    """Evaluations replayed before resuming; ``None``: the whole log (the budget test replays a capped one)."""
    state: tuple[str, ...]
    """Properties of the optimizer that a replay must restore."""
    budgets: tuple[int, ...]
    """``max_evaluations`` that cap the run before it ends by itself."""
    other: dict[str, Any]
    """Settings overrides whose log differs from the first evaluation on."""
    round_trip: dict[str, Any]
    """Settings other than the defaults, for the JSON round trip."""
    seed_diverges: range = range(0)
    """Where a log of seed + 1 first differs (seeded optimizers only)."""


CASES: dict[str, Case] = {
    # 25 evaluations to convergence (milliseconds): the replay resumes a run that converges.
    "powell": Case(
        PowellSettings, {**ODD_BOX, "max_evaluations": 40}, Status.CONVERGED, (1, 12, 24, None), ("iterations",),
        (5,), {"x0": ODD_OTHER_X0}, {"xtol": 0.1, "max_evaluations": 30},
    ),
    # 3 x 4 points: the budget is the grid's size, and the grid completes.
    "grid": Case(
        GridSettings,
        {"amplitudes_rad": (math.radians(10.0), math.radians(30.0), math.radians(50.0)),
         "phase_lags": (0.25, 0.75, 1.25, 1.5), "max_evaluations": 12},
        Status.COMPLETED, (1, 4, 11, None), (), (4,), {"amplitude_gain": 0.5},
        {"amplitudes_rad": (0.2, 0.4), "phase_lags": (0.5,), "amplitude_gain": 0.8, "max_evaluations": 2},
    ),
    # 4 + 3 x 3 = 13 evaluations (the elite is not asked again): generations end at 4, 7, 10.
    "genetic": Case(
        GeneticSettings, {"population": 4, "generations": 4, "seed": 2, "max_evaluations": 16}, Status.COMPLETED,
        (1, 3, 4, 5, 7, 8, 12, None), ("generation",), (5,), {"x0": DEFAULT_OTHER_X0},
        {"population": 6, "generations": 3, "seed": 9, "mutation_probability": 0.1},
        seed_diverges=range(1, 2),  # the first individual is x0, whatever the seed
    ),
    # 7 design points, then 5 model steps.
    "kriging": Case(
        KrigingSettings, {**ODD_BOX, "seed": 0, "max_evaluations": 12}, Status.BUDGET_EXHAUSTED, (7, 10),
        ("last_step",), (3, 10), {"x0": ODD_OTHER_X0},
        {"epsilon": 0.05, "nugget": 1e-3, "starts": 8, "seed": 7, "max_evaluations": 30},
        seed_diverges=range(7, 12),  # the seed draws the SQP starts of the model steps only
    ),
    # Seed 0 is a seed like any other (not cma's "random"); generations of 4 end at 4, 8, ...
    "cmaes": Case(
        CmaesSettings, {"seed": 0, "max_evaluations": 20}, Status.BUDGET_EXHAUSTED, (1, 3, 4, 5, 13, None),
        ("generation",), (9,), {"x0": DEFAULT_OTHER_X0},
        {"sigma0": 0.2, "popsize": 4, "seed": 7, "max_evaluations": 30},
        seed_diverges=range(0, 1),  # even the first point is sampled
    ),
    "bayes": Case(
        BayesSettings, {**ODD_BOX, "seed": 0, "max_evaluations": 12}, Status.BUDGET_EXHAUSTED, (7, 11),
        ("last_step",), (9,), {"x0": ODD_OTHER_X0},
        {"xi": 0.1, "starts": 8, "seed": 3, "max_evaluations": 25},
        seed_diverges=range(7, 12),
    ),
    # 7 interpolation points (x0 +/- rhobeg per axis), then trust-region steps: 13 evaluations to rhoend.
    "bobyqa": Case(
        BobyqaSettings, {**ODD_BOX, "max_evaluations": 40}, Status.CONVERGED, (1, 7, 8, 12, None), (), (5, 9),
        {"x0": ODD_OTHER_X0}, {"rhobeg": 0.25, "rhoend": 0.02, "npt": 8, "max_evaluations": 30},
    ),
    # The same through the fold of R^3 onto the box: 19 evaluations to rhoend.
    "newuoa": Case(
        NewuoaSettings, {**ODD_BOX, "max_evaluations": 40}, Status.CONVERGED, (1, 7, 8, 18, None), (), (5, 12),
        {"x0": ODD_OTHER_X0}, {"rhobeg": 0.25, "rhoend": 0.02, "npt": 8, "max_evaluations": 30},
    ),
}

REPLAYS = [(name, k) for name in OPTIMIZER_NAMES for k in CASES[name].replay_at]
BUDGETS = [(name, budget) for name in OPTIMIZER_NAMES for budget in CASES[name].budgets]


def box(name: str) -> tuple[np.ndarray, np.ndarray]:
    settings = CASES[name].settings
    return np.array(settings.get("lower", DEFAULT_LOWER)), np.array(settings.get("upper", DEFAULT_UPPER))


def quadratic(name: str, centre_u: np.ndarray):
    """A concave quadratic in the normalized coordinates of the optimizer's box, maximal (1) at ``centre_u``."""
    lower, upper = box(name)

    def value(x: np.ndarray) -> float:
        d = (np.asarray(x) - lower) / (upper - lower) - centre_u
        return float(1.0 - d @ HESSIAN @ d)

    return value


def run(optimizer, objective) -> Result:
    while not optimizer.done:
        x = optimizer.ask()
        optimizer.tell(x, objective(x))
    return optimizer.result()


def fresh(name: str, **overrides: Any):
    return make_optimizer(name, **{**CASES[name].settings, **overrides})


def state(name: str, optimizer) -> dict[str, Any]:
    return {attribute: getattr(optimizer, attribute) for attribute in CASES[name].state}


@dataclass(frozen=True)
class Run:
    settings: dict[str, Any]
    asked: tuple[np.ndarray, ...]
    states: tuple[dict[str, Any], ...]
    """``states[k]``: the state after ``k`` evaluations."""
    result: Result


@functools.cache
def uninterrupted(name: str) -> Run:
    """The short run of ``name`` on the quadratic maximal at :data:`CENTRE`, computed once."""
    optimizer = fresh(name)
    objective = quadratic(name, CENTRE)
    asked, states = [], [state(name, optimizer)]
    while not optimizer.done:
        asked.append(optimizer.ask())
        optimizer.tell(asked[-1], objective(asked[-1]))
        states.append(state(name, optimizer))
    return Run(optimizer.settings(), tuple(asked), tuple(states), optimizer.result())


def test_the_table_has_a_row_for_every_registered_optimizer():
    assert set(CASES) == set(OPTIMIZER_NAMES)
    for name in SEEDED_OPTIMIZERS:
        assert "seed" in CASES[name].settings and len(CASES[name].seed_diverges) > 0, name
    for name in STARTED_OPTIMIZERS:
        assert "x0" in CASES[name].other, name


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_a_short_run_ends_as_expected_within_its_budget(name):
    result = uninterrupted(name).result
    assert result.status is CASES[name].ends
    assert result.message != Status.RUNNING.message
    assert 0 < result.evaluations <= CASES[name].settings["max_evaluations"]
    assert result.evaluations == len(uninterrupted(name).asked)


@pytest.mark.parametrize(("name", "k"), REPLAYS, ids=[f"{n}-{'all' if k is None else k}" for n, k in REPLAYS])
def test_replay_of_k_evaluations_into_a_fresh_optimizer_from_its_settings_asks_the_same_next_point(name, k):
    full = uninterrupted(name)
    k = full.result.evaluations if k is None else k
    assert k <= full.result.evaluations, "the short run got shorter: move replay_at in CASES"
    settings = json.loads(json.dumps(full.settings))
    resumed = replay(make_optimizer(name, **settings), full.result.history[:k])
    assert resumed.result().history == full.result.history[:k]
    assert state(name, resumed) == full.states[k]
    if k < full.result.evaluations:
        assert np.array_equal(resumed.ask(), full.asked[k])
    else:
        assert resumed.done
        with pytest.raises(RuntimeError, match="done"):
            resumed.ask()
    assert run(resumed, quadratic(name, CENTRE)) == full.result


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_two_fresh_optimizers_told_the_same_values_ask_the_same_points(name):
    again = run(fresh(name), quadratic(name, CENTRE))
    assert again == uninterrupted(name).result  # bit for bit: no unseeded randomness


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_interleaved_optimizers_and_numpys_global_generator_do_not_disturb_each_other(name):
    objective = quadratic(name, CENTRE)
    alone = uninterrupted(name).result
    before = np.random.get_state()
    a, b = fresh(name), fresh(name)
    while not a.done:
        for optimizer in (a, b):
            x = optimizer.ask()
            optimizer.tell(x, objective(x))
    after = np.random.get_state()
    assert b.done
    assert a.result() == b.result() == alone
    # cma's own seeding would reseed the global generator: every optimizer leaves it alone.
    assert after[0] == before[0] and np.array_equal(after[1], before[1]) and after[2:] == before[2:]


@pytest.mark.parametrize("name", SEEDED_OPTIMIZERS)
def test_replay_rejects_a_log_of_another_seed(name):
    history = uninterrupted(name).result.history
    other = fresh(name, seed=CASES[name].settings["seed"] + 1)
    with pytest.raises(ValueError, match="diverges at evaluation") as error:
        replay(other, history)
    assert int(re.search(r"evaluation (\d+)", str(error.value)).group(1)) in CASES[name].seed_diverges


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_replay_rejects_a_log_of_other_settings_or_a_longer_one(name):
    history = uninterrupted(name).result.history
    with pytest.raises(ValueError, match="diverges at evaluation 0"):
        replay(fresh(name, **CASES[name].other), history)
    with pytest.raises(ValueError, match="more evaluations"):
        replay(fresh(name, max_evaluations=3), history)


@pytest.mark.parametrize(("name", "budget"), BUDGETS, ids=[f"{n}-{b}" for n, b in BUDGETS])
def test_budget_caps_the_evaluations_and_ask_after_done_raises(name, budget):
    optimizer = fresh(name, max_evaluations=budget)
    result = run(optimizer, quadratic(name, CENTRE))
    assert result.status is Status.BUDGET_EXHAUSTED
    assert result.evaluations == budget
    assert str(budget) in result.message
    with pytest.raises(RuntimeError, match="done"):
        optimizer.ask()
    with pytest.raises(RuntimeError, match="done"):
        optimizer.tell(result.history[-1].x, 0.0)
    # The capped log replays into a fresh optimizer from its settings to the same result.
    again = replay(make_optimizer(name, **optimizer.settings()), result.history)
    assert again.done and again.result() == result


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_settings_round_trip_through_json(name):
    case = CASES[name]
    optimizer = make_optimizer(name, **case.round_trip)
    settings = json.loads(json.dumps(optimizer.settings()))
    assert set(settings) == {f.name for f in fields(case.settings_type)}  # every field is written out
    for key, value in case.round_trip.items():
        assert settings[key] == (list(value) if isinstance(value, tuple) else value)
    if name in STARTED_OPTIMIZERS:
        assert settings["x0"] == list(SEED_START)  # the default start is written out
    assert case.settings_type(**settings) == case.settings_type(**case.round_trip)
    rebuilt = make_optimizer(name, **settings)
    assert rebuilt.settings() == optimizer.settings()
    assert rebuilt.name == optimizer.name == name
    assert np.array_equal(rebuilt.ask(), optimizer.ask())


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_every_asked_point_is_inside_the_box_and_nothing_is_printed(name, capfd):
    lower, upper = box(name)
    optimizer = fresh(name)
    objective = quadratic(name, CORNER)
    while not optimizer.done:
        x = optimizer.ask()
        assert np.all(x >= lower) and np.all(x <= upper)
        optimizer.tell(x, objective(x))
    captured = capfd.readouterr()  # pressed against the bounds, where cma would warn
    assert captured.out == "" and captured.err == ""


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_ask_twice_without_tell_returns_the_same_point_and_a_copy(name):
    optimizer = fresh(name)
    first = optimizer.ask()
    pending = first.copy()
    first[0] = 123.0  # mutating the copy must not move the pending point
    second = optimizer.ask()
    assert np.array_equal(second, pending)
    assert np.array_equal(optimizer.ask(), second)


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_tell_with_another_point_or_a_non_finite_value_is_rejected_and_changes_nothing(name):
    optimizer = fresh(name)
    x = optimizer.ask()
    for wrong in (x + 1e-12, x + 0.1, x[:2]):
        with pytest.raises(ValueError, match="not the pending point"):
            optimizer.tell(wrong, 0.1)
    for value in (math.nan, math.inf):
        with pytest.raises(ValueError, match="finite"):
            optimizer.tell(x, value)
    assert optimizer.result().evaluations == 0
    assert np.array_equal(optimizer.ask(), x)
    optimizer.tell(x, 0.1)
    assert optimizer.result().evaluations == 1


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_result_is_frozen_and_reports_the_best_told_value(name):
    optimizer = fresh(name)
    for value in (0.1, 0.3, 0.2):
        optimizer.tell(optimizer.ask(), value)
    result = optimizer.result()
    assert result.best_value == 0.3
    assert result.best_x == result.history[1].x
    with pytest.raises(AttributeError):
        result.best_value = 1.0  # type: ignore[misc]
