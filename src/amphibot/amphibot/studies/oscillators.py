"""`amphibot oscillators`: seed 001's comparison of oscillator models (its table 4.4) on this robot.

For each of seed 001's models (:mod:`cpg_node.oscillators`) and each reference of
:mod:`amphibot.studies.fitting` (the phase-oscillator CPG at the best flat 1 Hz gait, and a
square-ish wave of the same gait), the thesis' genetic algorithm fits the model's
parameters; then, with each fitted model in the head MCU:

- the crawl speed on flat ground (in-process lab, ``--seconds`` of sim time, the speed of
  the head along the world's forward axis after ``--settle`` seconds);
- the wave's locked phase lag Φ at the gait's Φ = 0.75 and at Φ = −1 (is Φ honoured?);
- Euler at the MCU's step against the float64 reference (RK45), over two cycles at 1 and 3 Hz;
- online changes (seed 000 fig. 6): the setpoints under ``amphibot.studies.switching.JUMP_SCHEDULE``,
  the largest setpoint change per tick and how much a switch raises it
  (:func:`amphibot.studies.switching.switch_excess`), beside the phase model and a time-indexed
  sine switched at once.

Writes ``results.json``, ``report.md`` (the table beside the thesis' table 4.4), a figure
per model (``<model>.png``: fitted signals over the references) and ``switches.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from amphibot.argtypes import bounded, seed

THESIS_TABLE_4_4 = {  # seed 001, table 4.4: model -> (number of parameters, best approximation)
    "van_der_pol": (28, 27.25),
    "rayleigh": (28, 26.32),
    "matsuoka": (76, 18.06),
    "duffing": (44, 19.42),
}
LABELS = {"phase": "phase (seed 000)", "van_der_pol": "Van der Pol", "rayleigh": "Rayleigh",
          "matsuoka": "Matsuoka", "duffing": "Duffing", "sine": "time-indexed sine"}
REFERENCE_LABELS = {"phase": "phase-oscillator CPG", "square": "square-ish wave"}
GENERATIONS_MAX = 1000
"""Most --generations (the thesis ran 50)."""
CRAWL_MAX_S = 3600.0
"""Longest --seconds (and --settle) of a crawl [s of sim time]."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--generations", type=bounded("--generations", 1, GENERATIONS_MAX, integer=True), default=None,
                   help=f"GA generations, 1..{GENERATIONS_MAX} (default 50, the thesis'; 2 with --quick)")
    p.add_argument("--quick", action="store_true",
                   help="a smoke run: 2 generations of 2 x parameters, 6 s crawls, 15 s of jumps")
    p.add_argument("--seed", type=seed, default=0, help="seed of the genetic algorithm")
    p.add_argument("--seconds", type=bounded("--seconds", 0.0, CRAWL_MAX_S, " s", above_lo=True, symbol="S"),
                   default=None, help="crawl length [s of sim time] (default 20)")
    p.add_argument("--settle", type=bounded("--settle", 0.0, CRAWL_MAX_S, " s"), default=None,
                   help="crawl settle before the speed is measured [s] (default 5), below --seconds")
    p.add_argument("--out", default="", help="output folder (default: runs/oscillators-<time>)")
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")
    p.add_argument("--robot", choices=("amphibot", "nao"), default="amphibot",
                   help="amphibot (default: the models on the snake's joints) or nao (table 4.4 on the NAO's hip "
                        "signals and the entrained Matsuoka CPG, `--gait` the trajectory gait)")
    p.add_argument("--gait", default=None, metavar="FILE",
                   help="--robot nao: the trajectory gait (best_gait.json of `amphibot reproduce --robot nao`; "
                        "default the hand-designed gait)")
    from amphibot.studies.nao_oscillators import add_nao_arguments

    add_nao_arguments(p)


def crawl_speed(oscillator, seconds: float, settle_s: float) -> float:
    """Head speed along +x on flat ground [m/s] over (settle_s, seconds] at the best flat gait."""
    from amphibot.inprocess import InProcessLab
    from amphibot.studies.fitting import BEST_FLAT_GAIT

    lab = InProcessLab("flat", BEST_FLAT_GAIT, oscillator=oscillator)
    lab.run(settle_s)
    x0 = lab.sim.head_pose()[0]
    lab.run(seconds - settle_s)
    return (lab.sim.head_pose()[0] - x0) / (seconds - settle_s)


