"""`amphibot compare`: the optimizers side by side on one world, frequency and protocol.

Each optimizer runs ``--seeds`` times through the in-process runner (run k: tracker-noise
seed and optimizer seed ``k``; run 0 from the seed's start point, run k > 0 from a point
drawn within ``--start-spread`` of it, the same point for every optimizer; with ``--warm-start``
the centre is the gait library's gait for the world interpolated from its other frequencies,
never one measured at ``--frequency``), in parallel
with the seed's grid on the same protocol (the landscape, noise-free), so every run is
scored against the grid maximum measured in the same command. The protocol is the one
the world has in the reproduction of the seed's study: ``simulation`` on flat ground
and on the slopes (from the start pose, a slide is a negative score, never voided) and
``swim`` in water. On flat ground ``--protocol online`` runs the real-robot crawl
instead; there an optimizer that explores the corners of the box (kriging's MSE step,
a GA's random individuals) can ask a gait that leaves the arena on every attempt, and
its run then fails after three voided attempts, as the driver does for any optimizer.

Per optimizer: evaluations until the best-so-far speed first reaches 95 % of the grid
maximum (median and quartiles over the seeds; a run that never reaches it counts as
never, and a median that is "never" is reported as not reached), the final best as a
fraction of the grid maximum, and the evaluations used. Written to
``<out>/compare.md``, ``compare.json``, ``runs.csv`` and ``best_so_far.png`` (median and
quartile band per optimizer). The folder resumes like ``amphibot reproduce``'s
(``amphibot.studies.study_folder``): run again with the same ``--out`` and settings, a stopped
comparison measures only its missing units.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import statistics
import time
from pathlib import Path

from amphibot.argtypes import add_preset_argument, bounded, frequency, refuse_amphibot_flags, run_robots_own
from amphibot.studies.floor import COST_KEYS, bare_step_costs, floor_words, study_costs
from amphibot.studies.reproduce import (
    DEFAULT_BUDGET,
    Unit,
    add_grid_arguments,
    add_study_arguments,
    cache_dir,
    grid_units,
    with_cache,
)
from amphibot.studies.study_folder import read_units
from amphibot.studies.workers import add_worker_arguments, measure_study
from lab_core.robots import DEFAULT_ROBOT, ROBOT_NAMES
from optimizer_node.interface import WarmStart, warm_start
from optimizer_node.library import GaitLibrary
from optimizer_node.optimizers import OPTIMIZER_NAMES
from optimizer_node.protocols import PROTOCOL_NAMES
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, START_SPREAD

DEFAULT_OPTIMIZERS = tuple(n for n in OPTIMIZER_NAMES if n != "grid")
"""Every optimizer but the grid itself."""

WORLD_PROTOCOLS = {"flat": "simulation", "slope_up": "simulation", "slope_down": "simulation", "water": "swim",
                   "ground_to_water": "swim"}
"""The protocol each world has in the seed's simulated study (``amphibot.studies.conditions``; swimming: the aquarium's)."""

TARGET_FRACTION = 0.95
"""Best-so-far must reach this share of the grid maximum."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``amphibot compare`` options."""
    p.add_argument("--world", choices=tuple(WORLD_PROTOCOLS), default="flat", help="the world: the robot's ground or water and its arena (README: Worlds)")
    add_preset_argument(p)
    p.add_argument("--frequency", type=frequency, default=1.0, help="CPG frequency [Hz]")
    p.add_argument("--optimizers", default=",".join(DEFAULT_OPTIMIZERS), help="comma-separated optimizer names")
    p.add_argument("--seeds", type=bounded("--seeds", 1, 100, integer=True), default=5,
                   help="runs per optimizer (noise and optimizer seeds 0..N-1), 1..100")
    add_study_arguments(p)
    p.add_argument("--protocol", choices=PROTOCOL_NAMES, default=None, help="override the world's protocol")
    add_worker_arguments(p)
    add_grid_arguments(p)
    p.add_argument("--out", default="", help="output folder (default: runs/compare-<time>-<world>); a comparison "
                   "stopped there resumes when run again with the same settings")
    p.add_argument("--warm-start", default=None, metavar="LIBRARY",
                   help="start every run from the gait library (a library .sqlite, a reproduce report folder or a run "
                        "folder): its gaits of this world and protocol at the other frequencies, interpolated to "
                        "--frequency; never a gait at --frequency itself (default: the seed's start point)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--robot", choices=ROBOT_NAMES, default=DEFAULT_ROBOT,
                   help="amphibot (default: the gait optimizers against the seed's grid) or hr18 (seed 002's ramp "
                        "experiment: the optimizers from p^(ini), against the best any of them found)")
    p.add_argument("--rebuild", default=None, metavar="DIR",
                   help="rewrite the tables and figure of an earlier comparison from DIR/units.jsonl (no simulation)")


