"""`amphibot bench`: speed and accuracy ratios measured side by side in one run.

Prints one JSON object (with --json) with:

- ``inprocess_vs_bare_mujoco``: physics steps/s of the in-process runner (CPG,
  servos, tracker, wheel law) over plain ``mj_step`` on the same model: the
  physics-only model without the visual geoms, which the in-process runner uses
  (``bare_mujoco_steps_per_s``; goal >= 0.8); the median of the ratios of
  ``inprocess_rounds`` interleaved rounds (bare, in-process, wrapper, bare again);
- ``lockstep_graph_vs_bare_mujoco``: the same for the lockstep graph (sim bridge, CPG,
  tracker processes; the tracker its only participant, so the CPG releases ticks up to
  ``lockstep_frames_ahead`` frames past the tracker's last acknowledgement), over plain ``mj_step`` on
  the model the bridge steps, which has no visual-only geoms, bracketing the graph run
  (``bare_mujoco_bridge_model_steps_per_s``); ``bare_mujoco_full_model_steps_per_s`` is
  the model with them, the one on ``/sim/description`` that renderers use;
  ``lockstep_one_frame_per_round_vs_bare_mujoco``: the same graph with ``lockstep_frames_ahead:=1`` (one round
  of messages per frame, as with an optimizer in the barrier), right after it; ``lockstep_frames_ahead_speedup``
  their ratio of ticks per second;
- ``dds_round_trip_ms`` (and ``_p90``): a ping-pong between two processes spun like the
  graph's nodes (:mod:`amphibot.graph.dds_probe`), the transport's own limit;
  ``lockstep_wall_ms_per_frame``: the lockstep graph's wall time per tracker frame (15 Hz
  of sim time, 6.67 ticks), beside ``lockstep_physics_ms_per_frame`` (bare MuJoCo for
  those ticks) and ``lockstep_frame_in_round_trips`` (one frame is three one-way hops:
  bridge -> tracker -> CPG -> bridge, i.e. 1.5 round trips, plus the physics);
- ``realtime_period_p99_error_ms`` and ``realtime_missed_ticks``: the realtime CPG's
  10 ms period, as the wake-up error of its loop after each deadline: the worst p99
  and the sum of missed ticks of the CPG's own 10 s reports that fall inside the
  ``--seconds`` measuring window (goal < 1 ms, zero missed); ``realtime_normal_scheduling_*``: the same for
  30 s with the CPG's ``realtime_priority:=0``, as where the system refuses SCHED_FIFO; ``realtime_received_*``: the same
  period as a subscriber in another process receives the setpoints (adds DDS
  delivery and the subscriber's own scheduling);
- ``optimization_physics_share``: of the CPU time of one in-process optimization run as the studies run them
  (flat ground, 1 Hz, ``simulation`` protocol, Powell, 12 evaluations, 1 cm tracker noise), the share spent in the
  C run of ticks (``sim_bridge._step_c.step_rows``: servos, wheel law, MuJoCo's step): what no change that computes
  the same steps can save;
- ``fixed_point_max_error_deg``: the MCU's fixed-point setpoints against the float64
  reference over ``--seconds`` with parameter jumps (goal < 0.5 deg);
- with ``--reproduce``: ``reproduce_vs_floor``, the wall time of ``amphibot reproduce --no-cache`` run now over
  its physics floor (its physics steps x bare ``mj_step`` cost / its cores, ``amphibot.studies.floor``), with
  ``reproduce_wall_s``, ``reproduce_physics_floor_s``, ``reproduce_physics_steps``;
- ``speeds``: the issue's reference gait (1 Hz, A = 40 deg, Phi = 0.75, alpha_1 = 1)
  on flat ground, the +15 deg slope and in water, m/s and body lengths/s.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import time

import numpy as np

from lab_core.lockstep import FRAMES_AHEAD
from lab_core.robot import BODY_LENGTH_M, TRACKER_RATE_HZ

NORMAL_SCHEDULING_S = 30.0
"""The realtime graph again with the CPG's ``realtime_priority:=0`` (normal scheduling): 30 s, its 10 s reports."""
BENCH_ROUNDS = 7
ROUND_SIM_S = 3.0
"""In-process against bare MuJoCo: 7 interleaved rounds of 3 s of sim time each."""


