"""The NAO's graph (issue 25): its body (``sim_bridge`` robot:=nao) and board (``cpg_node`` robot:=nao) over DDS.

Lockstep is the in-process walk (``nao.experiment.walk``) to the bit, marker and joints at every 5 ms
tick, with a gait file on the board (a trajectory gait, and the study's Matsuoka CPG); realtime, ``amphibot launch --robot nao`` walks the hand gait
forward without falling; a gait file that is not one refuses the board in one line.
"""

from __future__ import annotations

import io
import json
import math
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from graph_util import descendants, processes, spin_until, wait_for
from nao.model import JOINT_NAMES
from nao.sim import TICK_NS

yourdfpy = pytest.importorskip("yourdfpy")


def _tick(stamp) -> int:
    return (stamp.sec * 1_000_000_000 + stamp.nanosec) // TICK_NS


def _depth_qos():
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=10_000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)


def _inprocess(gait, ticks: int) -> dict[int, tuple[tuple[float, ...], tuple[float, ...]]]:
    """(marker, joint angles) at ticks 0..ticks-1 of ``nao.experiment.walk`` (the board and the body in one loop)."""
    from nao.experiment import walk
    from nao.sim import CONTROL_PERIOD_S, NaoSim

    start = NaoSim()
    out = {0: (tuple(start.marker_position().tolist()), tuple(start.joint_positions_rad().tolist()))}

    def record(sim) -> None:
        out[sim.tick] = (tuple(sim.marker_position().tolist()), tuple(sim.joint_positions_rad().tolist()))

    result = walk(gait, (ticks - 1) * CONTROL_PERIOD_S, on_tick=record)
    assert not result.fell
    return out


CPG_GAIT = Path(__file__).resolve().parents[1] / "docs" / "nao" / "cpg_gait.json"
"""The Matsuoka CPG gait that `amphibot reproduce --robot nao` entrained (and refined), as committed in docs/nao."""


@pytest.mark.graph
@pytest.mark.parametrize("kind", ["trajectory", "matsuoka_cpg"])
def test_the_nao_lockstep_graph_is_the_inprocess_walk_to_the_bit(tmp_path, kind):
    import rclpy
    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage

    from lab_core.ros import LATCHED
    from nao.gait import load_gait, sinusoid_gait

    gait_file = tmp_path / "gait.json"  # not the default gait: the board reads its gait_file
    if kind == "trajectory":
        gait_file.write_text(json.dumps(sinusoid_gait(period_s=0.45).to_vector().tolist()))
    else:  # the onboard CPG: the board integrates the oscillators one period at a time
        gait_file.write_text(CPG_GAIT.read_text())
    ticks = 600
    with processes(tmp_path) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args", "-p", "robot:=nao",
                                   "-p", "mode:=lockstep", "-p", "lockstep_resend_s:=0.2"])
        rclpy.init()
        node = rclpy.create_node("nao_recorder")
        marker: dict[int, tuple[float, ...]] = {}
        joints: dict[int, tuple[float, ...]] = {}
        names: list[list[str]] = []
        node.create_subscription(PointStamped, "/sim/led", lambda m: marker.setdefault(
            _tick(m.header.stamp), (m.point.x, m.point.y, m.point.z)), _depth_qos())

        def on_joints(m: JointState) -> None:
            joints.setdefault(_tick(m.header.stamp), tuple(m.position))
            names.append(list(m.name))

        node.create_subscription(JointState, "/joint_states", on_joints, _depth_qos())
        urdf: list[str] = []
        node.create_subscription(String, "/robot_description", lambda m: urdf.append(m.data), LATCHED)
        frames: set[str] = set()
        node.create_subscription(TFMessage, "/tf", lambda m: frames.update(t.child_frame_id for t in m.transforms), 10)
        try:
            # the bridge waits at tick 0, re-announcing it
            spin_until(node, lambda: 0 in marker and 0 in joints and urdf, 60.0, "tick 0 and the URDF", procs)
            procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "robot:=nao",
                                     "-p", "mode:=lockstep", "-p", f"gait_file:={gait_file}"])
            spin_until(node, lambda: all(k in marker and k in joints for k in range(ticks)) and frames, 90.0,
                       f"ticks 0..{ticks - 1}", procs)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
        for name in ("sim_bridge", "cpg_node"):
            assert procs.alive(name), procs.log(name)
    robot = yourdfpy.URDF.load(io.StringIO(urdf[0]), load_meshes=False, build_collision_scene_graph=False,
                               load_collision_meshes=False)
    assert set(JOINT_NAMES) <= set(robot.actuated_joint_names)  # ROS tools read the NAO from /robot_description
    assert frames <= set(robot.link_map) and len(frames) >= len(JOINT_NAMES)  # /tf moves the URDF's links
    assert all(n == list(JOINT_NAMES) for n in names)
    reference = _inprocess(load_gait(str(gait_file)), ticks)
    assert {k: marker[k] for k in range(ticks)} == {k: m for k, (m, _) in reference.items()}
    assert {k: joints[k] for k in range(ticks)} == {k: q for k, (_, q) in reference.items()}
    assert reference[ticks - 1][0][0] - reference[0][0][0] > 0.3  # it walked: the comparison is of a moving robot