def locked_phase_lag(config, phase_lag: float) -> float:
    """Φ [cycles] the model's wave locks to at the best flat gait with the given Φ (8 s, last 3 s)."""
    from amphibot.studies.fitting import BEST_FLAT_GAIT
    from amphibot.studies.switching import measured_phase_lag
    from cpg_node.oscillators import OscillatorCpg

    gait = BEST_FLAT_GAIT.with_changes(phase_lag_cycles=phase_lag)
    cpg = OscillatorCpg(gait, config)
    rows = []
    for _ in range(800):
        cpg.step()
        rows.append(cpg.setpoints_rad)
    return measured_phase_lag(np.array(rows[-300:]), gait.frequency_hz)


def euler_error(config, frequency_hz: float) -> float:
    """Max |Euler − RK45| setpoint error over two cycles from the same state on the cycle, / the largest setpoint."""
    from amphibot.studies.fitting import BEST_FLAT_GAIT
    from cpg_node.oscillators import euler_setpoints, initial_batch, reference_trajectory

    model, gait = config.spec, BEST_FLAT_GAIT.with_changes(frequency_hz=frequency_hz)
    par = model.prepare(np.array([config.values]))
    state = initial_batch(model, par, gait, converged=True)
    euler_setpoints(model, state, par, gait, 300)
    ticks = round(200 / frequency_hz)
    reference = reference_trajectory(config, gait, state, ticks, rtol=1e-8, atol=1e-10).setpoints  # errors are ~1 %
    return float(np.abs(euler_setpoints(model, state, par, gait, ticks)[0] - reference).max() / np.abs(reference).max())


def jumps(cpg, duration_s: float) -> tuple[dict, np.ndarray]:
    """The per-tick setpoint changes under JUMP_SCHEDULE from a state converged on its first gait:
    (summary [deg], setpoints (ticks + 1, N) [rad])."""
    from amphibot.studies.switching import (
        JUMP_INTERVAL_S,
        JUMP_SCHEDULE,
        schedule_setpoints,
        segment_amplitude_ratios,
        switch_excess,
    )

    cpg.set_params(JUMP_SCHEDULE[0])
    for _ in range(round(JUMP_INTERVAL_S * 100)):  # boot (ρ grows from 0) and converge on the first gait
        cpg.step()
    rows = schedule_setpoints(cpg, JUMP_SCHEDULE, JUMP_INTERVAL_S, duration_s)
    steps = np.abs(np.diff(rows, axis=0))
    excess = switch_excess(steps, round(JUMP_INTERVAL_S * 100))
    worst = int(np.argmax(excess))
    ratios = segment_amplitude_ratios(rows[1:], JUMP_SCHEDULE, round(JUMP_INTERVAL_S * 100))
    weakest = int(np.argmin(ratios))
    return {"max_step_deg": math.degrees(float(steps.max())),
            "max_switch_excess_deg": math.degrees(float(excess[worst])),
            "worst_switch": f"gait {worst % len(JUMP_SCHEDULE)} -> {(worst + 1) % len(JUMP_SCHEDULE)}",
            "switch_excess_deg": [round(math.degrees(float(e)), 3) for e in excess],
            "min_amplitude_ratio": float(ratios[weakest]), "weakest_segment": f"gait {weakest % len(JUMP_SCHEDULE)}",
            "amplitude_ratios": [round(float(r), 3) for r in ratios]}, rows


def best_sine_fitness(reference: np.ndarray) -> float:
    """Eq. 4.2 of the best-scaled, best-shifted phase-model wave against ``reference`` (a baseline row)."""
    from amphibot.studies.fitting import aligned_errors, normalize, phase_reference

    target, scale = normalize(reference)
    wave = normalize(phase_reference())[0]
    gains = np.linspace(0.5, 1.5, 1001)
    fitness, _ = aligned_errors(gains[:, None, None] * wave[None], target)
    return float(fitness.min())


