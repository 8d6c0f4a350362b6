"""Optimizer registry: build an optimizer by name from JSON-able settings.

``make_optimizer(name, **settings)`` with ``name`` in :data:`OPTIMIZER_NAMES`; the
settings are the fields of that optimizer's settings dataclass
(:class:`~optimizer_node.powell.PowellSettings`,
:class:`~optimizer_node.grid.GridSettings`, :class:`~optimizer_node.genetic.GeneticSettings`,
:class:`~optimizer_node.kriging.KrigingSettings`, :class:`~optimizer_node.cmaes.CmaesSettings`,
:class:`~optimizer_node.bayes.BayesSettings`, :class:`~optimizer_node.dfo.BobyqaSettings`,
:class:`~optimizer_node.dfo.NewuoaSettings`), all optional. ``optimizer.settings()``
returns them complete, so ``make_optimizer(opt.name, **opt.settings())`` rebuilds an
identical fresh optimizer: that pair is what the run store keeps.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from optimizer_node.ask_tell import AskTellOptimizer
from optimizer_node.bayes import BayesOptimizer, BayesSettings
from optimizer_node.cmaes import CmaesOptimizer, CmaesSettings
from optimizer_node.dfo import BobyqaOptimizer, BobyqaSettings, NewuoaOptimizer, NewuoaSettings
from optimizer_node.genetic import GeneticOptimizer, GeneticSettings
from optimizer_node.grid import GridOptimizer, GridSettings
from optimizer_node.kriging import KrigingOptimizer, KrigingSettings
from optimizer_node.powell import PowellOptimizer, PowellSettings

_REGISTRY: dict[str, tuple[type[Any], Any]] = {
    "powell": (PowellSettings, PowellOptimizer),
    "grid": (GridSettings, GridOptimizer),
    "genetic": (GeneticSettings, GeneticOptimizer),
    "kriging": (KrigingSettings, KrigingOptimizer),
    "cmaes": (CmaesSettings, CmaesOptimizer),
    "bayes": (BayesSettings, BayesOptimizer),
    "bobyqa": (BobyqaSettings, BobyqaOptimizer),
    "newuoa": (NewuoaSettings, NewuoaOptimizer),
}

OPTIMIZER_NAMES: tuple[str, ...] = tuple(_REGISTRY)
"""Names accepted by :func:`make_optimizer`."""


def _with_setting(name: str) -> tuple[str, ...]:
    return tuple(n for n, (settings_type, _) in _REGISTRY.items() if name in {f.name for f in fields(settings_type)})


SEEDED_OPTIMIZERS: tuple[str, ...] = _with_setting("seed")
"""Optimizers with randomness of their own, seeded by a ``seed`` setting."""

STARTED_OPTIMIZERS: tuple[str, ...] = _with_setting("x0")
"""Optimizers that start from a point ``x0`` (the seed's centre point by default)."""

ITERATING_OPTIMIZERS: tuple[str, ...] = tuple(n for n, (_, cls) in _REGISTRY.items()
                                              if isinstance(getattr(cls, "iterations", None), property))
"""Optimizers that count their iterations (``optimizer.iterations``; the seed reports Powell's)."""


def make_optimizer(name: str, **settings: Any) -> AskTellOptimizer:
    """A fresh optimizer ``name`` with ``settings``.

    Raises ``ValueError`` for an unknown name, an unknown setting or a value out of
    range (the message names the field and its range).
    """
    if name not in _REGISTRY:
        raise ValueError(f"optimizer must be one of {list(OPTIMIZER_NAMES)}, got {name!r}")
    settings_type, optimizer_type = _REGISTRY[name]
    known = [f.name for f in fields(settings_type)]
    unknown = sorted(set(settings) - set(known))
    if unknown:
        raise ValueError(f"unknown {name} setting(s) {unknown}; known: {known}")
    return optimizer_type(settings_type(**settings))
