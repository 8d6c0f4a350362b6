"""The `amphibot` entry script: launch the graph, optimize, sweep, bench.

    amphibot launch   [--robot amphibot|hr18|nao] [--gait FILE (nao)] [--mode realtime|lockstep] [--world W] [--tracker head|camera] [--no-optimizer]
                      [--viewer] [--foxglove [PORT]] [--record DIR] [--log-dir DIR] [--link-loss P ...]
    amphibot optimize --world flat --frequency 1.0 --optimizer powell [--mode lockstep|realtime|inprocess]
                      [--protocol online|reset|swim] [--budget N] [--seed S] [--json] [--attach] [--out DIR]
                      [--record [DIR]]
    amphibot sweep    --world W --frequency F [--jobs N] [--json] [--overlay RUN_DIR]
    amphibot reproduce [--list] [--conditions C,...] [--runs 5] [--jobs N] [--scheduler ADDR|local]
                       [--mode inprocess|lockstep] [--out DIR] [--json]
    amphibot compare  [--world W] [--frequency F] [--optimizers a,b,...] [--seeds 5] [--budget 40] [--json]
                      [--grid-amplitudes DEG,...] [--grid-phase-lags PHI,...]
    amphibot tune     [--optimizer powell|kriging|bayes|...] [--candidates NAME=V,...;...] [--runs 5] [--json]
    amphibot bench    [--json]
    amphibot oscillators [--generations N] [--quick] [--seed S] [--out DIR] [--json]
    amphibot video    --world W --frequency F --gait A_DEG,PHI,ALPHA1 [--seconds S] [--camera top|side|follow]
                      [--fps 30] -o FILE.mp4
    amphibot snapshots --world W --frequency F --gait A_DEG,PHI,ALPHA1 [--seconds S] [--every 0.12] -o FILE.png
    amphibot library  add|list|show|export|build|plot [--library FILE] ...
    amphibot drive    [--world W] [--environment E] [--mode realtime|lockstep] [--blocked-joint J] [--headless]
"""

from __future__ import annotations

import argparse
import importlib
import math
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path

from amphibot.argtypes import (
    add_preset_argument,
    bounded,
    even_pixels,
    frequency,
    gait_point,
    jobs,
    refuse_amphibot_flags,
    seed,
)
from amphibot.graph.launch import (
    TRACKERS,
    Graph,
    GraphFailure,
    graph_specs,
    hr18_graph_specs,
    nao_graph_specs,
    supervise,
)
from lab_core.gait import AMPLITUDE_GAIN_MAX, AMPLITUDE_SIDE_MAX_RAD, PHASE_LAG_MAX_CYCLES
from lab_core.robot import RUN_MODES
from lab_core.robots import DEFAULT_ROBOT, ROBOT_NAMES
from lab_core.worlds import WORLD_NAMES
from optimizer_node.campaign import MAX_BUDGET
from optimizer_node.optimizers import OPTIMIZER_NAMES
from optimizer_node.protocols import PROTOCOL_NAMES
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER

GAIT_BOX = ((0.0, 2 * AMPLITUDE_SIDE_MAX_RAD), (-PHASE_LAG_MAX_CYCLES, PHASE_LAG_MAX_CYCLES), (0.0, AMPLITUDE_GAIN_MAX))
"""What a straight gait (A rad, Phi cycles, alpha_1) may be (lab_core.gait.GaitParams: A = A_L + A_R)."""
SEARCH_BOX = tuple(zip(DEFAULT_LOWER, DEFAULT_UPPER, strict=True))
"""The optimizers' search box (A rad, Phi cycles, alpha_1): where a start point must lie."""


TRACKER_HELP = "head: the head's position from the sim (cheap); camera: the overhead camera's LED tracking"


