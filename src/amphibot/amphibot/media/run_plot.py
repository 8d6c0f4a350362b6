"""The figure of an optimization run: its evaluations over (A, Φ) with α₁, and its speed and α₁ per evaluation."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from amphibot.report import Row

ORDER_LABELS_MAX = 12
"""Evaluations numbered in the (A, Φ) panel: the first ones, the best and the last (all would overlap)."""


def plot_run(rows: list[Row], path: Path, title: str = "") -> None:
    """Three panels: evaluations over the (A, Phi) plane (colour = speed, size = alpha_1, the path in order,
    some numbered), speed per evaluation with the best so far, and alpha_1 per evaluation; voided
    attempts as red crosses, named in the legends; whole evaluations on the x axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    from amphibot.media.figures import legend_outside, speed_scale, wrapped

    valid = [r for r in rows if not r.voided]
    voided = [r for r in rows if r.voided]
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(15, 5), layout="constrained")
    if valid:
        a = [math.degrees(r.amplitude_rad) for r in valid]
        p = [r.phase_lag for r in valid]
        ax1.plot(a, p, "-", color="0.6", lw=0.6, zorder=1)
        sc = ax1.scatter(a, p, c=[r.speed_mps for r in valid], cmap="viridis",
                         s=[15 + 60 * r.amplitude_gain for r in valid], edgecolors="k", linewidths=0.3, zorder=2,
                         label="evaluation (size: α₁)")
        fig.colorbar(sc, ax=ax1, label="speed [m/s]")
        best = max(valid, key=lambda r: r.speed_mps)
        numbered = {*range(min(ORDER_LABELS_MAX - 2, len(valid))), valid.index(best), len(valid) - 1}
        for k in sorted(numbered):
            ax1.annotate(str(k), (a[k], p[k]), fontsize=6, xytext=(4, 4), textcoords="offset points")
        ax1.plot(math.degrees(best.amplitude_rad), best.phase_lag, "r*", ms=14, markeredgecolor="k",
                 markeredgewidth=0.5, ls="none", zorder=3, label="best")
        idx = list(range(len(valid)))
        speeds = [r.speed_mps for r in valid]
        ax2.plot(idx, speeds, "o-", ms=3, label="speed")
        ax2.plot(idx, [max(speeds[: i + 1]) for i in idx], "r-", label="best so far")
        speed_scale(ax2, speeds, max(speeds))
        ax3.plot(idx, [r.amplitude_gain for r in valid], "s-", ms=3, color="C2", label="α₁")
    if voided:
        ax1.scatter([math.degrees(r.amplitude_rad) for r in voided], [r.phase_lag for r in voided], marker="x",
                    color="red", zorder=3, label="voided (repeated)")
    points = [math.degrees(r.amplitude_rad) for r in rows], [r.phase_lag for r in rows]
    if rows:  # every point inside, with room for its marker
        span_a = max(points[0]) - min(points[0]) or 10.0
        span_p = max(points[1]) - min(points[1]) or 0.2
        ax1.set_xlim(min(points[0]) - 0.08 * span_a, max(points[0]) + 0.08 * span_a)
        ax1.set_ylim(min(points[1]) - 0.08 * span_p, max(points[1]) + 0.08 * span_p)
    ax1.set_xlabel("A [deg]")
    ax1.set_ylabel("Φ [cycles]")
    ax1.set_title("evaluations over (A, Φ)")
    ax2.set_xlabel("evaluation")
    ax2.set_ylabel("speed [m/s]")
    ax2.set_title(wrapped(title))
    ax3.set_xlabel("evaluation")
    ax3.set_ylabel("α₁ (head amplitude gain)")
    ax3.set_title("α₁ per evaluation")
    for ax in (ax2, ax3):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    for ax in (ax1, ax2, ax3):
        legend_outside(ax, ncol=3)
    fig.savefig(path, dpi=100)
    plt.close(fig)
