"""`amphibot drive`: a terminal teleop that steers the emulated robot through the operator node.

Starts the graph (sim bridge, CPG, tracker, optimizer node) and the operator node
(``ros2 run optimizer_node operator``) unless ``--attach``, then shows a curses screen:
the wanted speed and turning input it sends on /operator/command (geometry_msgs/Twist,
re-sent at 5 Hz), and what the operator node reports on /operator/status: the gait the
interface functions chose, the library's predicted speed, the measured speed and heading,
a speed drop and a re-optimization.

Keys: w / up faster, s / down slower (by --speed-step m/s), a / left and d / right turn
(by --turn-step of the turning input), space straight, x stop, e next library
environment (the operator's ``environment`` parameter), r re-optimize now
(/operator/reoptimize), q quit (stops the graph it started).
"""

from __future__ import annotations

import argparse
import curses
import json
import math
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from amphibot.argtypes import add_preset_argument, bounded
from amphibot.graph.launch import GraphFailure
from lab_core.robot import RUN_MODES
from lab_core.worlds import WORLD_NAMES
from optimizer_node.operator_core import REOPTIMIZE_BUDGET_RANGE, SETTING_RANGES

DAY_S = 86_400.0
"""Longest --seconds and --wall-limit of a headless drive [s]."""
KEYS_HELP = ("w/up faster  s/down slower  a/left d/right turn  space straight\n"
             "x stop  e environment  r re-optimize  q quit")


class Teleop:
    """The ROS side: the command publisher, the status subscriber, parameter and re-optimize clients."""

    def __init__(self, turn_full_scale_rad_s: float) -> None:
        import rclpy
        from geometry_msgs.msg import Twist
        from rcl_interfaces.srv import SetParameters
        from std_msgs.msg import String
        from std_srvs.srv import Trigger

        from lab_core.ros import RELIABLE

        rclpy.init()
        self._rclpy = rclpy
        self._Twist = Twist
        self.node = rclpy.create_node("amphibot_drive")
        self.full_scale = turn_full_scale_rad_s
        self.pub = self.node.create_publisher(Twist, "/operator/command", RELIABLE)
        self.status: dict | None = None
        self.message = ""
        self.node.create_subscription(String, "/operator/status", self._on_status, RELIABLE)
        self.params = self.node.create_client(SetParameters, "/operator/set_parameters")
        self.reopt = self.node.create_client(Trigger, "/operator/reoptimize")
        self._SetParameters, self._Trigger = SetParameters, Trigger

    def _on_status(self, msg) -> None:
        self.status = json.loads(msg.data)

    def send(self, speed_mps: float, turn: float) -> None:
        msg = self._Twist()
        msg.linear.x = speed_mps
        msg.angular.z = turn * self.full_scale
        self.pub.publish(msg)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            self._rclpy.spin_once(self.node, timeout_sec=max(0.0, min(0.02, end - time.monotonic())))
            if time.monotonic() >= end:
                return

    def set_environment(self, name: str) -> None:
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue

        request = self._SetParameters.Request(parameters=[Parameter(
            name="environment", value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=name))])
        self.message = f"asking for environment {name} ..."
        self.params.call_async(request).add_done_callback(self._on_set)

    def _on_set(self, future) -> None:
        result = future.result().results[0]
        self.message = "environment switched" if result.successful else f"refused: {result.reason}"

    def reoptimize(self) -> None:
        self.message = "asking for a re-optimization ..."
        self.reopt.call_async(self._Trigger.Request()).add_done_callback(
            lambda f: setattr(self, "message", f.result().message))

    def close(self) -> None:
        self.node.destroy_node()
        self._rclpy.try_shutdown()


def _fmt(value, spec: str, none: str = "-") -> str:
    return none if value is None else format(value, spec)


