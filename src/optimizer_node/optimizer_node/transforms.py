"""What an optimizer sees of a told value: the objective transforms for failed or sliding experiments.

Up a slope most gaits slide back, at up to -40 m/s, while the gaits that climb differ by
hundredths of a m/s. An optimizer that weighs values by their size then spends itself on
the slides: a surrogate rings around them, Powell's direction update keeps the direction
whose "largest decrease" was a slide getting shorter, a quadratic model fits the slides.
Seed 002 scores a failed walk as 0 (``clip``). The transforms here:

- ``signed``: the told value as it is;
- ``clip``: ``max(v, 0)``, seed 002's score of a failed walk;
- ``rank``: the values' ranks (ties averaged) scaled to [0, 1]: only their order counts
  (it needs all values at once, so only a surrogate refitted to all of them can use it);
- ``symlog``: ``sign(v) log(1 + |v| / SYMLOG_SCALE)``: sign and order kept, linear
  within 1 cm/s, logarithmic beyond, so a slide of 40 m/s no longer dwarfs the 0.1 m/s
  that tell the climbing gaits apart.

``signed`` and ``symlog`` are functions of each value alone (:data:`POINTWISE`): an
optimizer that keeps no model of all values (Powell, BOBYQA, NEWUOA) can use those.
"""

from __future__ import annotations

import numpy as np

TRANSFORMS: tuple[str, ...] = ("signed", "clip", "rank", "symlog")
"""The objective transforms a surrogate can be fitted to (``SurrogateSettings.transform``)."""

POINTWISE: tuple[str, ...] = ("signed", "symlog")
"""The transforms of one value at a time (``PowellSettings.transform``, ``DfoSettings.transform``)."""

SYMLOG_SCALE = 0.01
"""Where ``symlog`` turns from linear to logarithmic [units of the told value; m/s for a speed]: 1 cm/s, ten times
the error of a measured speed (0.7 mm/s over 20 s), a hundredth of the slides down a slope (tens of m/s)."""


def transformed(values: np.ndarray, transform: str) -> np.ndarray:
    """The told ``values`` as the optimizer sees them (:data:`TRANSFORMS`, module doc); ``rank`` of a single value
    is 0."""
    if transform == "symlog":
        return np.sign(values) * np.log1p(np.abs(values) / SYMLOG_SCALE)
    if transform == "clip":
        return np.maximum(values, 0.0)
    if transform == "rank":
        from scipy.stats import rankdata

        ranks = rankdata(values) - 1.0
        return ranks / max(len(values) - 1, 1)
    return values


def transformed_value(value: float, transform: str) -> float:
    """One told ``value`` under a :data:`POINTWISE` transform (``ValueError`` for another, :func:`check_pointwise`)."""
    return float(transformed(np.array([value], dtype=float), check_pointwise(transform))[0])


def check_pointwise(transform: object) -> str:
    """``transform`` if it is one of :data:`POINTWISE`; ``ValueError`` naming the field and the choices otherwise."""
    if transform not in POINTWISE:
        raise ValueError(f"transform must be one of {list(POINTWISE)}, got {transform!r}")
    return str(transform)
