"""`amphibot tune`: an optimizer's settings chosen on conditions the study never judges it on.

The reproduction (``amphibot reproduce``) and the comparison (``amphibot compare``) judge
the optimizers at the seed's two frequencies, 0.4 and 1.0 Hz. Settings tuned on those
conditions would be fitted to the exam. This command tunes on the same five experiments at
frequencies the studies never judge (``--frequencies``, default :data:`TUNING_FREQUENCIES_HZ`;
0.4 and 1.0 Hz are refused): simulated crawl on
flat ground and up and down the 15 deg slopes (``simulation`` protocol, ``sim`` preset), the
real-robot crawl (``online``) and swim (``swim``) on the ``real`` preset, each with the
seed's grid as its landscape (noise-free, never read by an optimizer: only by the score).

Each candidate (a set of the optimizer's settings, :data:`CANDIDATES` or ``--candidates``)
runs ``--runs`` times per tuning condition, run k from :func:`optimizer_node.space.start_point`
(run 0 the seed's start, run k > 0 drawn around it) with tracker-noise seed k, exactly as the
studies run. Per candidate: the median evaluations of its runs, and per condition the median
run's best as a fraction of the grid maximum. The chosen candidate keeps the median run at
>= 95 % of the grid maximum in every tuning condition (:data:`KEEP_FRACTION`) with the fewest
median evaluations (ties: the fewer median evaluations until the best so far reached 95 %, which tells
budget-bound optimizers apart, then the higher worst fraction). Written to ``<out>/tune.md`` and
``tune.json``; the folder resumes like the other studies'.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time
from pathlib import Path
from typing import Any

from amphibot.argtypes import bounded, numbers, optimizer_settings, settings_text
from amphibot.studies.compare import best_so_far, evals_to_reach
from amphibot.studies.conditions import FREQUENCIES_HZ
from amphibot.studies.reproduce import (
    DEFAULT_BUDGET,
    DEFAULT_NOISE_STD_M,
    Unit,
    add_cache_arguments,
    grid_units,
    with_cache,
)
from amphibot.studies.workers import add_worker_arguments, measure_study
from lab_core.gait import FREQUENCY_MAX_HZ
from optimizer_node.space import START_SPREAD

TUNING_FREQUENCIES_HZ: tuple[float, ...] = (0.7,)
"""The CPG frequencies the tuning runs at [Hz]: between the seed's 0.4 and 1.0 Hz, which judge the optimizers."""

TUNING_CONDITIONS: tuple[tuple[str, str, str], ...] = (
    ("flat", "simulation", "sim"),
    ("slope_up", "simulation", "sim"),
    ("slope_down", "simulation", "sim"),
    ("flat", "online", "real"),
    ("water", "swim", "real"),
)
"""(world, protocol, preset) of each tuning condition: the seed's five experiments, as the reproduction runs them."""

KEEP_FRACTION = 0.95
"""A candidate qualifies when its median run reaches this share of the grid maximum in every tuning condition."""

CANDIDATES: dict[str, tuple[dict[str, Any], ...]] = {
    "powell": (
        {"xtol": 0.07, "ftol": 0.02, "initial_step": 0.15, "adaptive_step": False},
        {"xtol": 0.1, "ftol": 0.05, "initial_step": 0.5, "adaptive_step": True},
        {"xtol": 0.15, "ftol": 0.05, "initial_step": 0.5, "adaptive_step": True},
        {"xtol": 0.15, "ftol": 0.1, "initial_step": 0.5, "adaptive_step": True},
        {"xtol": 0.2, "ftol": 0.05, "initial_step": 0.5, "adaptive_step": True},
        {"xtol": 0.25, "ftol": 0.05, "initial_step": 0.5, "adaptive_step": True},
        {"xtol": 0.12, "ftol": 0.1, "initial_step": 0.5, "adaptive_step": True},
        {"xtol": 0.15, "ftol": 0.2, "initial_step": 0.5, "adaptive_step": True},
        {"xtol": 0.18, "ftol": 0.1, "initial_step": 0.5, "adaptive_step": True},
        {"xtol": 0.18, "ftol": 0.2, "initial_step": 0.5, "adaptive_step": True},
    ),
    "kriging": ({"transform": "signed"}, {"transform": "clip"}, {"transform": "rank"}, {"transform": "symlog"},
                {"transform": "signed", "design_step": 0.2}, {"transform": "clip", "design_step": 0.2}),
    "bayes": ({"transform": "signed"}, {"transform": "clip"}, {"transform": "rank"}, {"transform": "symlog"},
              {"transform": "signed", "design_step": 0.2}, {"transform": "clip", "design_step": 0.2}),
}
"""The candidates tried by default, per optimizer (the first of each: the settings before tuning)."""


