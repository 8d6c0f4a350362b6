"""The figure of an optimization run: its evaluations over the (A, Φ) plane and its speed per evaluation."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from amphibot.report import Row


def plot_run(rows: list[Row], path: Path, title: str = "") -> None:
    """Evaluations over the (A, Phi) plane (colour = speed, numbers = order) and speed per evaluation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    valid = [r for r in rows if not r.voided]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    if valid:
        sc = ax1.scatter([math.degrees(r.amplitude_rad) for r in valid], [r.phase_lag for r in valid],
                         c=[r.speed_mps for r in valid], cmap="viridis", s=40, edgecolors="k", linewidths=0.3)
        fig.colorbar(sc, ax=ax1, label="speed [m/s]")
        ax1.plot([math.degrees(r.amplitude_rad) for r in valid], [r.phase_lag for r in valid], "-", color="0.6", lw=0.6)
        for r in valid:
            ax1.annotate(str(r.index), (math.degrees(r.amplitude_rad), r.phase_lag), fontsize=6,
                         xytext=(3, 3), textcoords="offset points")
        best = max(valid, key=lambda r: r.speed_mps)
        ax1.plot(math.degrees(best.amplitude_rad), best.phase_lag, "r*", ms=14, label="best")
        ax1.legend(loc="upper right")
        idx = list(range(len(valid)))
        speeds = [r.speed_mps for r in valid]
        ax2.plot(idx, speeds, "o-", ms=3, label="speed")
        ax2.plot(idx, [max(speeds[: i + 1]) for i in idx], "r-", label="best so far")
    voided = [r for r in rows if r.voided]
    if voided:
        ax1.scatter([math.degrees(r.amplitude_rad) for r in voided], [r.phase_lag for r in voided], marker="x",
                    color="red", label="voided")
    ax1.set_xlabel("A [deg]")
    ax1.set_ylabel("Φ [cycles]")
    ax1.set_title("evaluations over (A, Φ)")
    ax2.set_xlabel("evaluation")
    ax2.set_ylabel("speed [m/s]")
    ax2.set_title(title)
    ax2.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
