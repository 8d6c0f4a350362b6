"""The transport's own limit: the DDS round trip between two processes, as the graph's nodes spin.

``python -m amphibot.graph.dds_probe`` is the echo: a node that republishes every
``/bench/ping`` on ``/bench/pong``, spun by :func:`lab_core.ros.spin_node` like
every node of the graph. :func:`round_trip_ms` starts it, sends pings one at a
time from this process (the same executor) and times each answer. One lockstep
frame of the benchmark graph is three such one-way hops (bridge -> tracker ->
CPG -> bridge) plus the physics of the frame's ticks, so ``amphibot bench``
shows the graph's wall time per frame beside 1.5 round trips.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

PING, PONG = "/bench/ping", "/bench/pong"


def _echo_node():
    from amphibot_msgs.msg import LockstepAck
    from rclpy.node import Node

    from lab_core.ros import RELIABLE

    class Echo(Node):
        def __init__(self) -> None:
            super().__init__("dds_probe_echo")
            pub = self.create_publisher(LockstepAck, PONG, RELIABLE)
            self.create_subscription(LockstepAck, PING, pub.publish, RELIABLE)

    return Echo()


def round_trip_ms(n: int = 400, warmup: int = 50, timeout_s: float = 60.0) -> dict[str, float]:
    """Median and 90th percentile of ``n`` ping-pong round trips [ms] to an echo process."""
    import rclpy
    from amphibot_msgs.msg import LockstepAck
    from rclpy.experimental import EventsExecutor

    from lab_core.ros import RELIABLE

    echo = subprocess.Popen([sys.executable, "-m", "amphibot.graph.dds_probe"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    rclpy.init()
    node = rclpy.create_node("dds_probe")
    executor = EventsExecutor()
    executor.add_node(node)
    got: list[int] = []
    node.create_subscription(LockstepAck, PONG, lambda m: got.append(m.tick), RELIABLE)
    pub = node.create_publisher(LockstepAck, PING, RELIABLE)
    samples: list[float] = []
    try:
        deadline = time.monotonic() + timeout_s
        while not got and time.monotonic() < deadline:  # discovery: ping until the echo answers
            pub.publish(LockstepAck(tick=0, participant="probe"))
            executor.spin_once(timeout_sec=0.1)
        if not got:
            raise RuntimeError("the DDS echo process did not answer")
        for i in range(1, warmup + n + 1):
            start = time.perf_counter()
            pub.publish(LockstepAck(tick=i, participant="probe"))
            while (not got or got[-1] != i) and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.1)
            if i > warmup:
                samples.append((time.perf_counter() - start) * 1e3)
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
        echo.terminate()
        try:
            echo.wait(10)
        except subprocess.TimeoutExpired:
            echo.kill()
    return {"p50": float(np.percentile(samples, 50)), "p90": float(np.percentile(samples, 90))}


def main() -> None:
    from lab_core.ros import spin_node

    spin_node(_echo_node)


if __name__ == "__main__":
    main()
