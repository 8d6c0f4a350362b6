"""`amphibot reproduce --robot hr18`: seed 002's experiment — HR18's walking generator optimized online.

The seed (sec. 4-6, Algorithm 1, fig. 9, table 2): the PC evaluates an initial design of
2d + 1 = 11 parameter sets around the expert's p^(ini) (each of the five parameters moved on
its own by +-10 % of its range), fits DACE kriging to every experiment so far and walks the
next set SQP picks on the model, "about 50 experiments" in all. One experiment is the speed
ramp from standing (110 mm growing by 5 mm every 2 steps to 240 mm, 54 steps; ``hr18.params``)
scored by the distance the robot covers until it stops or falls, read to +-5 cm; a set that
does not walk forward scores 0 (``hr18.experiment``). The robot is put back at the start line
between experiments: each experiment starts from the standing pose.

Here: the project's ``kriging`` optimizer (``optimizer_node.kriging``: Algorithm 1 with its
predictor step, the MSE step where the model is unsure; ask/tell) with table 2's box, p^(ini)
as the start and ``design_step`` 0.1; the experiments in one Python loop over the board and
the simulated robot (``hr18.experiment.run_ramp``, the in-process way of running the lab),
each logged as it ends (``units.jsonl``) so a killed study resumes: the optimizer is replayed
from the log and asks the same sets. The reading error of experiment i is drawn from
``numpy.random.default_rng(1000 * seed + i)``.

Besides the optimum, the report holds the seed's own two optima p^(max1), p^(max2) and p^(ini)
walked on the same ramp (held out: nothing is fitted to them), and the speed of each at a
constant step length (``constant_step_speed_mps``: 0.21 m strides, the seed's 30 cm/s).

Output (``--out DIR``): ``report.md`` (table 2 beside this emulator's optimum, the speeds),
``fig09_objective.png`` (the objective per experiment, the initial design marked, as seed
fig. 9), ``experiments.csv``, ``summary.json``, ``best_walk.png`` (the best walk every step,
side view) and ``best_walk.mp4``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import time
from pathlib import Path

import numpy as np

from amphibot.studies.study_folder import open_study

DEFAULT_BUDGET = 50
"""Experiments in all, the initial design's 11 included (the seed: "about 50")."""
DESIGN_STEP = 0.1
"""The initial design's move of each parameter, as a fraction of its range (the seed's +-10 %)."""
SEED_SPEED_MPS = 0.30
"""The seed's walking speed of its optimized gait at a constant step length (sec. 6.3: 30 cm/s)."""
HELD_OUT = ("initial", "candidate_1", "candidate_2")
"""The seed's own parameter sets walked beside the optimum: p^(ini), p^(max1), p^(max2) (table 2)."""
_VIDEO_FPS = 12.5
_VIDEO_SIZE = (480, 360)
_STRIP_SIZE = (1200, 400)


def experiment_seed(seed: int, index: int) -> int:
    """The reading error's seed of experiment ``index`` of a study seeded ``seed``."""
    return 1000 * seed + index


def held_out_sets() -> dict[str, tuple[float, ...]]:
    from hr18.params import CANDIDATE_1, CANDIDATE_2, INITIAL

    return dict(zip(HELD_OUT, (INITIAL, CANDIDATE_1, CANDIDATE_2), strict=True))


def _experiment(index: int, x: tuple[float, ...], seed: int) -> dict:
    from hr18.experiment import run_ramp
    from hr18.params import WalkParams

    t0 = time.monotonic()
    r = run_ramp(WalkParams.from_vector(x), seed=experiment_seed(seed, index))
    return {"wall_s": time.monotonic() - t0, "index": index, "parameters": list(x), "score_m": r.score_m, "distance_m": r.distance_m, "fell": r.fell,
            "steps_walked": r.steps_walked, "sim_time_s": r.sim_time_s, "lateral_drift_m": r.lateral_drift_m}


def _speed(x: tuple[float, ...]) -> dict:
    """Constant-step speed [m/s] of a parameter set, None (and ``fell``) when it does not keep walking."""
    from hr18.experiment import constant_step_speed_mps
    from hr18.params import WalkParams

    try:
        return {"constant_step_speed_mps": constant_step_speed_mps(WalkParams.from_vector(x)), "fell": False}
    except RuntimeError as exc:  # it fell: no steady speed
        return {"constant_step_speed_mps": None, "fell": True, "why": str(exc)}


