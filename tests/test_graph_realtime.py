"""The realtime graph started with `ros2 run`: 100 Hz setpoints, head-first crawl, operator and sim input validated."""

from __future__ import annotations

import math
import re
import time

import pytest
import rclpy
from amphibot_msgs.msg import TrackerObservation
from geometry_msgs.msg import PointStamped, PoseStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from graph_util import processes, run_cli, wait_for
from graph_util import spin_until as wait_spinning

pytestmark = [pytest.mark.graph, pytest.mark.serial]


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    with processes(tmp_path_factory.mktemp("rt")) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge"])
        procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "use_sim_time:=true"])
        procs.start("tracker_node", ["ros2", "run", "tracker_node", "tracker_node", "--ros-args",
                                     "-p", "use_sim_time:=true", "-p", "tcp_port:=0"])
        ready = {"sim_bridge": "sim ready", "cpg_node": "CPG ready", "tracker_node": "tracker ready"}
        wait_for(lambda: all(line in procs.log(name) for name, line in ready.items()), 90.0, 0.2, "three nodes ready")
        yield procs
        for name in ("sim_bridge", "cpg_node", "tracker_node"):
            assert procs.alive(name), procs.log(name)


def test_setpoints_at_100_hz(graph):
    # a window of the last 200 periods: the first messages after discovery come in a burst
    out = run_cli(["ros2", "topic", "hz", "/cpg/setpoints", "--window", "200", "--duration", "5"], timeout=30)
    rates = [float(r) for r in re.findall(r"average rate: ([0-9.]+)", out.stdout)]
    assert rates, out.stdout + out.stderr
    assert 90.0 < rates[-1] < 110.0, out.stdout


def test_an_idle_graph_holds_still_and_the_tracker_keeps_seeing_it(graph):
    """Regression (issue 23): nobody drove the graph, yet the MCU ran its power-on gait and the robot
    crawled off the arena within ~45 s (observations NaN). Until its first gait the MCU holds still."""
    rclpy.init()
    node = rclpy.create_node("idle_probe")
    qos = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
    setpoints, poses, observations = [], [], []
    node.create_subscription(JointState, "/cpg/setpoints", lambda m: setpoints.append(max(map(abs, m.position))), qos)
    node.create_subscription(PoseStamped, "/sim/head_pose", lambda m: poses.append(m.pose.position.x), qos)
    node.create_subscription(TrackerObservation, "/tracker/observation", observations.append, qos)
    try:
        wait_spinning(node, lambda: len(setpoints) >= 200 and len(poses) >= 20 and len(observations) >= 10, 30.0,
                      "2 s of setpoints, poses and observations")
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    assert max(setpoints) == 0.0, "holding still: every setpoint 0 rad"
    assert max(poses) - min(poses) < 1e-3, (min(poses), max(poses))
    assert all(o.visible and math.isfinite(o.position.x) for o in observations[-5:])
    assert "holding still until the first gait" in graph.log("cpg_node")


def test_robot_crawls_head_first(graph):
    # the first gait: a parameter set to its default value starts the held MCU too
    assert run_cli(["ros2", "param", "set", "/cpg_node", "amplitude_deg", "40"]).returncode == 0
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


def test_a_non_finite_led_position_is_rejected_and_tracking_goes_on(graph):
    """/sim/led is the head tracker's only input: a NaN there is refused with the field named, and
    the tracker keeps publishing observations from the bridge's good positions."""
    rclpy.init()
    node = rclpy.create_node("led_probe")
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    observations: list = []
    node.create_subscription(TrackerObservation, "/tracker/observation", observations.append, qos)
    pub = node.create_publisher(PointStamped, "/sim/led", qos)
    try:
        wait_spinning(node, lambda: observations and pub.get_subscription_count() > 0, 30.0, "observations")
        bad = PointStamped()
        bad.header.stamp = observations[-1].header.stamp
        bad.point.x, bad.point.y = float("nan"), 0.0
        pub.publish(bad)
        wait_spinning(node, lambda: "rejected /sim/led" in graph.log("tracker_node"), 10.0, "the rejection")
        n = len(observations)
        wait_spinning(node, lambda: len(observations) >= n + 3, 20.0, "observations after the bad position")
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    assert "point" in graph.log("tracker_node").rsplit("rejected /sim/led", 1)[1]
    # Not visible (the robot crawls off the arena in this graph) is reported with NaN, by design; the
    # bad position was not taken for a visible one.
    assert all(math.isfinite(o.position.x) for o in observations[n:] if o.visible), "no NaN reached a visible one"
