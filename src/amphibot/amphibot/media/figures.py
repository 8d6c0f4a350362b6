"""Shared rules of the project's figures (matplotlib, Agg), so that every one reads the same way.

* Runs that took the same path, the same gaits in the same order (the ``simulation`` protocol is
  deterministic, so its five Powell runs that differ only by the tracker noise often do), are
  drawn once and named together (``runs 0, 2, 4: same gaits``, with how far their speeds lie
  apart): five curves on top of each other look like one.
* Each run (or group of identical runs) has one marker style of its own (:data:`MARKERS`) and one
  colour, in every panel.
* Nothing is drawn outside the axes: the limits hold every point, and a speed axis whose slides
  back are far larger than the forward speeds (slopes) is linear up to the forward range and
  logarithmic beyond (symlog), instead of cutting the curves off.
* Legends sit outside the axes, so they never hide a point; long titles are wrapped to the
  axes' width, so they stay inside the canvas.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from typing import Any

MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h")
"""One marker style per run (or group of identical runs), in run order."""


def run_groups(runs: Sequence[Any], key, names: Sequence[str] | None = None) -> list[tuple[str, list[int]]]:
    """Runs (in order) grouped by ``key(run)`` (their path): [(label, run indices)]; runs that took the
    same path share one entry. ``names``: how each run is called in the label (default its index)."""
    groups: dict[Any, list[int]] = {}
    for i, run in enumerate(runs):
        groups.setdefault(key(run), []).append(i)
    names = [str(i) for i in range(len(runs))] if names is None else list(names)
    out = []
    for members in groups.values():
        if len(members) == 1:
            out.append((f"run {names[members[0]]}", members))
        else:
            out.append((f"runs {', '.join(names[i] for i in members)}: same gaits", members))
    return out


PATH_DIGITS = 4
"""Gaits equal to this many decimals (A in rad, Phi, alpha_1: 0.006 deg, 1e-4) are the same gait in a figure."""


def path_key(rows: Sequence[dict]) -> tuple:
    """The gaits a run evaluated, in order (its valid evaluations'; to :data:`PATH_DIGITS` decimals)."""
    return tuple((round(r["amplitude_rad"], PATH_DIGITS), round(r["phase_lag"], PATH_DIGITS),
                  round(r["amplitude_gain"], PATH_DIGITS))
                 for r in rows if not r.get("voided") and r.get("speed_mps") is not None)


def style(k: int) -> dict[str, str]:
    """The colour and marker of the ``k``-th run group."""
    return {"color": f"C{k % 10}", "marker": MARKERS[k % len(MARKERS)]}


def speed_scale(ax, values: Sequence[float], top: float | None = None) -> None:
    """A speed axis that holds every value: where slides back reach below three times -``top`` (the
    forward range), symlog: linear over ±1.1 ``top``, logarithmic below, ticked in plain numbers;
    linear otherwise."""
    import math

    from matplotlib.ticker import FixedLocator, FuncFormatter, MaxNLocator, NullLocator

    finite = [v for v in values if v is not None and v == v]
    if not finite:
        return
    lo, hi = min(finite), max(finite)
    top = max(abs(top) if top else 0.0, hi, 1e-6)
    if lo < -3 * top:
        linthresh = 1.1 * top
        ax.set_yscale("symlog", linthresh=linthresh, linscale=4.0)
        ax.set_ylim(lo * 1.5, 1.15 * top)
        linear = [t for t in MaxNLocator(nbins=4).tick_values(-linthresh, linthresh) if abs(t) <= linthresh]
        decades = [-(10.0 ** k) for k in range(math.floor(math.log10(linthresh)) + 1,
                                                 math.floor(math.log10(-lo)) + 1) if 10.0 ** k > linthresh]
        ax.yaxis.set_major_locator(FixedLocator(sorted(set(linear) | set(decades))))
        ax.yaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    else:
        pad = 0.06 * ((top - lo) or 1.0)
        ax.set_ylim(lo - pad, top + pad)


def legend_outside(ax, ncol: int = 2, **kwargs) -> None:
    """The axes' legend below it, out of the data's way (needs a constrained layout)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        labels = [wrapped(label, 44) for label in labels]  # a long entry would widen the figure past its canvas
        ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=ncol, fontsize=7,
                  frameon=False, **kwargs)


def wrapped(title: str, width: int = 48) -> str:
    """A title wrapped to ``width`` characters a line."""
    return "\n".join(textwrap.wrap(title, width)) or title