def _optimizer_list(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    for n in names:
        if n not in OPTIMIZER_NAMES:
            raise ValueError(f"--optimizers: unknown optimizer {n!r}; allowed: {', '.join(OPTIMIZER_NAMES)}")
    if not names:
        raise ValueError("--optimizers: name at least one optimizer")
    return names


def library_start(path: Path, world: str, protocol: str, frequency_hz: float) -> WarmStart:
    """``--warm-start``: the start point from the gait library at ``path`` (a library file, a reproduce report or a run
    folder), from its gaits of ``world`` and ``protocol`` at other frequencies than ``frequency_hz``
    (:func:`optimizer_node.interface.warm_start`); ``ValueError`` naming the flag otherwise."""
    from amphibot.library import gaits_from_path

    try:
        if path.is_dir():
            gaits = gaits_from_path(path, None, "")
        else:
            with GaitLibrary(path, mode="r") as library:
                gaits = library.entries()
        return warm_start(gaits, world, protocol, frequency_hz, DEFAULT_LOWER, DEFAULT_UPPER)
    except ValueError as exc:
        raise ValueError(f"--warm-start {path}: {exc}") from None


def best_so_far(rows: list[dict]) -> list[float]:
    """Best valid speed [m/s] after each valid evaluation."""
    out: list[float] = []
    for r in rows:
        if not r["voided"]:
            out.append(r["speed_mps"] if not out else max(out[-1], r["speed_mps"]))
    return out


def evals_to_reach(curve: list[float], target_mps: float) -> int | None:
    """Evaluations until ``curve`` first reaches ``target_mps`` (1-based), None if it never does."""
    return next((i + 1 for i, v in enumerate(curve) if v >= target_mps), None)


def _quartiles(values: list[float]) -> tuple[float, float, float]:
    """Nearest-rank quartiles (no interpolation, so a "never" = inf stays inf instead of becoming nan)."""
    ranked = sorted(values)
    return tuple(ranked[max(0, math.ceil(p * len(ranked)) - 1)] for p in (0.25, 0.5, 0.75))


def summarize(optimizers: list[str], runs: list[dict], grid_max_mps: float | None) -> list[dict]:
    """Per optimizer: evaluations to 95 % of the grid maximum, final fraction, evaluations used."""
    out = []
    for name in optimizers:
        mine = sorted((r for r in runs if r["optimizer"] == name), key=lambda r: r["run"])
        curves = [best_so_far(r["rows"]) for r in mine]
        target = None if grid_max_mps is None else grid_max_mps - (1.0 - TARGET_FRACTION) * abs(grid_max_mps)
        reached = [None if target is None else evals_to_reach(c, target) for c in curves]
        # "never" sorts after every count: a median that is never means most runs never got there.
        ranks = [math.inf if n is None else float(n) for n in reached]
        q1, q2, q3 = _quartiles(ranks) if ranks else (math.inf,) * 3
        finals = [c[-1] / grid_max_mps for c in curves if c and grid_max_mps and grid_max_mps > 0]
        out.append({
            "name": name,
            "runs": len(mine),
            "evals_to_95_median": None if math.isinf(q2) else q2,
            "evals_to_95_quartiles": [None if math.isinf(q) else q for q in (q1, q3)],
            "evals_to_95": reached,
            "reached_95": sum(n is not None for n in reached),
            "final_fraction_median": statistics.median(finals) if finals else None,
            "final_best_mps": [c[-1] if c else None for c in curves],
            "evaluations_median": statistics.median([r["evaluations"] for r in mine]) if mine else None,
            "statuses": [r["status"] for r in mine],
        })
    return out


def run_compare(args: argparse.Namespace) -> int:
    """The comparison of ``--robot`` (each robot's own: ``ROBOT_COMPARISONS``); the AmphiBot comparison's own
    flags are refused for another robot."""
    refuse_amphibot_flags(args.robot, {"--world": args.world != "flat", "--protocol": bool(args.protocol),
                                       "--rebuild": bool(args.rebuild), "--scheduler": bool(args.scheduler),
                                       "--preset": args.preset != "sim",
                                       "--start-spread": args.start_spread != START_SPREAD,
                                       "--warm-start": bool(args.warm_start)}, "comparison")
    return run_robots_own(ROBOT_COMPARISONS, args)


ROBOT_COMPARISONS: dict[str, str] = {"amphibot": "amphibot.studies.compare:compare_amphibot",
                                     "hr18": "amphibot.studies.hr18_walk:compare_hr18"}
"""Each robot's comparison of the optimizers (``module:function``, imported when it runs)."""


def compare_amphibot(args: argparse.Namespace) -> int:
    """The optimizers side by side against the seed 000 grid in one world, several seeds each."""
    if args.rebuild:
        return _rebuild(Path(args.rebuild), args.json)
    optimizers = _optimizer_list(args.optimizers)
    args.budget = args.budget or DEFAULT_BUDGET
    protocol = args.protocol or WORLD_PROTOCOLS[args.world]
    jobs = args.jobs or os.cpu_count() or 1
    label = f"{args.world}_{args.frequency:g}"
    warm = None if args.warm_start is None else library_start(Path(args.warm_start), args.world, protocol,
                                                              args.frequency)
    center = SEED_START if warm is None else warm.point
    out = Path(args.out or time.strftime(f"runs/compare-%Y%m%d-%H%M%S-{label}"))
    stores = out / "stores"
    units = grid_units(label, args.world, args.frequency, protocol, args.grid_amplitudes, args.grid_phase_lags,
                       preset=args.preset) + [
        Unit(label, args.world, args.frequency, protocol, "run", optimizer=o, run=k, noise_std_m=args.noise, seed=k,
             budget=args.budget, store_dir=str(stores), preset=args.preset, start_spread=args.start_spread,
             start_center=center)
        for o in optimizers for k in range(args.seeds)]
    units = with_cache(sorted(units, key=lambda u: -u.cost), args)
    settings = {"--world": args.world, "--frequency": args.frequency, "--optimizers": ",".join(optimizers),
                "--seeds": args.seeds, "--budget": args.budget, "--noise": args.noise,
                "--start-spread": args.start_spread, "--protocol": protocol,
                "--grid-amplitudes": list(args.grid_amplitudes), "--grid-phase-lags": list(args.grid_phase_lags)}
    if args.preset != "sim":  # (a comparison folder from before presets has no such setting)
        settings["--preset"] = args.preset
    if warm is not None:  # (nor one from before warm starts)
        settings["--warm-start"] = {"library": str(Path(args.warm_start).resolve()), "start": list(center)}
    before = bare_step_costs(units)
    t0 = time.monotonic()
    measured: set[str] = set()
    results = measure_study(out, "compare", settings, units, jobs, args.scheduler, args.scheduler_timeout,
                            f"compare on {label} ({protocol})", measured)
    wall_s = time.monotonic() - t0
    meta = {"world": args.world, "frequency_hz": args.frequency, "preset": args.preset, "protocol": protocol, "seeds": args.seeds,
            "budget": args.budget, "noise_std_m": args.noise, "start_spread": args.start_spread, "wall_s": wall_s,
            **study_costs(units, results, jobs, wall_s, measured, before, cache_dir(args)),
            "grid_cells": sum(u.kind == "grid" for u in units),
            "start": {"point": list(center), "from": "seed" if warm is None else warm.describe()}}
    return _finish(out, optimizers, results, meta, args.json)


def _rebuild(folder: Path, as_json: bool) -> int:
    """The tables and figure of an earlier comparison, from the results it logged as they arrived."""
    log, previous = folder / "units.jsonl", folder / "compare.json"
    if log.is_file() and not previous.is_file() and (folder / "study.json").is_file():
        raise ValueError(f"--rebuild {folder}: the comparison there did not finish (no compare.json); run "
                         f"`amphibot compare --out {folder}` with its settings (study.json) to resume it")
    if not (log.is_file() and previous.is_file()):
        raise ValueError(f"--rebuild {folder}: units.jsonl and compare.json must both be there")
    results, _ = read_units(log)
    keys = ("world", "frequency_hz", "preset", "protocol", "seeds", "budget", "noise_std_m", "start_spread", "wall_s",
            "grid_cells", "start", *COST_KEYS)
    meta = {k: v for k, v in json.loads(previous.read_text()).items() if k in keys}
    optimizers = list(dict.fromkeys(r["optimizer"] for r in results if r["kind"] == "run"))
    return _finish(folder, optimizers, results, meta, as_json)


def _finish(out: Path, optimizers: list[str], results: list[dict], meta: dict, as_json: bool) -> int:
    cells = [r for r in results if r["kind"] == "grid" and r["speed_mps"] is not None]
    grid_best = max(cells, key=lambda r: r["speed_mps"]) if cells else None
    runs = [r for r in results if r["kind"] == "run"]
    grid_max = None if grid_best is None else grid_best["speed_mps"]
    summary = {**meta, "grid_best": grid_best, "optimizers": summarize(optimizers, runs, grid_max),
               "out": str(out.resolve())}
    _write(out, summary, runs)
    if as_json:
        print(json.dumps(summary, allow_nan=False))
    else:
        print(_markdown_table(summary))
        print(f"\n{len(results)} units in {summary['wall_s']:.0f} s wall{floor_words(summary)}; folder {out}")
    return 0


def _fmt(v, fmt: str) -> str:
    return "not reached" if v is None else format(v, fmt)


def _markdown_table(summary: dict) -> str:
    g = summary["grid_best"]
    head = (f"{summary['world']} at {summary['frequency_hz']:g} Hz, protocol {summary['protocol']}, "
            f"preset {summary.get('preset', 'sim')}, "
            f"{summary['seeds']} seeds, budget {summary['budget']}; grid maximum"
            + (f" ({summary['grid_cells']} cells) " if "grid_cells" in summary else " ")
            + ("none" if g is None else f"{g['speed_mps']:.3f} m/s at A = {g['amplitude_deg']:.0f} deg, "
               f"Phi = {g['phase_lag']:.2f}"))
    start = summary.get("start")
    if start is not None and start["from"] != "seed":
        head += f"; every run starts at the warm start {start['from']} (run k > 0 drawn around it)"
    lines = [head, "", "| optimizer | evaluations to 95 % (median) | quartiles | runs reaching 95 % | "
             "final best / grid max (median) | evaluations used (median) |", "|---|---|---|---|---|---|"]
    for o in summary["optimizers"]:
        q1, q3 = o["evals_to_95_quartiles"]
        lines.append(f"| {o['name']} | {_fmt(o['evals_to_95_median'], 'g')} | {_fmt(q1, 'g')}–{_fmt(q3, 'g')} | "
                     f"{o['reached_95']}/{o['runs']} | {_fmt(o['final_fraction_median'], '.3f')} | "
                     f"{_fmt(o['evaluations_median'], 'g')} |")
    return "\n".join(lines)


def _write(out: Path, summary: dict, runs: list[dict]) -> None:
    (out / "compare.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    (out / "compare.md").write_text("# Optimizers compared\n\n" + _markdown_table(summary)
                                    + "\n\n![best so far](best_so_far.png)\n")
    with open(out / "runs.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["optimizer", "run", "evaluation", "amplitude_deg", "phase_lag", "amplitude_gain", "speed_mps",
                    "voided", "best_so_far_mps"])
        for r in sorted(runs, key=lambda r: (r["optimizer"], r["run"])):
            best = -math.inf
            for k, e in enumerate(r["rows"]):
                if not e["voided"]:
                    best = max(best, e["speed_mps"])
                w.writerow([r["optimizer"], r["run"], k, math.degrees(e["amplitude_rad"]), e["phase_lag"],
                            e["amplitude_gain"], e["speed_mps"], e["voided"], best if math.isfinite(best) else ""])
    _plot(out / "best_so_far.png", summary, runs)


