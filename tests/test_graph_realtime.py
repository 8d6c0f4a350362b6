"""The realtime graph started with `ros2 run`: 100 Hz setpoints, head-first crawl, operator input validated."""

from __future__ import annotations

import re
import time

import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy

from graph_util import processes, run_cli, wait_for

pytestmark = pytest.mark.graph


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    with processes(tmp_path_factory.mktemp("rt")) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge"])
        procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "use_sim_time:=true"])
        procs.start("tracker_node", ["ros2", "run", "tracker_node", "tracker_node", "--ros-args",
                                     "-p", "use_sim_time:=true", "-p", "tcp_port:=0"])
        wait_for(lambda: all(n in run_cli(["ros2", "node", "list"]).stdout
                             for n in ("/sim_bridge", "/cpg_node", "/tracker_node")), 90.0, 0.5, "three nodes")
        yield procs
        for name in ("sim_bridge", "cpg_node", "tracker_node"):
            assert procs.alive(name), procs.log(name)


def test_setpoints_at_100_hz(graph):
    # a window of the last 200 periods: the first messages after discovery come in a burst
    out = run_cli(["ros2", "topic", "hz", "/cpg/setpoints", "--window", "200", "--duration", "5"], timeout=30)
    rates = [float(r) for r in re.findall(r"average rate: ([0-9.]+)", out.stdout)]
    assert rates, out.stdout + out.stderr
    assert 90.0 < rates[-1] < 110.0, out.stdout


def test_robot_crawls_head_first(graph):
    rclpy.init()
    node = rclpy.create_node("crawl_probe")
    poses: list[tuple[float, float]] = []
    node.create_subscription(PoseStamped, "/sim/head_pose", lambda m: poses.append((m.pose.position.x, time.monotonic())),
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    try:
        deadline = time.monotonic() + 20.0
        while (not poses or poses[-1][1] - poses[0][1] < 6.0) and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    (x0, t0), (x1, t1) = poses[0], poses[-1]
    speed = (x1 - x0) / (t1 - t0)
    assert speed > 0.1, f"head x speed {speed:.3f} m/s"


def test_operator_parameter_is_validated_and_the_node_stays_up(graph):
    ok = run_cli(["ros2", "param", "set", "/cpg_node", "amplitude_deg", "40"])
    assert ok.returncode == 0 and "Set parameter successful" in ok.stdout, ok.stdout + ok.stderr
    bad = run_cli(["ros2", "param", "set", "/cpg_node", "amplitude_deg", "400"])
    assert bad.returncode != 0
    assert "Setting parameter failed" in bad.stdout + bad.stderr and "amplitude" in bad.stdout + bad.stderr
    got = run_cli(["ros2", "param", "get", "/cpg_node", "amplitude_deg"])
    assert re.search(r"(Integer|Double) value is: 40(\.0)?$", got.stdout.strip()), got.stdout


def test_invalid_gait_on_the_radio_is_rejected_and_the_last_good_one_kept(graph):
    good = ("{frequency_hz: 1.0, amplitude_left_rad: 0.3, amplitude_right_rad: 0.3, "
            "phase_lag_cycles: 0.8, amplitude_gain: 0.9}")
    assert run_cli(["ros2", "topic", "pub", "--once", "/gait", "amphibot_msgs/msg/GaitParameters", good]).returncode == 0
    wait_for(lambda: "phase_lag_cycles: 0.8" in run_cli(["ros2", "topic", "echo", "--once", "/cpg/gait"]).stdout,
             15.0, 0.5, "the good gait acknowledged")
    bad = good.replace("phase_lag_cycles: 0.8", "phase_lag_cycles: 7.0")
    assert run_cli(["ros2", "topic", "pub", "--once", "/gait", "amphibot_msgs/msg/GaitParameters", bad]).returncode == 0
    time.sleep(1.0)
    assert "phase_lag_cycles: 0.8" in run_cli(["ros2", "topic", "echo", "--once", "/cpg/gait"]).stdout
    log = graph.log("cpg_node")
    assert "rejected gait" in log and "phase_lag_cycles" in log, log[-2000:]
    got = run_cli(["ros2", "param", "get", "/cpg_node", "phase_lag_cycles"])
    assert "0.8" in got.stdout


def test_tracker_tcp_server_answers(graph):
    from tracker_node.tcp_server import request_observation

    match = re.search(r"TCP observation server on ([0-9.]+):(\d+)", graph.log("tracker_node"))
    assert match, graph.log("tracker_node")
    obs = request_observation(match.group(1), int(match.group(2)), timeout_s=2.0)
    assert obs is not None and obs.source == "head"
