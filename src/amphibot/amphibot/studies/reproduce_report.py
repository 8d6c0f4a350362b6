"""The report folder of `amphibot reproduce`: tables beside the seed's, figures, and the findings of sec. VIII.

Files: ``report.md`` (one table per condition, this emulator beside the seed; the
findings with true/false and their numbers), ``results.csv`` (one row per grid maximum
and per Powell run), ``evaluations.csv`` (every Powell evaluation), ``grid.csv`` (every
grid cell), ``summary.json`` (what ``--json`` prints), and one figure per experiment in
the style of the seed's figures 8, 10, 11, 13, 14 (``fig08_crawl.png``, ...): the grid
landscape as a heatmap with the runs' evaluations overlaid, and speed per evaluation,
one row per frequency; ``snapshots/<condition>.png``: each condition's optimum rendered
as a snapshot strip like the seed's figures 7, 9, 12 (:func:`amphibot.media.video.write_snapshots`,
rendered whenever the report is written, ``--rebuild`` included).

A condition's optimum is the best measured gait of its runs (what an operator keeps);
"median" is the median over the runs of each run's best speed.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
from pathlib import Path
from typing import Any

from amphibot.studies.conditions import CONDITIONS, Condition, seed_results
from amphibot.studies.findings import SLIDE, findings, sim_down_bounds, sim_down_lines

TARGET_FRACTION = 0.95
"""The median Powell run must reach this share of the grid maximum ..."""

TARGET_EVALUATIONS = 40
"""... with at most this many evaluations."""

def summarize_condition(cond: Condition, grid: list[dict], runs: list[dict]) -> dict[str, Any]:
    """Grid maximum, runs, medians and the target check of one condition."""
    cells = [g for g in grid if g["speed_mps"] is not None]
    grid_best = max(cells, key=lambda g: g["speed_mps"]) if cells else None
    runs = sorted(runs, key=lambda r: r["run"])
    bests = [r["best"]["speed_mps"] for r in runs if r["best"] is not None]
    median_best = statistics.median(bests) if bests else None
    median_evals = statistics.median([r["evaluations"] for r in runs]) if runs else None
    best_run = max((r for r in runs if r["best"] is not None), key=lambda r: r["best"]["speed_mps"], default=None)
    meets = (grid_best is not None and median_best is not None and median_evals is not None
             and all(r["status"] != "FAILED" for r in runs)
             and median_best >= grid_best["speed_mps"] - (1.0 - TARGET_FRACTION) * abs(grid_best["speed_mps"])
             and median_evals <= TARGET_EVALUATIONS)
    return {
        "name": cond.name, "medium": cond.medium, "world": cond.world, "frequency_hz": cond.frequency_hz,
        "preset": next((u.get("preset", "sim") for u in [*grid, *runs]), cond.preset),
        "protocol": cond.protocol, "description": cond.description,
        "grid_best": None if grid_best is None else {k: grid_best[k] for k in ("amplitude_deg", "phase_lag", "amplitude_gain", "speed_mps", "speed_blps")},
        "grid_cells": len(grid), "grid_voided": sum(g["voided"] for g in grid),
        "runs": [{**{k: r[k] for k in ("run", "seed", "status", "best", "evaluations", "voided", "iterations", "sim_s",
                                       "store")}, "start": r.get("start")}  # (no start before --start-spread)
                 for r in runs],
        "best": None if best_run is None else best_run["best"],
        "median_best_speed_mps": median_best,
        "median_vs_grid": None if grid_best is None or median_best is None or grid_best["speed_mps"] <= 0
        else median_best / grid_best["speed_mps"],
        "median_evaluations": median_evals,
        "median_iterations": statistics.median([r["iterations"] for r in runs]) if runs else None,
        "meets_target": bool(meets),
        "seed": cond.seed(),
    }


def write_report(folder: Path, conditions: list[Condition], results: list[dict], meta: dict) -> dict[str, Any]:
    """Write the report folder from the units' results; returns the summary (the ``--json`` object)."""
    folder.mkdir(parents=True, exist_ok=True)
    grid = [r for r in results if r["kind"] == "grid"]
    runs = [r for r in results if r["kind"] == "run"]
    summaries = {c.name: summarize_condition(c, [g for g in grid if g["condition"] == c.name],
                                             [r for r in runs if r["condition"] == c.name]) for c in conditions}
    found = findings(summaries, grid)
    bounds = sim_down_bounds(summaries)
    figures = _figures(folder, conditions, grid, runs)
    strips = _snapshot_strips(folder, summaries)
    for s in summaries.values():
        s["figure"] = figures.get(CONDITIONS[s["name"]].medium)
        s["snapshots"] = strips.get(s["name"])
    out = {**meta, "conditions": list(summaries.values()), "findings": found, "sim_down_bounds": bounds,
           "report": str((folder / "report.md").resolve())}
    _write_csvs(folder, summaries, grid, runs)
    (folder / "summary.json").write_text(json.dumps(out, indent=1) + "\n")
    (folder / "report.md").write_text(_markdown(out))
    return out


