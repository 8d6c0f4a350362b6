"""`amphibot sweep`: the seed's systematic grid through the in-process runner, in parallel processes.

Each cell is one evaluation in a fresh lab (robot at the start pose, tick 0), with
the same protocol and the same driver as an optimization run (voided attempts are
repeated after a reposition), so cell speeds compare with an optimizer's speeds.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

from amphibot.report import rows_from_store
from lab_core.robot import BODY_LENGTH_M
from optimizer_node.grid import SEED_AMPLITUDE_GAIN, SEED_AMPLITUDES_RAD, SEED_PHASE_LAGS
from sim_bridge.presets import load_preset
from sim_bridge.robot import RobotSpec

if TYPE_CHECKING:
    from amphibot.evaluation_cache import EvaluationCache

GRID_AMPLITUDES_DEG = tuple(round(math.degrees(a), 9) for a in SEED_AMPLITUDES_RAD)
GRID_PHASE_LAGS = SEED_PHASE_LAGS
GRID_GAIN = SEED_AMPLITUDE_GAIN


def evaluate_cell(world: str, frequency_hz: float, protocol: str | None, amplitude_deg: float,
                  phase_lag: float, gain: float = GRID_GAIN, spec: RobotSpec | None = None,
                  cache: EvaluationCache | None = None) -> dict:
    """Speed of one gait, evaluated in process (one-cell grid through the optimizer driver); ``spec``: the
    robot's parameters (a preset's; None: the ``sim`` preset's); ``cache``: the evaluation cache."""
    from amphibot.evaluation_cache import cell_key
    from amphibot.inprocess import optimize_inprocess
    from optimizer_node.campaign import Request
    from optimizer_node.store import RunStore
    from sim_bridge.mjcf import PHYSICS_DT_S

    request = Request(world=world, frequency_hz=frequency_hz, optimizer="grid", protocol=protocol,
                      extra_settings=(("amplitudes_rad", (math.radians(amplitude_deg),)),
                                      ("phase_lags", (phase_lag,)), ("amplitude_gain", gain)))
    key = None
    if cache is not None:  # one noise-free evaluation from a fresh lab: a pure function under any protocol
        key = cell_key(world=world, frequency_hz=frequency_hz, protocol=request.protocol_name,
                       gait=(amplitude_deg, phase_lag, gain), spec=spec or RobotSpec(), physics_dt_s=PHYSICS_DT_S)
        cell = cache.get_record(key)
        if cell is not None:
            return cell
    with tempfile.TemporaryDirectory() as tmp, RunStore(Path(tmp) / "cell.sqlite") as store:
        outcome = optimize_inprocess(store, request, spec=spec, cache=cache)
        rows = rows_from_store(store, outcome.driver.run_id)
    valid = [r for r in rows if not r.voided]
    speed = valid[0].speed_mps if valid else None
    cell = {"amplitude_deg": amplitude_deg, "phase_lag": phase_lag, "amplitude_gain": gain,
            "speed_mps": speed, "speed_blps": None if speed is None else speed / BODY_LENGTH_M,
            "voided": len(rows) - len(valid), "sim_s": outcome.sim_s}
    if cache is not None and key is not None:
        cache.put_record(key, cell)
    return cell


