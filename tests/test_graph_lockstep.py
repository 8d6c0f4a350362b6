"""The lockstep graph is deterministic and equals the in-process runner, down to the bit."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import time

import pytest
import rclpy
from amphibot_msgs.msg import LockstepAck, TrackerObservation
from geometry_msgs.msg import PointStamped
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from amphibot.inprocess import InProcessLab
from graph_util import processes, run_cli, wait_for

pytestmark = pytest.mark.graph
TICKS = 400


def _start_graph(procs, participants: str) -> None:
    """Bridge, CPG and tracker in lockstep via `ros2 run`; the CPG waits for ``participants`` at every frame and
    runs its power-on gait from tick 0, as the in-process lab does (nobody sends a gait here; a held MCU would
    stand still: cpg_node.mcu, hold_until_gait)."""
    procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args", "-p", "mode:=lockstep"])
    procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "mode:=lockstep",
                             "-p", f"lockstep_participants:={participants}", "-p", "hold_until_gait:=false"])
    procs.start("tracker_node", ["ros2", "run", "tracker_node", "tracker_node", "--ros-args", "-p", "lockstep:=true"])


def _record_lockstep_led(tmp_path, ticks: int = TICKS) -> dict[int, tuple[float, float, float]]:
    """LED (x, y, z) for ticks 0..ticks-1 of a fresh lockstep graph (bridge, CPG, tracker via `ros2 run`).

    The recorder is a lockstep participant: it acknowledges tracker frame k only once it has the
    LED of tick k, so the sim waits for it and it sees the graph from tick 0. (Acknowledging on the
    observation alone lost the first ticks when DDS matched /tracker/observation before /sim/led:
    the bridge publishes a state topic only to matched subscribers, and re-announces only a tick it
    waits at.)
    """
    with processes(tmp_path) as procs:
        _start_graph(procs, "[tracker_node, recorder]")
        rclpy.init()
        node = rclpy.create_node("led_recorder")
        got: dict[int, tuple[float, float, float]] = {}
        qos = QoSProfile(depth=10_000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
        ack = node.create_publisher(LockstepAck, "/lockstep/ack", qos)

        def tick_of(stamp) -> int:
            return (stamp.sec * 1_000_000_000 + stamp.nanosec) // 10_000_000

        def on_led(m: PointStamped) -> None:
            got.setdefault(tick_of(m.header.stamp), (m.point.x, m.point.y, m.point.z))

        frames: set[int] = set()  # frame ticks observed and not yet acknowledged

        node.create_subscription(PointStamped, "/sim/led", on_led, qos)
        node.create_subscription(TrackerObservation, "/tracker/observation",
                                 lambda m: frames.add(tick_of(m.header.stamp)), qos)
        try:
            deadline = time.monotonic() + 90.0
            while not all(k in got for k in range(ticks)) and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
                for frame in sorted(k for k in frames if k in got):
                    ack.publish(LockstepAck(tick=frame, participant="recorder"))
                    frames.discard(frame)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
        for name in ("sim_bridge", "cpg_node", "tracker_node"):
            assert procs.alive(name), procs.log(name)
    missing = [k for k in range(ticks) if k not in got]
    assert not missing, f"recorded {len(got)} ticks; missing {len(missing)} of 0..{ticks - 1}, first {missing[:10]}"
    return {k: got[k] for k in range(ticks)}


def _inprocess_led(last_tick: int) -> dict[int, tuple[float, float, float]]:
    lab = InProcessLab("flat")
    out = {}
    for k in range(last_tick + 1):
        out[k] = lab.sim.led_position()
        lab.step()
    return out


@pytest.fixture(scope="module")
def lockstep_runs(tmp_path_factory):
    return [_record_lockstep_led(tmp_path_factory.mktemp(f"lockstep{i}")) for i in range(2)]


def test_two_lockstep_runs_are_bit_identical(lockstep_runs):
    first, second = lockstep_runs
    assert first == second
    assert first[TICKS - 1][0] > first[0][0] + 0.1, "the robot moved head-first"


def test_inprocess_gives_the_same_head_trajectory_as_lockstep(lockstep_runs):
    assert _inprocess_led(TICKS - 1) == lockstep_runs[0]


@pytest.mark.parametrize("protocol", [[], ["--protocol", "simulation", "--protocol-settings", "settle_s=1,measure_s=2"]],
                         ids=["online", "simulation"])
def test_lockstep_optimization_equals_inprocess(tmp_path, protocol):
    """The whole optimizer loop (tracker frames, gaits on the radio, store) matches the in-process runner. With the
    simulation protocol the optimizer names a horizon in its acknowledgements (it acts on no frame before its
    window's end), so the CPG runs frames ahead mid-evaluation: the same evaluations, bit for bit."""
    runs = {}
    for mode in ("inprocess", "lockstep"):
        out = run_cli(["amphibot", "optimize", "--mode", mode, "--budget", "2", "--json", "--no-video", "--out",
                       str(tmp_path), "--run-id", f"eq-{mode}", *protocol], timeout=300)
        assert out.returncode == 0, out.stderr[-3000:]
        runs[mode] = json.loads(out.stdout)
    a, b = runs["inprocess"], runs["lockstep"]
    assert a["evaluations"] == b["evaluations"] == 2
    assert a["best"] == b["best"]
    ea = json.loads((tmp_path / "eq-inprocess" / "evaluations.json").read_text())
    eb = json.loads((tmp_path / "eq-lockstep" / "evaluations.json").read_text())
    assert ea == eb


def _store_rows(path):
    with sqlite3.connect(path) as db:
        return db.execute("SELECT eval_index, attempt, voided FROM evaluations ORDER BY eval_index, attempt").fetchall()


def test_killed_optimizer_resumes_the_run_without_loss_or_duplicates(tmp_path):
    store = tmp_path / "store.sqlite"
    optimizer_cmd = ["ros2", "run", "optimizer_node", "optimizer_node", "--ros-args", "-p", f"store_path:={store}",
                     "-p", "lockstep:=true", "-p", "hold_when_idle:=true", "-p", "use_sim_time:=true"]
    with processes(tmp_path) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args", "-p", "mode:=lockstep"])
        procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "mode:=lockstep",
                                 "-p", "lockstep_participants:=[tracker_node, optimizer_node]"])
        procs.start("tracker_node", ["ros2", "run", "tracker_node", "tracker_node", "--ros-args",
                                     "-p", "lockstep:=true"])
        first = procs.start("optimizer_1", optimizer_cmd)
        client = procs.start("client", ["amphibot", "optimize", "--attach", "--budget", "4", "--run-id", "resume-me",
                                        "--out", str(tmp_path / "runs"), "--json"])

        def stored() -> int:
            try:
                return len(_store_rows(store))
            except sqlite3.Error:
                return 0

        wait_for(lambda: stored() >= 2, 180.0, 0.5, "two stored evaluations")
        first.kill()  # no goodbye: the store must be consistent as it is
        first.wait(10)
        procs.start("optimizer_2", optimizer_cmd)
        try:
            client.wait(timeout=300)
        except subprocess.TimeoutExpired:
            pytest.fail("client did not finish:\n" + procs.log("client")[-3000:] + procs.log("optimizer_2")[-3000:])
        assert client.returncode == 0, procs.log("client")[-3000:]
        summary = json.loads(procs.log("client").strip().splitlines()[-1])
        log2 = procs.log("optimizer_2")
    rows = _store_rows(store)
    valid = [idx for idx, _attempt, voided in rows if not voided]
    assert valid == [0, 1, 2, 3], rows
    assert len(set((i, a) for i, a, _ in rows)) == len(rows), "no duplicated attempt"
    assert summary["evaluations"] == 4
    assert "evaluations in the store" in log2 and "(0 evaluations in the store)" not in log2


