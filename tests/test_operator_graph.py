"""The operator node over DDS in the lockstep graph: speed and turning by /operator/command, and
re-optimization when the environment changes under the robot (friction_change world, a blocked joint).

The library is the repo's own measured optima (docs/reproduce: flat at 0.4 and 1.0 Hz), written
into a fresh SQLite file; the optimizer node runs the re-optimization through its Optimize action.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import pytest
import rclpy
from geometry_msgs.msg import Twist
from std_msgs.msg import String

from amphibot.graph.launch import Graph, NodeSpec, graph_specs
from amphibot.library import gaits_from_reproduce
from lab_core.lockstep import OPTIMIZER, TRACKER
from lab_core.ros import RELIABLE
from optimizer_node.library import GaitLibrary

pytestmark = pytest.mark.graph
REPO = Path(__file__).resolve().parents[1]


def _library(tmp_path: Path) -> Path:
    path = tmp_path / "library.sqlite"
    with GaitLibrary(path, mode="c") as lib:
        for g in gaits_from_reproduce(REPO / "docs" / "reproduce", None, "test"):
            lib.add(g)
    return path


class Operator:
    """The lockstep graph (bridge, CPG, tracker, optimizer) plus the operator node, and a client node.

    The operator is a lockstep participant (the graph waits for its gaits, so the robot does not run
    ahead while the nodes discover each other). The tracker follows the robot beyond the arena
    (nobody steers it back in these tests); the re-optimization's online protocol still voids and
    repositions by the arena's bounds.
    """

    def __init__(self, tmp_path: Path, world: str, operator: dict, bridge: dict | None = None) -> None:
        specs = graph_specs("lockstep", world, "head", optimizer=True,
                            optimizer_parameters={"store_path": str(tmp_path / "optimizer.sqlite")},
                            extra={"sim_bridge": bridge or {}, "tracker_node": {"follow": True},
                                   "cpg_node": {"lockstep_participants": [TRACKER, OPTIMIZER, "operator"]}})
        specs.append(NodeSpec("optimizer_node", "operator", {"library_path": str(_library(tmp_path)), "world": world,
                                                             "environment": "flat", "lockstep": True, **operator}))
        self.graph = Graph(specs, sink=lambda _line: None, log_dir=tmp_path / "logs").start()
        self.log_dir = tmp_path / "logs"
        rclpy.init()
        self.node = rclpy.create_node("operator_test_client")
        self.pub = self.node.create_publisher(Twist, "/operator/command", RELIABLE)
        self.status: dict | None = None
        self.node.create_subscription(String, "/operator/status", self._on_status, RELIABLE)

    def _on_status(self, msg: String) -> None:
        self.status = json.loads(msg.data)

    def command(self, speed_mps: float, yaw_rad_s: float = 0.0) -> None:
        msg = Twist()
        msg.linear.x, msg.angular.z = speed_mps, yaw_rad_s
        self.pub.publish(msg)

    def spin_until(self, predicate, timeout_s: float, what: str) -> dict:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.05)
            if (dead := self.graph.dead()) is not None:
                raise AssertionError(f"node {dead[0]} exited with {dead[1]}: "
                                     + (self.log_dir / f"{dead[0]}.log").read_text()[-3000:])
            if self.status is not None and predicate(self.status):
                return self.status
        raise AssertionError(f"timed out after {timeout_s} s waiting for {what}; last status {self.status}; operator log: "
                             + (self.log_dir / "operator.log").read_text()[-3000:])

    def run_for(self, sim_s: float, timeout_s: float = 60.0) -> dict:
        """Let ``sim_s`` of sim time pass (commands are re-sent: the first may precede discovery)."""
        start = self.spin_until(lambda s: True, 30.0, "a status")["t_s"]
        return self.spin_until(lambda s: s["t_s"] >= start + sim_s, timeout_s, f"{sim_s} s of sim time")

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown()
        self.graph.stop()


def _hold(op: Operator, speed: float, yaw: float, sim_s: float) -> dict:
    """Send (speed, yaw) until the operator has it, then let sim_s pass; the last status."""
    op.spin_until(lambda s: True, 30.0, "a status")
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        op.command(speed, yaw)
        rclpy.spin_once(op.node, timeout_sec=0.05)
        s = op.status
        if s and abs(s["command"]["speed_mps"] - min(speed, s["top_speed_mps"])) < 1e-9 and \
                abs(s["command"]["turn"] - yaw) < 1e-9:
            break
    return op.run_for(sim_s)


def test_command_speed_and_turning_over_dds(tmp_path):
    op = Operator(tmp_path, "flat", {"turn_full_scale_rad_s": 1.0})
    try:
        slow = _hold(op, 0.15, 0.0, 9.0)
        fast = _hold(op, 0.40, 0.0, 9.0)
        left = _hold(op, 0.30, 0.5, 6.0)
        right = _hold(op, 0.30, -0.5, 6.0)
    finally:
        op.close()
    print(f"\nslow: commanded 0.15 m/s -> nu {slow['gait']['frequency_hz']:.2f} Hz, measured {slow['measured_mps']:.3f} m/s; "
          f"fast: commanded 0.40 m/s -> nu {fast['gait']['frequency_hz']:.2f} Hz, measured {fast['measured_mps']:.3f} m/s")
    print(f"left (turn +0.5): yaw rate {left['yaw_rate_rad_s']:+.2f} rad/s; right (turn -0.5): {right['yaw_rate_rad_s']:+.2f} rad/s")
    assert fast["gait"]["frequency_hz"] > slow["gait"]["frequency_hz"]
    assert fast["measured_mps"] > 1.5 * slow["measured_mps"] > 0.0
    assert left["gait"]["turn"] == pytest.approx(0.5) and right["gait"]["turn"] == pytest.approx(-0.5)
    assert left["yaw_rate_rad_s"] > 0.2, "a left turning input turns the robot counterclockwise (+yaw)"
    assert right["yaw_rate_rad_s"] < -0.2


def _reoptimize(tmp_path, world: str, operator: dict, bridge: dict | None = None) -> dict:
    settings = {"auto_reoptimize": True, "drop_window_s": 3.0, "reoptimize_budget": 5, **operator}
    op = Operator(tmp_path, world, settings, bridge)
    try:
        _hold(op, 0.44, 0.0, 1.0)
        op.spin_until(lambda s: s["state"] == "reoptimizing", 120.0, "the speed drop and the re-optimization")
        return op.spin_until(lambda s: (s["reoptimization"] or {}).get("after_mps") is not None
                             or (s["reoptimization"] or {}).get("success") is False, 180.0, "the re-optimized gait")
    finally:
        op.close()


def _check_reoptimized(status: dict, tmp_path: Path, drop_ratio: float = 0.8) -> None:
    r, d = status["reoptimization"], status["drop"]
    print(f"\n{status['world']}: drop at t = {d['t_s']:.1f} s: {d['measured_mps']:.3f} m/s against {d['predicted_mps']:.3f} "
          f"predicted ({100 * d['ratio']:.0f} %); re-optimized ({r['evaluations']} evaluations, {r['protocol']}) to "
          f"A = {r['best']['amplitude_deg']:.1f} deg, Phi = {r['best']['phase_lag']:.2f}, alpha_1 = "
          f"{r['best']['amplitude_gain']:.2f}: before {r['before_mps']:.3f} m/s, after {r['after_mps']:.3f} m/s")
    assert r["success"], r
    assert d["ratio"] < drop_ratio
    assert status["environment"] == "flat+reoptimized"
    assert r["after_mps"] > r["before_mps"], "the re-optimized gait is faster than the library's in the new environment"
    with GaitLibrary(tmp_path / "library.sqlite") as lib:
        (stored,) = lib.best("flat+reoptimized")
    assert stored.world == status["world"] and stored.preset == "operator" and stored.speed_mps == pytest.approx(
        r["best_speed_mps"])


def test_reoptimizes_when_the_floor_turns_to_carpet(tmp_path):
    status = _reoptimize(tmp_path, "friction_change", {})
    assert status["drop"]["since_s"] >= 10.0, "no drop before the friction changes at 10 s"
    _check_reoptimized(status, tmp_path)


def test_reoptimizes_with_a_blocked_joint(tmp_path):
    # One stuck servo costs about a fifth of the speed (joint 4, the library's 1 Hz flat gait of docs/reproduce:
    # 0.434 -> 0.355 m/s, 82 %): judged at 85 %.
    status = _reoptimize(tmp_path, "flat", {"drop_ratio": 0.85, "reoptimize_budget": 10}, {"blocked_joint": 4})
    _check_reoptimized(status, tmp_path, 0.85)
    assert math.isfinite(status["measured_mps"])
