"""`amphibot library add|list|show|export|build|plot`: the gait library (seed 000 sec. VIII).

The library itself (one SQLite file, its schema) is ``optimizer_node.library``; the
interface functions over it are ``optimizer_node.interface``. ``build`` fills it by
optimizing in process, one Powell run per frequency in parallel worker processes (only
plain parameters cross to a worker; each writes its own run store).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from amphibot.argtypes import add_preset_argument, bounded, jobs, numbers
from lab_core.gait import FREQUENCY_MAX_HZ
from lab_core.worlds import WORLD_NAMES
from optimizer_node.campaign import MAX_BUDGET
from optimizer_node.library import GaitLibrary, LibraryGait, check_library, code_version

DEFAULT_LIBRARY = "runs/gait_library.sqlite"
DEFAULT_FREQUENCIES = "0.2,0.5,0.8,1.1,1.4"


# --- add: run folders and reproduce reports -------------------------------------------------


def gaits_from_run_folder(folder: Path, environment: str | None, version: str) -> list[LibraryGait]:
    """The best gait of an ``amphibot optimize`` run folder (its summary.json).

    Raises ValueError naming summary.json (and the field) when it is unreadable, truncated or incomplete."""
    path = folder / "summary.json"
    try:
        s = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read the run summary ({exc})") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not a valid run summary (truncated or not JSON: {exc})") from None
    if not isinstance(s, dict):
        raise ValueError(f"{path}: not a run summary (a JSON {type(s).__name__}, expected an object)")
    best = s.get("best")
    if best is None:
        raise ValueError(f"{path}: the run has no valid evaluation (best = null)")
    try:
        return [LibraryGait(environment=environment or s["world"], frequency_hz=float(s["frequency_hz"]),
                            amplitude_rad=math.radians(best["amplitude_deg"]), phase_lag_cycles=best["phase_lag"],
                            amplitude_gain=best["amplitude_gain"], speed_mps=best["speed_mps"], world=s["world"],
                            optimizer=s.get("optimizer", ""), protocol=s.get("protocol", ""), preset=s.get("mode", ""),
                            run_id=s.get("run_id", ""), source=str(folder.resolve()), evaluations=s.get("evaluations"),
                            code_version=version)]
    except KeyError as exc:
        raise ValueError(f"{path}: not a complete run summary (no field {exc.args[0]!r})") from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from None


def gaits_from_reproduce(folder: Path, environment: str | None, version: str) -> list[LibraryGait]:
    """Per condition of an ``amphibot reproduce`` report (results.csv), its fastest optimizer run."""
    from amphibot.studies.conditions import CONDITIONS

    path = folder / "results.csv"
    try:
        with open(path, newline="") as fh:
            rows = [r for r in csv.DictReader(fh) if r["source"] != "grid_max" and r["speed_mps"]]
        best: dict[str, dict] = {}
        for r in rows:
            if r["condition"] not in best or float(r["speed_mps"]) > float(best[r["condition"]]["speed_mps"]):
                best[r["condition"]] = r
        out = []
        for name, r in sorted(best.items()):
            if name not in CONDITIONS:
                raise ValueError(f"unknown condition {name!r}")
            c = CONDITIONS[name]
            out.append(LibraryGait(environment=environment or c.world, frequency_hz=c.frequency_hz,
                                   amplitude_rad=math.radians(float(r["amplitude_deg"])),
                                   phase_lag_cycles=float(r["phase_lag"]), amplitude_gain=float(r["amplitude_gain"]),
                                   speed_mps=float(r["speed_mps"]), world=c.world, optimizer="powell",
                                   protocol=c.protocol, preset=name, run_id=r["source"], source=str(folder.resolve()),
                                   evaluations=int(r["evaluations"]) if r["evaluations"] else None,
                                   code_version=version))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path}: cannot read the reproduce results ({exc})") from None
    except KeyError as exc:
        raise ValueError(f"{path}: not a complete reproduce report (no column {exc.args[0]!r})") from None
    except (TypeError, ValueError) as exc:  # a short row gives None fields; a cut number fails float()
        raise ValueError(f"{path}: {exc}") from None
    return out


def gaits_from_path(path: Path, environment: str | None, version: str) -> list[LibraryGait]:
    if (path / "summary.json").is_file():
        return gaits_from_run_folder(path, environment, version)
    if (path / "results.csv").is_file():
        return gaits_from_reproduce(path, environment, version)
    raise ValueError(f"{path}: neither a run folder (summary.json) nor a reproduce report (results.csv)")


# --- build: one optimization per frequency, in parallel -------------------------------------


def optimize_frequency(world: str, frequency_hz: float, optimizer: str, protocol: str | None, budget: int,
                       store_path: str, run_id: str, preset: str = "sim") -> dict:
    """One in-process optimization (a worker process) on robot ``preset``; returns its best gait and counts as
    plain data."""
    from amphibot.inprocess import optimize_inprocess
    from optimizer_node.campaign import Request
    from optimizer_node.store import RunStore
    from sim_bridge.presets import load_preset

    request = Request(world=world, frequency_hz=frequency_hz, optimizer=optimizer, protocol=protocol,
                      budget=budget, run_id=run_id)
    t0 = time.monotonic()
    with RunStore(store_path) as store:
        outcome = optimize_inprocess(store, request, spec=load_preset(preset).spec)
        records = store.evaluations(outcome.driver.run_id)
    result = outcome.finished.result
    valid = [r for r in records if not r.voided]
    return {"world": world, "frequency_hz": frequency_hz, "optimizer": optimizer, "protocol": request.protocol_name,
            "run_id": outcome.driver.run_id, "store": store_path, "status": result.status.name,
            "best_x": None if result.best_x is None else [float(v) for v in result.best_x],
            "best_speed_mps": None if result.best_value is None else float(result.best_value),
            "evaluations": len(valid), "voided": len(records) - len(valid), "sim_s": outcome.sim_s,
            "wall_s": time.monotonic() - t0}


def _build_label(preset: str) -> str:
    return "build" if preset == "sim" else f"build-{Path(preset).stem}"


def run_build(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import Progress

    environment = args.environment or args.world
    check_library(args.library, "c")  # a foreign or damaged library is refused before the build, not after
    stamp = time.strftime("%Y%m%d-%H%M%S")
    folder = Path(args.runs_dir) / f"library-{stamp}-{environment}"
    folder.mkdir(parents=True, exist_ok=True)
    version = code_version()
    jobs = args.jobs or os.cpu_count() or 1
    t0 = time.monotonic()
    results = []
    with Progress(console=Console(stderr=True)) as bar, ProcessPoolExecutor(jobs) as pool:
        task = bar.add_task(f"library build: {environment}", total=len(args.frequencies))
        futures = [pool.submit(optimize_frequency, args.world, f, args.optimizer, args.protocol, args.budget,
                               str(folder / f"{f:g}Hz.sqlite"), f"library-{stamp}-{environment}-{f:g}Hz", args.preset)
                   for f in args.frequencies]
        for fut in futures:
            results.append(fut.result())
            bar.advance(task)
    added = []
    with GaitLibrary(args.library, mode="c") as lib:
        for r in results:
            if r["best_x"] is None:
                continue
            a, phi, gain = r["best_x"]
            added.append(lib.add(LibraryGait(environment=environment, frequency_hz=r["frequency_hz"], amplitude_rad=a,
                                             phase_lag_cycles=phi, amplitude_gain=gain, speed_mps=r["best_speed_mps"],
                                             world=r["world"], optimizer=r["optimizer"], protocol=r["protocol"],
                                             preset=args.label or _build_label(args.preset), run_id=r["run_id"],
                                             source=r["store"],
                                             evaluations=r["evaluations"], code_version=version)))
    out = {"environment": environment, "library": str(Path(args.library).resolve()), "runs_dir": str(folder.resolve()),
           "jobs": jobs, "wall_s": time.monotonic() - t0, "runs": results}
    (folder / "build.json").write_text(json.dumps(out, indent=2) + "\n")
    if args.json:
        print(json.dumps(out))
    else:
        for r in results:
            print(_build_line(r))
        print(f"{len(added)} gaits added to {args.library} ({out['wall_s']:.0f} s wall, {jobs} workers)")
    return 0 if len(added) == len(results) else 1


def _build_line(r: dict) -> str:
    if r["best_x"] is None:
        return f"{r['frequency_hz']:g} Hz: no valid evaluation ({r['status']})"
    a, phi, gain = r["best_x"]
    return (f"{r['frequency_hz']:g} Hz: A = {math.degrees(a):.1f} deg, Phi = {phi:.2f}, alpha_1 = {gain:.2f}: "
            f"{r['best_speed_mps']:.3f} m/s ({r['evaluations']} evaluations, {r['status']}, {r['wall_s']:.0f} s wall)")


# --- list, show, export, plot ----------------------------------------------------------------


def _line(g: LibraryGait) -> str:
    return (f"{g.environment:<16} {g.frequency_hz:5.2f} Hz  A {g.amplitude_deg:5.1f} deg  Phi {g.phase_lag_cycles:5.2f}  "
            f"alpha_1 {g.amplitude_gain:4.2f}  {g.speed_mps:6.3f} m/s  [{g.optimizer}/{g.protocol} {g.preset} "
            f"{g.run_id} {g.code_version} {g.created_utc}]")


def run_add(args: argparse.Namespace) -> int:
    version = code_version()
    gaits = [g for p in args.paths for g in gaits_from_path(Path(p), args.environment, version)]
    with GaitLibrary(args.library, mode="c") as lib:
        for g in gaits:
            print("added " + _line(lib.add(g)))
    return 0


def run_list(args: argparse.Namespace) -> int:
    with GaitLibrary(args.library) as lib:
        rows = lib.entries(args.environment) if args.all else lib.best(args.environment)
    if args.json:
        print(json.dumps([g.to_dict() for g in rows]))
    else:
        for g in rows:
            print(_line(g))
        if not rows:
            print(f"{args.library}: no gaits" + (f" for {args.environment!r}" if args.environment else ""))
    return 0


def run_show(args: argparse.Namespace) -> int:
    from optimizer_node.interface import InterfaceFunctions

    with GaitLibrary(args.library) as lib:
        rows = lib.require(args.environment)
    f = InterfaceFunctions(rows)
    out = {"environment": args.environment, "gaits": [g.to_dict() for g in rows],
           "max_speed_mps": f.max_speed_mps, "interface": []}
    for speed in [f.max_speed_mps * k / 4 for k in range(1, 5)]:
        g = f.gait(speed, 0.0)
        out["interface"].append({"speed_mps": speed, "frequency_hz": g.frequency_hz,
                                 "amplitude_deg": math.degrees(g.amplitude_rad), "phase_lag": g.phase_lag_cycles,
                                 "amplitude_gain": g.amplitude_gain})
    if args.json:
        print(json.dumps(out))
        return 0
    for g in rows:
        print(_line(g))
    print(f"interface functions (fastest {f.max_speed_mps:.3f} m/s):")
    for r in out["interface"]:
        print(f"  wanted {r['speed_mps']:.3f} m/s -> nu {r['frequency_hz']:.3f} Hz, A {r['amplitude_deg']:.1f} deg, "
              f"Phi {r['phase_lag']:.2f}, alpha_1 {r['amplitude_gain']:.2f}")
    return 0


def run_export(args: argparse.Namespace) -> int:
    with GaitLibrary(args.library) as lib:
        rows = lib.entries(args.environment) if args.all else lib.best(args.environment)
    dicts = [g.to_dict() for g in rows]
    fh = open(args.output, "w", newline="") if args.output else sys.stdout  # noqa: SIM115
    try:
        if args.format == "json":
            fh.write(json.dumps(dicts, indent=1) + "\n")
        else:
            fields = list(dicts[0]) if dicts else list(LibraryGait.__dataclass_fields__) + ["amplitude_deg"]
            w = csv.DictWriter(fh, fieldnames=fields)
            w.writeheader()
            w.writerows(dicts)
    finally:
        if fh is not sys.stdout:
            fh.close()
    return 0


def plot_interface(functions: list, path: Path) -> None:
    """The interface functions of each environment over ν (like the seed's ref. [3]) and the turning map."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, 5, figsize=(19, 3.8))
    for k, f in enumerate(functions):
        colour = f"C{k}"
        nu = np.linspace(0.02, f.frequencies_hz[-1], 300)
        nu_shape = np.linspace(f.frequencies_hz[0], f.frequencies_hz[-1], 300)
        shapes = np.array([f.shape(v) for v in nu_shape])
        pts = f.gaits
        for ax, values, points in ((axes[0], np.degrees(shapes[:, 0]), [g.amplitude_deg for g in pts]),
                                   (axes[1], shapes[:, 1], [g.phase_lag_cycles for g in pts]),
                                   (axes[2], shapes[:, 2], [g.amplitude_gain for g in pts])):
            ax.plot(nu_shape, values, "-", color=colour, label=f.environment)
            ax.plot(f.frequencies_hz, points, "o", color=colour)
        axes[3].plot(nu, [f.predicted_speed(v) for v in nu], "-", color=colour, label=f.environment)
        axes[3].plot(f.frequencies_hz, [g.speed_mps for g in pts], "o", color=colour)
        u = np.linspace(-1, 1, 101)
        mid = f.gait(f.max_speed_mps / 2, 0.0)
        sides = np.array([[g.amplitude_left_rad, g.amplitude_right_rad] for g in (f.gait(f.max_speed_mps / 2, v) for v in u)])
        axes[4].plot(u, np.degrees(sides[:, 0]), "-", color=colour, label=f"{f.environment} A_L ({mid.frequency_hz:.2f} Hz)")
        axes[4].plot(u, np.degrees(sides[:, 1]), "--", color=colour, label=f"{f.environment} A_R")
    for ax, label in zip(axes, ("A [deg]", "Φ [cycles]", "α1", "predicted speed [m/s]"), strict=False):
        ax.set_xlabel("ν [Hz]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[3].set_title("speed: ν for a wanted speed")
    axes[4].set_xlabel("turning input u (> 0: left)")
    axes[4].set_ylabel("side amplitude [deg]")
    axes[4].set_title("turning at half the top speed")
    axes[4].legend(fontsize=6)
    axes[4].grid(alpha=0.3)
    fig.suptitle("interface functions: library optima (dots), PCHIP interpolation over ν (lines)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run_plot(args: argparse.Namespace) -> int:
    from optimizer_node.interface import InterfaceFunctions

    with GaitLibrary(args.library) as lib:
        envs = [e.strip() for e in args.environments.split(",") if e.strip()] if args.environments else lib.environments()
        functions = [InterfaceFunctions(lib.require(e)) for e in envs]
    if not functions:
        raise ValueError(f"{args.library}: no gaits to plot")
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    plot_interface(functions, out)
    print(f"wrote {out}")
    return 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    from optimizer_node.optimizers import OPTIMIZER_NAMES
    from optimizer_node.protocols import PROTOCOL_NAMES

    sub = p.add_subparsers(dest="library_command", required=True)

    def command(name: str, text: str, func):
        q = sub.add_parser(name, help=text)
        q.add_argument("--library", default=DEFAULT_LIBRARY, help=f"the library's SQLite file (default {DEFAULT_LIBRARY})")
        q.set_defaults(library_func=func)
        return q

    q = command("add", "add the best gait of run folders / reproduce reports", run_add)
    q.add_argument("paths", nargs="+", help="run folders (summary.json) or reproduce report folders (results.csv)")
    q.add_argument("--environment", default=None, help="library key (default: the run's world)")
    q = command("list", "the gait in use per environment and frequency", run_list)
    q.add_argument("--environment", default=None, help="only this environment (flat, water, ...)")
    q.add_argument("--all", action="store_true", help="every row, not only the fastest per frequency")
    q.add_argument("--json", action="store_true", help="print as JSON")
    q = command("show", "one environment's gaits and its interface functions", run_show)
    q.add_argument("environment", help="the library key to show (flat, water, ...)")
    q.add_argument("--json", action="store_true", help="print as JSON")
    q = command("export", "the library as CSV or JSON", run_export)
    q.add_argument("--environment", default=None, help="only this environment (flat, water, ...)")
    q.add_argument("--all", action="store_true", help="every stored gait, not only the best per environment and frequency")
    q.add_argument("--format", choices=("csv", "json"), default="csv", help="the table's format")
    q.add_argument("-o", "--output", default=None, help="file (default stdout)")
    q = command("build", "fill the library by optimizing at several frequencies (parallel, in process)", run_build)
    q.add_argument("--world", choices=WORLD_NAMES, default="flat", help="the world: the robot's ground or water and its arena (README: Worlds)")
    q.add_argument("--environment", default=None, help="library key (default: the world)")
    q.add_argument("--frequencies", type=numbers("--frequencies", 0.0, FREQUENCY_MAX_HZ, " Hz", above_lo=True, symbol="f"),
                   default=DEFAULT_FREQUENCIES,
                   help=f"comma-separated CPG frequencies [Hz] (default {DEFAULT_FREQUENCIES})")
    q.add_argument("--optimizer", choices=OPTIMIZER_NAMES, default="powell", help="the optimizer of each frequency's run")
    q.add_argument("--protocol", choices=PROTOCOL_NAMES, default=None,
                   help="evaluation protocol (default: swim in water, online elsewhere)")
    q.add_argument("--budget", type=bounded("--budget", 0, MAX_BUDGET, integer=True), default=0,
                   help=f"max valid evaluations per frequency, 0..{MAX_BUDGET} (0: optimizer default)")
    q.add_argument("--jobs", type=jobs, default=0, help="parallel processes (0: one per core)")
    add_preset_argument(q)
    q.add_argument("--label", default=None,
                   help="label stored with each gait (default: build, or build-<preset> on a preset other than sim)")
    q.add_argument("--runs-dir", default="runs", help="folder for the build's run stores")
    q.add_argument("--json", action="store_true", help="print as JSON")
    q = command("plot", "plot the interface functions (A, Phi, alpha_1, speed over nu; turning)", run_plot)
    q.add_argument("--environments", default="", help="comma-separated (default: all)")
    q.add_argument("-o", "--output", default="docs/library/interface.png", help="the PNG file to write")
