"""The objective transforms of one value at a time (signed, symlog) in Powell, BOBYQA and NEWUOA."""

from __future__ import annotations

import numpy as np
import pytest
from box_problems import GAIT, INTERIOR, run

from optimizer_node.ask_tell import Status
from optimizer_node.optimizers import make_optimizer
from optimizer_node.transforms import POINTWISE, SYMLOG_SCALE, transformed, transformed_value

POINTWISE_OPTIMIZERS = ("powell", "bobyqa", "newuoa")


def sliding(x: np.ndarray) -> float:
    """A climbing landscape [m/s]: walks of up to 0.1 m/s in a corner, slides of tens of m/s elsewhere."""
    d = GAIT.normalized(x) - np.array([0.8, 0.65, 0.95])
    walk = 0.1 - 0.3 * float(d @ d)
    return walk if walk > 0.0 else -400.0 * walk * walk


def asks(optimizer, objective) -> list[tuple[float, ...]]:
    points = []
    while not optimizer.done:
        x = optimizer.ask()
        points.append(tuple(float(c) for c in x))
        optimizer.tell(x, objective(x))
    return points


@pytest.mark.parametrize("name", POINTWISE_OPTIMIZERS)
def test_symlog_is_the_signed_search_of_the_transformed_values_and_the_history_keeps_the_speeds(name):
    transformed_optimizer = make_optimizer(name, transform="symlog")
    on_speeds = asks(transformed_optimizer, sliding)
    on_symlog = asks(make_optimizer(name), lambda x: transformed_value(sliding(x), "symlog"))
    assert on_speeds == on_symlog
    history = transformed_optimizer.result().history
    assert [e.value for e in history] == [sliding(np.array(p)) for p in on_speeds]  # the told speeds, as told
    # and the transform changed the search: the slides no longer shape it
    assert asks(make_optimizer(name), sliding) != on_speeds


@pytest.mark.parametrize("name", POINTWISE_OPTIMIZERS)
def test_a_symlog_search_still_finds_the_quadratic_maximum(name):
    def quadratic(x):
        d = GAIT.normalized(x) - INTERIOR
        return float(1.0 - d @ d)

    result = run(make_optimizer(name, transform="symlog", max_evaluations=40), quadratic)
    assert result.status in (Status.CONVERGED, Status.BUDGET_EXHAUSTED)
    assert result.best_value >= 0.98


@pytest.mark.parametrize("name", POINTWISE_OPTIMIZERS)
@pytest.mark.parametrize("transform", ["rank", "clip", "log", 1])
def test_a_transform_that_needs_all_values_or_is_unknown_is_refused_naming_the_field(name, transform):
    with pytest.raises(ValueError, match=r"transform must be one of \['signed', 'symlog'\]"):
        make_optimizer(name, transform=transform)


def test_the_pointwise_transform_of_one_value_is_the_vector_transform():
    values = np.array([-40.0, -0.5, -SYMLOG_SCALE, 0.0, 0.003, 0.1])
    for transform in POINTWISE:
        assert [transformed_value(v, transform) for v in values] == transformed(values, transform).tolist()
    assert transformed_value(-40.0, "symlog") == pytest.approx(-np.log(4001.0))
    with pytest.raises(ValueError, match="transform"):
        transformed_value(0.1, "rank")