@pytest.mark.serial
@pytest.mark.graph
def test_the_nao_graph_walks_forward_in_realtime(tmp_path):
    import rclpy
    from geometry_msgs.msg import PointStamped, PoseStamped

    from nao.experiment import FALL_HEIGHT_M, FALL_TILT_RAD
    from nao.sim import NaoSim

    log_path = tmp_path / "launch.log"
    log = open(log_path, "w")  # noqa: SIM115
    proc = subprocess.Popen(["amphibot", "launch", "--robot", "nao"], stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, cwd=tmp_path)
    log.close()
    rclpy.init()
    node = rclpy.create_node("nao_watcher")
    try:
        wait_for(lambda: "NAO board ready" in log_path.read_text() or proc.poll() is not None, 60.0, 0.5,
                 "the NAO board")
        assert proc.poll() is None, log_path.read_text()[-2000:]
        x0 = float(NaoSim().marker_position()[0])  # the start pose's
        marker: list[tuple[int, float]] = []
        trunk: list[tuple[int, float, float]] = []  # tick, height [m], tilt [rad]

        def on_pose(m: PoseStamped) -> None:
            q = m.pose.orientation
            up_z = 1.0 - 2.0 * (q.x * q.x + q.y * q.y)  # the trunk's z axis, its world z component
            trunk.append((_tick(m.header.stamp), m.pose.position.z, math.acos(max(-1.0, min(1.0, up_z)))))

        arrived: list[float] = []  # each marker's arrival, monotonic [s]

        def on_marker(m: PointStamped) -> None:
            marker.append((_tick(m.header.stamp), m.point.x - x0))
            arrived.append(time.monotonic())

        node.create_subscription(PointStamped, "/sim/led", on_marker, _depth_qos())
        node.create_subscription(PoseStamped, "/sim/head_pose", on_pose, _depth_qos())
        # the pace is timed from the first marker that arrives, not from before discovery (which can take
        # seconds on a loaded machine), over at least 2 s of wall time
        spin_until(node, lambda: bool(marker) and marker[-1][1] > 0.5 and arrived[-1] - arrived[0] >= 2.0, 40.0,
                   "a walk of 0.5 m, watched for 2 s")
        wall = arrived[-1] - arrived[0]
        fallen = [t for t in trunk if t[1] < FALL_HEIGHT_M or t[2] > FALL_TILT_RAD]
        assert not fallen, f"the robot fell: tick, trunk height, tilt {fallen[0]}"
        sim_s = (marker[-1][0] - marker[0][0]) * TICK_NS / 1e9
        assert sim_s > 0.5 * wall, (sim_s, wall)  # realtime, give or take a loaded machine's slips
        assert proc.poll() is None
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        nodes = descendants(proc.pid)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
        for pid in nodes:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def test_a_bad_gait_file_refuses_the_board_and_the_launch_in_one_line(tmp_path):
    bad = tmp_path / "gait.json"
    bad.write_text(json.dumps({"kind": "trajectory", "parameters": [0.1, 0.2]}))
    board = subprocess.run(["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "robot:=nao",
                            "-p", f"gait_file:={bad}"], capture_output=True, text=True, timeout=60)
    assert board.returncode == 2, board.stderr
    lines = board.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("[cpg_node] error: gait_file: ") and str(bad) in lines[0], lines
    launch = subprocess.run(["amphibot", "launch", "--robot", "nao", "--gait", str(tmp_path / "missing.json")],
                            capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert launch.returncode == 2, launch.stderr
    lines = launch.stderr.strip().splitlines()
    assert len(lines) == 1 and "--gait" in lines[0] and "missing.json" in lines[0], lines
    other = subprocess.run(["amphibot", "launch", "--robot", "hr18", "--gait", str(bad)], capture_output=True,
                           text=True, timeout=60, cwd=tmp_path)
    assert other.returncode == 2 and "--robot nao" in other.stderr, other.stderr


@pytest.mark.graph
def test_a_recorded_nao_lockstep_graph_holds_the_boards_setpoints_tick_for_tick(tmp_path):
    """`amphibot launch --robot nao --mode lockstep --record DIR`: the bag's /cpg/setpoints are, at every recorded
    tick, what the board computes in process (``NaoBoard``, the hand gait), and the body's topics are in it."""
    import re

    import numpy as np
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from nao.controller import NaoBoard
    from nao.gait import sinusoid_gait

    bag = tmp_path / "bag"
    wanted = {"/cpg/setpoints", "/sim/imu", "/sim/led", "/joint_states"}
    with processes(tmp_path) as procs:
        launch = procs.start("launch", ["amphibot", "launch", "--robot", "nao", "--mode", "lockstep", "--record", str(bag)])
        wait_for(lambda: wanted <= set(re.findall(r"Subscribed to topic '([^']+)'", procs.log("launch")))
                 or not procs.alive("launch"), 120.0, 0.2, what="launch --record subscribed to the NAO's topics")
        assert procs.alive("launch"), procs.log("launch")
        time.sleep(4.0)
        os.killpg(launch.pid, signal.SIGINT)
        assert launch.wait(timeout=60) == 0, procs.log("launch")
    store = get_typestore(Stores.EMPTY)
    setpoints: dict[int, tuple[float, ...]] = {}
    counts: dict[str, int] = {}
    with Reader(bag) as reader:
        for c in reader.connections:
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        for c, _, raw in reader.messages():
            counts[c.topic] = counts.get(c.topic, 0) + 1
            if c.topic == "/cpg/setpoints":
                m = store.deserialize_cdr(bytes(raw), c.msgtype)
                setpoints.setdefault(_tick(m.header.stamp), tuple(np.asarray(m.position).tolist()))
    assert wanted <= set(counts), counts
    assert len(setpoints) >= 50, f"only {len(setpoints)} ticks recorded"
    board = NaoBoard(sinusoid_gait())
    expected = [tuple(board.step().tolist()) for _ in range(max(setpoints) + 1)]
    assert {k: v for k, v in setpoints.items()} == {k: expected[k] for k in setpoints}
