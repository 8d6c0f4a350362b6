"""Run folders: an optimization run's evaluations as rows, its summary.json, evaluations.json and figure."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

from amphibot.media.run_plot import plot_run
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
    sim_time_sent_s: float | None = None
    """When the evaluated gait went out [s of sim time] (None in folders written before it was kept)."""


def rows_from_store(store, run_id: str) -> list[Row]:
    return [Row(r.index, r.attempt, r.x[0], r.x[1], r.x[2], r.speed_mps, r.voided, r.reason, r.sim_time_end_s,
                r.sim_time_sent_s) for r in store.evaluations(run_id)]


def rows_from_msgs(msgs) -> list[Row]:
    out = []
    for m in msgs:
        p = m.parameters
        speed = None if m.voided or math.isnan(m.speed_mps) else m.speed_mps
        out.append(Row(m.index, m.attempt, p.amplitude_left_rad + p.amplitude_right_rad, p.phase_lag_cycles,
                       p.amplitude_gain, speed, m.voided, m.reason, m.sim_time_end.sec + m.sim_time_end.nanosec * 1e-9,
                       p.header.stamp.sec + p.header.stamp.nanosec * 1e-9))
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
    out.setdefault("sim_s", run_duration_s(rows))
    return out


def run_duration_s(rows: list[Row]) -> float:
    """The run's length in sim time [s]: from its first gait's send time to its last evaluation's end.

    Not the sim clock at the end: a run attached to a graph that ran before starts late on that
    clock (the first send time of an in-process run, or of a fresh lockstep graph, is 0).
    """
    if not rows:
        return 0.0
    sent = [r.sim_time_sent_s for r in rows if r.sim_time_sent_s is not None]
    return max(r.sim_time_end_s for r in rows) - (min(sent) if sent else 0.0)


def write_run_folder(folder: Path, rows: list[Row], summary_dict: dict) -> None:
    """summary.json, evaluations.json and the figure evaluations.png (:func:`~amphibot.media.run_plot.plot_run`)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "summary.json").write_text(json.dumps(summary_dict, indent=2) + "\n")
    (folder / "evaluations.json").write_text(json.dumps([asdict(r) for r in rows], indent=1) + "\n")
    plot_run(rows, folder / "evaluations.png", title=f"{summary_dict.get('optimizer', '')} on "
             f"{summary_dict.get('world', '')} at {summary_dict.get('frequency_hz', '')} Hz")
