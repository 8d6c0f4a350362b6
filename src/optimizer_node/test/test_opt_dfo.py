"""BOBYQA and NEWUOA (pdfo) as ask/tell optimizers: optima, replay, settings, no thread.

The contract (replay at any cut, budgets, JSON round trip, box, nothing printed) is
checked for both in test_opt_contract; here is what is particular to them: the
quadratic problems of box_problems, the optimum on a face, the replay's own guard,
the sentinel that stops the Fortran, and the setting ranges.
"""

from __future__ import annotations

import json
import math
import threading
import time

import numpy as np
import pytest
from box_problems import BEYOND_UPPER_0, GAIT, INTERIOR, SCALED, first_within, run

from optimizer_node.ask_tell import Status, replay
from optimizer_node.dfo import _HUGE, BobyqaOptimizer, BobyqaSettings, NewuoaSettings, _fold
from optimizer_node.optimizers import make_optimizer
from optimizer_node.space import SEED_START

METHODS = ("bobyqa", "newuoa")
BOXES = {"gait": GAIT, "scaled": SCALED}


def centred(box) -> dict:
    return {"lower": tuple(box.lower), "upper": tuple(box.upper), "x0": tuple(box.lower + 0.5 * box.span)}


@pytest.mark.parametrize("box_name", BOXES)
@pytest.mark.parametrize("name", METHODS)
def test_an_interior_optimum_is_reached_within_the_budget(name, box_name):
    box = BOXES[box_name]
    result = run(make_optimizer(name, **centred(box)), box.quadratic(INTERIOR))
    assert result.status is Status.CONVERGED
    assert "rhoend = 0.05" in result.message and name.upper() in result.message
    assert result.evaluations <= 20  # measured: 10 (bobyqa) and 16 (newuoa) of the budget of 40
    assert first_within(result, 1.0) <= 10  # within 5 % after the initial model and a few steps
    assert result.best_value > 0.99
    assert np.allclose(box.normalized(result.best_x), INTERIOR, atol=0.1)


@pytest.mark.parametrize("box_name", BOXES)
def test_bobyqa_finds_an_optimum_on_a_bound(box_name):
    box = BOXES[box_name]
    result = run(make_optimizer("bobyqa", **centred(box)), box.quadratic(BEYOND_UPPER_0))
    assert result.status is Status.CONVERGED
    assert result.evaluations <= 25  # measured: 19
    u = box.normalized(result.best_x)
    assert result.best_x[0] == box.upper[0]  # on the bound itself, not next to it
    assert np.allclose(u[1:], box.face_point(BEYOND_UPPER_0)[1:], atol=0.05)
    assert result.best_value == pytest.approx(box.face_value(BEYOND_UPPER_0), abs=1e-3)


def test_newuoa_reaches_an_optimum_on_a_bound_through_the_fold():
    result = run(make_optimizer("newuoa", **centred(GAIT)), GAIT.quadratic(BEYOND_UPPER_0))
    assert result.status is Status.CONVERGED
    assert result.best_value == pytest.approx(GAIT.face_value(BEYOND_UPPER_0), abs=1e-3)
    assert GAIT.normalized(result.best_x)[0] > 0.99


@pytest.mark.parametrize("name", METHODS)
def test_replay_of_the_told_log_asks_the_same_next_point_bit_for_bit(name):
    objective = SCALED.quadratic(INTERIOR)
    live = make_optimizer(name, **centred(SCALED))
    asked = []
    while not live.done:
        asked.append(live.ask())
        live.tell(asked[-1], objective(asked[-1]))
    history = live.result().history
    settings = json.loads(json.dumps(live.settings()))  # as the run store keeps them
    for k in (0, 1, 6, 7, len(history) - 1):
        resumed = replay(make_optimizer(name, **settings), history[:k])
        assert resumed.ask().tobytes() == asked[k].tobytes()
    resumed = replay(make_optimizer(name, **settings), history)
    assert resumed.done and resumed.result() == live.result()


@pytest.mark.parametrize("name", METHODS)
def test_no_thread_is_started(name):
    before = threading.active_count()
    optimizer = make_optimizer(name, **centred(GAIT))
    objective = GAIT.quadratic(INTERIOR)
    while not optimizer.done:
        x = optimizer.ask()
        assert threading.active_count() == before
        optimizer.tell(x, objective(x))
    assert threading.active_count() == before


@pytest.mark.parametrize("name", METHODS)
def test_a_replay_is_cheap_at_the_whole_budget(name):
    # rhoend far below the quadratic's resolution: the run uses its whole budget of 40.
    optimizer = make_optimizer(name, rhoend=1e-9)
    objective = GAIT.quadratic(INTERIOR)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    while not optimizer.done:
        x = optimizer.ask()
        optimizer.tell(x, objective(x) * (1.0 + 0.03 * rng.standard_normal()))  # a 3 % scatter
    elapsed = time.perf_counter() - start
    assert optimizer.result().evaluations == 40 and optimizer.status is Status.BUDGET_EXHAUSTED
    assert elapsed < 2.0  # measured about 10 ms for the 40 restarts of the solver


