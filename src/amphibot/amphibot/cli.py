"""The `amphibot` entry script: launch the graph, optimize, sweep, bench.

    amphibot launch   [--mode realtime|lockstep] [--world W] [--tracker head|camera] [--no-optimizer]
    amphibot optimize --world flat --frequency 1.0 --optimizer powell [--mode lockstep|realtime|inprocess]
                      [--protocol online|reset|swim] [--budget N] [--seed S] [--json] [--attach] [--out DIR]
    amphibot sweep    --world W --frequency F [--jobs N] [--json] [--overlay RUN_DIR]
    amphibot reproduce [--list] [--conditions C,...] [--runs 5] [--jobs N] [--scheduler ADDR|local]
                       [--mode inprocess|lockstep] [--out DIR] [--json]
    amphibot compare  [--world W] [--frequency F] [--optimizers a,b,...] [--seeds 5] [--budget 40] [--json]
    amphibot bench    [--json]
"""

from __future__ import annotations

import argparse
import math
import sys

from amphibot.graph import MODES, TRACKERS, Graph, graph_specs, supervise
from optimizer_node.optimizers import OPTIMIZER_NAMES
from optimizer_node.protocols import PROTOCOL_NAMES

WORLDS = ("flat", "slope_up", "slope_down", "water", "ground_to_water")


def _start_point(text: str) -> tuple[float, float, float]:
    """'A_DEG,PHI,ALPHA1' -> (A rad, Phi cycles, alpha_1)."""
    try:
        a_deg, phi, gain = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--start {text!r}: expected A_DEG,PHI,ALPHA1, e.g. 30,0.75,0.5") from None
    return (math.radians(a_deg), phi, gain)


def _launch(args: argparse.Namespace) -> int:
    specs = graph_specs(args.mode, args.world, args.tracker, optimizer=not args.no_optimizer)
    return supervise(Graph(specs))


def _optimize(args: argparse.Namespace) -> int:
    from amphibot.optimize import run_optimize

    return run_optimize(args)


def _sweep(args: argparse.Namespace) -> int:
    from amphibot.sweep import run_sweep

    return run_sweep(args)


def _reproduce(args: argparse.Namespace) -> int:
    from amphibot.reproduce import run_reproduce

    return run_reproduce(args)


def _compare(args: argparse.Namespace) -> int:
    from amphibot.compare import run_compare

    return run_compare(args)


def _bench(args: argparse.Namespace) -> int:
    from amphibot.bench import run_bench

    return run_bench(args)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="amphibot", description="AmphiBot II emulator: graph, optimization, sweeps, benchmark.")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("launch", help="start the four nodes (Ctrl-C stops them all)")
    p.add_argument("--mode", choices=MODES, default="realtime")
    p.add_argument("--world", choices=WORLDS, default="flat")
    p.add_argument("--tracker", choices=TRACKERS, default="head")
    p.add_argument("--no-optimizer", action="store_true", help="start only the sim bridge, CPG and tracker")
    p.set_defaults(func=_launch)

    p = sub.add_parser("optimize", help="run one online gait optimization")
    p.add_argument("--world", choices=WORLDS, default="flat")
    p.add_argument("--frequency", type=float, default=1.0, help="CPG frequency [Hz]")
    p.add_argument("--optimizer", choices=OPTIMIZER_NAMES, default="powell")
    p.add_argument("--mode", choices=("lockstep", "realtime", "inprocess"), default="lockstep")
    p.add_argument("--protocol", choices=PROTOCOL_NAMES, default=None,
                   help="evaluation protocol (default: swim in water and ground_to_water, online elsewhere; "
                        "simulation: the seed's simulated protocol, from the start pose, never voided)")
    p.add_argument("--budget", type=int, default=0, help="max valid evaluations (0: the optimizer's default)")
    p.add_argument("--start", type=_start_point, default=None, metavar="A_DEG,PHI,ALPHA1",
                   help="Powell's start point (default: the seed's centre point 30,0.75,0.5)")
    p.add_argument("--seed", type=int, default=0, help="tracker noise seed")
    p.add_argument("--noise", type=float, default=0.0, help="tracker noise per axis [m]")
    p.add_argument("--tracker", choices=TRACKERS, default="head")
    p.add_argument("--attach", action="store_true", help="drive a graph started by `amphibot launch`")
    p.add_argument("--run-id", default="", help="resume this run (or name a new one)")
    p.add_argument("--out", default="runs", help="folder for run folders")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=_optimize)

    p = sub.add_parser("sweep", help="the seed's systematic grid through the in-process runner")
    p.add_argument("--world", choices=WORLDS, default="flat")
    p.add_argument("--frequency", type=float, default=1.0)
    p.add_argument("--protocol", choices=PROTOCOL_NAMES, default=None)
    p.add_argument("--jobs", type=int, default=0, help="parallel processes (0: one per core)")
    p.add_argument("--overlay", default=None, help="run folder whose evaluations are drawn on the heatmap")
    p.add_argument("--out", default="runs", help="folder for the sweep folder")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_sweep)

    p = sub.add_parser("reproduce", help="seed 000's whole study: ten conditions, grid and Powell runs, a report")
    from amphibot.reproduce import add_arguments

    add_arguments(p)
    p.set_defaults(func=_reproduce)

    p = sub.add_parser("compare", help="the optimizers side by side against the grid, several seeds each")
    from amphibot.compare import add_arguments as add_compare_arguments

    add_compare_arguments(p)
    p.set_defaults(func=_compare)

    p = sub.add_parser("bench", help="speed and accuracy ratios measured side by side")
    p.add_argument("--json", action="store_true")
    p.add_argument("--seconds", type=float, default=60.0, help="length of the realtime and fixed-point runs [s]")
    p.set_defaults(func=_bench)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"amphibot: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
