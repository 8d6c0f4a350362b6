"""`amphibot calibrate`: the `real` robot preset, fitted to seed 000's real-robot figures.

The seed measured its robot in four conditions (sec. VII-A/B: crawl on linoleum and swim in
the aquarium, at 0.4 and 1.0 Hz): a 6 x 6 grid over (A, Phi) at alpha_1 = 1 (its maximum)
and Powell's optima (gaits and speeds). The `sim` preset reproduces the seed's *simulator*;
this command fits the physical parameters that the seed does not give, or gives only as "a
first approximation", so that the emulator reproduces the *robot*:

1. stage ``crawl`` (crawl 0.4 and 1.0 Hz, the `online` protocol): the wheels (eq. 6's mu_par,
   mu_perp, a viscous term across the wheels) and the servos (stall torque x gearbox
   efficiency, the back-EMF's torque-speed line, a scale on the PD gains). The issue that asked
   for this study suggested wheels at 0.4 Hz first and servos at 1 Hz after; a first look at
   the landscape showed the servo limit already moving the 0.4 Hz optimum (the seed's optima at
   A ~ 52 deg need a weak actuator), so they are fitted together, on both frequencies;
2. stage ``swim`` (swim 0.4 and 1.0 Hz, the `swim` protocol), the servos fixed by stage 1: the
   casings' drag and lift coefficients (scales on MuJoCo's ellipsoid fluid model) and the air
   tube's drag on the head.

A candidate's score: per condition, the grid's maximum speed against the seed's, the speed
at each of the seed's optimum gaits against the seed's, and the distance of the grid's best
cell from the seed's optimum beyond one grid cell (10 deg in A, 0.25 in Phi): residuals
(relative errors, cells), summed in squares. Each candidate's evaluations run in parallel
(a process pool), and each candidate is logged (``candidates.jsonl`` through
:mod:`amphibot.studies.study_folder`) as it is scored, so a killed calibration resumes: the
optimizer (CMA-ES, ask/tell, seeded) is replayed from the log and asks the same candidates.

Output (``--out DIR``): ``real.yaml`` (the preset, with its provenance: targets, optimizer,
evaluations, residuals, date, code version), ``report.md``, ``calibration.json``,
``targets.png`` (target vs emulator), ``heatmaps.png`` (the fitted grid per condition, the
seed's optima marked).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path

from amphibot import argtypes
from amphibot.studies.conditions import CONDITIONS
from amphibot.studies.study_folder import open_study
from amphibot.studies.sweep import GRID_AMPLITUDES_DEG, GRID_GAIN, GRID_PHASE_LAGS, evaluate_cell
from amphibot.studies.workers import Workers, add_worker_arguments
from sim_bridge.presets import load_preset, preset_document
from sim_bridge.robot import RobotSpec

CELL_DEG, CELL_PHI = 10.0, 0.25
"""One grid cell of the seed's grid: 10 deg in A, 0.25 cycles in Phi."""
MUJOCO_FLUID_COEFFICIENTS = (0.5, 0.25, 1.5, 1.0, 1.0)
"""MuJoCo's defaults of the ellipsoid fluid model (blunt, slender, angular drag, Kutta, Magnus lift)."""


@dataclass(frozen=True)
class Parameter:
    """One fitted parameter: its name, box [lo, hi] in ``unit``, the start value and its meaning."""

    name: str
    lo: float
    hi: float
    start: float
    unit: str
    meaning: str


@dataclass(frozen=True)
class Stage:
    """One stage of the fit: the conditions it scores and the parameters it moves."""

    name: str
    conditions: tuple[str, ...]
    parameters: tuple[Parameter, ...]