def optimization_physics_share(budget: int = 12) -> float:
    """See the module docstring: CPU seconds inside ``_step_c.step_rows`` over the run's CPU seconds. The module's
    ``step_rows`` is wrapped by a timer for the run (one call per batch: the wrapper adds well under 1 %)."""
    import tempfile
    from pathlib import Path

    import sim_bridge.sim as sim_module
    from amphibot.inprocess import optimize_inprocess
    from optimizer_node.campaign import Request
    from optimizer_node.store import RunStore

    inside = [0.0]
    real = sim_module._step_c
    if real is None:
        return math.nan

    class _Timed:
        bind = real.bind

        @staticmethod
        def step_rows(*args):
            start = time.process_time()
            try:
                return real.step_rows(*args)
            finally:
                inside[0] += time.process_time() - start

    sim_module._step_c = _Timed  # type: ignore[assignment]
    try:
        with tempfile.TemporaryDirectory(prefix="bench-share-") as tmp:
            start = time.process_time()
            optimize_inprocess(RunStore(Path(tmp) / "store.sqlite"),
                               Request(world="flat", frequency_hz=1.0, protocol="simulation", budget=budget),
                               noise_std_m=0.01)
            total = time.process_time() - start
    finally:
        sim_module._step_c = real
    return inside[0] / total


def inprocess_steps_per_s(world: str = "flat", sim_seconds: float = 10.0) -> float:
    from amphibot.inprocess import InProcessLab

    lab = InProcessLab(world)
    start = time.perf_counter()
    lab.run(sim_seconds, on_observation=lambda _obs: None)
    return lab.tick * lab.sim.n_substeps / (time.perf_counter() - start)


SWIM_SETTLE_S = 1.5
"""In water the speed is measured as the swim protocol does: after 1.5 s, until the end line."""


def reference_speeds(sim_seconds: float = 20.0, settle_s: float = 5.0) -> dict:
    """Net head speed of the reference gait per world, after a settle time (sim ground truth).

    In the aquarium (a world with an end line) the window starts after ``SWIM_SETTLE_S``
    and ends where the head crosses the end line, before the glass at the far end.
    """
    from amphibot.inprocess import InProcessLab
    from lab_core.robot import TICK_NS

    out = {}
    for world in ("flat", "slope_up", "water"):
        lab = InProcessLab(world)
        end_line = lab.sim.world.end_line_x_m
        lab.run(SWIM_SETTLE_S if end_line is not None else settle_s)
        x0, y0, _ = lab.sim.head_pose()
        t0 = lab.time_s
        for _ in range(round((sim_seconds - settle_s) * 1e9 / TICK_NS)):
            lab.step()
            if end_line is not None and lab.sim.head_pose()[0] >= end_line:
                break
        x1, y1, _ = lab.sim.head_pose()
        duration = lab.time_s - t0
        forward = (x1 - x0) / duration
        out[world] = {"forward_speed_mps": forward, "forward_speed_blps": forward / BODY_LENGTH_M,
                      "lateral_drift_m": y1 - y0, "window_s": duration}
    return out


