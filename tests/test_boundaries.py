"""Every node boundary refuses bad input with a reason, stays up, and keeps its last good state.

Regression tests of issue 10's defects on the node side: a future-stamped /gait was
acknowledged but never ran; /cpg/setpoints with unknown joint names or 1e6 rad were
applied silently; one /sim/state with mismatched lengths killed the camera tracker; a
burst of /sim/reposition calls left most callers unanswered; a bad parameter value
stopped a node with a traceback; SIGTERM printed a traceback from the CPG's 10 ms thread.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import rclpy
from amphibot_msgs.msg import GaitParameters, TrackerObservation
from amphibot_msgs.srv import Reposition
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from graph_util import private_domain_env, processes, wait_for
from graph_util import spin_until as wait_spinning
from lab_core.gait import GaitParams
from lab_core.robot import JOINT_NAMES
from lab_core.ros import gait_to_msg

pytestmark = pytest.mark.serial

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
NS = 1_000_000_000


# --- the bridge's mapping of /cpg/setpoints by joint name (no graph) ---------------------------
def test_setpoints_are_mapped_by_joint_name_in_any_order():
    from sim_bridge.node import setpoints_by_name

    names = list(reversed(JOINT_NAMES))
    got = setpoints_by_name(names, [0.1 * i for i in range(7)])
    assert got.tolist() == [0.1 * i for i in reversed(range(7))]


@pytest.mark.parametrize("names, positions, match", [
    (["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "elbow"], [0.0] * 7, "unknown joints"),
    (list(JOINT_NAMES), [0.0] * 6, "equal lengths"),
    (list(JOINT_NAMES[:6]), [0.0] * 6, "lacks joints"),
    ([], [0.0] * 7, "equal lengths"),
    (list(JOINT_NAMES[:6]) + ["joint_1"], [0.0] * 7, "repeats"),
    (list(JOINT_NAMES), [0.0] * 6 + [1e6], "beyond"),
    (list(JOINT_NAMES), [0.0] * 6 + [math.nan], "non-finite"),
    (list(JOINT_NAMES), [math.inf] + [0.0] * 6, "non-finite"),
])
def test_bad_setpoints_are_refused_naming_the_field(names, positions, match):
    from sim_bridge.node import setpoints_by_name

    with pytest.raises(ValueError, match=match):
        setpoints_by_name(names, positions)


# --- a realtime graph fed bad input ----------------------------------------------------------------
@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    with processes(tmp_path_factory.mktemp("boundaries")) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge"])
        procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "use_sim_time:=true"])
        procs.start("tracker_node", ["ros2", "run", "tracker_node", "tracker_node", "--ros-args",
                                     "-p", "use_sim_time:=true", "-p", "source:=camera",
                                     "-p", "width:=200", "-p", "height:=150", "-p", "rate_hz:=5.0"])
        rclpy.init()
        node = rclpy.create_node("boundary_probe")
        got: dict[str, list] = {"ack": [], "obs": [], "repositioned": []}
        node.create_subscription(GaitParameters, "/cpg/gait_ack", got["ack"].append, RELIABLE)
        node.create_subscription(TrackerObservation, "/tracker/observation", got["obs"].append, RELIABLE)
        node.create_subscription(Header, "/sim/repositioned", got["repositioned"].append, RELIABLE)
        pubs = {
            "gait": node.create_publisher(GaitParameters, "/gait", RELIABLE),
            "setpoints": node.create_publisher(JointState, "/cpg/setpoints", RELIABLE),
            "state": node.create_publisher(JointState, "/sim/state", RELIABLE),
        }

        def spin_until(predicate, timeout: float, what: str) -> None:
            wait_spinning(node, predicate, timeout, what, procs)

        try:
            spin_until(lambda: len(got["obs"]) >= 2, 90.0, "camera observations")
            spin_until(lambda: all(p.get_subscription_count() for p in pubs.values()), 30.0, "the nodes' subscriptions")
            yield procs, node, got, pubs, spin_until
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
        for name in ("sim_bridge", "cpg_node", "tracker_node"):
            assert procs.alive(name), procs.log(name)


def _stamp_ns(stamp) -> int:
    return stamp.sec * NS + stamp.nanosec


def test_future_stamped_gait_is_rejected_not_acknowledged_and_a_good_one_still_runs(graph):
    procs, node, got, pubs, spin_until = graph
    now_ns = _stamp_ns(got["obs"][-1].header.stamp)
    gait = GaitParams.straight(1.0, math.radians(30.0), 0.75, 0.8)
    far = gait_to_msg(gait, now_ns + 1000 * NS)
    pubs["gait"].publish(far)
    bad = gait_to_msg(gait)
    bad.phase_lag_cycles = math.nan
    pubs["gait"].publish(bad)
    good = gait_to_msg(gait)
    spin_until(lambda: "ahead of the MCU's clock" in procs.log("cpg_node") and "phase_lag_cycles" in procs.log("cpg_node"),
               10.0, "the two rejections in the CPG's log")
    pubs["gait"].publish(good)
    spin_until(lambda: got["ack"], 10.0, "the good gait's acknowledgement")
    assert got["ack"] == [good], "only the good gait is acknowledged"
    assert "max_gait_lead_s" in procs.log("cpg_node")


@pytest.mark.parametrize("names, positions, reason", [
    (["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "joint_99"], [0.0] * 7, "unknown joints"),
    (list(JOINT_NAMES), [1e6] * 7, "beyond"),
    (list(JOINT_NAMES), [0.1] * 3, "equal lengths"),
    (list(JOINT_NAMES), [math.nan] * 7, "non-finite"),
])
def test_bad_setpoints_are_rejected_by_the_bridge_with_the_reason(graph, names, positions, reason):
    procs, node, got, pubs, spin_until = graph
    before = procs.log("sim_bridge").count("rejected /cpg/setpoints")
    time.sleep(2.1)  # the bridge's rejections are throttled to one per 2 s
    pubs["setpoints"].publish(JointState(name=names, position=positions))
    spin_until(lambda: procs.log("sim_bridge").count("rejected /cpg/setpoints") > before, 10.0, "the rejection")
    assert reason in procs.log("sim_bridge").rsplit("rejected /cpg/setpoints", 1)[1]
    assert procs.alive("sim_bridge")


def test_sim_state_with_mismatched_lengths_does_not_kill_the_camera_tracker(graph):
    procs, node, got, pubs, spin_until = graph
    bad = JointState(name=["root_x", "root_y"], position=[1.0])
    bad.header.stamp = got["obs"][-1].header.stamp
    pubs["state"].publish(bad)
    spin_until(lambda: "rejected /sim/state" in procs.log("tracker_node"), 10.0, "the tracker's rejection")
    assert "equal lengths" in procs.log("tracker_node")
    n = len(got["obs"])
    spin_until(lambda: len(got["obs"]) >= n + 2, 20.0, "observations after the bad state")
    assert procs.alive("tracker_node")


def test_a_burst_of_reposition_calls_gets_every_caller_an_answer(graph):
    procs, node, got, pubs, spin_until = graph
    n_before = len(got["repositioned"])
    clients = [node.create_client(Reposition, "/sim/reposition", qos_profile=RELIABLE) for _ in range(30)]
    try:
        for client in clients:
            assert client.wait_for_service(timeout_sec=10.0)
        futures = [client.call_async(Reposition.Request()) for client in clients for _ in range(2)]
        spin_until(lambda: all(f.done() for f in futures), 30.0,
                   f"60 answers ({sum(f.done() for f in futures)} so far)")
        assert all(f.result().success for f in futures)
        spin_until(lambda: len(got["repositioned"]) >= n_before + 60, 10.0, "60 /sim/repositioned")
        assert {h.frame_id for h in got["repositioned"][n_before:]} == {"service"}
    finally:
        for client in clients:
            node.destroy_client(client)


# --- parameters and signals --------------------------------------------------------------------------
# Each case is its own process; the cases of a group start together (one node start each, in
# parallel) in a module fixture, and each test checks its own case's outcome.
BAD_PARAMETERS = [
    ("sim_bridge", "mode:=fast", ["mode", "realtime, lockstep"]),
    ("sim_bridge", "world:=moon", ["world", "flat"]),
    ("sim_bridge", "realtime_factor:=1000.0", ["realtime_factor", "0.01..100"]),
    ("cpg_node", "mode:=fast", ["mode", "realtime, lockstep"]),
    ("cpg_node", "integrator:=rk4", ["integrator", "fixed_point, float64"]),
    ("cpg_node", "oscillator:=hopf", ["oscillator", "matsuoka"]),
    ("cpg_node", "link_loss:=1.5", ["link_loss", "0..1"]),
    ("cpg_node", "link_latency_ms:=abc", ["link_latency_ms", "0..10000"]),
    ("cpg_node", "amplitude_deg:=400.0", ["amplitude_deg"]),
    ("cpg_node", "lockstep_frames_ahead:=0", ["lockstep_frames_ahead = 0", "an integer 1..16"]),
    ("tracker_node", "source:=lidar", ["source", "head, camera"]),
    ("tracker_node", "mode:=camera", ["parameter 'mode' is now 'source' (head|camera)"]),
    ("tracker_node", "tcp_idle_timeout_s:=-1.0", ["tcp_idle_timeout_s", "> 0"]),
    ("tracker_node", "rate_hz:=abc", ["rate_hz"]),
    ("viewer_node", "rate_hz:=0.0", ["rate_hz", "0.1..1000"]),
]


@pytest.fixture(scope="module")
def bad_parameter_runs():
    """(stdout + stderr, return code) of every BAD_PARAMETERS case, all started at once, each in a DDS
    domain of its own. A case still running after 60 s is killed and fails alone, with its output."""
    procs = [subprocess.Popen(["ros2", "run", package, package, "--ros-args", "-p", parameter],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=private_domain_env(k),
                              start_new_session=True)
             for k, (package, parameter, _) in enumerate(BAD_PARAMETERS)]
    deadline = time.monotonic() + 60.0
    runs = {}
    for case, proc in zip(BAD_PARAMETERS, procs, strict=True):
        try:
            text = proc.communicate(timeout=max(0.1, deadline - time.monotonic()))[0]
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            text = proc.communicate()[0] + "\n[test: still running after 60 s, killed]"
        runs[case[:2]] = (text, proc.returncode)
    return runs


@pytest.mark.parametrize("package, parameter, names", BAD_PARAMETERS)
def test_a_bad_parameter_stops_the_node_with_one_line_and_no_traceback(bad_parameter_runs, package, parameter, names):
    text, returncode = bad_parameter_runs[(package, parameter)]
    assert returncode == 2, text
    assert "Traceback" not in text, text
    [line] = [ln for ln in text.splitlines() if "error" in ln]
    assert line.startswith(f"[{package}] error:"), text
    assert all(n in line for n in names), line


SIGNAL_NODES = [
    ("cpg_node", [], "CPG ready"),
    ("sim_bridge", [], "sim ready"),
    ("tracker_node", ["-p", "tcp_port:=0"], "tracker ready"),
    ("viewer_node", [], "viewer ready"),
]
SIGNALS = [signal.SIGTERM, signal.SIGINT]


@pytest.fixture(scope="module")
def signal_runs(tmp_path_factory):
    """(return code, log) of every node stopped by every signal: all eight started at once, each
    with a DDS domain of its own (two bridges in one domain would drive each other's nodes)."""
    tmp = tmp_path_factory.mktemp("signals")
    runs = {}
    for k, ((package, args, ready), sig) in enumerate((n, s) for n in SIGNAL_NODES for s in SIGNALS):
        log = tmp / f"{package}.{sig.name}.log"
        with open(log, "wb") as out:
            proc = subprocess.Popen(["ros2", "run", package, package, "--ros-args", *args], stdout=out,
                                    stderr=subprocess.STDOUT, env=private_domain_env(k), start_new_session=True)
        runs[(package, sig)] = (proc, log, ready)
    try:
        def started(proc: subprocess.Popen, log: Path, ready: str) -> bool:
            return ready in log.read_text(errors="replace") or proc.poll() is not None

        wait_for(lambda: all(started(*run) for run in runs.values()), 90.0, 0.2, "the eight nodes ready")
        time.sleep(1.0)  # the CPG's 10 ms thread and the bridge's timer running
        for (_, sig), (proc, _, _) in runs.items():
            if proc.poll() is None:
                os.killpg(proc.pid, sig)
        return {key: (proc.wait(timeout=30), log.read_text(errors="replace")) for key, (proc, log, _) in runs.items()}
    finally:
        for proc, _, _ in runs.values():
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


@pytest.mark.parametrize("package", [n[0] for n in SIGNAL_NODES])
@pytest.mark.parametrize("sig", SIGNALS)
def test_every_node_stops_on_a_signal_without_a_traceback(signal_runs, package, sig):
    rc, text = signal_runs[(package, sig)]
    ready = next(r for p, _, r in SIGNAL_NODES if p == package)
    assert ready in text, text
    assert rc == 0, text
    assert "Traceback" not in text and "context is invalid" not in text, text


def test_a_stalled_lockstep_graph_names_the_silent_node_and_topic(tmp_path):
    """Bridge and CPG in lockstep without the tracker and the optimizer they wait for."""
    env = private_domain_env(len(SIGNAL_NODES) * 2 + 1)  # not the module graph's domain: it has a tracker
    with processes(tmp_path) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args", "-p", "mode:=lockstep"],
                    env=env)
        procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "mode:=lockstep",
                                 "-p", "lockstep_participants:=[tracker_node, optimizer_node]"], env=env)
        wait_for(lambda: "waiting for /lockstep/ack from optimizer_node, tracker_node" in procs.log("cpg_node")
                 and "[WARN]" in procs.log("sim_bridge"), 40.0, 0.5, "both stall messages")
        cpg = procs.log("cpg_node")
        assert "at frame tick 0" in cpg and "is tracker_node running?" in cpg, cpg
        bridge = procs.log("sim_bridge")
        assert "waiting at tick 0 for /lockstep/setpoints from cpg_node" in bridge, bridge