def _plot(path: Path, summary: dict, runs: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.ticker import MaxNLocator

    from amphibot.media.figures import legend_outside, speed_scale, wrapped

    grid_max = summary["grid_best"]["speed_mps"] if summary["grid_best"] else None
    fig, ax = plt.subplots(figsize=(8, 5.6), layout="constrained")
    shown: list[float] = []
    for k, o in enumerate(summary["optimizers"]):
        curves = [best_so_far(r["rows"]) for r in runs if r["optimizer"] == o["name"]]
        curves = [c for c in curves if c]
        if not curves:
            continue
        n = max(len(c) for c in curves)
        # A run that stopped early keeps its final best for the remaining evaluations.
        padded = np.array([c + [c[-1]] * (n - len(c)) for c in curves])
        q1, med, q3 = np.percentile(padded, [25, 50, 75], axis=0)
        x = np.arange(1, n + 1)
        ax.plot(x, med, color=f"C{k}", label=o["name"])
        ax.fill_between(x, q1, q3, color=f"C{k}", alpha=0.2)
        shown += [*q1, *q3]
    if grid_max is not None:
        ax.axhline(grid_max, color="k", ls="--", lw=0.8, label="grid maximum")
        ax.axhline(grid_max - (1 - TARGET_FRACTION) * abs(grid_max), color="k", ls=":", lw=0.8, label="95 %")
    # the first evaluations of a slope slide back far below the forward speeds: symlog, not squashed
    speed_scale(ax, shown + ([grid_max] if grid_max is not None else []), grid_max)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("evaluation")
    ax.set_ylabel("best speed so far [m/s]" + (" (symlog)" if ax.get_yscale() == "symlog" else ""))
    ax.set_title(wrapped(f"{summary['world']}, {summary['frequency_hz']:g} Hz, {summary['protocol']}: median and "
                         f"quartiles over {summary['seeds']} seeds", 70))
    legend_outside(ax, ncol=4)
    fig.savefig(path, dpi=100)
    plt.close(fig)