def _graph_probe(mode: str, seconds: float, topic: str, lines: list[tuple[float, str]] | None = None,
                 cpg: dict[str, object] | None = None):
    """Start the graph (no optimizer), return receive times of ``topic`` and sim time covered.

    ``lines`` collects the nodes' log lines (for the CPG's own timing report). ``cpg``: parameters of the CPG
    node (``lockstep_frames_ahead``, ``realtime_priority``).
    """
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from amphibot.graph.launch import Graph, graph_specs

    def sink(line: str) -> None:
        if lines is not None:
            lines.append((time.monotonic(), line))

    graph = Graph(graph_specs(mode, "flat", "head", optimizer=False, extra={"cpg_node": cpg or {}}), sink=sink).start()
    rclpy.init()
    node = rclpy.create_node("amphibot_bench")
    stamps: list[float] = []
    sim: list[float] = []
    try:
        if topic == "/clock":
            node.create_subscription(Clock, "/clock", lambda m: (stamps.append(time.monotonic()),
                                                                 sim.append(m.clock.sec + m.clock.nanosec * 1e-9)),
                                     QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        else:
            node.create_subscription(JointState, topic, lambda m: stamps.append(time.monotonic()),
                                     QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        deadline = time.monotonic() + 60.0
        while not stamps and time.monotonic() < deadline:  # graph up and discovered
            rclpy.spin_once(node, timeout_sec=0.1)
        warm = time.monotonic() + 2.0
        while time.monotonic() < warm:
            rclpy.spin_once(node, timeout_sec=0.05)
        stamps.clear()
        sim.clear()
        start = time.monotonic()
        end = start + seconds
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        if lines is not None:  # keep the log lines of the measuring window only
            lines[:] = [(t, line) for t, line in lines if start <= t <= end]
        return stamps, sim
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        graph.stop()


def _timing_windows(lines: list[tuple[float, str]]) -> list[re.Match]:
    """The CPG's own 10 s window reports (p99, max, missed) among the log lines of a measuring window."""
    found = [re.search(r"p99 ([0-9.]+) ms, max ([0-9.]+) ms, missed (\d+)", line)
             for _t, line in lines if "realtime loop (last 10 s)" in line]
    return [m for m in found if m]


def reproduce_floor() -> dict:
    """``amphibot reproduce --no-cache`` in a child process, on this machine now: its wall time, its physics floor
    (``amphibot.studies.floor``: its physics steps at bare MuJoCo's cost, over its cores) and their ratio."""
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory(prefix="bench-reproduce-") as tmp:
        proc = subprocess.run([sys.executable, "-m", "amphibot.cli", "reproduce", "--no-cache", "--out",
                               f"{tmp}/reproduce", "--json"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"bench --reproduce: amphibot reproduce failed: {proc.stderr[-2000:]}")
    summary = json.loads(proc.stdout)
    return {"reproduce_wall_s": summary["wall_s"], "reproduce_physics_steps": summary["physics_steps"],
            "reproduce_physics_floor_s": summary["physics_floor_s"], "reproduce_cores": summary["physics_cores"],
            "reproduce_vs_floor": summary["wall_vs_physics_floor"]}


def run_bench(args: argparse.Namespace) -> int:
    from amphibot.graph.dds_probe import round_trip_ms
    from amphibot.studies.fixed_point_error import fixed_point_max_error_deg
    from sim_bridge.sim import Simulation
    from sim_bridge.speed import bare_mujoco_steps_per_s, simulation_steps_per_s

    seconds = args.seconds
    n_substeps = Simulation("flat").n_substeps
    # Interleaved rounds (bare, in-process, wrapper alone, bare again), ratio per round, median:
    # on a shared machine the speed of the core drifts by tens of percent within a minute.
    rounds = []
    for _ in range(BENCH_ROUNDS):
        bare_a = bare_mujoco_steps_per_s("flat", ROUND_SIM_S, visuals=False)
        inproc_r = inprocess_steps_per_s("flat", ROUND_SIM_S)
        sim_r = simulation_steps_per_s("flat", ROUND_SIM_S, visuals=False)
        bare_b = bare_mujoco_steps_per_s("flat", ROUND_SIM_S, visuals=False)
        rounds.append((0.5 * (bare_a + bare_b), inproc_r, sim_r))
    bare = float(np.median([r[0] for r in rounds]))
    inproc = float(np.median([r[1] for r in rounds]))
    inproc_ratio = float(np.median([r[1] / r[0] for r in rounds]))
    sim_only_ratio = float(np.median([r[2] / r[0] for r in rounds]))
    bare_full = bare_mujoco_steps_per_s("flat", 10.0)
    bare_lean = bare_mujoco_steps_per_s("flat", 10.0, visuals=False)

    rtt = round_trip_ms()

    def lockstep_ticks_per_s(frames_ahead: int) -> float:
        wall, sim = _graph_probe("lockstep", min(20.0, seconds), "/clock", cpg={"lockstep_frames_ahead": frames_ahead})
        return (sim[-1] - sim[0]) / 0.01 / (wall[-1] - wall[0]) if len(sim) > 1 else 0.0

    # the CPG's default (FRAMES_AHEAD frames per round at most), then one round of messages per frame
    lockstep_ticks_per_s, one_round_ticks_per_s = lockstep_ticks_per_s(FRAMES_AHEAD), lockstep_ticks_per_s(1)
    lockstep_steps = lockstep_ticks_per_s * n_substeps
    bare_full_after = bare_mujoco_steps_per_s("flat", 10.0)
    bare_full_mean = 0.5 * (bare_full + bare_full_after)
    bare_lean = 0.5 * (bare_lean + bare_mujoco_steps_per_s("flat", 10.0, visuals=False))  # bracket the graph run
    ticks_per_frame = 100.0 / TRACKER_RATE_HZ
    frame_ms = 1e3 / (lockstep_ticks_per_s / ticks_per_frame) if lockstep_ticks_per_s > 0 else math.inf

    lines: list[tuple[float, str]] = []
    recv, _ = _graph_probe("realtime", seconds, "/cpg/setpoints", lines)
    windows = _timing_windows(lines)
    normal: list[tuple[float, str]] = []  # the same without SCHED_FIFO, as where the system refuses it
    _graph_probe("realtime", NORMAL_SCHEDULING_S, "/cpg/setpoints", normal, cpg={"realtime_priority": 0})
    normal_windows = _timing_windows(normal)
    periods = np.diff(recv) * 1e3
    err = np.abs(periods - 10.0)
    expected = round((recv[-1] - recv[0]) / 0.01) if len(recv) > 1 else 0
    out = {
        "bare_mujoco_steps_per_s": bare,
        "inprocess_steps_per_s": inproc,
        "inprocess_vs_bare_mujoco": inproc_ratio,
        "simulation_only_vs_bare_mujoco": sim_only_ratio,
        "inprocess_rounds": BENCH_ROUNDS,
        "lockstep_graph_steps_per_s": lockstep_steps,
        "bare_mujoco_full_model_steps_per_s": bare_full_mean,
        "bare_mujoco_bridge_model_steps_per_s": bare_lean,
        "lockstep_graph_vs_bare_mujoco": lockstep_steps / bare_lean,
        "lockstep_frames_ahead": FRAMES_AHEAD,
        "lockstep_one_frame_per_round_vs_bare_mujoco": one_round_ticks_per_s * n_substeps / bare_lean,
        "lockstep_frames_ahead_speedup": lockstep_ticks_per_s / one_round_ticks_per_s if one_round_ticks_per_s else math.nan,
        "lockstep_realtime_factor": lockstep_ticks_per_s * 0.01,
        "lockstep_wall_ms_per_frame": frame_ms,
        "lockstep_physics_ms_per_frame": 1e3 * ticks_per_frame * n_substeps / bare_lean,
        "dds_round_trip_ms": rtt["p50"],
        "dds_round_trip_p90_ms": rtt["p90"],
        "lockstep_frame_in_round_trips": frame_ms / rtt["p50"],
        "realtime_seconds": seconds,
        "realtime_windows_10s": len(windows),
        "realtime_period_p99_error_ms": max((float(m.group(1)) for m in windows), default=math.nan),
        "realtime_period_max_error_ms": max((float(m.group(2)) for m in windows), default=math.nan),
        "realtime_missed_ticks": sum(int(m.group(3)) for m in windows) if windows else -1,
        "realtime_normal_scheduling_p99_error_ms": max((float(m.group(1)) for m in normal_windows), default=math.nan),
        "realtime_normal_scheduling_max_error_ms": max((float(m.group(2)) for m in normal_windows), default=math.nan),
        "realtime_normal_scheduling_missed_ticks": sum(int(m.group(3)) for m in normal_windows) if normal_windows else -1,
        "realtime_received_period_mean_ms": float(periods.mean()) if len(periods) else math.nan,
        "realtime_received_period_p99_error_ms": float(np.percentile(err, 99)) if len(err) else math.nan,
        "realtime_received_missing_messages": int(max(0, expected - (len(recv) - 1))),
        "optimization_physics_share": optimization_physics_share(),
        "fixed_point_max_error_deg": fixed_point_max_error_deg(seconds),
        "speeds": reference_speeds(),
    }
    if args.reproduce:
        out.update(reproduce_floor())
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0