def screen_lines(status: dict | None, speed: float, turn: float, message: str, environments: list[str]) -> list[str]:
    """The teleop screen as text lines (what the terminal shows)."""
    lines = ["AmphiBot II teleop (amphibot drive)", ""]
    lines.append(f"wanted speed {speed:.3f} m/s   turning input {turn:+.2f} (> 0: left)")
    if status is None:
        lines.append("waiting for the operator node (/operator/status) ...")
    else:
        g = status.get("gait")
        lines.append(f"world {status['world']}   environment {status['environment']}   state {status['state']}")
        lines.append(f"sim time {status['t_s']:.1f} s   top speed here {status['top_speed_mps']:.3f} m/s")
        lines.append(f"operator command {status['command']['speed_mps']:.3f} m/s, turn {status['command']['turn']:+.2f}")
        if g is not None:
            lines.append(f"gait: nu {g['frequency_hz']:.3f} Hz  A {g['amplitude_deg']:.1f} deg  Phi {g['phase_lag']:.2f}  "
                         f"alpha_1 {g['amplitude_gain']:.2f}  turn {g['turn']:+.2f}")
        measured = f"predicted {status['predicted_mps']:.3f} m/s   measured {_fmt(status['measured_mps'], '.3f')} m/s"
        if status["measured_mps"] is None:  # say why there is no number
            measured += ("  (the tracker does not see the robot: it left the arena; --follow tracks it beyond)"
                         if status.get("visible") is False else "  (measuring: the speed window is not full yet)")
        lines.append(measured)
        lines.append(f"heading {_fmt(status['heading_deg'], '+.0f')} deg   yaw rate {_fmt(status['yaw_rate_rad_s'], '+.2f')} rad/s")
        d = status.get("drop")
        if d:
            lines.append(f"speed drop at {d['t_s']:.1f} s: {d['measured_mps']:.3f} of {d['predicted_mps']:.3f} m/s "
                         f"({100 * d['ratio']:.0f} %)")
        r = status.get("reoptimization")
        if r:
            text = f"re-optimization in {r['world']} at {r['frequency_hz']:.2f} Hz: {r.get('evaluations', 0)} evaluations"
            if "best_speed_mps" in r:
                text += f", best {r['best_speed_mps']:.3f} m/s -> {r.get('new_environment')}"
            if "after_mps" in r:
                text += f"; before {_fmt(r.get('before_mps'), '.3f')} m/s, after {r['after_mps']:.3f} m/s"
            lines.append(text)
    lines += ["", f"library environments: {', '.join(environments) or '-'}", message, "", *KEYS_HELP.split("\n")]
    return lines


def _ui(stdscr, teleop: Teleop, speed: float, speed_step: float, turn_step: float, environments: list[str],
        check) -> None:
    """The terminal UI from the wanted ``speed`` [m/s]; each key moves it by ``speed_step`` [m/s], the turn by
    ``turn_step`` (of -1..1)."""
    curses.curs_set(0)
    stdscr.timeout(50)
    turn = 0.0
    last_send = 0.0
    while True:
        check()
        key = stdscr.getch()
        if key in (ord("q"), ord("Q")):
            teleop.send(0.0, 0.0)
            return
        if key in (ord("w"), curses.KEY_UP):
            speed += speed_step
        elif key in (ord("s"), curses.KEY_DOWN):
            speed = max(0.0, speed - speed_step)
        elif key in (ord("a"), curses.KEY_LEFT):
            turn = min(1.0, turn + turn_step)
        elif key in (ord("d"), curses.KEY_RIGHT):
            turn = max(-1.0, turn - turn_step)
        elif key == ord(" "):
            turn = 0.0
        elif key == ord("x"):
            speed = 0.0
        elif key == ord("e") and environments:
            current = teleop.status["environment"] if teleop.status else None
            nxt = environments[(environments.index(current) + 1) % len(environments)] if current in environments else environments[0]
            teleop.set_environment(nxt)
        elif key == ord("r"):
            teleop.reoptimize()
        if teleop.status is not None:  # the operator clips to its top speed: so does the screen
            speed = min(speed, teleop.status["top_speed_mps"])
        now = time.monotonic()
        if key != -1 or now - last_send > 0.2:
            teleop.send(speed, turn)
            last_send = now
        teleop.spin(0.02)
        stdscr.erase()
        height, width = stdscr.getmaxyx()
        for row, line in enumerate(screen_lines(teleop.status, speed, turn, teleop.message, environments)[:height]):
            stdscr.addnstr(row, 0, line, max(1, width - 1))
        stdscr.refresh()