def _write_csvs(folder: Path, summaries: dict[str, dict], grid: list[dict], runs: list[dict]) -> None:
    with open(folder / "results.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["condition", "source", "amplitude_deg", "phase_lag", "amplitude_gain", "speed_mps", "speed_blps",
                    "evaluations", "voided", "iterations", "status"])
        for name, s in summaries.items():
            g = s["grid_best"]
            if g is not None:
                w.writerow([name, "grid_max", g["amplitude_deg"], g["phase_lag"], g["amplitude_gain"], g["speed_mps"],
                            g["speed_blps"], s["grid_cells"], s["grid_voided"], "", ""])
            for r in s["runs"]:
                b = r["best"] or {}
                w.writerow([name, f"powell_run_{r['run']}", b.get("amplitude_deg"), b.get("phase_lag"),
                            b.get("amplitude_gain"), b.get("speed_mps"), b.get("speed_blps"), r["evaluations"],
                            r["voided"], r["iterations"], r["status"]])
    with open(folder / "evaluations.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["condition", "run", "index", "attempt", "amplitude_deg", "phase_lag", "amplitude_gain", "speed_mps",
                    "voided", "reason", "sim_time_end_s"])
        for r in sorted(runs, key=lambda r: (r["condition"], r["run"])):
            for e in r["rows"]:
                w.writerow([r["condition"], r["run"], e["index"], e["attempt"], math.degrees(e["amplitude_rad"]),
                            e["phase_lag"], e["amplitude_gain"], e["speed_mps"], e["voided"], e["reason"],
                            e["sim_time_end_s"]])
    with open(folder / "grid.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["condition", "amplitude_deg", "phase_lag", "amplitude_gain", "speed_mps", "speed_blps", "voided"])
        for g in sorted(grid, key=lambda g: (g["condition"], g["amplitude_deg"], g["phase_lag"])):
            w.writerow([g["condition"], g["amplitude_deg"], g["phase_lag"], g["amplitude_gain"], g["speed_mps"],
                        g["speed_blps"], g["voided"]])


def _figures(folder: Path, conditions: list[Condition], grid: list[dict], runs: list[dict]) -> dict[str, str]:
    """One figure per medium (the seed's figure number in the file name); returns medium -> file name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    from amphibot.media.figures import legend_outside, path_key, run_groups, speed_scale, style, wrapped
    from amphibot.studies.sweep import draw_landscape

    names: dict[str, str] = {}
    for medium in dict.fromkeys(c.medium for c in conditions):
        rows = [c for c in conditions if c.medium == medium]
        fig, axes = plt.subplots(len(rows), 2, figsize=(12, 5.6 * len(rows)), squeeze=False, layout="constrained")
        for (ax_map, ax_speed), cond in zip(axes, rows, strict=True):
            cells = [g for g in grid if g["condition"] == cond.name]
            cond_runs = sorted((r for r in runs if r["condition"] == cond.name), key=lambda r: r["run"])
            draw_landscape(fig, ax_map, cells, [r["rows"] for r in cond_runs])
            ax_map.set_title(wrapped(f"{cond.description}, {cond.frequency_hz:.1f} Hz"), fontsize=10)

            def speeds_of(run: dict) -> list[float]:
                return [e["speed_mps"] for e in run["rows"] if not e["voided"]]

            groups = run_groups(cond_runs, key=lambda r: path_key(r["rows"]),
                                names=[f"{r['run']} (seed {r['seed']})" for r in cond_runs])
            for k, (label, members) in enumerate(groups):
                speeds = speeds_of(cond_runs[members[0]])
                if len(members) > 1:  # the same gaits: the speeds differ by the tracker noise only
                    spread = max(abs(a - b) for i in members for a, b in zip(speeds_of(cond_runs[i]), speeds, strict=True))
                    label += f" (speeds within {spread:.2g} m/s)"
                ax_speed.plot(range(len(speeds)), speeds, ls="-", ms=3, lw=0.7, label=label, **style(k))
            seed = cond.seed()
            ax_speed.axhline(seed["grid_max"]["speed_mps"], color="0.4", ls=":", label="seed's grid max")
            valid = [g["speed_mps"] for g in cells if g["speed_mps"] is not None]
            top = max(valid) if valid else None
            if top is not None:
                ax_speed.axhline(top, color="k", ls="--", label="grid max (this emulator)")
            everything = [v for r in cond_runs for v in speeds_of(r)] + [seed["grid_max"]["speed_mps"]]
            speed_scale(ax_speed, everything, top if top and top > 0 else None)
            ax_speed.xaxis.set_major_locator(MaxNLocator(integer=True))
            ax_speed.set_xlabel("evaluation")
            ax_speed.set_ylabel("speed [m/s]" + (" (symlog)" if ax_speed.get_yscale() == "symlog" else ""))
            ax_speed.set_title(f"speed per evaluation (seed fig. {cond.seed_figure})", fontsize=10)
            legend_outside(ax_speed, ncol=2)
        name = f"fig{rows[0].seed_figure:02d}_{medium}.png"
        fig.savefig(folder / name, dpi=90)
        plt.close(fig)
        names[medium] = name
    return names


def _snapshot_strips(folder: Path, summaries: dict[str, dict]) -> dict[str, str]:
    """Each condition's optimum as a snapshot strip (seed figs. 7, 9, 12): condition -> ``snapshots/<name>.png``."""
    from rich.console import Console

    from amphibot.media.video import gait_of, write_snapshots

    names: dict[str, str] = {}
    quiet = Console(stderr=True, quiet=True)
    for name, s in summaries.items():
        b = s["best"]
        if b is None:
            continue
        gait = gait_of(math.radians(b["amplitude_deg"]), b["phase_lag"], b["amplitude_gain"], s["frequency_hz"])
        rel = f"snapshots/{name}.png"
        write_snapshots(folder / rel, s["world"], gait, width=720, height=240, console=quiet)
        names[name] = rel
    return names


def _num(v: Any, fmt: str = ".3f") -> str:
    return "–" if v is None else format(v, fmt)


def _powell_text(out: dict) -> str:
    """``, Powell with name=value, ...`` for a study run with ``--powell``; nothing for the defaults."""
    given = out.get("powell") or []
    return "" if not given else ", Powell with " + ", ".join(f"{name}={value}" for name, value in given)


def _markdown(out: dict) -> str:
    lines = ["# Seed 000 reproduced: every condition, this emulator beside the seed", "",
             f"`amphibot reproduce`: {len(out['conditions'])} conditions, {out['runs']} Powell runs each (budget "
             f"{out['budget']} evaluations, tracker noise {out['noise_std_m']} m per axis, seeds {out['seed']}.."
             f"{out['seed'] + out['runs'] - 1}{_powell_text(out)}), grid at alpha_1 = 1 without noise; {out['wall_s']:.0f} s wall on "
             f"{out['jobs']} workers ({out['scheduler']}, {out['mode']}){_floor_text(out)}.", "",
             "Emulator rows: *best* is the best measured gait of the runs, *median* the median of the runs' best "
             "speeds. Seed rows: the optimum the text gives (see `optimum_is` in `seed_results.yaml`).", ""]
    for c in out["conditions"]:
        seed, g, b = c["seed"], c["grid_best"], c["best"]
        so = seed["optimum"]
        lines += [f"## {c['name']}: {c['description']}, {c['frequency_hz']:.1f} Hz (seed sec. {seed['section']}, "
                  f"fig. {seed['figure']})", "",
                  f"World `{c['world']}`, protocol `{c['protocol']}`. Target (median ≥ {TARGET_FRACTION:.0%} of the grid "
                  f"maximum with ≤ {TARGET_EVALUATIONS} evaluations, no run failed): "
                  f"**{'met' if c['meets_target'] else 'missed'}**"
                  + ("" if c["median_vs_grid"] is None else f" (median / grid max = {c['median_vs_grid']:.3f})") + ".",
                  "", "| | A [deg] | Φ | α₁ | speed [m/s] | [BL/s] | evaluations | iterations | grid max [m/s] |",
                  "|---|---|---|---|---|---|---|---|---|"]
        if b is not None:
            lines.append(f"| emulator, best | {b['amplitude_deg']:.1f} | {b['phase_lag']:.2f} | {b['amplitude_gain']:.2f} "
                         f"| {b['speed_mps']:.3f} | {b['speed_blps']:.3f} | {_num(c['median_evaluations'], 'g')} (median) "
                         f"| {_num(c['median_iterations'], 'g')} (median) | {_num(g and g['speed_mps'])} |")
        lines.append(f"| emulator, median | | | | {_num(c['median_best_speed_mps'])} | "
                     f"{_num(c['median_best_speed_mps'] and c['median_best_speed_mps'] / seed_results()['body_length_m'])} "
                     f"| | | |")
        lines.append(f"| seed | {so['amplitude_deg']} | {so['phase_lag']} | {so['amplitude_gain']} | {so['speed_mps']} | "
                     f"{so['speed_blps']} | {seed['evaluations']} | {seed['iterations']} | {seed['grid_max']['speed_mps']} |")
        if g is not None:
            lines += ["", f"Grid maximum here: A = {g['amplitude_deg']:.0f} deg, Φ = {g['phase_lag']:.2f} at "
                          f"{g['speed_mps']:.3f} m/s ({g['speed_blps']:.3f} BL/s); {c['grid_voided']} voided cell attempts."]
        lines += ["", "| run | seed | status | A [deg] | Φ | α₁ | best [m/s] | evaluations | voided | iterations |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in c["runs"]:
            rb = r["best"] or {}
            lines.append(f"| {r['run']} | {r['seed']} | {r['status']} | {_num(rb.get('amplitude_deg'), '.1f')} | "
                         f"{_num(rb.get('phase_lag'), '.2f')} | {_num(rb.get('amplitude_gain'), '.2f')} | "
                         f"{_num(rb.get('speed_mps'))} | {r['evaluations']} | {r['voided']} | {r['iterations']} |")
        bounds = out.get("sim_down_bounds")
        if c["medium"] == SLIDE and bounds:
            lines += ["", f"Downhill the seed's protocol bounds a straight slide's average speed to "
                      f"{bounds['frictionless_mps']:.1f} m/s (frictionless) and {bounds['with_mu_parallel_mps']:.1f} m/s "
                      f"(μ∥ = {bounds['mu_parallel']:g}): the seed's {so['speed_mps']} m/s is beyond both; compare the "
                      "optimum's shape, not its speed (see *sim_down as the seed's protocol makes it*)."]
        if seed["uncertain"]:
            lines += ["", "Uncertain seed readings: " + "; ".join(seed["uncertain"])]
        if c.get("figure"):
            lines += ["", f"![{c['name']}]({c['figure']})"]
        if c.get("snapshots"):
            lines += ["", "The best gait, the body every 0.12 s over one period (seed figs. 7, 9, 12; the oldest "
                      "snapshot yellow, the newest purple):", "", f"![{c['name']}: best gait]({c['snapshots']})"]
        lines.append("")
    if any(c["medium"] == SLIDE for c in out["conditions"]) and out.get("sim_down_bounds"):
        lines += ["## sim_down as the seed's protocol makes it", "", *sim_down_lines(out["sim_down_bounds"]), ""]
    lines += ["## Findings of seed sec. VIII on these results", "",
              "Each finding: the seed's sentence, the criterion (its threshold read off the seed's numbers where the "
              "seed gives them; *measured* where it gives none), the same test on the seed's own numbers "
              "(`seed_results.yaml`), and this emulator's verdict with its numbers.", ""]
    for i, f in enumerate(out["findings"], 1):
        lines += [f"### {i}. {f['claim']}: **{f['verdict'].upper()}**", "",
                  f"> \"{f['seed_sentence']}\" (seed sec. {f['seed_section']})", ""]
        if f.get("seed_context"):
            lines += ["Also read: " + "; ".join(f["seed_context"]), ""]
        lines += [f"- Criterion: {f['criterion']}.",
                  f"- The seed's own data: **{_seed_verdict(f)}**: {f['seed_evidence']}.",
                  f"- This emulator: **{f['verdict']}**: {f['evidence']}.", ""]
    return "\n".join(lines) + "\n"


def _seed_verdict(f: dict) -> str:
    """How the seed's own numbers fare under a finding's criterion."""
    return {True: "holds", False: "fails", None: "no threshold"}[f["seed_holds"]]


README_BEGIN = "<!-- amphibot reproduce: begin (regenerated by `amphibot reproduce --readme README.md`) -->"
README_END = "<!-- amphibot reproduce: end -->"


def readme_block(out: dict) -> str:
    """The README's measured table of a whole study: per condition, grid maximum, Powell median, seed."""
    lines = [README_BEGIN, "",
             f"`amphibot reproduce` ({len(out['conditions'])} conditions × (grid + {out['runs']} Powell runs"
             f"{_powell_text(out)}), "
             f"{out['jobs']} workers, {out['scheduler']}): **{out['wall_s']:.0f} s wall**{_floor_text(out)}.", "",
             "| condition | preset | grid max [m/s] | Powell median best [m/s] (/ grid) | median evaluations | "
             "best gait A°, Φ, α₁ | seed: optimum [m/s], grid max [m/s], evaluations | target |",
             "|---|---|---|---|---|---|---|---|"]
    for c in out["conditions"]:
        g, b, sd = c["grid_best"], c["best"], c["seed"]
        ratio = "" if c["median_vs_grid"] is None else f" ({c['median_vs_grid']:.3f})"
        gait = "–" if b is None else f"{b['amplitude_deg']:.1f}, {b['phase_lag']:.2f}, {b['amplitude_gain']:.2f}"
        lines.append(f"| {c['name']} | {c['preset']} | {_num(g and g['speed_mps'])} | {_num(c['median_best_speed_mps'])}{ratio} | "
                     f"{_num(c['median_evaluations'], 'g')} | {gait} | {sd['optimum']['speed_mps']}, "
                     f"{sd['grid_max']['speed_mps']}, {sd['evaluations']} | {'met' if c['meets_target'] else 'missed'} |")
    lines += ["", "Findings of seed sec. VIII on these results (each under the seed's own criterion; `report.md` "
              "quotes the seed and gives the numbers):", ""]
    for f in out["findings"]:
        lines.append(f"- {f['claim']}: **{f['verdict']}** (the seed's data: {_seed_verdict(f)}) — {f['key']}")
    lines += ["", README_END]
    return "\n".join(lines)


def _floor_text(out: dict) -> str:
    """The wall time against the physics floor and the evaluations the cache replayed (studies since they exist)."""
    if out.get("physics_floor_s") is None:
        return ""
    cache = out.get("cache")
    replayed = (f"{out.get('replayed_evaluations', 0)} evaluations replayed from the evaluation cache"
                if cache else "no evaluation cache")
    return (f", {out['wall_vs_physics_floor']:.2f} × its physics floor ({out['physics_steps'] / 1e6:.1f} M steps "
            f"at bare MuJoCo's cost on {out['physics_cores']} cores: {out['physics_floor_s']:.0f} s); {replayed}")


def split_readme(path: Path) -> tuple[str, str]:
    """The README's text before and after the measured block; ``ValueError`` naming the markers if absent."""
    text = path.read_text()
    if README_BEGIN not in text or README_END not in text:
        raise ValueError(f"--readme {path}: the markers {README_BEGIN!r} ... {README_END!r} are missing")
    head, rest = text.split(README_BEGIN, 1)
    return head, rest.split(README_END, 1)[1]


def update_readme(path: Path, out: dict) -> None:
    """Replace the block between the README markers with :func:`readme_block`."""
    head, tail = split_readme(path)
    path.write_text(head + readme_block(out) + tail)