def test_the_default_start_is_the_seeds_and_bobyqa_asks_it_first():
    assert np.array_equal(make_optimizer("bobyqa").ask(), SEED_START)
    first = make_optimizer("newuoa").ask()
    assert np.allclose(first, SEED_START, rtol=1e-15, atol=1e-15)  # up to the rounding of the fold
    assert make_optimizer("newuoa").settings()["npt"] == 7  # 2n + 1, written out


def test_bobyqa_moves_a_start_within_rhobeg_of_a_bound_to_rhobeg_from_it():
    # Powell's rule: a start 0.1 inside the lower bound (< rhobeg = 0.2) moves to 0.2; one on a bound stays.
    x0 = GAIT.lower + np.array([0.1, 0.5, 0.0]) * GAIT.span
    first = make_optimizer("bobyqa", x0=tuple(x0)).ask()
    assert GAIT.normalized(first).tolist() == pytest.approx([0.2, 0.5, 0.0], abs=1e-15)
    assert np.array_equal(first[1:], x0[1:])


def test_a_solver_that_asks_another_point_on_replay_is_refused():
    optimizer = BobyqaOptimizer(BobyqaSettings())
    for value in (0.1, 0.3):
        optimizer.tell(optimizer.ask(), value)
    optimizer._asked[1] = optimizer._asked[1] + 1e-12  # as if the solver had asked another point before
    with pytest.raises(RuntimeError, match="at evaluation 1, not the .* not deterministic"):
        optimizer.tell(optimizer.ask(), 0.2)


def test_an_exception_through_the_fortran_unwinds_but_is_printed_so_a_target_value_stops_it(capfd):
    # What the module doc says of pdfo's callback: an exception reaches Python and the
    # gateway works again afterwards, but f2py prints to the C stderr; the target stops cleanly.
    from pdfo import fbobyqa
    from pdfo.gethuge import gethuge

    assert gethuge("fun") == _HUGE  # the values the module's sentinel and clipping are built on

    class Stop(Exception):
        pass

    def raising(x):
        raise Stop

    args = (7, np.full(3, 0.5), np.zeros(3), np.ones(3), 0.2, 0.05, 0, 50)
    with pytest.raises(Stop):
        fbobyqa.mbobyqa(*args, -math.inf, raising)
    assert "Call-back" in capfd.readouterr().err
    calls = []
    result = fbobyqa.mbobyqa(*args, -(2.0**99), lambda x: calls.append(x.copy()) or -(2.0**100))
    assert result[2] == 1 and len(calls) == 1  # status 1: the target value, at the first evaluation
    assert capfd.readouterr().err == ""


def test_the_fold_maps_the_line_onto_the_unit_interval():
    y = np.linspace(-3.0, 3.0, 601)
    u = _fold(y)
    assert np.all((u >= 0.0) & (u <= 1.0))
    assert _fold(np.array([0.0, 1.0, 2.0, -1.0])).tolist() == [0.0, 1.0, 0.0, 1.0]
    assert np.allclose(_fold(np.arccos(1.0 - 2.0 * np.array([0.1, 0.5, 0.9])) / math.pi), [0.1, 0.5, 0.9])


@pytest.mark.parametrize("settings_type", [BobyqaSettings, NewuoaSettings])
@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"rhobeg": 0.0}, r"rhobeg must be in \(0, 0.5\]"),
        ({"rhobeg": 0.6}, r"rhobeg must be a finite number in \[0.0, 0.5\]"),
        ({"rhobeg": math.nan}, r"rhobeg must be a finite number"),
        ({"rhoend": 0.3}, r"rhoend must be a finite number in \[0.0, 0.2\]"),
        ({"rhoend": 0.0}, r"rhoend must be in \(0, rhobeg = 0.2\]"),
        ({"npt": 4}, r"npt must be an integer in \[n \+ 2, \(n \+ 1\)\(n \+ 2\)/2\] = \[5, 10\] for n = 3, got 4"),
        ({"npt": 11}, r"npt .* = \[5, 10\] .* got 11"),
        ({"npt": 7.0}, r"npt must be an integer"),
        ({"max_evaluations": 0}, r"max_evaluations must be an integer >= 1"),
        ({"x0": (2.0, 0.5, 0.5)}, r"x0\[0\] = 2.0 must be in \[lower, upper\]"),
        ({"lower": (0.0,), "upper": (1.0,), "x0": (0.5,)}, r"at least 2 parameters"),
    ],
)
def test_a_setting_out_of_range_names_the_field_and_its_range(settings_type, settings, message):
    with pytest.raises(ValueError, match=message):
        settings_type(**settings)
    name = "bobyqa" if settings_type is BobyqaSettings else "newuoa"
    with pytest.raises(ValueError, match=message):
        make_optimizer(name, **settings)


def test_unknown_settings_and_the_other_methods_settings_are_refused():
    with pytest.raises(ValueError, match=r"unknown bobyqa setting\(s\) \['sigma0'\]"):
        make_optimizer("bobyqa", sigma0=0.2)
    with pytest.raises(TypeError, match="needs BobyqaSettings"):
        BobyqaOptimizer(NewuoaSettings())  # type: ignore[arg-type]