def run_hr18(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from hr18.params import INITIAL, LOWER, PARAM_NAMES, UPPER
    from optimizer_node.optimizers import make_optimizer

    budget = args.budget or DEFAULT_BUDGET
    if budget < 2 * len(PARAM_NAMES) + 1:
        raise ValueError(f"--budget {budget}: at least {2 * len(PARAM_NAMES) + 1} for --robot hr18 "
                         "(the initial design alone is 2d + 1 experiments)")
    out = Path(args.out or time.strftime("runs/reproduce-hr18-%Y%m%d-%H%M%S"))
    settings = {"--robot": "hr18", "--budget": budget, "--seed": args.seed}
    keys = [f"experiment/{i}" for i in range(budget)] + [f"ramp/{k}" for k in HELD_OUT] + \
        [f"speed/{k}" for k in ("best", *HELD_OUT)]
    opt = make_optimizer("kriging", lower=LOWER, upper=UPPER, x0=INITIAL, design_step=DESIGN_STEP,
                         max_evaluations=budget, seed=args.seed)
    console = Console(stderr=True)
    t0 = time.monotonic()
    experiments: list[dict] = []
    with open_study(out, "reproduce", settings, keys) as study, \
            Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                     console=console) as bar:
        if study.resumed:
            console.print(f"resuming {out}: {study.resumed} units from its units.jsonl", markup=False, highlight=False)
        task = bar.add_task("HR18: Algorithm 1 on the speed ramp", total=budget)
        for i in range(budget):
            if opt.done:
                break
            x = tuple(float(v) for v in opt.ask())
            key = f"experiment/{i}"
            result = study.done.get(key)
            if result is not None and result["parameters"] != list(x):
                raise ValueError(f"{out}: experiment {i} in the log is {result['parameters']}, the replay asks "
                                 f"{list(x)}; pick another --out")
            if result is None:
                result = {"unit": key, **_experiment(i, x, args.seed)}
                study.record(result)
            opt.tell(x, result["score_m"])
            experiments.append(result)
            best_so_far = max(e["score_m"] for e in experiments)
            bar.update(task, advance=1, description=f"HR18 experiment {i + 1}: {result['score_m']:.2f} m "
                                                    f"(best {best_so_far:.2f} m)")
        best = max(experiments, key=lambda e: e["score_m"])  # the first of equal scores
        sets = {"best": tuple(best["parameters"]), **held_out_sets()}
        ramps, speeds = {}, {}
        for name in HELD_OUT:
            ramps[name] = _logged(study, f"ramp/{name}", lambda n=name: _experiment(budget + HELD_OUT.index(n), sets[n], args.seed))
        for name, x in sets.items():
            speeds[name] = _logged(study, f"speed/{name}", lambda x=x: _speed(x))
    summary = {
        "robot": "hr18", "seed_paper": "002", "budget": budget, "seed": args.seed,
        "parameter_names": list(PARAM_NAMES), "lower": list(LOWER), "upper": list(UPPER),
        "experiments": [{k: e[k] for k in ("index", "parameters", "score_m", "fell", "distance_m", "steps_walked",
                                           "lateral_drift_m")} for e in experiments],
        "best": {"index": best["index"], "parameters": best["parameters"], "score": best["score_m"],
                 "fell": best["fell"], "constant_step_speed_mps": speeds["best"]["constant_step_speed_mps"]},
        "held_out": {n: {"parameters": list(sets[n]), "score": ramps[n]["score_m"], "fell": ramps[n]["fell"],
                         "constant_step_speed_mps": speeds[n]["constant_step_speed_mps"]} for n in HELD_OUT},
        "ramp_plan_m": _ramp_plan_m(), "seed_speed_mps": SEED_SPEED_MPS,
        "experiments_wall_s": sum(e["wall_s"] for e in experiments),
        "out": str(out.resolve()),
    }
    summary["wall_s"] = time.monotonic() - t0
    _write(out, summary)
    if not args.no_video:
        _best_walk_media(out, sets["best"], args.seed, console)
    summary["wall_s"] = time.monotonic() - t0
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    if args.json:
        print(json.dumps(summary, allow_nan=False))
    else:
        b = summary["best"]
        v = b["constant_step_speed_mps"]
        print(f"best of {len(experiments)} experiments: #{b['index'] + 1} "
              + ", ".join(f"{n} {p:.3f}" for n, p in zip(PARAM_NAMES, b["parameters"], strict=True))
              + f": {b['score']:.2f} m on the ramp{' (fell)' if b['fell'] else ''}; "
              + ("fell at a constant step" if v is None else f"{v:.3f} m/s at a constant step (seed 0.30 m/s)")
              + f"; report {out / 'report.md'} ({summary['wall_s']:.0f} s)")
    return 0


