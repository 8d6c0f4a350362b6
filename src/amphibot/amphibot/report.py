"""Run folders: summary.json and the figure of an optimization run."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

from lab_core.robot import BODY_LENGTH_M


@dataclass(frozen=True)
class Row:
    """One evaluation as the report sees it (from the store or from the action result)."""

    index: int
    attempt: int
    amplitude_rad: float
    phase_lag: float
    amplitude_gain: float
    speed_mps: float | None
    voided: bool
    reason: str
    sim_time_end_s: float


def rows_from_store(store, run_id: str) -> list[Row]:
    return [Row(r.index, r.attempt, r.x[0], r.x[1], r.x[2], r.speed_mps, r.voided, r.reason, r.sim_time_end_s)
            for r in store.evaluations(run_id)]


def rows_from_msgs(msgs) -> list[Row]:
    out = []
    for m in msgs:
        p = m.parameters
        speed = None if m.voided or math.isnan(m.speed_mps) else m.speed_mps
        out.append(Row(m.index, m.attempt, p.amplitude_left_rad + p.amplitude_right_rad, p.phase_lag_cycles,
                       p.amplitude_gain, speed, m.voided, m.reason, m.sim_time_end.sec + m.sim_time_end.nanosec * 1e-9))
    return out


def summary(rows: list[Row], **info) -> dict:
    """The run's summary: best gait (A in degrees), counts, times; ``info`` adds run metadata."""
    valid = [r for r in rows if not r.voided]
    best = max(valid, key=lambda r: r.speed_mps) if valid else None
    out = dict(info)
    out["best"] = None if best is None else {
        "amplitude_deg": math.degrees(best.amplitude_rad),
        "phase_lag": best.phase_lag,
        "amplitude_gain": best.amplitude_gain,
        "speed_mps": best.speed_mps,
        "speed_blps": best.speed_mps / BODY_LENGTH_M,
        "index": best.index,
    }
    out["evaluations"] = len(valid)
    out["voided"] = len(rows) - len(valid)
    out.setdefault("sim_s", max((r.sim_time_end_s for r in rows), default=0.0))
    return out


def write_run_folder(folder: Path, rows: list[Row], summary_dict: dict) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "summary.json").write_text(json.dumps(summary_dict, indent=2) + "\n")
    (folder / "evaluations.json").write_text(json.dumps([asdict(r) for r in rows], indent=1) + "\n")
    plot_run(rows, folder / "evaluations.png", title=f"{summary_dict.get('optimizer', '')} on "
             f"{summary_dict.get('world', '')} at {summary_dict.get('frequency_hz', '')} Hz")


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
