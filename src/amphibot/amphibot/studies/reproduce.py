"""`amphibot reproduce`: seed 000's whole study (sec. VII) in one command, with a report beside the seed.

For each condition (``amphibot.studies.conditions``): the seed's grid (A 10..60 deg x Phi
0.25..1.5 at alpha_1 = 1, each cell a fresh lab, noise-free: the landscape) and
``--runs`` Powell runs: run 0 from the seed's start point (30 deg, 0.75, 0.5), run k > 0 from
a point drawn within ``--start-spread`` (default 10 %) of each range around it, each with
its own seed of the tracker's measurement noise (run k uses seed ``--seed + k`` for both).
The simulated conditions' physics is deterministic after the full reset, so runs from one
start point differ only by the noise; in sim_down_0.4 they were one run five times.

Noise model: the tracker reports the head LED with independent Gaussian errors of
``--noise`` [m] standard deviation per axis and frame (default 0.01 m, about one
camera pixel on the 10 m arena: 800 px over 10 m is 1.25 cm/px). A speed is the
displacement between two frames over the window, so its error is about
sqrt(2) * noise / window (0.7 mm/s over 20 s, 1.4 mm/s over 10 s); on top of it
the online protocol carries each gait's start from the previous one (no reset),
which the seed's real-robot runs had too.

Work units (grid cells, Powell runs) run in a process pool over the local cores
(``--jobs``), or on a Dask distributed cluster (``--scheduler tcp://HOST:PORT``, or
``local`` for a LocalCluster on this machine). ``--mode lockstep`` runs the Powell runs
through the four-node lockstep graph instead of the in-process runner (one graph after
the other; same numbers bit for bit); the grid cells stay in process (the Optimize
action has no goal for a single cell). Every Powell run's store is kept in
``<report>/stores/`` and every unit's result in ``<report>/units.jsonl`` as it arrives
(``amphibot.studies.study_folder``): a study stopped by a crash or a kill resumes when the
same command runs again with the same ``--out``, measuring only the units that have no
line yet. A Powell run that was under way when the study stopped starts again from
scratch (its store is deleted first); its numbers do not depend on that, the noise and
the optimizer being seeded. Pool workers die with the command (:func:`amphibot.children.die_with_parent`).
A Dask scheduler is reached first (``--scheduler-timeout``, 10 s), before anything is
written to ``--out``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import time
from dataclasses import asdict, dataclass, replace
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from amphibot.argtypes import (
    bounded,
    numbers,
    optimizer_settings,
    preset_name,
    refuse_amphibot_flags,
    run_robots_own,
    seed,
)
from amphibot.studies.conditions import CONDITIONS, get_conditions
from amphibot.studies.floor import COST_KEYS, bare_step_costs, floor_words, study_costs
from amphibot.studies.study_folder import read_units
from amphibot.studies.sweep import GRID_AMPLITUDES_DEG, GRID_PHASE_LAGS
from amphibot.studies.workers import add_worker_arguments, open_workers_and_study
from lab_core.robots import DEFAULT_ROBOT, ROBOT_NAMES
from optimizer_node.campaign import MAX_BUDGET
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER, SEED_START, START_SPREAD
from sim_bridge.presets import load_preset
from sim_bridge.robot import RobotSpec

if TYPE_CHECKING:
    from amphibot.evaluation_cache import EvaluationCache

DEFAULT_NOISE_STD_M = 0.01
"""Default tracker noise per axis [m] (see the module docstring)."""

DEFAULT_BUDGET = 40
"""Powell's evaluation budget per run (the issue's bound; the seed used 9 to 37)."""


@dataclass(frozen=True)
class Unit:
    """One piece of work: a grid cell or an optimization run (picklable: plain fields only).

    ``label`` groups the units of one condition (its name) or of one comparison.
    """

    label: str
    world: str
    frequency_hz: float
    protocol: str
    kind: str
    """``grid`` or ``run``."""
    optimizer: str = "powell"
    run: int = 0
    amplitude_deg: float = 0.0
    phase_lag: float = 0.0
    noise_std_m: float = 0.0
    seed: int = 0
    budget: int = DEFAULT_BUDGET
    store_dir: str = ""
    mode: str = "inprocess"
    preset: str = "sim"
    """The robot preset (sim_bridge.presets) its physics runs on."""
    start_spread: float = 0.0
    """A run's start point: run 0 at the seed's, run k > 0 drawn within +/- this fraction of each range around it
    (``optimizer_node.space.start_point`` with ``seed``)."""
    settings: tuple[tuple[str, Any], ...] = ()
    """Optimizer settings over its defaults, as (name, value) pairs (e.g. ``amphibot tune``'s candidates)."""
    cache_dir: str | None = None
    """The evaluation cache's directory (``amphibot.evaluation_cache``), None: none. Not in :attr:`key`: the cache
    changes no number."""
    start_center: tuple[float, ...] = SEED_START
    """The point run 0 starts at and the others are drawn around (A rad, Phi, alpha_1): the seed's, or a warm start
    from the gait library (``amphibot compare --warm-start``)."""

    @property
    def key(self) -> str:
        """The unit's name in ``units.jsonl``: unique within a study, independent of the folder."""
        if self.kind == "grid":
            return f"{self.label}/grid/{self.amplitude_deg!r}/{self.phase_lag!r}"
        tuned = "".join(f"/{name}={value!r}" for name, value in self.settings)
        warm = "" if self.start_center == SEED_START else "/from=" + ",".join(f"{c!r}" for c in self.start_center)
        return f"{self.label}/{self.optimizer}{tuned}{warm}/run{self.run}"

    @property
    def cost(self) -> float:
        """Rough sim seconds, to start the longest units first."""
        per_eval = {"simulation": 30.0, "online": 13.0, "reset": 30.0, "swim": 10.0}[self.protocol]
        return per_eval * (30 if self.kind == "run" else 1)


def run_unit(unit: Unit) -> dict:
    """Carry out one unit and return its result as plain data (see :func:`_grid_cell`, :func:`_run`)."""
    t0 = time.monotonic()
    out = _grid_cell(unit) if unit.kind == "grid" else _run(unit)
    out["wall_s"] = time.monotonic() - t0
    out["unit"] = unit.key
    return out


def _grid_cell(unit: Unit) -> dict:
    from amphibot.studies.sweep import evaluate_cell

    cache = unit_cache(unit)
    before = 0 if cache is None else cache.stats.hits
    cell = evaluate_cell(unit.world, unit.frequency_hz, unit.protocol, unit.amplitude_deg, unit.phase_lag,
                         spec=preset_spec(unit.preset), cache=cache)
    return {"condition": unit.label, "kind": "grid", "preset": unit.preset, **cell,
            "replayed": 0 if cache is None else cache.stats.hits - before}


def unit_cache(unit: Unit) -> EvaluationCache | None:
    """This process's evaluation cache of ``unit.cache_dir`` (None: no cache)."""
    from amphibot.evaluation_cache import shared_cache

    return None if unit.cache_dir is None else shared_cache(unit.cache_dir)


@cache
def preset_spec(name: str) -> RobotSpec:
    """The robot parameters of preset ``name``, loaded once per process."""
    return load_preset(name).spec


def _run(unit: Unit) -> dict:
    from amphibot.report import rows_from_store, summary
    from optimizer_node.campaign import Request
    from optimizer_node.driver import resume_optimizer
    from optimizer_node.optimizers import ITERATING_OPTIMIZERS, SEEDED_OPTIMIZERS, STARTED_OPTIMIZERS
    from optimizer_node.space import start_point
    from optimizer_node.store import RunStore

    tuned = "".join(f"-{name}-{value}" for name, value in unit.settings)
    run_id = f"{unit.label}-{unit.optimizer}{tuned}-run{unit.run}"
    # The optimizer's own randomness (where it has any) is seeded like the tracker's noise.
    extra = (("seed", unit.seed),) if unit.optimizer in SEEDED_OPTIMIZERS else ()
    start = start_point(unit.run, unit.seed, unit.start_spread, unit.start_center)
    request = Request(world=unit.world, frequency_hz=unit.frequency_hz, optimizer=unit.optimizer,
                      protocol=unit.protocol, budget=unit.budget, run_id=run_id, start=start,
                      extra_settings=extra + unit.settings)
    store_path = Path(unit.store_dir) / f"{run_id}.sqlite"
    for stale in store_path.parent.glob(store_path.name + "*"):
        stale.unlink()  # a run cut short by a kill starts again: same seeds, same numbers
    # Only Powell counts iterations (the seed reports them); the in-process run's optimizer is read as it ended,
    # the graph's is replayed from its store (a replay refits a surrogate: never for an optimizer without them).
    iterations: int | None = None
    replayed = 0
    if unit.mode == "lockstep":
        from amphibot.optimize import optimize_graph

        optimize_graph(request, mode="lockstep", tracker="head", noise_std_m=unit.noise_std_m, seed=unit.seed,
                       store_path=store_path, log_dir=store_path.parent / f"{run_id}-logs", preset=unit.preset)
    else:
        from amphibot.inprocess import optimize_inprocess

        cache = unit_cache(unit)
        before = 0 if cache is None else cache.stats.hits
        with RunStore(store_path) as store:
            outcome = optimize_inprocess(store, request, noise_std_m=unit.noise_std_m, seed=unit.seed,
                                         spec=preset_spec(unit.preset), cache=cache)
        iterations = getattr(outcome.driver.optimizer, "iterations", None)
        replayed = 0 if cache is None else cache.stats.hits - before
    with RunStore(store_path) as store:
        info = store.run(run_id)
        rows = rows_from_store(store, run_id)
        if unit.mode == "lockstep" and unit.optimizer in ITERATING_OPTIMIZERS:
            iterations = resume_optimizer(store, run_id).iterations  # type: ignore[attr-defined]
    out = summary(rows, status=info.status.name, message=info.message)
    return {"condition": unit.label, "kind": "run", "preset": unit.preset, "optimizer": unit.optimizer, "run": unit.run,
            "seed": unit.seed,
            "noise_std_m": unit.noise_std_m, "status": out["status"], "message": out["message"],
            "best": out["best"], "evaluations": out["evaluations"], "voided": out["voided"],
            "iterations": iterations, "sim_s": out["sim_s"], "store": str(store_path.resolve()),
            "start": list(start) if unit.optimizer in STARTED_OPTIMIZERS else None,
            "settings": [[name, value] for name, value in unit.settings], "replayed": replayed,
            "rows": [asdict(r) for r in rows]}


def grid_units(label: str, world: str, frequency_hz: float, protocol: str,
               amplitudes_deg: tuple[float, ...] = GRID_AMPLITUDES_DEG,
               phase_lags: tuple[float, ...] = GRID_PHASE_LAGS, preset: str = "sim") -> list[Unit]:
    """The seed's grid (or the given cells) of one world, frequency and protocol, on robot ``preset``."""
    return [Unit(label, world, frequency_hz, protocol, "grid", amplitude_deg=a, phase_lag=p, preset=preset)
            for a in amplitudes_deg for p in phase_lags]


def plan(conditions: list, runs: int, noise_std_m: float, seed: int, budget: int, store_dir: Path,
         amplitudes_deg: tuple[float, ...] = GRID_AMPLITUDES_DEG,
         phase_lags: tuple[float, ...] = GRID_PHASE_LAGS, preset: str | None = None,
         start_spread: float = 0.0, powell: tuple[tuple[str, Any], ...] = ()) -> list[Unit]:
    """Every unit of the study, longest first (so the pool's last units are short); each condition on its own
    preset (:attr:`Condition.preset`) unless ``preset`` names one for all; ``powell``: Powell's settings over its
    defaults, as (name, value) pairs."""
    units = []
    for c in conditions:
        on = preset or c.preset
        units += [Unit(c.name, c.world, c.frequency_hz, c.protocol, "run", run=k, noise_std_m=noise_std_m,
                       seed=seed + k, budget=budget, store_dir=str(store_dir), preset=on, start_spread=start_spread,
                       settings=powell)
                  for k in range(runs)]
        units += grid_units(c.name, c.world, c.frequency_hz, c.protocol, amplitudes_deg, phase_lags, on)
    return sorted(units, key=lambda u: -u.cost)


def add_cache_arguments(p: argparse.ArgumentParser) -> None:
    """--cache DIR and --no-cache (``amphibot reproduce``, ``compare``, ``tune``)."""
    from amphibot.evaluation_cache import CACHE_DIR_ENV, DEFAULT_CACHE_DIR, default_cache_dir

    p.add_argument("--cache", default=default_cache_dir(), metavar="DIR",
                   help="the evaluation cache: full-reset (simulation protocol) evaluations and grid cells computed "
                        "once, replayed with the same numbers bit for bit, shared between commands (default "
                        f"${CACHE_DIR_ENV} or {DEFAULT_CACHE_DIR})")
    p.add_argument("--no-cache", action="store_true", help="compute every evaluation (no cache read or written)")


def cache_dir(args: argparse.Namespace) -> str | None:
    """The evaluation cache's directory of ``--cache`` / ``--no-cache`` (None: no cache), absolute."""
    return None if args.no_cache else str(Path(args.cache).resolve())


def with_cache(units: list[Unit], args: argparse.Namespace) -> list[Unit]:
    """``units`` with the evaluation cache of ``--cache`` / ``--no-cache`` (its directory checked first)."""
    from amphibot.evaluation_cache import claim_directory

    directory = cache_dir(args)
    if directory is None:
        return units
    claim_directory(Path(directory))
    return [replace(u, cache_dir=directory) for u in units]


def add_study_arguments(p: argparse.ArgumentParser) -> None:
    """--budget, --noise, --start-spread and the cache (``amphibot reproduce`` and ``compare``)."""
    add_cache_arguments(p)
    p.add_argument("--budget", type=bounded("--budget", 1, MAX_BUDGET, integer=True), default=None,
                   help=f"max valid evaluations per run (1..{MAX_BUDGET}; default {DEFAULT_BUDGET}; "
                        "reproduce --robot hr18: experiments in all, default 50)")
    p.add_argument("--noise", type=bounded("--noise", 0.0, 1.0, " m"), default=DEFAULT_NOISE_STD_M,
                   help="tracker noise per axis [m]")
    p.add_argument("--start-spread", type=bounded("--start-spread", 0.0, 0.5, " of each range"), default=START_SPREAD,
                   metavar="FRACTION",
                   help="run 0 starts at the seed's point (30 deg, 0.75, 0.5), run k > 0 at a point drawn within "
                        f"+/- this fraction of each parameter's range around it (default {START_SPREAD:g}; 0: every "
                        "run from the seed's point)")


def add_grid_arguments(p: argparse.ArgumentParser) -> None:
    """--grid-amplitudes and --grid-phase-lags: the grid's cells, inside the search box (``reproduce``, ``compare``)."""
    # Rounded: the box is in rad, and degrees(radians(60)) is 59.99999999999999.
    a_lo, a_hi = (round(math.degrees(v), 9) for v in (DEFAULT_LOWER[0], DEFAULT_UPPER[0]))
    p.add_argument("--grid-amplitudes", type=numbers("--grid-amplitudes", a_lo, a_hi, " deg"),
                   default=GRID_AMPLITUDES_DEG, metavar="DEG,...",
                   help="grid amplitudes [deg] (default: the seed's 10..60)")
    p.add_argument("--grid-phase-lags", type=numbers("--grid-phase-lags", DEFAULT_LOWER[1], DEFAULT_UPPER[1], " cycles"),
                   default=GRID_PHASE_LAGS, metavar="PHI,...",
                   help="grid total phase lags [cycles] (default: the seed's 0.25..1.5)")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``amphibot reproduce`` options."""
    p.add_argument("--list", action="store_true", help="list the conditions and exit")
    p.add_argument("--conditions", default="", help="comma-separated condition names (default: all ten)")
    p.add_argument("--runs", type=bounded("--runs", 1, 100, integer=True), default=5,
                   help="Powell runs per condition (differing by start point and noise seed), 1..100")
    add_study_arguments(p)
    p.add_argument("--seed", type=seed, default=0,
                   help="noise seed of run 0 (run k: seed + k)")
    add_worker_arguments(p)
    p.add_argument("--powell", default=None, metavar="NAME=V,...",
                   help="Powell's settings over its defaults, e.g. transform=symlog,ftol=0.005 (default: the defaults, "
                        "amphibot tune's choice at 0.7 Hz)")
    p.add_argument("--mode", choices=("inprocess", "lockstep"), default="inprocess",
                   help="lockstep: the Powell runs go through the four-node lockstep graph")
    p.add_argument("--preset", type=preset_name, default=None,
                   help="robot preset for every condition (default: sim for the simulated conditions, real for the "
                        "real-robot ones)")
    add_grid_arguments(p)
    p.add_argument("--out", default="", help="report folder (default: runs/reproduce-<time>); a study stopped "
                   "there resumes when run again with the same settings")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--rebuild", default=None, metavar="DIR",
                   help="rewrite the report of an earlier study from its DIR/units.jsonl (no simulation)")
    p.add_argument("--readme", default=None, metavar="README.md",
                   help="also rewrite the measured block of this README (between its reproduce markers)")
    p.add_argument("--robot", choices=ROBOT_NAMES, default=DEFAULT_ROBOT,
                   help="whose study: amphibot (seed 000, the ten conditions; default), hr18 (seed 002: Algorithm 1 "
                        "on the speed ramp, --budget 50 by default) or nao (seed 001: the GA on the trajectory gait)")
    p.add_argument("--no-video", action="store_true", help="--robot hr18: skip the best walk's video and strip")
    p.add_argument("--population", type=bounded("--population", 2, 10_000, integer=True), default=None,
                   help="--robot nao: the GA's population (default 24; the thesis' 1500)")
    p.add_argument("--generations", type=bounded("--generations", 1, 1000, integer=True), default=None,
                   help="--robot nao: the GA's generations (default 10; the thesis' 45)")
    from amphibot.studies.nao_oscillators import add_nao_arguments

    add_nao_arguments(p)




def run_reproduce(args: argparse.Namespace) -> int:
    """The study of ``--robot`` (each robot's own: ``ROBOT_STUDIES``); the AmphiBot study's own flags are
    refused for another robot (``--scheduler`` also runs the NAO's walks on Dask)."""
    refuse_amphibot_flags(args.robot, {"--conditions": bool(args.conditions), "--preset": bool(args.preset),
                                       "--rebuild": bool(args.rebuild), "--readme": bool(args.readme),
                                       "--scheduler": bool(args.scheduler) and args.robot != "nao", "--list": args.list,
                                       "--mode": args.mode != "inprocess", "--powell": bool(args.powell),
                                       "--start-spread": args.start_spread != START_SPREAD}, "study")
    return run_robots_own(ROBOT_STUDIES, args)


ROBOT_STUDIES: dict[str, str] = {"amphibot": "amphibot.studies.reproduce:run_seed000",
                                 "hr18": "amphibot.studies.hr18_walk:run_hr18",
                                 "nao": "amphibot.studies.nao_walk:run_nao"}
"""Each robot's reproduction of its seed (``module:function``, imported when it runs)."""


def powell_settings(text: str) -> tuple[tuple[str, Any], ...]:
    """``--powell``: one set of Powell's settings (``name=value,...``), checked by building the optimizer."""
    found = optimizer_settings("--powell", "powell", text)
    if len(found) != 1:
        raise ValueError(f"--powell {text!r}: one set of settings (name=value,...), not {len(found)}")
    return tuple(found[0].items())


def run_seed000(args: argparse.Namespace) -> int:
    """Seed 000's whole study: the ten conditions' grids and Powell runs, the report beside the seed."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from amphibot.studies.reproduce_report import split_readme, write_report

    args.budget = args.budget or DEFAULT_BUDGET

    if args.list:
        for c in CONDITIONS.values():
            print(f"{c.name:14s} world={c.world:10s} {c.frequency_hz:.1f} Hz protocol={c.protocol:10s} "
                  f"seed fig. {c.seed_figure}: {c.description}")
        return 0
    conditions = get_conditions(args.conditions)
    if args.readme:
        split_readme(Path(args.readme))  # fail now, not after the study
    if args.rebuild:
        return _rebuild(Path(args.rebuild), conditions, args.readme, args.json)
    jobs = args.jobs or os.cpu_count() or 1
    out = Path(args.out or time.strftime("runs/reproduce-%Y%m%d-%H%M%S"))
    store_dir = out / "stores"
    powell = () if args.powell is None else powell_settings(args.powell)
    powell_pairs = [[name, value] for name, value in powell]  # as JSON keeps them
    units = plan(conditions, args.runs, args.noise, args.seed, args.budget, store_dir,
                 args.grid_amplitudes, args.grid_phase_lags, args.preset, args.start_spread, powell)
    units = with_cache(units, args)
    # What decides the study's units and numbers, by flag (study.json: a resume must match it).
    settings = {"--conditions": ",".join(c.name for c in conditions), "--runs": args.runs, "--budget": args.budget,
                "--noise": args.noise, "--start-spread": args.start_spread, "--seed": args.seed, "--mode": args.mode,
                "--grid-amplitudes": list(args.grid_amplitudes), "--grid-phase-lags": list(args.grid_phase_lags)}
    if args.preset:  # (a study folder from before presets has no such setting)
        settings["--preset"] = args.preset
    if powell:  # (nor one from before --powell)
        settings["--powell"] = powell_pairs
    before = bare_step_costs(units)
    t0 = time.monotonic()
    console = Console(stderr=True)
    with open_workers_and_study(out, "reproduce", settings, units, jobs, args.scheduler, args.scheduler_timeout,
                                console) as (workers, study, todo):
        store_dir.mkdir(exist_ok=True)
        pooled = [u for u in todo if u.kind == "grid" or args.mode == "inprocess"]
        graphed = [replace(u, mode="lockstep") for u in todo if u not in pooled]
        measured = {u.key for u in todo}
        with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                      TextColumn("{task.fields[last]}"), TimeElapsedColumn(), console=console) as bar:
            task = bar.add_task(f"reproduce: {len(conditions)} conditions", total=len(units),
                                completed=study.resumed, last="")
            for result in itertools.chain(workers.run(pooled), map(run_unit, graphed)):
                study.record(result)
                bar.update(task, advance=1, last=_describe(result))
        results = study.results(units)
    wall_s = time.monotonic() - t0
    summary = write_report(out, conditions, results, {
        "wall_s": wall_s, "jobs": jobs, "scheduler": args.scheduler or "process pool", "mode": args.mode,
        "runs": args.runs, "budget": args.budget, "noise_std_m": args.noise, "seed": args.seed,
        "powell": powell_pairs,
        **study_costs(units, results, jobs, wall_s, measured, before, cache_dir(args))})
    return _finish(summary, args.readme, args.json, len(results), out, study.resumed)


def _rebuild(folder: Path, conditions: list, readme: str | None, as_json: bool) -> int:
    """The report of an earlier study, from the results it logged as they arrived."""
    from amphibot.studies.reproduce_report import write_report

    log, previous = folder / "units.jsonl", folder / "summary.json"
    if not log.is_file():
        raise ValueError(f"--rebuild {folder}: no units.jsonl there")
    if not previous.is_file() and (folder / "study.json").is_file():
        raise ValueError(f"--rebuild {folder}: the study there did not finish (no summary.json); run "
                         f"`amphibot reproduce --out {folder}` with its settings (study.json) to resume it")
    results, _ = read_units(log)
    meta_keys = ("wall_s", "jobs", "scheduler", "mode", "runs", "budget", "noise_std_m", "seed")
    meta = {k: v for k, v in json.loads(previous.read_text()).items() if k in meta_keys} if previous.is_file() else {}
    if set(meta) != set(meta_keys):
        raise ValueError(f"--rebuild {folder}: summary.json is missing or lacks {sorted(set(meta_keys) - set(meta))}")
    meta.update({k: v for k, v in json.loads(previous.read_text()).items() if k in (*COST_KEYS, "powell")})
    present = {r["condition"] for r in results}
    summary = write_report(folder, [c for c in conditions if c.name in present], results, meta)
    return _finish(summary, readme, as_json, len(results), folder)


def _finish(summary: dict, readme: str | None, as_json: bool, units: int, out: Path, resumed: int = 0) -> int:
    """Print the study's summary (``as_json``: as one JSON object), rewrite ``readme``'s measured block if given."""
    from amphibot.studies.reproduce_report import update_readme

    wall_s = summary["wall_s"]
    if readme:
        update_readme(Path(readme), summary)
    if as_json:
        print(json.dumps(summary))
    else:
        for c in summary["conditions"]:
            print(_condition_line(c))
        earlier = f" ({resumed} of them from an earlier command's units.jsonl)" if resumed else ""
        print(f"{units} units{earlier} in {wall_s:.0f} s wall{floor_words(summary)}; report {out / 'report.md'}")
    return 0 if all(r["status"] != "FAILED" for c in summary["conditions"] for r in c["runs"]) else 1


def _describe(result: dict) -> str:
    if result["kind"] == "grid":
        speed = result["speed_mps"]
        return f"{result['condition']} grid {result['amplitude_deg']:.0f} deg, {result['phase_lag']:.2f}: " + (
            "voided" if speed is None else f"{speed:.3f} m/s")
    best = result["best"]
    return f"{result['condition']} {result['optimizer']} run {result['run']}: {result['status']}, " + (
        "no valid evaluation" if best is None else f"{best['speed_mps']:.3f} m/s in {result['evaluations']} evaluations")


def _condition_line(c: dict) -> str:
    grid = c["grid_best"]
    med = c["median_best_speed_mps"]
    grid_text = "no grid" if grid is None else f"grid max {grid['speed_mps']:.3f} m/s"
    med_text = "no run" if med is None else f"median Powell best {med:.3f} m/s"
    return (f"{c['name']:14s} {grid_text}, {med_text} ({c['median_evaluations']} evaluations), "
            f"{'meets' if c['meets_target'] else 'misses'} the 95 % / 40 evaluations target")