def test_a_realtime_bridge_without_setpoints_holds_and_keeps_saying_so(tmp_path):
    """The realtime watchdog: servos hold the last command, said at once and then every 10 s (here the
    sim runs 5 x faster than the wall clock, so 10 s of sim time without a CPG pass in 2 s)."""
    with processes(tmp_path) as procs:  # a domain of its own: the module's graph has a CPG
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args",
                                   "-p", "realtime_factor:=5.0"], env=private_domain_env(len(SIGNAL_NODES) * 2))
        wait_for(lambda: "still no /cpg/setpoints" in procs.log("sim_bridge"), 40.0, 0.2, "the reminder")
        log = procs.log("sim_bridge")
    first = log.index("no /cpg/setpoints (cpg_node) for 100 ms of sim time")
    reminder = log[log.index("still no /cpg/setpoints"):].splitlines()[0]
    assert first < log.index("still no /cpg/setpoints") and "is cpg_node running?" in reminder, log
    assert float(reminder.split("after ")[1].split(" s")[0]) >= 10.0, reminder


def test_viewer_and_camera_refuse_a_mismatched_state_before_touching_the_pose():
    import numpy as np

    from sim_bridge.sim import Simulation
    from tracker_node.sim_camera import CameraFrontend
    from viewer_node.scene import Scene

    mjcf = Simulation("flat").description_mjcf
    scene = Scene(mjcf)
    camera = CameraFrontend(mjcf, 80, 60)
    try:
        for data, pose, pose_qpos in ((scene.data, lambda n, p: scene.pose_joints(n, p, 0),
                                       lambda q: scene.pose_qpos(q, 0)),
                                      (camera.data, lambda n, p: camera.observe(n, p, 0.0),
                                       lambda q: camera.observe_qpos(q, 0.0))):
            before = np.array(data.qpos)
            with pytest.raises(ValueError, match="equal lengths"):
                pose(["joint_1", "joint_2"], [0.5])
            with pytest.raises(ValueError, match="non-finite"):
                pose(["joint_1"], [math.nan])
            with pytest.raises(ValueError, match="non-finite"):
                pose_qpos([math.nan] * len(before))
            np.testing.assert_array_equal(data.qpos, before)
        with pytest.raises(ValueError, match="lacks"):
            camera.observe(["joint_1", "elbow"], [0.1, 0.2], 0.0)
    finally:
        camera.close()