def run_sweep(args: argparse.Namespace) -> int:
    jobs = args.jobs or os.cpu_count() or 1
    cells = [(a, p) for a in GRID_AMPLITUDES_DEG for p in GRID_PHASE_LAGS]
    folder = Path(args.out) / time.strftime(f"sweep-%Y%m%d-%H%M%S-{args.world}-{args.frequency:g}Hz")
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    from rich.console import Console
    from rich.progress import Progress

    with Progress(console=Console(stderr=True)) as bar, ProcessPoolExecutor(jobs) as pool:
        task = bar.add_task(f"grid on {args.world}", total=len(cells))
        spec = load_preset(args.preset).spec
        futures = [pool.submit(evaluate_cell, args.world, args.frequency, args.protocol, a, p, spec=spec)
                   for a, p in cells]
        results = []
        for f in futures:
            results.append(f.result())
            bar.advance(task)
    with open(folder / "landscape.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(results[0]))
        w.writeheader()
        w.writerows(results)
    valid = [r for r in results if r["speed_mps"] is not None]
    best = max(valid, key=lambda r: r["speed_mps"]) if valid else None
    overlay = _overlay_rows(args.overlay) if args.overlay else []
    plot_landscape(results, folder / "heatmap.png", f"{args.world}, {args.frequency:g} Hz, α1 = {GRID_GAIN}, preset {args.preset}", overlay)
    out = {"world": args.world, "frequency_hz": args.frequency, "preset": args.preset, "cells": len(results), "best": best,
           "wall_s": time.monotonic() - t0, "jobs": jobs, "sweep_dir": str(folder.resolve())}
    (folder / "summary.json").write_text(json.dumps(out, indent=2) + "\n")
    if args.json:
        print(json.dumps(out))
    else:
        print(f"best cell: A = {best['amplitude_deg']:.0f} deg, Phi = {best['phase_lag']:.2f}: "
              f"{best['speed_mps']:.3f} m/s ({best['speed_blps']:.3f} BL/s); sweep folder {folder}")
    return 0


def _overlay_rows(run_dir: str) -> list[dict]:
    data = json.loads((Path(run_dir) / "evaluations.json").read_text())
    return [r for r in data if not r["voided"]]


def plot_landscape(results: list[dict], path: Path, title: str, overlay: list[dict]) -> None:
    """Heatmap of speed over (A, Phi) in the style of seed fig. 8, one run's evaluations on top."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from amphibot.media.figures import wrapped

    fig, ax = plt.subplots(figsize=(6.5, 5.4), layout="constrained")
    draw_landscape(fig, ax, results, [overlay] if overlay else [])
    ax.set_title(wrapped(title))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw_landscape(fig, ax, results: list[dict], overlays: list[list[dict]]) -> None:
    """Draw the grid's speeds over (A, Phi) as a heatmap on ``ax``, each overlaid run's valid evaluations on top.

    ``results``: grid cells (``amplitude_deg``, ``phase_lag``, ``speed_mps``); ``overlays``: runs, each a
    list of evaluations (``amplitude_rad``, ``phase_lag``, ``speed_mps``), each run (or group of identical runs)
    in a marker style of its own with its best as a star, the legend below the axes (amphibot.media.figures).
    """
    import numpy as np

    grid = np.full((len(GRID_PHASE_LAGS), len(GRID_AMPLITUDES_DEG)), np.nan)
    for r in results:
        if r["speed_mps"] is not None and r["amplitude_deg"] in GRID_AMPLITUDES_DEG and r["phase_lag"] in GRID_PHASE_LAGS:
            grid[GRID_PHASE_LAGS.index(r["phase_lag"]), GRID_AMPLITUDES_DEG.index(r["amplitude_deg"])] = r["speed_mps"]
    da, dp = 5.0, 0.125
    top = np.nanmax(grid) if np.isfinite(grid).any() else 1.0
    # Slides back (large negative speeds on a slope) would flatten the colours of the gaits
    # that move forward: the scale stops at -top and everything below shares its colour.
    low = max(np.nanmin(grid), -abs(top)) if np.isfinite(grid).any() else 0.0
    im = ax.imshow(grid, origin="lower", cmap="viridis", aspect="auto", vmin=low, vmax=top,
                   extent=(GRID_AMPLITUDES_DEG[0] - da, GRID_AMPLITUDES_DEG[-1] + da,
                           GRID_PHASE_LAGS[0] - dp, GRID_PHASE_LAGS[-1] + dp))
    fig.colorbar(im, ax=ax, label="grid speed [m/s] (α1 = 1)", extend="min" if np.nanmin(grid) < low else "neither")
    from amphibot.media.figures import legend_outside, path_key, run_groups, style

    def valid(run: list[dict]) -> list[dict]:
        return [r for r in run if not r.get("voided") and r["speed_mps"] is not None]

    # runs that evaluated the same gaits (a deterministic protocol) drawn once, named together
    groups = run_groups(overlays, key=path_key)
    single = len(overlays) == 1
    for k, (label, members) in enumerate(groups):
        run = valid(overlays[members[0]])
        if not run:
            continue
        look = {"color": "w", "marker": "o"} if single else style(k)
        a = [math.degrees(r["amplitude_rad"]) for r in run]
        p = [r["phase_lag"] for r in run]
        ax.plot(a, p, ls="-" if single else "none", lw=0.7, ms=5 if single else 4, markeredgecolor="k",
                markeredgewidth=0.3, label="optimizer evaluations" if single else label, **look)
        best = max(run, key=lambda r: r["speed_mps"])
        ax.plot(math.degrees(best["amplitude_rad"]), best["phase_lag"], "*", color="r" if single else look["color"],
                ms=13, markeredgecolor="k", markeredgewidth=0.5, ls="none",
                label="best" if single else ("best of each run" if k == 0 else None))
    # the whole search box (A 0..60 deg, Phi 0..1.5), with room for a marker on its edges
    ax.set_xlim(-4.0, GRID_AMPLITUDES_DEG[-1] + da + 1.0)
    ax.set_ylim(-0.1, GRID_PHASE_LAGS[-1] + dp + 0.04)
    if overlays:
        legend_outside(ax, ncol=2)
    ax.set_xlabel("A [deg]")
    ax.set_ylabel("Φ [cycles]")
