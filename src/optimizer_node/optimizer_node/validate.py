"""Coercion and range checks for settings dataclasses (``ValueError`` names the field).

Settings arrive from JSON (the run store), YAML or ROS parameters, so lists stand for
tuples and ints for floats; these helpers turn them into the canonical types or fail
fast with the field's name and the accepted range.
"""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Any


def number(field: str, value: Any, low: float = -math.inf, high: float = math.inf) -> float:
    """``value`` as a finite float in ``[low, high]``."""
    if isinstance(value, bool):
        raise ValueError(f"{field} must be a number, got {value!r}")
    try:
        result = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a number, got {value!r}") from None
    if not math.isfinite(result) or not low <= result <= high:
        raise ValueError(f"{field} must be a finite number in [{low}, {high}], got {value!r}")
    return result


def positive(field: str, value: Any) -> float:
    """``value`` as a finite float > 0."""
    result = number(field, value)
    if result <= 0.0:
        raise ValueError(f"{field} must be > 0, got {value!r}")
    return result


def integer(field: str, value: Any, low: int) -> int:
    """``value`` as an int >= ``low`` (bools and non-integral floats rejected)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{field} must be an integer >= {low}, got {value!r}")
    if value < low:
        raise ValueError(f"{field} must be an integer >= {low}, got {value!r}")
    return value


def vector(field: str, value: Any) -> tuple[float, ...]:
    """``value`` as a non-empty tuple of finite floats."""
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f"{field} must be a list of numbers, got {value!r}") from None
    if not items:
        raise ValueError(f"{field} must be a non-empty list of numbers")
    return tuple(number(f"{field}[{i}]", item) for i, item in enumerate(items))


def box_and_start(settings: Any) -> None:
    """Coerce ``settings.lower``/``upper``/``x0`` (a frozen dataclass) to tuples and check the box.

    The three must have one length, ``lower[i] < upper[i]`` and ``x0`` inside the box.
    """
    for field in ("lower", "upper", "x0"):
        object.__setattr__(settings, field, vector(field, getattr(settings, field)))
    lower, upper, x0 = settings.lower, settings.upper, settings.x0
    if not len(lower) == len(upper) == len(x0):
        raise ValueError(f"lower, upper and x0 must have the same length, got {len(lower)}, {len(upper)}, {len(x0)}")
    for i, (lo, hi, start) in enumerate(zip(lower, upper, x0, strict=True)):
        if not lo < hi:
            raise ValueError(f"lower[{i}] = {lo} must be < upper[{i}] = {hi}")
        if not lo <= start <= hi:
            raise ValueError(f"x0[{i}] = {start} must be in [lower, upper] = [{lo}, {hi}]")


def settings_dict(settings: Any) -> dict[str, Any]:
    """JSON-able form of a settings dataclass (tuples as lists); ``type(settings)(**d)`` rebuilds it."""
    return {key: list(v) if isinstance(v, tuple) else v for key, v in asdict(settings).items()}