STAGES: tuple[Stage, ...] = (
    Stage("crawl", ("crawl_0.4", "crawl_1.0"), (
        Parameter("mu_parallel", 0.0, 0.3, 0.06, "1", "eq. 6 along the wheels (rolling resistance)"),
        Parameter("mu_perpendicular", 0.3, 3.0, 1.5, "1", "eq. 6 across the wheels"),
        Parameter("wheel_viscous_parallel_n_s_per_m", 0.0, 2.0, 0.3, "N s/m", "viscous term along the wheels"),
        Parameter("wheel_viscous_perpendicular_n_s_per_m", 0.0, 2.0, 0.2, "N s/m", "viscous term across the wheels"),
        Parameter("torque_limit_nm", 0.2, 0.525, 0.3, "Nm", "servo stall torque (4.2 mNm x 125 x a gearbox efficiency of 40-100 %)"),
        Parameter("back_emf_damping_nm_s_per_rad", 0.0, 0.1, 0.02, "Nm s/rad", "back-EMF: the torque-speed line"),
        Parameter("gain_scale", 0.1, 1.0, 0.55, "1", "scale on the PD gains kp, kd of every servo"),
    )),
    Stage("swim", ("swim_0.4", "swim_1.0"), (
        Parameter("fluid_drag_scale", 0.2, 3.0, 1.0, "1", "scale on the casings' blunt, slender, angular drag"),
        Parameter("fluid_lift_scale", 0.0, 3.0, 1.0, "1", "scale on the casings' Kutta lift"),
        Parameter("tether_drag_n_s_per_m", 0.0, 2.0, 0.2, "N s/m", "drag of the air tube on the head"),
    )),
)


@dataclass(frozen=True)
class Check:
    """A held-out check of the fitted preset (reported, never fitted): the seed's grid in ``world`` at
    ``frequency_hz`` under ``protocol``, the robot's density (so its mass) scaled by ``density_scale``."""

    name: str
    world: str
    frequency_hz: float
    protocol: str
    density_scale: float = 1.0
    condition: str | None = None
    """The fitted condition it repeats (the mass checks), whose targets it is scored against."""

    def spec(self, fitted: RobotSpec) -> RobotSpec:
        return replace(fitted, density_kg_m3=fitted.density_kg_m3 * self.density_scale)


MASS_SCALES = (0.8, 1.2)
"""The mass sensitivity: every fitted condition again at -20 % and +20 % mass (density; the volume kept)."""
CHECKS: tuple[Check, ...] = (
    *(Check(f"{w}_{f:g}", w, f, p) for w, p in (("slope_up", "online"), ("slope_down", "online"),
                                                 ("ground_to_water", "swim")) for f in (0.4, 1.0)),
    *(Check(f"{c}_mass_x{s:g}", CONDITIONS[c].world, CONDITIONS[c].frequency_hz, CONDITIONS[c].protocol, s, c)
      for s in MASS_SCALES for c in ("crawl_0.4", "crawl_1.0", "swim_0.4", "swim_1.0")),
)
"""The seed measured its robot on flat ground and in the aquarium only: the slopes and the step into the water
are the real preset's predictions, the mass checks say how much the fit leans on the assumed mass."""


def _grid_speed(job: tuple[RobotSpec, Check, float, float]) -> float | None:
    """One grid cell's speed [m/s] of a check (None: every attempt voided)."""
    spec, check, amplitude_deg, phase_lag = job
    return evaluate_cell(check.world, check.frequency_hz, check.protocol, amplitude_deg, phase_lag, GRID_GAIN,
                         spec=check.spec(spec))["speed_mps"]


def check_result(check: Check, speeds: list[float | None]) -> dict:
    """A check's grid maximum and best cell (A [deg], Phi [cycles]); a mass check also its grid maximum's residual."""
    best = _grid_best(speeds)
    out = {"name": check.name, "world": check.world, "frequency_hz": check.frequency_hz, "protocol": check.protocol,
           "density_scale": check.density_scale, "grid_max_mps": best and best[0],
           "best_amplitude_deg": best and best[1], "best_phase_lag": best and best[2],
           "voided_cells": sum(v is None for v in speeds)}
    if check.condition is not None and best is not None:
        target = CONDITIONS[check.condition].seed()["grid_max"]["speed_mps"]
        out.update(condition=check.condition, target_mps=target, residual=(best[0] - target) / target)
    return out


def apply(spec: RobotSpec, values: dict[str, float]) -> RobotSpec:
    """``spec`` with fitted ``values`` (stage parameters by name) put in."""
    direct = {k: v for k, v in values.items() if hasattr(spec, k)}
    spec = replace(spec, **direct)
    if "gain_scale" in values:
        s = values["gain_scale"]
        base = RobotSpec()
        spec = replace(spec, kp_nm_per_rad=tuple(k * s for k in base.kp_nm_per_rad),
                       kd_nm_s_per_rad=tuple(k * s for k in base.kd_nm_s_per_rad))
    if "fluid_drag_scale" in values or "fluid_lift_scale" in values:
        d, lift = values.get("fluid_drag_scale", 1.0), values.get("fluid_lift_scale", 1.0)
        b, sl, ang, kutta, magnus = MUJOCO_FLUID_COEFFICIENTS
        spec = replace(spec, fluid_coefficients=(b * d, sl * d, ang * d, kutta * lift, magnus))
    return spec