def run_oscillators(args: argparse.Namespace) -> int:
    if getattr(args, "robot", "amphibot") == "nao":
        if args.quick or args.generations is not None or args.settle is not None:
            raise ValueError("--quick, --generations and --settle are the snake's; for --robot nao use "
                             "--fit-generations and the other --robot nao flags")
        from amphibot.studies.nao_oscillators import run_nao_oscillators

        return run_nao_oscillators(args)
    nao_only = [flag for flag in ("gait",) if getattr(args, flag, None) is not None]
    if nao_only:
        raise ValueError(f"--{nao_only[0]} is for --robot nao only")
    from amphibot.studies.fitting import REFERENCES, GaSettings, fit
    from amphibot.studies.switching import JUMP_SCHEDULE, TimeIndexedSine
    from cpg_node.model import FloatCpg
    from cpg_node.oscillators import MODELS, OscillatorCpg

    quick = args.quick
    generations = args.generations if args.generations is not None else (2 if quick else 50)
    settings = GaSettings(population_per_parameter=2 if quick else 15, generations=generations, seed=args.seed)
    seconds = args.seconds if args.seconds is not None else (6.0 if quick else 20.0)
    settle = args.settle if args.settle is not None else (2.0 if quick else 5.0)
    if not 0.0 <= settle < seconds:
        raise ValueError(f"--settle {settle} must be >= 0 and below --seconds {seconds}")
    jump_s = 15.0 if quick else 45.0
    folder = Path(args.out or time.strftime("runs/oscillators-%Y%m%d-%H%M%S"))
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()

    def say(text: str) -> None:
        print(f"[oscillators {time.monotonic() - t0:6.1f} s] {text}", file=sys.stderr, flush=True)

    references = {name: make() for name, make in REFERENCES.items()}
    models: dict[str, dict] = {}
    fits: dict[tuple[str, str], object] = {}
    for name, model in MODELS.items():
        entry: dict = {"parameters": len(model.parameters), "substeps": model.substeps, "fits": {}, "crawl_mps": {}}
        for ref_name, reference in references.items():
            result = fit(name, reference, settings)
            fits[name, ref_name] = result
            entry["fits"][ref_name] = {
                "fitness": result.fitness, "rms": result.rms, "points": result.points, "wall_s": result.wall_s,
                "evaluations": result.evaluations, "history": list(result.history), "config": result.config.as_dict()}
            say(f"{name} fitted to the {ref_name} reference: {result.fitness:.3f} ({result.wall_s:.1f} s)")
        models[name] = entry
    for name, entry in models.items():
        for ref_name in references:
            entry["crawl_mps"][ref_name] = crawl_speed(fits[name, ref_name].config, seconds, settle)
        config = fits[name, "phase"].config
        entry["locked_phase_lag"] = {str(phi): locked_phase_lag(config, phi) for phi in (0.75, -1.0)}
        entry["euler_error"] = {f"{f:g}_hz": euler_error(config, f) for f in (1.0, 3.0)}
        say(f"{name}: crawls at {entry['crawl_mps']['phase']:.3f} m/s (fit to phase), "
            f"{entry['crawl_mps']['square']:.3f} m/s (fit to square)")
    baseline_speed = crawl_speed("phase", seconds, settle)
    generators = {"phase": FloatCpg(JUMP_SCHEDULE[0]), "sine": TimeIndexedSine(JUMP_SCHEDULE[0])}
    generators.update({name: OscillatorCpg(JUMP_SCHEDULE[0], fits[name, "phase"].config) for name in MODELS})
    jump_rows, jump_summary = {}, {}
    for name, cpg in generators.items():
        jump_summary[name], jump_rows[name] = jumps(cpg, jump_s)
    say("jumps measured")
    out = {
        "settings": {**{k: getattr(settings, k) for k in ("population_per_parameter", "generations",
                                                           "crossover_probability", "mutation_probability", "seed")},
                     "crawl_seconds": seconds, "crawl_settle_s": settle, "jump_seconds": jump_s, "quick": quick},
        "references": {"gait": "nu = 1 Hz, A = 33.4 deg, Phi = 0.75, alpha_1 = 0.88", "points": int(references["phase"].size),
                       "best_sine_fitness": {r: best_sine_fitness(ref) for r, ref in references.items()}},
        "models": models,
        "phase_crawl_mps": baseline_speed,
        "jumps": jump_summary,
        "thesis_table_4_4": {k: {"parameters": v[0], "best_approximation": v[1]} for k, v in THESIS_TABLE_4_4.items()},
    }
    for name in MODELS:
        plot_fits(name, references, fits, folder / f"{name}.png")
    plot_switches(jump_rows, folder / "switches.png")
    out["wall_s"] = time.monotonic() - t0
    out["folder"] = str(folder.resolve())
    (folder / "results.json").write_text(json.dumps(out, indent=2) + "\n")
    (folder / "report.md").write_text(report(out))
    if args.json:
        print(json.dumps(out))
    else:
        print(tables(out))
        print(f"folder: {folder}")
    return 0


