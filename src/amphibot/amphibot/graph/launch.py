"""Start the four-node graph as separate processes, supervise it, stop it cleanly.

Each node is the executable `ros2 run <package> <executable>` starts, resolved
through the ament index (``<prefix>/lib/<package>/<executable>``), with its
parameters as ``--ros-args -p name:=value``. Children run in their own process
groups (a terminal's Ctrl-C reaches only this supervisor, which then stops them in
order) and get SIGTERM if the supervisor itself dies (:func:`amphibot.children.die_with_parent`),
so no node outlives it.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from amphibot.children import die_with_parent
from lab_core.lockstep import OPTIMIZER, TRACKER
from lab_core.robot import RUN_MODES
from tracker_node.observation import SOURCES

TRACKERS = SOURCES
"""The tracker node's ``source`` values: ``amphibot --tracker``."""

@dataclass(frozen=True)
class NodeSpec:
    """One node process: package, executable, ROS parameters."""

    package: str
    executable: str
    parameters: dict[str, object] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.executable



class GraphFailure(RuntimeError):
    """A node of the launched graph died, or the graph did not answer in time: one line for the user (exit 1)."""

def resolve_executable(package: str, executable: str) -> Path:
    """``<prefix>/lib/<package>/<executable>`` from the ament index, as ros2run does."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise ValueError(f"Package '{package}' not found (is ros_ws/install/setup.bash sourced?)") from None
    path = Path(prefix) / "lib" / package / executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise ValueError(f"No executable found: {path}")
    return path


def _param_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_param_value(v) for v in value) + "]"
    return str(value)


def command_line(spec: NodeSpec) -> list[str]:
    cmd = [str(resolve_executable(spec.package, spec.executable)), "--ros-args"]
    for key, value in spec.parameters.items():
        cmd += ["-p", f"{key}:={_param_value(value)}"]
    return cmd


def graph_specs(
    mode: str = "realtime",
    world: str = "flat",
    tracker: str = "head",
    optimizer: bool = True,
    optimizer_parameters: dict[str, object] | None = None,
    extra: dict[str, dict[str, object]] | None = None,
    viewer: bool = False,
    foxglove_port: int = -1,
    link: dict[str, object] | None = None,
) -> list[NodeSpec]:
    """The AmphiBot graph: sim bridge, CPG, tracker and (optionally) optimizer and viewer nodes.

    ``foxglove_port`` >= 0 starts the viewer with its Foxglove WebSocket server on that port
    (0: any free one), bound to 127.0.0.1. ``link``: the CPG's radio link parameters
    (``link_loss``, ``link_latency_ms``, ``link_jitter_ms``, ``link_seed``); default: a perfect link.
    """
    if mode not in RUN_MODES:
        raise ValueError(f"mode = {mode!r}, allowed: {', '.join(RUN_MODES)}")
    if tracker not in TRACKERS:
        raise ValueError(f"tracker = {tracker!r}, allowed: {', '.join(TRACKERS)}")
    lockstep = mode == "lockstep"
    participants = [TRACKER] + ([OPTIMIZER] if optimizer else [])
    specs = [
        NodeSpec("sim_bridge", "sim_bridge", {"world": world, "mode": mode}),
        # In lockstep every stamp comes from the tick counter in the messages: the CPG and the
        # tracker need no /clock (one message less to handle per frame for each).
        NodeSpec("cpg_node", "cpg_node", {"mode": mode, "use_sim_time": not lockstep,
                                          **({"lockstep_participants": participants} if lockstep else {}),
                                          **(link or {})}),
        NodeSpec("tracker_node", "tracker_node", {"source": tracker, "world": world, "lockstep": lockstep,
                                                  "use_sim_time": not lockstep}),
    ]
    if optimizer:
        specs.append(NodeSpec("optimizer_node", "optimizer_node",
                              {"lockstep": lockstep, "use_sim_time": True, **(optimizer_parameters or {})}))
    if viewer or foxglove_port >= 0:  # no use_sim_time: it goes by the stamps of the states it shows
        specs.append(NodeSpec("viewer_node", "viewer_node", {"lockstep": lockstep, "foxglove_port": foxglove_port}))
    for spec in specs:
        spec.parameters.update((extra or {}).get(spec.name, {}))
    return specs


def hr18_graph_specs(mode: str = "realtime") -> list[NodeSpec]:
    """The HR18 graph (seed 002): its body in the sim bridge, its SH7145 board in the CPG node, the tracker
    on the trunk's marker (``/sim/led``, on sim time in either mode); the board walks p^(ini) from power-on.
    Lockstep: the bridge waits for the board at every tick (the tracker only watches)."""
    return _board_graph_specs("hr18", mode, {})


def nao_graph_specs(mode: str = "realtime", gait_file: str = "") -> list[NodeSpec]:
    """The NAO graph (seed 001): its body in the sim bridge, its gait program in the CPG node (``gait_file``:
    a gait JSON file, ``nao.gait.load_gait``; "" the hand-designed sinusoid gait), the tracker on the trunk's
    marker (``/sim/led``, on sim time in either mode); the board walks from power-on. Lockstep: the bridge
    waits for the board at every 5 ms tick (the tracker only watches)."""
    return _board_graph_specs("nao", mode, {"gait_file": gait_file} if gait_file else {})


def _board_graph_specs(robot: str, mode: str, board: dict[str, object]) -> list[NodeSpec]:
    """A humanoid's graph: its body (``sim_bridge.board_bridge``), its board with ``board``'s parameters, the
    tracker watching the marker."""
    if mode not in RUN_MODES:
        raise ValueError(f"mode = {mode!r}, allowed: {', '.join(RUN_MODES)}")
    return [
        NodeSpec("sim_bridge", "sim_bridge", {"robot": robot, "mode": mode}),
        NodeSpec("cpg_node", "cpg_node", {"robot": robot, "mode": mode, "use_sim_time": True, **board}),
        NodeSpec("tracker_node", "tracker_node", {"source": "head", "world": "flat", "lockstep": False,
                                                  "use_sim_time": True}),
    ]


def open_log(path: Path, cmd: list[str]) -> IO[str]:
    """A process's log, opened for appending with a header line naming the start and the command.

    Appended, never overwritten: a resumed run keeps the logs of its earlier attempts.
    """
    log = open(path, "a")  # noqa: SIM115 - closed by the caller's pump thread
    log.write(f"--- {time.strftime('%Y-%m-%d %H:%M:%S')} started: {' '.join(cmd)}\n")
    log.flush()
    return log


class Graph:
    """Supervised node processes with prefixed logs.

    ``sink`` receives each output line already prefixed with ``[node]``; by
    default lines go to stdout. Use as a context manager: leaving it stops
    every node (SIGINT, then SIGKILL after ``grace_s``).
    """

    def __init__(self, specs: list[NodeSpec], sink: Callable[[str], None] | None = None,
                 log_dir: Path | None = None, grace_s: float = 5.0) -> None:
        self.specs = specs
        self.grace_s = grace_s
        self._sink = sink or (lambda line: print(line, flush=True))
        self._log_dir = log_dir
        self.procs: dict[str, subprocess.Popen] = {}
        self._threads: list[threading.Thread] = []

    def start(self) -> Graph:
        commands = [(spec.name, command_line(spec)) for spec in self.specs]  # resolve all before starting any
        if self._log_dir is not None:
            self._log_dir.mkdir(parents=True, exist_ok=True)
        for name, cmd in commands:
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    start_new_session=True, preexec_fn=die_with_parent)
            self.procs[name] = proc
            log = open_log(self._log_dir / f"{name}.log", cmd) if self._log_dir is not None else None
            t = threading.Thread(target=self._pump, args=(name, proc.stdout, log), daemon=True)
            t.start()
            self._threads.append(t)
        return self

    def _pump(self, name: str, stream: IO[bytes], log: IO[str] | None) -> None:
        for raw in iter(stream.readline, b""):
            line = raw.decode(errors="replace").rstrip()
            if log is not None:
                log.write(line + "\n")
                log.flush()
            self._sink(f"[{name}] {line}")
        if log is not None:
            log.close()

    def log_path(self, name: str) -> Path | None:
        """Node ``name``'s log file, or None when this graph keeps no log files."""
        return None if self._log_dir is None else self._log_dir / f"{name}.log"

    def dead(self) -> tuple[str, int] | None:
        """The first node that exited, with its exit code, or None while all run."""
        for name, proc in self.procs.items():
            code = proc.poll()
            if code is not None:
                return name, code
        return None

    def stop(self) -> None:
        for proc in self.procs.values():
            if proc.poll() is None:
                try:
                    os.killpg(proc.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + self.grace_s
        for proc in self.procs.values():
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        for t in self._threads:
            t.join(timeout=2.0)

    def __enter__(self) -> Graph:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


class StopRequested(Exception):
    """SIGINT or SIGTERM arrived."""


def install_stop_handlers() -> None:
    """Turn SIGINT and SIGTERM into StopRequested in the main thread."""

    def handler(signum, _frame):
        raise StopRequested(signal.Signals(signum).name)

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


def supervise(graph: Graph, poll_s: float = 0.1) -> int:
    """Run until a signal (exit 0 after a clean stop) or until a node dies (exit 1, naming it)."""
    install_stop_handlers()
    try:
        graph.start()
        while True:
            dead = graph.dead()
            if dead is not None:
                name, code = dead
                log = graph.log_path(name)
                print(f"amphibot: node {name} exited with code {code}" + (f" (its log: {log})" if log else "")
                      + "; stopping the graph", file=sys.stderr, flush=True)
                return 1
            time.sleep(poll_s)
    except StopRequested as stop:
        print(f"amphibot: {stop}: stopping the graph", file=sys.stderr, flush=True)
        return 0
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        graph.stop()