@dataclass(frozen=True)
class Gait:
    """A gait the score needs: grid cell or a seed optimum (A [deg], Phi [cycles], alpha_1)."""

    condition: str
    amplitude_deg: float
    phase_lag: float
    gain: float
    optimum: bool


def gaits_of(condition: str) -> list[Gait]:
    """The grid cells and the seed's optimum gaits of ``condition``."""
    seed = CONDITIONS[condition].seed()
    cells = [Gait(condition, a, p, GRID_GAIN, False) for a in GRID_AMPLITUDES_DEG for p in GRID_PHASE_LAGS]
    optima = [seed["optimum"], *seed.get("other_optima", [])]
    return cells + [Gait(condition, o["amplitude_deg"], o["phase_lag"], o["amplitude_gain"], True) for o in optima]


def _speed(job: tuple[RobotSpec, Gait]) -> float | None:
    """The gait's speed [m/s] under the candidate's parameters; None when every attempt was voided."""
    spec, g = job
    c = CONDITIONS[g.condition]
    return evaluate_cell(c.world, c.frequency_hz, c.protocol, g.amplitude_deg, g.phase_lag, g.gain, spec=spec)["speed_mps"]


VOIDED_RESIDUAL = 10.0
"""The residual of a seed optimum whose gait the emulator could not measure (every attempt voided)."""


def residuals(condition: str, gaits: list[Gait], speeds: list[float | None]) -> dict[str, tuple[float, float, float]]:
    """Per target of ``condition``: (target, emulator value, residual); speeds [m/s], distances [cells].

    A voided gait (None) counts as NaN m/s: never the grid's best, residual VOIDED_RESIDUAL as an optimum.
    """
    seed = CONDITIONS[condition].seed()
    measured = [math.nan if v is None else v for v in speeds]
    grid = [(g, v) for g, v in zip(gaits, measured, strict=True) if not g.optimum]
    best, best_v = max(grid, key=lambda gv: gv[1] if math.isfinite(gv[1]) else -math.inf)
    out = {}
    target = seed["grid_max"]["speed_mps"]
    out[f"{condition}/grid_max_mps"] = (target, best_v, (best_v - target) / target if math.isfinite(best_v)
                                        else VOIDED_RESIDUAL)
    optima = [seed["optimum"], *seed.get("other_optima", [])]
    at_optima = [v for g, v in zip(gaits, measured, strict=True) if g.optimum]
    for i, (o, v) in enumerate(zip(optima, at_optima, strict=True)):
        t = o["speed_mps"]
        out[f"{condition}/optimum_{i + 1}_mps"] = (t, v, (v - t) / t if math.isfinite(v) else VOIDED_RESIDUAL)
    cells = min(max(abs(best.amplitude_deg - o["amplitude_deg"]) / CELL_DEG, abs(best.phase_lag - o["phase_lag"]) / CELL_PHI)
                for o in optima)
    out[f"{condition}/best_cell_distance_cells"] = (1.0, cells, max(0.0, cells - 1.0))
    return out


def loss(terms: dict[str, tuple[float, float, float]]) -> float:
    """Sum of squared residuals (relative speed errors, cells beyond the first)."""
    return float(sum(r * r for _, _, r in terms.values()))


def _code_version() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--budget", type=argtypes.bounded("--budget", 4, 1000, integer=True), default=60,
                   help="candidates per stage (default 60)")
    p.add_argument("--popsize", type=argtypes.bounded("--popsize", 3, 100, integer=True), default=8,
                   help="CMA-ES population (default 8)")
    p.add_argument("--seed", type=argtypes.seed, default=0, help="CMA-ES seed (default 0)")
    p.add_argument("--stages", default="crawl,swim", help="stages to fit, in order (default crawl,swim)")
    add_worker_arguments(p)
    p.add_argument("--start", default="sim", help="the preset the fit starts from (default sim)")
    p.add_argument("--out", default=None, help="folder (default runs/calibrate-<time>); rerun to resume")
    p.add_argument("--no-checks", action="store_true",
                   help="skip the held-out checks (slopes, ground_to_water, mass +-20 %%) after the fit")
    p.add_argument("--json", action="store_true", help="print targets, parameters and the held-out checks as JSON")


