"""`amphibot launch --robot hr18` (issue 24): the HR18's body, board and tracker as real nodes over DDS.

What the issue asks of the graph: ``/cpg/setpoints`` at 90-110 Hz (``ros2 topic hz``), the HR18's
joints on ``/joint_states`` and a walk of at least 1 m with table 2's initial set without falling
(the trunk's marker stays up).
"""

from __future__ import annotations

import io
import os
import re
import signal
import statistics
import subprocess
import time

import pytest

from graph_util import descendants, run_cli, wait_for
from hr18.model import JOINT_NAMES

yourdfpy = pytest.importorskip("yourdfpy")

STANDING_MARKER_Z_M = 0.2
"""The trunk's marker is ~0.28 m up on a standing robot and ~0.08 m on a fallen one."""


def _marker(env=None) -> tuple[float, float, float]:
    out = run_cli(["ros2", "topic", "echo", "--once", "/sim/led"], timeout=30)
    assert out.returncode == 0, out.stderr[-1000:]
    x, y, z = (float(re.search(rf"\b{k}: (\S+)", out.stdout.split("point:")[1]).group(1)) for k in "xyz")
    return x, y, z


@pytest.mark.serial
@pytest.mark.graph
def test_the_hr18_graph_walks_a_metre_at_100_hz(tmp_path):
    log = open(tmp_path / "launch.log", "w")  # noqa: SIM115
    proc = subprocess.Popen(["amphibot", "launch", "--robot", "hr18"], stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, cwd=tmp_path)
    log.close()
    try:
        wait_for(lambda: "HR18 board ready" in (tmp_path / "launch.log").read_text() or proc.poll() is not None,
                 60.0, 0.5, "the HR18 board")
        assert proc.poll() is None, (tmp_path / "launch.log").read_text()[-2000:]
        from hr18.sim import Hr18Sim

        x0 = float(Hr18Sim().marker_position()[0])  # the start pose's
        hz = subprocess.Popen(["ros2", "topic", "hz", "/cpg/setpoints", "--window", "200"], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, start_new_session=True)
        time.sleep(6.0)
        os.killpg(hz.pid, signal.SIGINT)
        rates = [float(r) for r in re.findall(r"average rate: ([0-9.]+)", hz.communicate(timeout=10)[0])]
        assert rates and 90.0 <= statistics.median(rates) <= 110.0, rates  # a window may dip on a loaded 2-core VM
        joints = run_cli(["ros2", "topic", "echo", "--once", "/joint_states"], timeout=30)
        names = re.search(r"name:\n((?:- .*\n)+)", joints.stdout).group(1)
        assert [n[2:].strip() for n in names.splitlines()] == list(JOINT_NAMES)
        walked: list[tuple[float, float, float]] = []

        def far_enough() -> bool:
            walked.append(_marker())
            if walked[-1][0] - x0 >= 1.0:  # a metre from the start pose; a fall after it does not undo it
                return True
            assert walked[-1][2] > STANDING_MARKER_Z_M, f"the robot fell before 1 m: marker at {walked[-1]}"
            return False

        wait_for(far_enough, 40.0, 1.0, "a walk of 1 m")
        assert proc.poll() is None
    finally:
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


def _inprocess_marker(ticks: int) -> dict[int, tuple[float, float, float]]:
    """The marker at ticks 0..ticks-1 of one Python loop over the board and the body, walking p^(ini) at the
    board's default stride from tick 0 (what the board node does from power-on)."""
    from cpg_node.hr18_node import STEP_LENGTH_M
    from hr18.controller import Hr18Board
    from hr18.params import INITIAL_PARAMS
    from hr18.sim import Hr18Sim

    sim, board = Hr18Sim(), Hr18Board(INITIAL_PARAMS)
    board.set_step_length_m(STEP_LENGTH_M)
    board.start_walking()
    out = {}
    for k in range(ticks):
        out[k] = tuple(float(v) for v in sim.marker_position())
        sim.step(board.step(k, sim.gyro_rad_s(), sim.accel_m_s2()))
    return out


@pytest.mark.graph
def test_the_hr18_lockstep_graph_is_the_inprocess_loop_to_the_bit(tmp_path):
    import rclpy
    from geometry_msgs.msg import PointStamped
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from graph_util import processes
    from lab_core.ros import LATCHED

    ticks = 400
    with processes(tmp_path) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args", "-p", "robot:=hr18",
                                   "-p", "mode:=lockstep", "-p", "lockstep_resend_s:=0.2"])
        rclpy.init()
        node = rclpy.create_node("marker_recorder")
        got: dict[int, tuple[float, float, float]] = {}
        qos = QoSProfile(depth=10_000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)

        def on_led(m: PointStamped) -> None:
            tick = (m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec) // 10_000_000
            got.setdefault(tick, (m.point.x, m.point.y, m.point.z))

        node.create_subscription(PointStamped, "/sim/led", on_led, qos)
        urdf: list[str] = []
        node.create_subscription(String, "/robot_description", lambda m: urdf.append(m.data), LATCHED)
        try:
            deadline = time.monotonic() + 60.0
            while (0 not in got or not urdf) and time.monotonic() < deadline:  # the bridge waits at tick 0, re-announcing it
                rclpy.spin_once(node, timeout_sec=0.05)
            assert 0 in got, procs.log("sim_bridge")
            procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "robot:=hr18",
                                     "-p", "mode:=lockstep"])
            deadline = time.monotonic() + 90.0
            while not all(k in got for k in range(ticks)) and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
        for name in ("sim_bridge", "cpg_node"):
            assert procs.alive(name), procs.log(name)
    robot = yourdfpy.URDF.load(io.StringIO(urdf[0]), load_meshes=False, build_collision_scene_graph=False,
                               load_collision_meshes=False)
    assert set(JOINT_NAMES) <= set(robot.actuated_joint_names)  # ROS tools read the HR18 from /robot_description
    missing = [k for k in range(ticks) if k not in got]
    assert not missing, f"missing {len(missing)} of ticks 0..{ticks - 1}, first {missing[:10]}"
    reference = _inprocess_marker(ticks)
    assert {k: got[k] for k in range(ticks)} == reference
    assert reference[ticks - 1][0] - reference[0][0] > 0.3  # it walked: the comparison is of a moving robot
