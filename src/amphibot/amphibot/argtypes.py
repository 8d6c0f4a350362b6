"""The argparse types of the `amphibot` commands: every number a flag takes is checked before any work.

A refused value is one line that names the flag, what was typed and what is allowed, in the
flag's units, e.g. ``--fps '0': expected a number 1..120`` (``amphibot.cli`` prints it as
``amphibot: error: ...`` and exits 2). Text, NaN and values out of range (infinities included)
are refused alike.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any

from lab_core.gait import FREQUENCY_MAX_HZ

SEED_MAX = 2**31 - 1
"""Largest --seed (numpy's seeds are non-negative; this one fits every integer the seed passes through)."""
JOBS_MAX = 1024
"""Largest --jobs (parallel worker processes; 0 means one per core)."""


def _span(lo: float, hi: float, unit: str, integer: bool, above_lo: bool, below_hi: bool, symbol: str) -> str:
    """The allowed range as the error states it: ``1..120``, ``0 < F <= 3 Hz``, or in words ``above 0 up to 600 s``."""
    low, high = (f"{lo}", f"{hi}") if integer else (f"{lo:g}", f"{hi:g}")
    if not (above_lo or below_hi):
        return f"{low}..{high}{unit}"
    if not symbol:
        return f"above {low} up to {high}{unit}"
    return f"{low} {'<' if above_lo else '<='} {symbol} {'<' if below_hi else '<='} {high}{unit}"


def _inside(value: float, lo: float, hi: float, above_lo: bool, below_hi: bool) -> bool:
    """Whether ``value`` lies in the range; NaN never does."""
    return (lo < value if above_lo else lo <= value) and (value < hi if below_hi else value <= hi)


def bounded(flag: str, lo: float, hi: float, unit: str = "", *, integer: bool = False, above_lo: bool = False,
            below_hi: bool = False, symbol: str = "", why: str = "") -> Callable[[str], float]:
    """An argparse type: a number in lo..hi, in the flag's units (``unit``, e.g. ``" s"``).

    ``integer``: a whole number. ``above_lo`` / ``below_hi`` leave that end out; the error then
    writes the range with ``symbol`` (``0 < S <= 3600 s``) or, without one, in words (``above 0 up
    to 600 s``, an open low end only). ``why`` is appended to the error.
    """
    if below_hi and not symbol:
        raise ValueError(f"bounded({flag!r}): an open high end needs a symbol to write the range")
    span = _span(lo, hi, unit, integer, above_lo, below_hi, symbol)
    kind = "a whole number" if integer else "a number"

    def parse(text: str) -> float:
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            value = math.nan
        if not _inside(value, lo, hi, above_lo, below_hi):
            raise argparse.ArgumentTypeError(f"{flag} {text!r}: expected {kind} {span}{why}")
        return value

    return parse


def numbers(flag: str, lo: float, hi: float, unit: str = "", *, above_lo: bool = False,
            symbol: str = "") -> Callable[[str], tuple[float, ...]]:
    """An argparse type: comma-separated numbers (at least one), each in lo..hi (see :func:`bounded`)."""
    span = _span(lo, hi, unit, False, above_lo, False, symbol)

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(",") if v.strip())
        except ValueError:
            values = ()
        if not values or not all(_inside(v, lo, hi, above_lo, False) for v in values):
            raise argparse.ArgumentTypeError(f"{flag} {text!r}: expected comma-separated numbers {span}")
        return values

    return parse