def _stages(text: str) -> list[Stage]:
    by_name = {s.name: s for s in STAGES}
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in by_name]
    if bad or not names:
        raise ValueError(f"--stages {text!r}: allowed a comma-separated list of {', '.join(by_name)}")
    return [by_name[n] for n in names]


def run_calibrate(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import Progress

    from optimizer_node.optimizers import make_optimizer

    stages = _stages(args.stages)
    spec = load_preset(args.start).spec
    out = Path(args.out or time.strftime("runs/calibrate-%Y%m%d-%H%M%S"))
    settings = {"--budget": args.budget, "--popsize": args.popsize, "--seed": args.seed, "--stages": args.stages,
                "--start": args.start}
    checks = () if args.no_checks else CHECKS
    keys = [f"{s.name}/{i}" for s in stages for i in range(args.budget)] + [f"check/{k.name}" for k in checks]
    code_version = _code_version()  # the code the candidates are scored with
    t0 = time.monotonic()
    fitted: dict[str, tuple[float, str, str]] = {}
    final_terms: dict[str, tuple[float, float, float]] = {}
    best_speeds: dict[str, list[float]] = {}
    # The workers first: a calibration whose scheduler does not answer leaves no folder behind.
    with Workers(args.jobs or os.cpu_count() or 1, args.scheduler, args.scheduler_timeout) as workers, \
            open_study(out, "calibrate", settings, keys) as study, \
            Progress(console=Console(stderr=True)) as bar:
        resumed = study.resumed
        if resumed:
            print(f"resuming {out}: {resumed} candidates from its log", file=sys.stderr)
        for stage in stages:
            params = stage.parameters
            opt = make_optimizer("cmaes", lower=tuple(p.lo for p in params), upper=tuple(p.hi for p in params),
                                 x0=tuple(p.start for p in params), popsize=args.popsize, seed=args.seed,
                                 max_evaluations=args.budget)
            gaits = [g for c in stage.conditions for g in gaits_of(c)]
            task = bar.add_task(f"stage {stage.name}", total=args.budget, status="")
            best: tuple[float, dict[str, float], dict, list[float]] | None = None
            for i in range(args.budget):
                if opt.done:
                    break
                x = tuple(float(v) for v in opt.ask())
                values = {p.name: v for p, v in zip(params, x, strict=True)}
                key = f"{stage.name}/{i}"
                logged = study.done.get(key)
                if logged is not None:
                    if logged["x"] != list(x):
                        raise ValueError(f"{out}: candidate {key} in the log is {logged['x']}, the replay asks {list(x)}; "
                                         "pick another --out")
                    speeds = logged["speeds"]
                else:
                    candidate = apply(spec, values)
                    speeds = workers.map(_speed, [(candidate, g) for g in gaits])
                terms = {}
                for c in stage.conditions:
                    idx = [j for j, g in enumerate(gaits) if g.condition == c]
                    terms.update(residuals(c, [gaits[j] for j in idx], [speeds[j] for j in idx]))
                value = loss(terms)
                if logged is None:
                    study.record({"unit": key, "x": list(x), "speeds": speeds, "loss": value})
                opt.tell(x, -value)
                if best is None or value < best[0]:
                    best = (value, values, terms, speeds)
                bar.update(task, advance=1, description=f"stage {stage.name}: loss {value:.3f} (best {best[0]:.3f})")
            assert best is not None
            spec = apply(spec, best[1])
            fitted.update({p.name: (best[1][p.name], p.unit, stage.name) for p in params})
            final_terms.update(best[2])
            for c in stage.conditions:
                best_speeds[c] = [v for g, v in zip(gaits, best[3], strict=True) if g.condition == c]
        task = bar.add_task("held-out checks", total=len(checks), status="")
        check_results = []
        for check in checks:
            key = f"check/{check.name}"
            logged = study.done.get(key)
            if logged is not None:
                speeds = logged["speeds"]
            else:
                speeds = workers.map(_grid_speed, [(spec, check, a, p) for a in GRID_AMPLITUDES_DEG
                                                   for p in GRID_PHASE_LAGS])
                study.record({"unit": key, "speeds": speeds})
            check_results.append(check_result(check, speeds))
            bar.update(task, advance=1, description=f"held-out check {check.name}")
    wall = time.monotonic() - t0
    targets = [{"name": k, "target": t, "value": v, "residual": r} for k, (t, v, r) in final_terms.items()]
    parameters = [{"name": k, "value": v, "unit": u, "stage": s} for k, (v, u, s) in fitted.items()]
    provenance = {
        "targets": {t["name"]: t["target"] for t in targets},
        "residuals": {t["name"]: round(t["residual"], 4) for t in targets},
        "fitted": {p["name"]: p["value"] for p in parameters},
        "optimizer": f"cmaes (popsize {args.popsize}, seed {args.seed}), {args.budget} candidates per stage",
        "evaluations": sum(len(gaits_of(c)) for s in stages for c in s.conditions) * args.budget,
        "stages": [s.name for s in stages],
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d"),
        "code_version": code_version,
        "command": "amphibot calibrate " + " ".join(f"{k} {v}" for k, v in settings.items()),
    }
    (out / "real.yaml").write_text(preset_document("real", spec, "fitted to seed 000's real-robot figures "
                                                   "(amphibot calibrate)", provenance))
    summary = {"targets": targets, "parameters": parameters, "checks": check_results,
               "findings": findings(best_speeds), "wall_s": wall, "resumed_units": resumed, "units": len(keys),
               "out": str(out.resolve())}
    (out / "calibration.json").write_text(json.dumps(summary, indent=1) + "\n")
    _report(out, summary, best_speeds)
    if args.json:
        print(json.dumps(summary))
    else:
        for t in targets:
            print(f"{t['name']:45s} target {t['target']:.3f}  emulator {t['value']:.3f}  residual {t['residual']:+.3f}")
        print(f"preset: {out / 'real.yaml'}; report: {out / 'report.md'} ({wall:.0f} s)")
    return 0


CRAWL_RATIO, CRAWL_RATIO_TOLERANCE = 0.278 / 0.201, 0.15
"""The real robot's crawl speed ratio 1.0 / 0.4 Hz (grid maxima, seed sec. VII-A) and the tolerance it is held to."""


def _grid_best(speeds: list[float | None]) -> tuple[float, float, float] | None:
    """(speed [m/s], A [deg], Phi [cycles]) of the best grid cell in a condition's gait speeds (grid first)."""
    cells = [(a, p) for a in GRID_AMPLITUDES_DEG for p in GRID_PHASE_LAGS]
    valid = [(v, a, p) for v, (a, p) in zip(speeds[:len(cells)], cells, strict=True)
             if v is not None and math.isfinite(v)]
    return max(valid) if valid else None


def _show(v) -> str:
    return "-" if v is None else f"{v:.3f}" if isinstance(v, float) else str(v)


def findings(speeds: dict[str, list[float | None]]) -> list[dict]:
    """The seed's real-robot findings that the fitted grids can be held to (sec. VII-A/B, VIII), with numbers."""
    best = {c: _grid_best(v) for c, v in speeds.items()}
    out = []
    if best.get("crawl_0.4") and best.get("crawl_1.0"):
        ratio = best["crawl_1.0"][0] / best["crawl_0.4"][0]
        out.append({"name": "crawl speed ratio 1.0 / 0.4 Hz (grid maxima)", "seed": round(CRAWL_RATIO, 3),
                    "value": ratio, "holds": abs(ratio - CRAWL_RATIO) <= CRAWL_RATIO_TOLERANCE,
                    "criterion": f"within {CRAWL_RATIO_TOLERANCE} of the seed's"})
        per_cycle = [best[c][0] / CONDITIONS[c].frequency_hz for c in ("crawl_0.4", "crawl_1.0")]
        out.append({"name": "crawl distance per cycle 0.4 -> 1.0 Hz [m] (grid maxima)", "seed": "0.50 -> 0.28",
                    "value": f"{per_cycle[0]:.2f} -> {per_cycle[1]:.2f}", "holds": None,
                    "criterion": "reported (the real robot loses more at 1 Hz than eq. 6's model)"})
    if best.get("crawl_0.4") and best.get("swim_0.4"):
        swim, crawl = best["swim_0.4"][2], best["crawl_0.4"][2]
        out.append({"name": "at 0.4 Hz swimming uses a shorter phase lag than crawling (best cells' Phi)",
                    "seed": "0.45 < 0.87 (the optima)", "value": f"{swim:.2f} vs {crawl:.2f}", "holds": swim < crawl,
                    "criterion": "swim Phi < crawl Phi"})
    return out


def _report(out: Path, summary: dict, speeds: dict[str, list[float]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    targets, parameters, wall = summary["targets"], summary["parameters"], summary["wall_s"]
    lines = ["# `amphibot calibrate`: the `real` preset", "",
             f"{wall:.0f} s wall" + (f" for the {summary['units'] - summary['resumed_units']} of {summary['units']} units "
                                     "this invocation measured (the others resumed from its log)"
                                     if summary["resumed_units"] else "") + ". Targets from seed 000 (sec. VII-A/B): grid maxima and optimum speeds [m/s], "
             "the grid's best cell's distance from the seed's optimum [grid cells; within one is no residual].", "",
             "| target | seed | emulator | residual |", "|---|---|---|---|"]
    lines += [f"| {t['name']} | {t['target']:.3f} | {t['value']:.3f} | {t['residual']:+.3f} |" for t in targets]
    lines += ["", "| parameter | value | unit | stage |", "|---|---|---|---|"]
    lines += [f"| {p['name']} | {p['value']:.4g} | {p['unit']} | {p['stage']} |" for p in parameters]
    if summary["findings"]:
        lines += ["", "## The seed's real-robot findings under the fit", "",
                  "| finding | seed | emulator | holds |", "|---|---|---|---|"]
        lines += [f"| {f['name']} | {f['seed']} | {_show(f['value'])} | "
                  f"{'reported' if f['holds'] is None else ('yes' if f['holds'] else 'no')} ({f['criterion']}) |"
                  for f in summary["findings"]]
    if summary["checks"]:
        lines += ["", "## Held-out checks (reported, not fitted)", "",
                  "The seed measured its robot on flat ground and in the aquarium only: on the slopes and across the "
                  "step into the water the real preset predicts; the mass checks repeat the fitted conditions at "
                  "-20 % and +20 % mass (the density scaled, the volume kept).", "",
                  "| check | world | f [Hz] | protocol | mass | grid max [m/s] | best cell A [deg], Φ | "
                  "vs seed's grid max | voided cells |", "|---|---|---|---|---|---|---|---|---|"]
        for k in summary["checks"]:
            vs = f"{k['residual']:+.3f}" if "residual" in k else ""
            cell = "" if k["grid_max_mps"] is None else f"{k['best_amplitude_deg']:.0f}, {k['best_phase_lag']:.2f}"
            lines.append(f"| {k['name']} | {k['world']} | {k['frequency_hz']:g} | {k['protocol']} | "
                         f"x{k['density_scale']:g} | {_show(k['grid_max_mps'])} | {cell} | {vs} | {k['voided_cells']} |")
    lines += ["", "![targets](targets.png)", "", "![heatmaps](heatmaps.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
    speed_targets = [t for t in targets if t["name"].endswith("_mps")]
    fig, ax = plt.subplots(figsize=(9, 3.5))
    xs = np.arange(len(speed_targets))
    ax.bar(xs - 0.2, [t["target"] for t in speed_targets], 0.4, label="seed (real robot)")
    ax.bar(xs + 0.2, [t["value"] for t in speed_targets], 0.4, label="emulator, real preset")
    ax.set_xticks(xs, [t["name"].replace("/", "\n") for t in speed_targets], fontsize=7)
    ax.set_ylabel("speed [m/s]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "targets.png", dpi=120)
    plt.close(fig)
    conditions = list(speeds)
    fig, axes = plt.subplots(1, len(conditions), figsize=(4 * len(conditions), 3.6), squeeze=False)
    for ax, c in zip(axes[0], conditions, strict=True):
        n_a, n_p = len(GRID_AMPLITUDES_DEG), len(GRID_PHASE_LAGS)
        grid = np.array(speeds[c][: n_a * n_p]).reshape(n_a, n_p)
        im = ax.imshow(grid.T, origin="lower", aspect="auto", cmap="viridis",
                       extent=(GRID_AMPLITUDES_DEG[0] - 5, GRID_AMPLITUDES_DEG[-1] + 5,
                               GRID_PHASE_LAGS[0] - 0.125, GRID_PHASE_LAGS[-1] + 0.125))
        seed = CONDITIONS[c].seed()
        for o in [seed["optimum"], *seed.get("other_optima", [])]:
            ax.plot(o["amplitude_deg"], o["phase_lag"], "r*", ms=12, label="seed optimum")
        ax.set_title(f"{c}: grid max {np.nanmax(grid):.3f} (seed {seed['grid_max']['speed_mps']:.3f}) m/s", fontsize=8)
        ax.set_xlabel("A [deg]")
        ax.set_ylabel("Φ [cycles]")
        fig.colorbar(im, ax=ax, label="m/s")
    fig.tight_layout()
    fig.savefig(out / "heatmaps.png", dpi=120)
    plt.close(fig)