def test_frames_ahead_give_the_same_frames_and_states_as_the_inprocess_runner(tmp_path):
    """The tracker the only participant: the CPG releases ticks up to lockstep_frames_ahead (8) frames past the
    tracker's last acknowledgement and the bridge announces each frame tick as it passes it. The /sim/tick
    announcements are exactly the tracker's frame ticks, once each, and they and the observations equal the
    in-process runner's (one round per frame) bit for bit."""
    from amphibot_msgs.msg import SimTick

    with processes(tmp_path) as procs:
        _start_graph(procs, "[tracker_node]")
        rclpy.init()
        node = rclpy.create_node("frames_recorder")
        qos = QoSProfile(depth=10_000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
        announced: list[tuple[int, tuple[float, float, float]]] = []
        observed: list[tuple[int, int, float, float, bool]] = []
        node.create_subscription(SimTick, "/sim/tick", lambda m: announced.append(
            (m.tick, (m.led.x, m.led.y, m.led.z))), qos)
        node.create_subscription(TrackerObservation, "/tracker/observation", lambda m: observed.append(
            (m.header.stamp.sec, m.header.stamp.nanosec, m.position.x, m.position.y, m.visible)), qos)
        try:
            deadline = time.monotonic() + 90.0
            while min(len(observed), len(announced)) < 150 and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
        for name in ("sim_bridge", "cpg_node", "tracker_node"):
            assert procs.alive(name), procs.log(name)
    assert min(len(observed), len(announced)) >= 150, f"{len(observed)} observations, {len(announced)} announcements"
    lab = InProcessLab("flat")
    led: dict[int, tuple[float, float, float]] = {}
    frames: dict[tuple[int, int], tuple[float, float, bool]] = {}
    last = max(t for t, _ in announced)
    # The observation of a frame can arrive before the frame's announcement (two topics): the recording may end
    # with an observation past the last announcement, so the in-process runner goes as far as either.
    seen_last = max((s * 1_000_000_000 + n) // 10_000_000 for s, n, *_ in observed)
    while lab.tick <= max(last, seen_last):
        led[lab.tick] = lab.sim.led_position()
        obs = lab.step()
        if obs is not None:
            ns = round(obs.stamp_s * 1e9)
            frames[(ns // 1_000_000_000, ns % 1_000_000_000)] = (obs.x_m, obs.y_m, obs.visible)
    first = announced[0][0]  # whatever came before DDS matched the recorder is not here
    while len(announced) > 1 and announced[1][0] == first:  # re-announced until the tracker matched
        announced.pop(0)
    ticks = [t for t, _ in announced]
    frame_ticks = sorted(t for t in ((s * 1_000_000_000 + n) // 10_000_000 for s, n in frames) if first <= t <= last)
    assert ticks == frame_ticks, "one announcement per frame tick, in order, none missing or repeated"
    assert all(led[t] == xyz for t, xyz in announced)
    mine = [(s, n, *frames[(s, n)]) for s, n, *_ in observed]
    assert repr(observed) == repr(mine), "the tracker's frames are the in-process runner's (repr: NaN where unseen)"
    assert announced[-1][1][0] > announced[0][1][0] + 0.05, "the robot moved head-first"