def _headless(teleop: Teleop, speed: float, seconds: float, wall_limit_s: float, check) -> int:
    """No terminal UI: hold ``speed`` [m/s] straight for ``seconds`` of sim time (or until a re-optimization's
    gait has been measured, within ``wall_limit_s`` of wall time), print the drop and the re-optimization, the
    last status as JSON."""
    start = None
    seen_drop = seen_reopt = False
    deadline = time.monotonic() + wall_limit_s
    while time.monotonic() < deadline:
        check()
        teleop.send(speed, 0.0)
        teleop.spin(0.2)
        s = teleop.status
        if s is None:
            continue
        start = s["t_s"] if start is None else start
        if s["drop"] and not seen_drop:
            seen_drop = True
            d = s["drop"]
            print(f"t = {d['t_s']:.1f} s: speed drop, {d['measured_mps']:.3f} m/s measured against {d['predicted_mps']:.3f} "
                  f"predicted ({100 * d['ratio']:.0f} %) since {d['since_s']:.1f} s", file=sys.stderr, flush=True)
        r = s["reoptimization"] or {}
        if "best_speed_mps" in r and not seen_reopt:
            seen_reopt = True
            print(f"re-optimized ({r['evaluations']} evaluations, {r['protocol']}): first evaluation (the library's gait) "
                  f"{r['first_evaluation_mps']:.3f} m/s, best {r['best_speed_mps']:.3f} m/s -> {r['new_environment']}",
                  file=sys.stderr, flush=True)
        if "after_mps" in r or s["t_s"] - start >= seconds:
            print(json.dumps(s))
            return 0
    raise GraphFailure(f"--headless: no result within --wall-limit {wall_limit_s} s")


def drive_graph_specs(args: argparse.Namespace, library: Path) -> list:
    """The graph ``amphibot drive`` starts: the four nodes and the operator node.

    In lockstep the operator is a participant too (the graph waits for its gaits), and a person
    steering needs the robot at the speed of the world: the sim bridge paces the lockstep graph
    to the wall clock (``lockstep_realtime_factor`` = 1). ``--headless`` runs as fast as it goes.
    """
    from amphibot.graph.launch import NodeSpec, graph_specs
    from lab_core.lockstep import OPERATOR, OPTIMIZER, TRACKER

    lockstep = args.mode == "lockstep"
    bridge = {"blocked_joint": args.blocked_joint, **({"preset": args.preset} if args.preset != "sim" else {})}
    if lockstep and not args.headless:
        bridge["lockstep_realtime_factor"] = 1.0
    specs = graph_specs(args.mode, args.world, "head", optimizer=True,
                        extra={"sim_bridge": bridge, "tracker_node": {"follow": args.follow},
                               "cpg_node": {"lockstep_participants": [TRACKER, OPTIMIZER, OPERATOR]} if lockstep else {}})
    options = {"drop_window_s": args.drop_window, "drop_ratio": args.drop_ratio, "reoptimize_budget": args.budget}
    specs.append(NodeSpec("optimizer_node", "operator", {
        "library_path": str(library.resolve()), "world": args.world, "environment": args.environment,
        "lockstep": lockstep,
        "turn_full_scale_rad_s": args.turn_full_scale, "auto_reoptimize": args.auto_reoptimize,
        **{k: v for k, v in options.items() if v is not None}}))
    return specs