class _Help(argparse.HelpFormatter):
    """Help that shows each option's default, unless its text already says it or there is none to show."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (action.option_strings and "default" not in text and default not in (None, False, "", argparse.SUPPRESS)
                and not isinstance(action, argparse._HelpAction)):
            text += " (default: %(default)s)"
        return text


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one line, ``amphibot: error: ...``, the usage a ``-h`` away; help with defaults."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", _Help)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        message = re.sub(r"^argument [^:]+: (?=-)", "", message)  # the types' messages start with their flag
        self.exit(2, f"amphibot: error: {message} (usage: {self.prog} -h)\n")


SEARCH_BOX_WHY = (f" (the seed's search box around its grid, A 10..60 deg; the robot runs gaits up to "
                  f"{math.degrees(GAIT_BOX[0][1]):.1f} deg, the servos' range, but the optimizers search where "
                  "the seed did)")
"""Why the optimizers' box is narrower than what a gait may be."""
_start_point = gait_point("--start", "30,0.75,0.5", SEARCH_BOX, "the search box", SEARCH_BOX_WHY)
_gait = gait_point("--gait", "33,0.75,0.88", GAIT_BOX, "a gait's range")


def _output(suffixes: tuple[str, ...]):
    """An argparse type: -o FILE whose folder exists and that can be written (amphibot.media.video.output_problem)."""
    from amphibot.media.video import output_problem

    def parse(text: str) -> str:
        if (problem := output_problem(Path(text), suffixes)) is not None:
            raise argparse.ArgumentTypeError(f"-o {text!r}: {problem}")
        return text

    return parse


def _add_link_arguments(p: argparse.ArgumentParser, *, radio_needed: bool) -> None:
    """The emulated PC <-> robot radio link of the CPG node (lab_core.link.RadioLink).

    ``radio_needed``: the command needs gaits to reach the robot (an optimization), so a link
    that loses every copy is refused; ``amphibot launch`` allows it, a fault experiment.
    """
    from lab_core.link import LATENCY_MAX_S

    ms = LATENCY_MAX_S * 1e3
    if radio_needed:
        loss = bounded("--link-loss", 0.0, 1.0, below_hi=True, symbol="P",
                        why=": at 1 every copy is lost and no gait ever reaches the robot")
    else:
        loss = bounded("--link-loss", 0.0, 1.0)
    p.add_argument("--link-loss", type=loss, default=0.0, metavar="P",
                   help="radio link: probability that one copy of a gait or of its acknowledgement is lost "
                        + ("(0 <= P < 1)" if radio_needed else "(0..1; 1: the radio is dead, no gait gets through)"))
    p.add_argument("--link-latency-ms", type=bounded("--link-latency-ms", 0.0, ms, " ms"), default=0.0, metavar="L",
                   help="radio link: one-way latency [ms]; in lockstep the gait applies that much sim time later")
    p.add_argument("--link-jitter-ms", type=bounded("--link-jitter-ms", 0.0, ms, " ms"), default=0.0, metavar="J",
                   help="radio link: extra one-way delay, uniform in [0, J) [ms]")
    p.add_argument("--link-seed", type=int, default=0, help="radio link: seed of the drop and jitter draws")


def _link_parameters(args: argparse.Namespace) -> dict[str, object]:
    """The CPG node's link parameters from the flags; empty for a perfect link (the command lines stay as they were)."""
    if not (args.link_loss or args.link_latency_ms or args.link_jitter_ms):
        return {}
    return {"link_loss": args.link_loss, "link_latency_ms": args.link_latency_ms,
            "link_jitter_ms": args.link_jitter_ms, "link_seed": args.link_seed}


def _amphibot_graph_flags(args: argparse.Namespace) -> dict[str, bool]:
    """The AmphiBot graph's own flags -> whether each was given (``refuse_amphibot_flags``)."""
    return {"--preset": args.preset != "sim", "--world": args.world != "flat", "--tracker": args.tracker != "head",
            "--viewer": args.viewer, "--foxglove": args.foxglove is not None, "--link-*": bool(_link_parameters(args))}


def _refuse_nao_gait(args: argparse.Namespace) -> None:
    if args.gait:
        raise ValueError(f"--gait {args.gait}: the NAO graph's (--robot nao), not --robot {args.robot}'s")