def even_pixels(flag: str, lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an even number of pixels in lo..hi (a yuv420p video halves the image)."""
    whole = bounded(flag, lo, hi, " px", integer=True)

    def parse(text: str) -> int:
        value = whole(text)
        if value % 2:
            raise argparse.ArgumentTypeError(f"{flag} {text!r}: expected an even number of pixels "
                                             f"(yuv420p halves it), {lo}..{hi} px")
        return value

    return parse


_POINT = (("A", " deg"), ("Phi", " cycles"), ("alpha_1", ""))


def gait_point(flag: str, example: str, box, where: str, why: str = "") -> Callable[[str], tuple[float, float, float]]:
    """An argparse type: 'A_DEG,PHI,ALPHA1' -> (A rad, Phi cycles, alpha_1), each inside ``box`` (rad, cycles, 1).

    ``where`` names the box in the error (``the search box``); A's edges are written in degrees;
    ``why`` is appended (why this box and not another).
    """
    def parse(text: str) -> tuple[float, float, float]:
        try:
            a_deg, phi, gain = (float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} {text!r}: expected A_DEG,PHI,ALPHA1, e.g. {example}") from None
        point = (math.radians(a_deg), phi, gain)
        for (name, unit), typed, value, (lo, hi) in zip(_POINT, (a_deg, phi, gain), point, box, strict=True):
            if not lo <= value <= hi:  # NaN fails too
                shown = (_degrees(lo, upper=False), _degrees(hi, upper=True)) if name == "A" else (f"{lo:g}", f"{hi:g}")
                raise argparse.ArgumentTypeError(f"{flag} {text!r}: {name} = {typed:g}{unit} is outside {where} "
                                                 f"{shown[0]}..{shown[1]}{unit}{why}")
        return point

    return parse


def _degrees(edge_rad: float, *, upper: bool) -> str:
    """A box's edge [rad] in degrees to 6 digits, rounded into the box: typed back, it is accepted."""
    deg = math.degrees(edge_rad)
    text = f"{deg:g}"
    outside = math.radians(float(text)) > edge_rad if upper else math.radians(float(text)) < edge_rad
    if outside and deg:
        step = 10.0 ** (math.floor(math.log10(abs(deg))) - 5)
        text = f"{deg - step if upper else deg + step:g}"
    return text


frequency = bounded("--frequency", 0.0, FREQUENCY_MAX_HZ, " Hz", above_lo=True, symbol="F")
"""--frequency: the CPG frequency of a gait, 0 < F <= 3 Hz (lab_core.gait.GaitParams)."""
seed = bounded("--seed", 0, SEED_MAX, integer=True)
"""--seed: a random generator's seed, 0..SEED_MAX."""
jobs = bounded("--jobs", 0, JOBS_MAX, integer=True)
"""--jobs: parallel worker processes, 0 (one per core)..JOBS_MAX."""


def preset_name(text: str) -> str:
    """--preset: a robot preset shipped with sim_bridge (``sim``, ``real``) or a preset .yaml file, checked now."""
    from sim_bridge.presets import load_preset

    try:
        load_preset(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--preset {text!r}: {exc}") from None
    return text


def add_preset_argument(p: argparse.ArgumentParser) -> None:
    """--preset: the robot preset a command's physics runs on (every command that simulates takes it)."""
    p.add_argument("--preset", type=preset_name, default="sim",
                   help="robot preset (sim_bridge.presets): sim (the seed's simulator, default), real (the fit to its "
                        "robot: amphibot calibrate) or a preset .yaml file")


def refuse_amphibot_flags(robot: str, given: dict[str, bool], what: str) -> None:
    """For a robot other than the AmphiBot, a ValueError naming the AmphiBot-only flags that were ``given``
    (flag -> whether it was given); ``what``: the command's thing ("study", "graph", ...)."""
    from lab_core.robots import DEFAULT_ROBOT

    flags = [flag for flag, set_ in given.items() if set_]
    if robot != DEFAULT_ROBOT and flags:
        raise ValueError(f"{', '.join(flags)}: the AmphiBot {what}'s (--robot amphibot), not --robot {robot}'s")


def run_robots_own(table: dict[str, str], args: argparse.Namespace) -> int:
    """``table[args.robot]`` (``module:function``, imported now) run on ``args``: each robot's own command."""
    import importlib

    if args.robot not in table:
        raise ValueError(f"--robot {args.robot}: this command has no {args.robot} yet (it has {', '.join(table)})")
    module, function = table[args.robot].split(":")
    return getattr(importlib.import_module(module), function)(args)


def optimizer_settings(flag: str, optimizer: str, text: str) -> list[dict[str, Any]]:
    """Settings of ``optimizer`` typed as ``name=value,...`` sets, ``;`` between sets (``amphibot tune --candidates``,
    ``amphibot reproduce --powell``): values read as true/false, integers, numbers or text; each set checked by
    building the optimizer, so a ValueError names ``flag``, the set and the field with its range."""
    from optimizer_node.optimizers import make_optimizer

    found: list[dict[str, Any]] = []
    for part in (p.strip() for p in text.split(";") if p.strip()):
        settings: dict[str, Any] = {}
        for pair in (q.strip() for q in part.split(",") if q.strip()):
            name, sep, value = pair.partition("=")
            if not sep:
                raise ValueError(f"{flag}: {pair!r} is not name=value")
            settings[name.strip()] = _setting_value(value.strip())
        found.append(settings)
    if not found:
        raise ValueError(f"{flag}: name at least one setting (name=value,...)")
    for settings in found:
        try:
            make_optimizer(optimizer, **settings)
        except ValueError as exc:
            raise ValueError(f"{flag} {settings_text(settings)}: {exc}") from None
    return found


def settings_text(settings: dict[str, Any]) -> str:
    """``name=value,...`` of optimizer settings, ``(defaults)`` for none."""
    return ",".join(f"{k}={v}" for k, v in settings.items()) or "(defaults)"


def _setting_value(text: str) -> Any:
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text