def run_drive(args: argparse.Namespace) -> int:
    from amphibot.graph.launch import Graph
    from optimizer_node.interface import InterfaceFunctions
    from optimizer_node.library import GaitLibrary

    library = Path(args.library)
    with GaitLibrary(library) as lib:  # read-only: a missing, foreign or damaged file is refused here
        environments = lib.environments()
        top = InterfaceFunctions(lib.require(args.environment)).max_speed_mps
    if not (math.isfinite(args.speed) and 0.0 <= args.speed <= top):
        raise ValueError(f"--speed {args.speed:g} m/s is out of range, allowed 0 <= --speed <= {top:.3f} m/s "
                         f"(the top speed of environment {args.environment!r} in {library})")
    graph = None
    if not args.attach:
        folder = Path(args.out) / datetime.now(timezone.utc).strftime(f"drive-%Y%m%d-%H%M%S-{args.world}")
        graph = Graph(drive_graph_specs(args, library), sink=lambda _line: None, log_dir=folder / "logs").start()

    def check() -> None:
        if graph is not None and (dead := graph.dead()) is not None:
            raise GraphFailure(f"node {dead[0]} exited with code {dead[1]} (logs in {folder / 'logs'})")

    teleop = Teleop(args.turn_full_scale)
    try:
        if args.headless:
            return _headless(teleop, args.speed, args.seconds, args.wall_limit, check)
        curses.wrapper(_ui, teleop, args.speed, args.speed_step, args.turn_step, environments, check)
    finally:
        teleop.close()
        if graph is not None:
            graph.stop()
    return 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--world", choices=WORLD_NAMES, default="flat", help="the world the sim runs")
    add_preset_argument(p)
    p.add_argument("--environment", default="flat", help="the library environment to start with")
    p.add_argument("--library", default="runs/gait_library.sqlite", help="the gait library (amphibot library build)")
    p.add_argument("--mode", choices=RUN_MODES, default="realtime",
                   help="realtime: paced to the wall clock; lockstep: deterministic, paced to the wall clock by the "
                        "sim bridge (as fast as the graph goes with --headless)")
    p.add_argument("--attach", action="store_true", help="drive a running graph with an operator node")
    p.add_argument("--speed", type=float, default=0.0, help="wanted speed at the start [m/s], 0 .. the environment's top speed in the library")
    p.add_argument("--speed-step", type=bounded("--speed-step", 0.0, 1.0, " m/s", above_lo=True, symbol="D"),
                   default=0.05, help="speed change per key [m/s], 0 < D <= 1")
    p.add_argument("--turn-step", type=bounded("--turn-step", 0.0, 2.0, above_lo=True, symbol="T"), default=0.25,
                   help="turning input change per key (of -1..1), 0 < T <= 2")
    p.add_argument("--turn-full-scale",
                   type=bounded("--turn-full-scale", *SETTING_RANGES["turn_full_scale_rad_s"], " rad/s"), default=1.0,
                   help="angular.z of a full turning input [rad/s]")
    p.add_argument("--blocked-joint", type=int, default=0, choices=range(0, 8), metavar="0..7",
                   help="a damaged module: this joint's servo holds 0 rad (0: none)")
    p.add_argument("--auto-reoptimize", action="store_true", help="re-optimize on a speed drop without asking")
    p.add_argument("--out", default="runs", help="folder for the drive's logs")
    p.add_argument("--headless", action="store_true",
                   help="no terminal UI: drive straight at --speed, print a speed drop and a re-optimization, "
                        "end with the status as JSON (after the re-optimized gait is measured, or --seconds)")
    p.add_argument("--seconds", type=bounded("--seconds", 0.0, DAY_S, " s", above_lo=True, symbol="S"), default=600.0,
                   help="--headless: sim time to drive at most [s]")
    p.add_argument("--wall-limit", type=bounded("--wall-limit", 0.0, DAY_S, " s", above_lo=True, symbol="W"),
                   default=900.0, help="--headless: wall time at most [s]")
    p.add_argument("--drop-window", type=bounded("--drop-window", *SETTING_RANGES["drop_window_s"], " s"), default=None,
                   help="the operator's drop_window_s [s]")
    p.add_argument("--drop-ratio", type=bounded("--drop-ratio", *SETTING_RANGES["drop_ratio"]), default=None,
                   help="the operator's drop_ratio")
    p.add_argument("--budget", type=bounded("--budget", *REOPTIMIZE_BUDGET_RANGE, integer=True), default=None,
                   help="the operator's reoptimize_budget")
    p.add_argument("--follow", action="store_true", help="the tracker follows the robot beyond the arena")