def _amphibot_graph(args: argparse.Namespace) -> list:
    _refuse_nao_gait(args)
    return graph_specs(args.mode, args.world, args.tracker, optimizer=not args.no_optimizer, viewer=args.viewer,
                       foxglove_port=-1 if args.foxglove is None else args.foxglove, link=_link_parameters(args),
                       extra={"sim_bridge": {"preset": args.preset}} if args.preset != "sim" else None)


def _hr18_graph(args: argparse.Namespace) -> list:
    refuse_amphibot_flags(args.robot, _amphibot_graph_flags(args), "graph")
    _refuse_nao_gait(args)
    return hr18_graph_specs(args.mode)


def _nao_graph(args: argparse.Namespace) -> list:
    from nao.gait import load_gait

    refuse_amphibot_flags(args.robot, _amphibot_graph_flags(args), "graph")
    if not args.gait:
        return nao_graph_specs(args.mode)
    gait_file = str(Path(args.gait).resolve())  # the nodes may run elsewhere than here
    try:
        load_gait(gait_file)  # refused here in one line rather than by the board node after the bridge started
    except ValueError as exc:
        raise ValueError(f"--gait: {exc}") from None
    return nao_graph_specs(args.mode, gait_file)


ROBOT_GRAPHS = {"amphibot": _amphibot_graph, "hr18": _hr18_graph, "nao": _nao_graph}
"""The graph ``amphibot launch --robot`` starts, per robot."""


def _launch(args: argparse.Namespace) -> int:
    from amphibot.graph.domain import refusal, survey

    if args.robot not in ROBOT_GRAPHS:
        raise ValueError(f"--robot {args.robot}: no {args.robot} graph yet (graphs: {', '.join(ROBOT_GRAPHS)})")
    specs = ROBOT_GRAPHS[args.robot](args)
    if (line := refusal(survey(tuple(s.name for s in graph_specs(args.mode, viewer=True))))) is not None:
        print(f"amphibot launch: error: {line}", file=sys.stderr, flush=True)
        return 1
    log_dir = Path(args.log_dir or time.strftime("runs/launch-%Y%m%d-%H%M%S/logs"))
    graph = Graph(specs, log_dir=log_dir)
    print(f"amphibot: node logs in {log_dir}/<node>.log", file=sys.stderr, flush=True)
    if args.record is not None:
        from amphibot.graph.record import supervise_recorded

        return supervise_recorded(graph, Path(args.record))
    return supervise(graph)


def _optimize(args: argparse.Namespace) -> int:
    from amphibot.optimize import OptimizeOptions, run_optimize
    from optimizer_node.campaign import Request, parse_protocol_overrides

    link = _link_parameters(args)
    if link and args.attach:
        print("amphibot optimize: error: --link-* needs a graph this command starts or --mode inprocess "
              "(--attach: the running graph's CPG has its own; give them to `amphibot launch` instead)", file=sys.stderr)
        return 2
    request = Request(world=args.world, frequency_hz=args.frequency, optimizer=args.optimizer, protocol=args.protocol,
                      budget=args.budget, start=args.start, run_id=args.run_id or None,
                      protocol_overrides=parse_protocol_overrides(args.protocol_settings))
    return run_optimize(OptimizeOptions(
        request, mode=args.mode, tracker=args.tracker, noise_std_m=args.noise, seed=args.seed, attach=args.attach,
        out=Path(args.out), json=args.json, record=args.record, video=not args.no_video, link=link,
        preset=args.preset))


def _lazy(handler: str) -> Callable[[argparse.Namespace], int]:
    """The command handler ``module:function``, imported only when its command runs (a fast start)."""
    module, function = handler.split(":")

    def run(args: argparse.Namespace) -> int:
        return getattr(importlib.import_module(module), function)(args)

    return run