def candidate_list(optimizer: str, text: str | None) -> list[dict[str, Any]]:
    """``--candidates`` (``name=value,...;name=value,...``) or the optimizer's :data:`CANDIDATES`; each checked by
    building the optimizer (``ValueError`` naming the field and its range)."""
    if text is not None:
        return optimizer_settings("--candidates", optimizer, text)
    if optimizer not in CANDIDATES:
        raise ValueError(f"--optimizer {optimizer}: no default candidates; give --candidates "
                         f"(default candidates exist for {', '.join(CANDIDATES)})")
    return [dict(c) for c in CANDIDATES[optimizer]]


def _label(world: str, protocol: str, frequency_hz: float) -> str:
    return f"tune_{world}_{protocol}_{frequency_hz:g}Hz"


def labels(frequencies_hz: tuple[float, ...]) -> list[str]:
    """Every tuning condition's label at every tuning frequency, in table order."""
    return [_label(w, p, f) for f in frequencies_hz for w, p, _ in TUNING_CONDITIONS]


def tuning_frequencies(text: str) -> tuple[float, ...]:
    """``--frequencies``: comma-separated CPG frequencies [Hz], 0 < f <= the CPG's maximum, none the studies judge."""
    values = numbers("--frequencies", 0.0, FREQUENCY_MAX_HZ, " Hz", above_lo=True, symbol="F")(text)
    judged = [f for f in values if any(abs(f - j) < 1e-9 for j in FREQUENCIES_HZ)]
    if judged:
        raise argparse.ArgumentTypeError(f"--frequencies {text!r}: {', '.join(f'{f:g}' for f in judged)} Hz is "
                                         f"judged by the studies ({', '.join(f'{j:g}' for j in FREQUENCIES_HZ)} Hz); "
                                         "tune at other frequencies")
    return tuple(dict.fromkeys(values))


def plan(optimizer: str, candidates: list[dict[str, Any]], runs: int, budget: int, noise_std_m: float,
         start_spread: float, store_dir: Path,
         frequencies_hz: tuple[float, ...] = TUNING_FREQUENCIES_HZ) -> list[Unit]:
    """The grids of the tuning conditions at every tuning frequency and every candidate's runs, longest first."""
    units: list[Unit] = []
    for frequency_hz in frequencies_hz:
        for world, protocol, preset in TUNING_CONDITIONS:
            label = _label(world, protocol, frequency_hz)
            units += grid_units(label, world, frequency_hz, protocol, preset=preset)
            units += [Unit(label, world, frequency_hz, protocol, "run", optimizer=optimizer, run=k,
                           noise_std_m=noise_std_m, seed=k, budget=budget, store_dir=str(store_dir), preset=preset,
                           start_spread=start_spread, settings=tuple(c.items()))
                      for c in candidates for k in range(runs)]
    return sorted(units, key=lambda u: -u.cost)


def score(optimizer: str, candidates: list[dict[str, Any]], results: list[dict],
          frequencies_hz: tuple[float, ...] = TUNING_FREQUENCIES_HZ) -> dict[str, Any]:
    """Per candidate and tuning condition: median evaluations, median run's best / grid maximum, evaluations to 95 %
    (median); the chosen candidate (see the module docstring)."""
    grid_max: dict[str, float] = {}
    for r in results:
        if r["kind"] == "grid" and r["speed_mps"] is not None:
            grid_max[r["condition"]] = max(grid_max.get(r["condition"], -float("inf")), r["speed_mps"])
    rows = []
    for candidate in candidates:
        settings = [[k, v] for k, v in candidate.items()]
        mine = [r for r in results if r["kind"] == "run" and r.get("settings", []) == settings]
        per_condition = {}
        for label in labels(frequencies_hz):
            runs = [r for r in mine if r["condition"] == label]
            top = grid_max.get(label)
            if not runs or top is None or top <= 0:
                continue
            bests = [r["best"]["speed_mps"] if r["best"] else -float("inf") for r in runs]
            reached = [evals_to_reach(best_so_far(r["rows"]), KEEP_FRACTION * top) for r in runs]
            per_condition[label] = {
                "evals_to_95": [math.inf if n is None else n for n in reached],
                "grid_max_mps": top,
                "median_fraction": statistics.median(bests) / top,
                "median_evaluations": statistics.median(r["evaluations"] for r in runs),
                "reached_95": sum(n is not None for n in reached),
            }
        evaluations = [r["evaluations"] for r in mine]
        fractions = [c["median_fraction"] for c in per_condition.values()]
        to_95 = [n for c in per_condition.values() for n in c.pop("evals_to_95")]
        median_to_95 = statistics.median(to_95) if to_95 else math.inf
        rows.append({"settings": candidate, "text": settings_text(candidate), "runs": len(mine),
                     "median_evaluations": statistics.median(evaluations) if evaluations else None,
                     "median_evals_to_95": None if math.isinf(median_to_95) else median_to_95,
                     "worst_median_fraction": min(fractions) if fractions else None,
                     "qualifies": bool(fractions) and min(fractions) >= KEEP_FRACTION,
                     "conditions": per_condition})
    qualified = [r for r in rows if r["qualifies"]]
    # Evaluations used decide for an optimizer that stops itself (Powell); a budget-bound one (every run uses the
    # budget) is told apart by how soon it reached 95 %.
    chosen = min(qualified, key=lambda r: (r["median_evaluations"], _never_last(r["median_evals_to_95"]),
                                           -r["worst_median_fraction"]), default=None)
    return {"optimizer": optimizer, "frequencies_hz": list(frequencies_hz), "keep_fraction": KEEP_FRACTION,
            "candidates": rows, "chosen": None if chosen is None else chosen["settings"]}