def tables(out: dict) -> str:
    """The comparison table (beside the thesis' table 4.4) and the jump table, as markdown."""
    lines = ["| model | parameters | fitness: phase ref. (RMS) | fitness: square ref. (RMS) | fit wall [s] | "
             "thesis: parameters | thesis: best approximation | crawl [m/s]: phase fit | crawl [m/s]: square fit | "
             "locked Φ at 0.75 / −1 | Euler error 1 / 3 Hz |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, m in out["models"].items():
        f = m["fits"]
        thesis = THESIS_TABLE_4_4[name]
        lag = m["locked_phase_lag"]
        lines.append(
            f"| {LABELS[name]} | {m['parameters']} | {f['phase']['fitness']:.2f} ({f['phase']['rms']:.3f}) | "
            f"{f['square']['fitness']:.2f} ({f['square']['rms']:.3f}) | "
            f"{f['phase']['wall_s'] + f['square']['wall_s']:.0f} | {thesis[0]} | {thesis[1]} | "
            f"{m['crawl_mps']['phase']:.3f} | {m['crawl_mps']['square']:.3f} | "
            f"{lag['0.75']:.2f} / {lag['-1.0']:.2f} | "
            f"{100 * m['euler_error']['1_hz']:.1f} % / {100 * m['euler_error']['3_hz']:.1f} % |")
    sine = out["references"]["best_sine_fitness"]
    lines.append(f"| phase (seed 000), amplitude fitted | 1 | {sine['phase']:.2f} | {sine['square']:.2f} | — | — | — | "
                 f"{out['phase_crawl_mps']:.3f} | — | 0.75 / −1.00 (exact) | 0 (its Euler is exact on the cycle) |")
    lines += ["", "| generator | largest setpoint change per tick [deg] | largest rise at a switch [deg] | at the switch | "
              "tail amplitude at the segments' ends / A: lowest | in |",
              "|---|---|---|---|---|---|"]
    for name, j in out["jumps"].items():
        lines.append(f"| {LABELS[name]} | {j['max_step_deg']:.1f} | {j['max_switch_excess_deg']:.1f} | {j['worst_switch']} | "
                     f"{j['min_amplitude_ratio']:.2f} | {j['weakest_segment']} |")
    return "\n".join(lines)


def report(out: dict) -> str:
    s = out["settings"]
    n = out["references"]["points"]
    return "\n".join([
        "# Seed 001's oscillator comparison (table 4.4) on AmphiBot II",
        "",
        f"`amphibot oscillators` ({'quick run' if s['quick'] else 'full run'}), {out['wall_s']:.0f} s wall. "
        f"GA: population {s['population_per_parameter']} × parameters, {s['generations']} generations, roulette, "
        f"crossover {s['crossover_probability']}, mutation {s['mutation_probability']}, seed {s['seed']}. "
        f"Fitness: seed 001 eq. 4.2, √Σ(X − X̄)² over n = {n} points (7 joints × 2 s at 10 ms) of the "
        "setpoints normalized by each reference joint's peak, at the best common time shift. "
        f"References at the best flat gait ({out['references']['gait']}): the phase-oscillator CPG's "
        "joint trajectories, and a square-ish wave α_i A tanh(3 cos θ_i)/tanh 3 of the same wave. "
        f"Crawl: flat ground, in process, {s['crawl_seconds']:g} s, speed of the head after {s['crawl_settle_s']:g} s. "
        "Locked Φ: the wave's measured phase lag with the fitted (phase-reference) model. Euler error: the MCU's "
        "explicit Euler (the model's substeps per 10 ms) against RK45, max over two cycles / the largest setpoint.",
        "",
        "The thesis' numbers are for a humanoid's hip signals with 4 oscillators and full coupling matrices "
        "(its parameter counts), over a number of points it does not state: compare the ranking, not the values.",
        "",
        tables(out),
        "",
        f"Jumps: `amphibot.studies.switching.JUMP_SCHEDULE` ({s['jump_seconds']:g} s, a new gait every 5 s: ν, A_L/A_R, Φ, α_1), "
        "with the phase-reference fits. The rise at a switch is the largest per-tick change in the 1 s after it "
        "minus the larger of the two gaits' steady maxima (`amphibot.studies.switching.switch_excess`): ≤ 0 means the switch "
        "moves the joints no faster than either gait by itself. The amplitude column: the tail joint's half-range "
        "over the last cycle of each 5 s segment / that gait's A (1: the wave is back at its amplitude before the "
        "next switch).",
        "",
        "Figures: `<model>.png` (fitted signals over both references, normalized), `switches.png` (the tail joint "
        "under the jump schedule, seed fig. 6 style).",
        "",
        "Fitted parameters (fit time, 1 Hz; see `cpg_node.oscillators`):",
        "",
        "| model | reference | parameters |",
        "|---|---|---|",
        *(f"| {LABELS[name]} | {ref} | " + ", ".join(f"{k} = {v:.4g}" for k, v in fit_["config"].items()) + " |"
          for name, m in out["models"].items() for ref, fit_ in m["fits"].items()),
        "",
    ])


def plot_fits(name: str, references: dict, fits: dict, path: Path) -> None:
    """The fitted model's joints over each reference (normalized, joint 1 on top)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from amphibot.studies.fitting import normalize

    fig, axes = plt.subplots(1, len(references), figsize=(11, 7), sharey=True)
    for ax, (ref_name, reference) in zip(axes, references.items(), strict=True):
        target, scale = normalize(reference)
        result = fits[name, ref_name]
        t = 0.01 * np.arange(target.shape[0])
        for j in range(target.shape[1]):
            offset = -2.6 * j
            ax.plot(t, target[:, j] + offset, "k--", lw=1.0, label="reference" if j == 0 else None)
            ax.plot(t, result.output[:, j] / scale[j] + offset, color="C1", lw=1.2,
                    label=f"{LABELS[name]} (fitted)" if j == 0 else None)
        ax.set_yticks([-2.6 * j for j in range(target.shape[1])], [f"joint {j + 1}" for j in range(target.shape[1])])
        ax.set_title(f"{REFERENCE_LABELS[ref_name]}: fitness {result.fitness:.2f}")
        ax.set_xlabel("t [s] (the window after 2 s)")
    axes[0].legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{LABELS[name]} fitted by seed 001's GA (setpoints / each reference joint's peak)")
    fig.savefig(path, dpi=80)
    plt.close(fig)


def plot_switches(rows: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(rows), 1, figsize=(11, 1.6 * len(rows)), sharex=True, sharey=True)
    for ax, (name, setpoints) in zip(axes, rows.items(), strict=True):
        t = 0.01 * np.arange(setpoints.shape[0])
        ax.plot(t, np.degrees(setpoints[:, -1]), lw=0.8)
        for k in range(int(t[-1] // 5) + 1):
            ax.axvline(5 * k, color="0.7", lw=0.6)
        ax.set_ylabel(f"{LABELS[name]}\n[deg]", fontsize=8)
    axes[-1].set_xlabel("t [s]; a new gait of JUMP_SCHEDULE at every grey line")
    fig.suptitle("tail joint setpoint under parameter jumps (seed 000 fig. 6)")
    fig.savefig(path, dpi=80)
    plt.close(fig)