def _module_command(sub, name: str, module: str, text: str) -> None:
    """The command ``name`` of a module that declares its flags (``add_arguments``) and runs it (``run_<name>``)."""
    p = sub.add_parser(name, help=text)
    importlib.import_module(module).add_arguments(p)
    p.set_defaults(func=_lazy(f"{module}:run_{name}"))


def _library(args: argparse.Namespace) -> int:
    return args.library_func(args)


def _add_gait_arguments(p: argparse.ArgumentParser, settle_s: float, suffixes: tuple[str, ...],
                        size: tuple[int, int]) -> None:
    from amphibot.media.video import IMAGE_RANGE_PX, SECONDS_MAX_S

    p.add_argument("--world", choices=WORLD_NAMES, default="flat", help="the world: the robot's ground or water and its arena (README: Worlds)")
    add_preset_argument(p)
    p.add_argument("--frequency", type=frequency, default=1.0, help="CPG frequency [Hz]")
    p.add_argument("--gait", type=_gait, required=True, metavar="A_DEG,PHI,ALPHA1",
                   help="the gait: amplitude A [deg], phase lag Phi [cycles], head amplitude gain alpha_1")
    p.add_argument("--settle", type=bounded("--settle", 0.0, SECONDS_MAX_S, " s"), default=settle_s,
                   help=f"sim time before the first frame [s] (default {settle_s:g})")
    p.add_argument("-o", "--output", type=_output(suffixes), required=True,
                   help=f"the {'/'.join(suffixes)} file, in a folder that exists (an existing file is replaced)")
    p.add_argument("--width", type=even_pixels("--width", *IMAGE_RANGE_PX), default=size[0], help=f"image width [px], even (default {size[0]})")
    p.add_argument("--height", type=even_pixels("--height", *IMAGE_RANGE_PX), default=size[1],
                   help=f"image height [px], even (default {size[1]})")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="amphibot", description="AmphiBot II emulator: graph, optimization, sweeps, benchmark.")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("launch", help="start the four nodes (Ctrl-C stops them all)")
    p.add_argument("--robot", choices=ROBOT_NAMES, default=DEFAULT_ROBOT,
                   help="amphibot (seed 000, default), hr18 (seed 002: its body, its board walking p^(ini) and the "
                        "tracker; no optimizer node yet) or nao (seed 001: its body, its board walking --gait, the "
                        "tracker)")
    p.add_argument("--mode", choices=RUN_MODES, default="realtime",
                   help="realtime: sim time paced to the wall clock, the CPG on its own 10 ms loop; lockstep: "
                        "deterministic, as fast as the nodes answer")
    p.add_argument("--gait", metavar="FILE", default="",
                   help="--robot nao: the board's gait, a gait JSON file (the best_gait.json of `amphibot reproduce "
                        "--robot nao`, a Matsuoka CPG gait); default the hand-designed sinusoid gait")
    add_preset_argument(p)
    p.add_argument("--world", choices=WORLD_NAMES, default="flat", help="the world: the robot's ground or water and its arena (README: Worlds)")
    p.add_argument("--tracker", choices=TRACKERS, default="head", help=TRACKER_HELP)
    p.add_argument("--no-optimizer", action="store_true", help="start only the sim bridge, CPG and tracker")
    p.add_argument("--viewer", action="store_true", help="start the viewer node too (/tf, /viewer/markers)")
    p.add_argument("--foxglove", type=bounded("--foxglove", 0, 65535, integer=True, why=" (a TCP port; 0: any free one)"), nargs="?", const=8765, default=None, metavar="PORT",
                   help="start the viewer with a Foxglove WebSocket server on 127.0.0.1:PORT (default 8765; "
                        "0: any free port); the viewer logs the app URL")
    p.add_argument("--record", metavar="DIR", help="record every topic into the rosbag2 bag DIR (`ros2 bag record -a`)")
    p.add_argument("--log-dir", metavar="DIR", default="",
                   help="each node's output also goes to DIR/<node>.log, appended (default: runs/launch-<time>/logs)")
    _add_link_arguments(p, radio_needed=False)
    p.set_defaults(func=_launch)

    p = sub.add_parser("optimize", help="run one online gait optimization")
    p.add_argument("--world", choices=WORLD_NAMES, default="flat", help="the world: the robot's ground or water and its arena (README: Worlds)")
    add_preset_argument(p)
    p.add_argument("--frequency", type=frequency, default=1.0, help="CPG frequency [Hz]")
    p.add_argument("--optimizer", choices=OPTIMIZER_NAMES, default="powell",
                   help="powell (the seed's), grid (its 36 cells), genetic, kriging, cmaes, bayes, bobyqa, newuoa")
    p.add_argument("--mode", choices=("lockstep", "realtime", "inprocess"), default="lockstep",
                   help="lockstep: the four-node graph, deterministic; realtime: the graph paced to the wall "
                        "clock; inprocess: the same core objects in one process, no DDS (same numbers as lockstep)")
    p.add_argument("--protocol", choices=PROTOCOL_NAMES, default=None,
                   help="evaluation protocol (default: swim in water and ground_to_water, online elsewhere; "
                        "simulation: the seed's simulated protocol, from the start pose, never voided)")
    p.add_argument("--budget", type=bounded("--budget", 0, MAX_BUDGET, integer=True), default=0,
                   help=f"max valid evaluations, 0..{MAX_BUDGET} (0: the optimizer's default)")
    p.add_argument("--start", type=_start_point, default=None, metavar="A_DEG,PHI,ALPHA1",
                   help="the optimizer's start point, inside the search box A 0..60 deg, Phi 0..1.5, alpha_1 0..1 "
                        "(the seed's; gaits up to 80.2 deg run, e.g. with --gait or ros2 param, but are not "
                        "searched) (default: the seed's centre point 30,0.75,0.5)")
    p.add_argument("--protocol-settings", default="", metavar="NAME=NUMBER,...",
                   help="protocol settings over the world's defaults for a new run, e.g. settle_s=2,measure_s=4 "
                        "(a resumed run keeps its stored ones)")
    p.add_argument("--seed", type=seed, default=0, help="tracker noise seed")
    p.add_argument("--noise", type=bounded("--noise", 0.0, 1.0, " m"), default=0.0,
                   help="tracker noise per axis [m], 0..1")
    p.add_argument("--tracker", choices=TRACKERS, default="head", help=TRACKER_HELP)
    p.add_argument("--attach", action="store_true", help="drive a graph started by `amphibot launch`")
    p.add_argument("--run-id", default="", help="resume this run (or name a new one)")
    p.add_argument("--out", default="runs", help="folder for run folders")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--record", nargs="?", const="", default=None, metavar="DIR",
                   help="record every topic of the run into the rosbag2 bag DIR (default <run folder>/bag); "
                        "the goal is sent once the recorder has subscribed to all of the graph's topics")
    p.add_argument("--no-video", action="store_true",
                   help="skip the best gait's clip and snapshot strip (best.mp4, best_snapshots.png)")
    _add_link_arguments(p, radio_needed=True)
    p.set_defaults(func=_optimize)

    p = sub.add_parser("sweep", help="the seed's systematic grid through the in-process runner")
    p.add_argument("--world", choices=WORLD_NAMES, default="flat", help="the world: the robot's ground or water and its arena (README: Worlds)")
    add_preset_argument(p)
    p.add_argument("--frequency", type=frequency, default=1.0, help="CPG frequency [Hz]")
    p.add_argument("--protocol", choices=PROTOCOL_NAMES, default=None,
                   help="evaluation protocol of each cell (default: the world's: swim in water, online elsewhere)")
    p.add_argument("--jobs", type=jobs, default=0,
                   help="parallel processes (0: one per core)")
    p.add_argument("--overlay", default=None, help="run folder whose evaluations are drawn on the heatmap")
    p.add_argument("--out", default="runs", help="folder for the sweep folder")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.set_defaults(func=_lazy("amphibot.studies.sweep:run_sweep"))

    _module_command(sub, "reproduce", "amphibot.studies.reproduce",
                    "seed 000's whole study: ten conditions, grid and Powell runs, a report")

    _module_command(sub, "compare", "amphibot.studies.compare",
                    "the optimizers side by side against the grid, several seeds each")

    _module_command(sub, "tune", "amphibot.studies.tune",
                    "an optimizer's settings chosen on conditions the studies never judge (other frequencies)")

    _module_command(sub, "calibrate", "amphibot.studies.calibrate",
                    "fit the real preset to the seed's real-robot figures (CMA-ES, in stages)")

    p = sub.add_parser("bench", help="speed and accuracy ratios measured side by side")
    p.add_argument("--json", action="store_true", help="print the ratios as one JSON object")
    p.add_argument("--seconds", type=bounded("--seconds", 0.0, 3600.0, " s", above_lo=True, symbol="S"), default=60.0,
                   help="length of the realtime and fixed-point runs [s]")
    p.add_argument("--reproduce", action="store_true",
                   help="also run the whole reproduction without the cache (minutes) and report its wall time against "
                        "its physics floor (reproduce_vs_floor)")
    p.set_defaults(func=_lazy("amphibot.graph.bench:run_bench"))

    _module_command(sub, "oscillators", "amphibot.studies.oscillators",
                    "seed 001's oscillator models fitted by its GA (table 4.4), crawl, jumps")

    p = sub.add_parser("library", help="the gait library per environment and frequency, its interface functions")
    from amphibot.library import add_arguments as add_library_arguments

    add_library_arguments(p)
    p.set_defaults(func=_library)

    _module_command(sub, "drive", "amphibot.drive",
                    "terminal teleop: steer the robot by speed and direction (operator node)")

    from amphibot.media.video import (
        CAMERAS,
        EVERY_RANGE_S,
        FPS_RANGE,
        SECONDS_MAX_S,
        SNAPSHOT_CAMERAS,
        SNAPSHOT_EVERY_S,
        SNAPSHOT_SPAN_MAX_S,
        SNAPSHOT_SUFFIXES,
        VIDEO_SUFFIXES,
    )

    p = sub.add_parser("video", help="render a gait to an MP4 (headless MuJoCo, libx264)")
    _add_gait_arguments(p, settle_s=0.0, suffixes=VIDEO_SUFFIXES, size=(640, 480))
    p.add_argument("--seconds", type=bounded("--seconds", 0.0, SECONDS_MAX_S, " s", above_lo=True, symbol="S"),
                   default=10.0, help="length of the clip [s of sim time]")
    p.add_argument("--camera", choices=CAMERAS, default="follow",
                   help="top/side: a fixed camera framing the whole clip; follow: tracks the body")
    p.add_argument("--fps", type=bounded("--fps", *FPS_RANGE), default=30.0, help="frames per second of sim time")
    p.set_defaults(func=_lazy("amphibot.media.video:run_video"))

    p = sub.add_parser("snapshots", help="the body every 0.12 s on one image (seed fig. 7 style), a PNG")
    _add_gait_arguments(p, settle_s=2.0, suffixes=SNAPSHOT_SUFFIXES, size=(1200, 400))
    p.add_argument("--seconds", type=bounded("--seconds", 0.0, SNAPSHOT_SPAN_MAX_S, " s"), default=None,
                   help="span of the snapshots [s] (default: one gait period)")
    p.add_argument("--every", type=bounded("--every", *EVERY_RANGE_S, " s"), default=SNAPSHOT_EVERY_S,
                   help="time between snapshots [s]")
    p.add_argument("--camera", choices=SNAPSHOT_CAMERAS, default="top", help="the fixed camera every snapshot is taken from")
    p.set_defaults(func=_lazy("amphibot.media.video:run_snapshots"))
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"amphibot: error: {exc}", file=sys.stderr)
        return 2
    except GraphFailure as exc:  # a node died or did not answer: one line, as `amphibot optimize` says it
        print(f"amphibot: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
