"""Killed nodes rejoin a running lockstep graph, and the bridge reports every reposition.

One lockstep graph (bridge, CPG, head tracker, this test as a lockstep participant):
each of the three node processes is killed with SIGKILL in turn and started again,
and the graph must move on in sim time after each restart. A restarted bridge
starts again at tick 0: the tracker must frame it from there (its frame clock is
ahead) and the CPG must resume where the bridge waits. A restarted CPG comes back
with its power-on gait and says so on /cpg/gait (restart = true).
"""

from __future__ import annotations

import os
import signal
import time

import pytest
import rclpy
from amphibot_msgs.msg import GaitParameters, LockstepAck, TrackerObservation
from amphibot_msgs.srv import Reposition
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header

from graph_util import processes

pytestmark = pytest.mark.graph
NS = 1_000_000_000
BRIDGE = ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args", "-p", "mode:=lockstep"]
CPG = ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "mode:=lockstep",
       "-p", "lockstep_participants:=[tracker_node, probe]"]
TRACKER = ["ros2", "run", "tracker_node", "tracker_node", "--ros-args", "-p", "lockstep:=true"]


def _ns(stamp) -> int:
    return stamp.sec * NS + stamp.nanosec


def test_killed_nodes_rejoin_the_lockstep_graph_and_repositions_are_announced(tmp_path):
    with processes(tmp_path) as procs:
        procs.start("sim_bridge", BRIDGE)
        procs.start("cpg_node", CPG)
        procs.start("tracker_node", TRACKER)
        rclpy.init()
        node = rclpy.create_node("probe")
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        ack = node.create_publisher(LockstepAck, "/lockstep/ack", reliable)
        frames: list[int] = []
        gaits: list[GaitParameters] = []
        repositioned: list[Header] = []

        def on_frame(m: TrackerObservation) -> None:
            frames.append(_ns(m.header.stamp))
            ack.publish(LockstepAck(tick=_ns(m.header.stamp) // 10_000_000, participant="probe"))

        node.create_subscription(TrackerObservation, "/tracker/observation", on_frame, reliable)
        node.create_subscription(GaitParameters, "/cpg/gait", gaits.append, latched)
        node.create_subscription(Header, "/sim/repositioned", repositioned.append, reliable)

        def spin_until(predicate, timeout: float, what: str) -> None:
            deadline = time.monotonic() + timeout
            while not predicate():
                if time.monotonic() > deadline:
                    logs = "\n".join(f"--- {n}\n{procs.log(n)[-1500:]}" for n, _ in procs.procs)
                    pytest.fail(f"timed out after {timeout} s waiting for {what}; frames up to "
                                f"{max(frames, default=-1) / NS:.2f} s\n{logs}")
                rclpy.spin_once(node, timeout_sec=0.05)

        def kill(name: str) -> None:
            [proc] = [p for n, p in procs.procs if n == name and p.poll() is None]
            os.killpg(proc.pid, signal.SIGKILL)  # its own session: the node and anything ros2 run started
            proc.wait(10)

        try:
            spin_until(lambda: frames and frames[-1] >= 2 * NS, 90.0, "2 s of sim time")

            kill("sim_bridge")
            before = len(frames)
            procs.start("sim_bridge_2", BRIDGE)
            spin_until(lambda: any(t < 2 * NS for t in frames[before:]), 60.0, "a frame of the restarted bridge")
            restart_at = next(i for i in range(before, len(frames)) if frames[i] < 2 * NS)
            spin_until(lambda: frames[-1] >= frames[restart_at] + NS, 60.0, "1 s after the bridge's restart")
            log = procs.log("tracker_node")
            assert "sim time went back" in log and "frame clock reset" in log, log[-2000:]

            kill("cpg_node")
            killed_at, n_gaits = frames[-1], len(gaits)
            procs.start("cpg_node_2", CPG)
            spin_until(lambda: frames[-1] >= killed_at + NS, 60.0, "1 s after the CPG's restart")
            spin_until(lambda: len(gaits) > n_gaits, 10.0, "the restarted CPG's /cpg/gait")
            power_on = gaits[-1]
            assert power_on.restart, "a restarted MCU reports its power-on gait with restart = true"
            assert _ns(power_on.header.stamp) >= killed_at, "it runs from where the bridge waited"

            kill("tracker_node")
            killed_at = frames[-1]
            procs.start("tracker_node_2", TRACKER)
            spin_until(lambda: frames[-1] >= killed_at + NS, 60.0, "1 s after the tracker's restart")

            client = node.create_client(Reposition, "/sim/reposition")
            assert client.wait_for_service(timeout_sec=10.0)
            future = client.call_async(Reposition.Request())
            spin_until(lambda: future.done() and repositioned, 20.0, "the reposition and its announcement")
            response = future.result()
            assert response.success
            [header] = repositioned
            assert header.frame_id == "service" and _ns(header.stamp) == _ns(response.stamp)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
        for name in ("sim_bridge_2", "cpg_node_2", "tracker_node_2"):
            assert procs.alive(name), procs.log(name)