def _never_last(n: float | None) -> float:
    return math.inf if n is None else n


def markdown(summary: dict[str, Any]) -> str:
    """The tuning table: one row per candidate, one column per tuning condition."""
    columns = labels(tuple(summary["frequencies_hz"]))
    head = ["candidate", "median evaluations", "median evaluations to 95 %",
            *[f"{lab[5:]}: best/grid, evals" for lab in columns], "qualifies"]
    at = " and ".join(f"{f:g}" for f in summary["frequencies_hz"])
    lines = [f"# Tuning {summary['optimizer']} at {at} Hz", "",
             f"Each candidate's runs on the tuning conditions (never judged: the studies run at 0.4 and 1.0 Hz); "
             f"qualifies = the median run reaches {summary['keep_fraction']:.0%} of the grid maximum everywhere. "
             f"Chosen: **{settings_text(summary['chosen']) if summary['chosen'] is not None else 'none qualifies'}**.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in summary["candidates"]:
        cells = []
        for lab in columns:
            c = row["conditions"].get(lab)
            cells.append("–" if c is None else f"{c['median_fraction']:.3f}, {c['median_evaluations']:g}")
        med = row["median_evaluations"]
        to_95 = row["median_evals_to_95"]
        lines.append(f"| {row['text']} | {'–' if med is None else format(med, 'g')} | "
                     f"{'not reached' if to_95 is None else format(to_95, 'g')} | " + " | ".join(cells)
                     + f" | {'yes' if row['qualifies'] else 'no'} |")
    return "\n".join(lines) + "\n"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``amphibot tune`` options."""
    p.add_argument("--optimizer", default="powell", help="the optimizer to tune (default powell)")
    p.add_argument("--candidates", default=None, metavar="NAME=V,...;...",
                   help="the settings to try, ';' between candidates (default: the optimizer's own list)")
    p.add_argument("--frequencies", type=tuning_frequencies, default=TUNING_FREQUENCIES_HZ, metavar="HZ,...",
                   help="CPG frequencies to tune at [Hz], any but the judged 0.4 and 1.0 (default "
                        + ",".join(f"{f:g}" for f in TUNING_FREQUENCIES_HZ) + ")")
    p.add_argument("--runs", type=bounded("--runs", 1, 100, integer=True), default=5,
                   help="runs per candidate and tuning condition, 1..100")
    p.add_argument("--budget", type=bounded("--budget", 1, 100, integer=True), default=DEFAULT_BUDGET,
                   help=f"max valid evaluations per run (default {DEFAULT_BUDGET})")
    p.add_argument("--noise", type=bounded("--noise", 0.0, 1.0, " m"), default=DEFAULT_NOISE_STD_M,
                   help="tracker noise per axis [m]")
    p.add_argument("--start-spread", type=bounded("--start-spread", 0.0, 0.5, " of each range"), default=START_SPREAD,
                   metavar="FRACTION", help=f"start points of runs k > 0 (default {START_SPREAD:g}, as the studies)")
    add_cache_arguments(p)
    add_worker_arguments(p)
    p.add_argument("--out", default="", help="output folder (default runs/tune-<time>-<optimizer>); resumes")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")


def run_tune(args: argparse.Namespace) -> int:
    """Run every candidate on the tuning conditions and write the table (see the module docstring)."""
    candidates = candidate_list(args.optimizer, args.candidates)
    out = Path(args.out or time.strftime(f"runs/tune-%Y%m%d-%H%M%S-{args.optimizer}"))
    units = with_cache(plan(args.optimizer, candidates, args.runs, args.budget, args.noise, args.start_spread,
                            out / "stores", args.frequencies), args)
    settings = {"--optimizer": args.optimizer, "--candidates": [settings_text(c) for c in candidates],
                "--frequencies": list(args.frequencies), "--runs": args.runs,
                "--budget": args.budget, "--noise": args.noise, "--start-spread": args.start_spread}
    jobs = args.jobs or os.cpu_count() or 1
    t0 = time.monotonic()
    results = measure_study(out, "tune", settings, units, jobs, args.scheduler, args.scheduler_timeout,
                            f"tune {args.optimizer}: {len(candidates)} candidates")
    summary = {**score(args.optimizer, candidates, results, args.frequencies), "runs": args.runs, "budget": args.budget,
               "wall_s": time.monotonic() - t0, "out": str(out.resolve())}
    (out / "tune.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "tune.md").write_text(markdown(summary))
    print(json.dumps(summary) if args.json else markdown(summary))
    return 0