def _logged(study, key: str, compute) -> dict:
    """The unit ``key`` from the study's log, else computed now and logged."""
    result = study.done.get(key)
    if result is None:
        result = {"unit": key, **compute()}
        study.record(result)
    return result


def _ramp_plan_m() -> float:
    """Forward travel the whole ramp plans [m]: half of every stride (the feet meet the hip at mid-step)."""
    from hr18.walking import ramp_step_lengths_m

    return float(sum(ramp_step_lengths_m()) / 2)


def _write(out: Path, s: dict) -> None:
    names, units = s["parameter_names"], ["1", "mm", "mm", "deg", "deg"]
    with open(out / "experiments.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["experiment", *names, "score_m", "fell", "distance_m", "steps_walked", "lateral_drift_m"])
        for e in s["experiments"]:
            w.writerow([e["index"] + 1, *e["parameters"], e["score_m"], e["fell"], e["distance_m"], e["steps_walked"],
                        e["lateral_drift_m"]])
    (out / "summary.json").write_text(json.dumps(s, indent=1, allow_nan=False) + "\n")
    _figure(out / "fig09_objective.png", s)
    b, h = s["best"], s["held_out"]

    def speed(v):
        return "fell" if v is None else f"{v:.3f}"

    def row(label, p, score="", fell="", v=""):
        return f"| {label} | " + " | ".join(f"{x:.3f}" for x in p) + f" | {score} | {fell} | {v} |"

    seed_rows = {"initial": "p^(ini): walks, not the whole ramp", "candidate_1": "p^(max1): the whole ramp",
                 "candidate_2": "p^(max2): the whole ramp"}
    lines = [
        "# Seed 002 reproduced: HR18's walking generator optimized online (kriging + SQP)", "",
        f"`amphibot reproduce --robot hr18`: {len(s['experiments'])} experiments (the first 11 the initial design "
        f"around p^(ini), +-10 % of each range), seed {s['seed']}; the experiments took {s['experiments_wall_s']:.0f} s of "
        "wall time (one after the other, as on the robot). One experiment: the "
        f"speed ramp from standing, 54 steps from 110 to 240 mm (its plan: {s['ramp_plan_m']:.2f} m forward); the "
        "score is the distance covered until the robot stops or falls, read to +-5 cm, 0 for a set that does not "
        "walk forward.", "",
        "## Table 2 beside this emulator", "",
        "| parameter set | " + " | ".join(f"{n} [{u}]" for n, u in zip(names, units, strict=True))
        + " | ramp score here [m] | fell here | constant-step speed here [m/s] |",
        "|---" * (len(names) + 4) + "|",
        row("p^(l) (lower bound)", s["lower"]), row("p^(u) (upper bound)", s["upper"]),
    ]
    for n in HELD_OUT:
        lines.append(row(f"seed {seed_rows[n]}", h[n]["parameters"], f"{h[n]['score']:.2f}",
                         "yes" if h[n]["fell"] else "no", speed(h[n]["constant_step_speed_mps"])))
    lines.append(row(f"**emulator optimum** (experiment {b['index'] + 1})", b["parameters"], f"{b['score']:.2f}",
                     "yes" if b["fell"] else "no", speed(b["constant_step_speed_mps"])))
    from hr18.params import RAMP_N_STEPS

    walked = sum(not e["fell"] and e["steps_walked"] == RAMP_N_STEPS for e in s["experiments"])
    lines += [
        "", f"The seed's optimized gait walks at {s['seed_speed_mps']:.2f} m/s at a constant step length (sec. 6.3); "
        f"here the optimum walks at {speed(b['constant_step_speed_mps'])} m/s (0.21 m strides, after the ramp's "
        f"acceleration). Of the {len(s['experiments'])} experiments, {walked} walked all {RAMP_N_STEPS} steps of the "
        f"ramp without falling, {sum(e['fell'] for e in s['experiments'])} fell.", "",
        "![objective per experiment](fig09_objective.png)", "",
        "The best walk, one snapshot per step (side view), and its video `best_walk.mp4`:", "",
        "![best walk](best_walk.png)", "",
    ]
    (out / "report.md").write_text("\n".join(lines))


def _figure(path: Path, s: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ex = s["experiments"]
    n = np.arange(1, len(ex) + 1)
    score = np.array([e["score_m"] for e in ex])
    fell = np.array([e["fell"] for e in ex])
    design = n <= 2 * len(s["parameter_names"]) + 1
    fig, ax = plt.subplots(figsize=(8, 4.6))
    ax.axhline(s["ramp_plan_m"], color="0.6", ls="--", lw=1, label=f"the whole ramp ({s['ramp_plan_m']:.2f} m)")
    ax.plot(n, np.maximum.accumulate(score), color="C2", lw=1.5, label="best so far")
    for mask, marker, label in ((design & ~fell, "s", "initial design"), (design & fell, "X", "initial design, fell"),
                                (~design & ~fell, "o", "kriging + SQP"), (~design & fell, "x", "kriging + SQP, fell")):
        if mask.any():
            ax.plot(n[mask], score[mask], marker, ls="none", color="C0" if marker in "sX" else "C1", label=label)
    ax.set_xlabel("experiment")
    ax.set_ylabel("objective: distance covered [m]")
    ax.set_xlim(0, len(ex) + 1)
    ax.set_ylim(0, max(s["ramp_plan_m"], float(score.max())) * 1.15)
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.set_title("HR18 on the speed ramp: objective per experiment (seed 002 fig. 9)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize=8, ncols=3, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _best_walk_media(out: Path, x: tuple[float, ...], seed: int, console) -> None:
    """The best set's ramp again, recorded: a side-view strip (one pose per step) and a follow-camera video."""
    from amphibot.media.video import write_walk_media
    from hr18.experiment import run_ramp
    from hr18.model import build_spec
    from hr18.params import TICKS_PER_STEP, WalkParams
    from lab_core.robot import CONTROL_PERIOD_S

    every = max(1, round(1.0 / (_VIDEO_FPS * CONTROL_PERIOD_S)))
    frames: list[tuple[float, np.ndarray]] = []

    def keep(sim) -> None:
        if sim.tick % every == 0:
            frames.append((sim.time_s, sim.data.qpos.copy()))

    run_ramp(WalkParams.from_vector(x), seed=seed, on_tick=keep)
    per_step = TICKS_PER_STEP * CONTROL_PERIOD_S  # one pose per step over steps 20-30 of the ramp (its steady part)
    write_walk_media(out / "best_walk.mp4", out / "best_walk.png", build_spec().to_xml(),
                     np.array([t for t, _ in frames]), np.array([q for _, q in frames]),
                     [0.3 + k * per_step for k in range(20, 31)], console=console, video_size=_VIDEO_SIZE,
                     strip_size=_STRIP_SIZE)


# --- amphibot compare --robot hr18 ---------------------------------------------------------------
COMPARE_TARGET_FRACTION = 0.95
"""A run "reaches" when its best score is this share of the best score any run of the comparison found
(the HR18 has no grid to be judged against)."""


def _compare_run(job: tuple[str, int, int]) -> dict:
    """One optimizer run on the ramp (a worker process): ``budget`` experiments from p^(ini), seeded ``seed``."""
    from hr18.params import INITIAL, LOWER, UPPER
    from optimizer_node.optimizers import SEEDED_OPTIMIZERS, make_optimizer

    name, seed, budget = job
    settings = {"lower": LOWER, "upper": UPPER, "x0": INITIAL, "max_evaluations": budget}
    if name in SEEDED_OPTIMIZERS:
        settings["seed"] = seed
    if name in ("kriging", "bayes"):
        settings["design_step"] = DESIGN_STEP
    opt = make_optimizer(name, **settings)
    rows = []
    for i in range(budget):
        if opt.done:
            break
        x = tuple(float(v) for v in opt.ask())
        r = _experiment(i, x, seed)
        opt.tell(x, r["score_m"])
        rows.append({k: r[k] for k in ("parameters", "score_m", "fell", "steps_walked")})
    return {"unit": f"run/{name}/{seed}", "optimizer": name, "seed": seed, "rows": rows}


def compare_hr18(args: argparse.Namespace) -> int:
    """``amphibot compare --robot hr18``: the optimizers on seed 002's experiment, ``--seeds`` runs each."""
    import statistics

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from amphibot.studies.compare import _optimizer_list
    from amphibot.studies.workers import Workers

    optimizers = [n for n in _optimizer_list(args.optimizers) if n != "grid"]
    budget = args.budget or DEFAULT_BUDGET
    out = Path(args.out or time.strftime("runs/compare-hr18-%Y%m%d-%H%M%S"))
    settings = {"--robot": "hr18", "--optimizers": ",".join(optimizers), "--seeds": args.seeds, "--budget": budget}
    jobs = [(o, k, budget) for o in optimizers for k in range(args.seeds)]
    console = Console(stderr=True)
    t0 = time.monotonic()
    with Workers(args.jobs or os.cpu_count() or 1, None) as workers, \
            open_study(out, "compare", settings, [f"run/{o}/{k}" for o, k, _ in jobs]) as study, \
            Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                     console=console) as bar:
        todo = [j for j in jobs if f"run/{j[0]}/{j[1]}" not in study.done]
        task = bar.add_task(f"HR18: {len(optimizers)} optimizers x {args.seeds} seeds, {budget} experiments each",
                            total=len(jobs), completed=len(jobs) - len(todo))
        for result in workers.as_completed(_compare_run, todo):
            study.record(result)
            bar.advance(task)
        runs = [study.done[f"run/{o}/{k}"] for o, k, _ in jobs]
    best_any = max(r["score_m"] for run in runs for r in run["rows"])
    target = COMPARE_TARGET_FRACTION * best_any
    summary_rows = []
    for name in optimizers:
        mine = [r for r in runs if r["optimizer"] == name]
        curves = [np.maximum.accumulate([r["score_m"] for r in run["rows"]]).tolist() for run in mine]
        reached = [next((i + 1 for i, v in enumerate(c) if v >= target), None) for c in curves]
        ranks = sorted(math.inf if n is None else n for n in reached)
        median = ranks[(len(ranks) - 1) // 2] if ranks else math.inf
        summary_rows.append({
            "name": name, "runs": len(mine), "final_best_median_m": statistics.median(c[-1] for c in curves),
            "final_best_m": [c[-1] for c in curves], "evals_to_95_median": None if math.isinf(median) else median,
            "reached_95": sum(n is not None for n in reached),
            "falls_median": statistics.median(sum(r["fell"] for r in run["rows"]) for run in mine)})
    summary = {"robot": "hr18", "budget": budget, "seeds": args.seeds, "best_any_m": best_any, "target_m": target,
               "optimizers": summary_rows, "wall_s": time.monotonic() - t0, "out": str(out.resolve())}
    (out / "compare.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    table = ["| optimizer | final best, median [m] | experiments to 95 % of the best found (median) | runs reaching it "
             "| falls per run (median) |", "|---|---|---|---|---|"]
    table += [f"| {o['name']} | {o['final_best_median_m']:.2f} | "
              f"{'not reached' if o['evals_to_95_median'] is None else o['evals_to_95_median']} | "
              f"{o['reached_95']}/{o['runs']} | {o['falls_median']:g} |" for o in summary_rows]
    head = (f"# Optimizers compared on seed 002's experiment (HR18, the speed ramp)\n\n{args.seeds} seeds x {budget} "
            f"experiments from p^(ini); the best score any run found: {best_any:.2f} m (95 %: {target:.2f} m).\n\n")
    (out / "compare.md").write_text(head + "\n".join(table) + "\n\n![best so far](best_so_far.png)\n")
    _compare_figure(out / "best_so_far.png", optimizers, runs, target)
    if args.json:
        print(json.dumps(summary, allow_nan=False))
    else:
        print("\n".join(table))
        print(f"\n{len(jobs)} runs in {summary['wall_s']:.0f} s wall; folder {out}")
    return 0


def _compare_figure(path: Path, optimizers: list[str], runs: list[dict], target: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.6))
    for k, name in enumerate(optimizers):
        curves = [np.maximum.accumulate([r["score_m"] for r in run["rows"]]) for run in runs if run["optimizer"] == name]
        n = min(len(c) for c in curves)
        stack = np.array([c[:n] for c in curves])
        x = np.arange(1, n + 1)
        ax.plot(x, np.median(stack, axis=0), color=f"C{k}", label=f"{name} (median of {len(curves)})")
        ax.fill_between(x, np.percentile(stack, 25, axis=0), np.percentile(stack, 75, axis=0), color=f"C{k}",
                        alpha=0.15, lw=0)
    ax.axhline(target, color="0.5", ls=":", lw=1, label="95 % of the best found")
    ax.set_xlabel("experiment")
    ax.set_ylabel("best distance so far [m]")
    ax.set_ylim(bottom=0)
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.set_title("HR18 on the speed ramp: best so far per optimizer (median, quartiles)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize=8, ncols=3, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
