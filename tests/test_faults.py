"""The fault suite (issue 10): kill -9 of each node at several points of a lockstep optimization.

One lockstep optimization of the seed's `simulation` protocol (settle 1 s, measure 3 s, Powell,
budget 6) runs undisturbed; the same request then runs while the test kills each node at chosen
points (inside a store write, inside a measuring window, at a reset frame, at a tracker frame),
restarts it and, for the optimizer, lets `amphibot optimize --attach` send the goal again (resume).
Since every evaluation of that protocol starts from a full reset on the frame pattern, it is a
pure function of its gait: the disturbed run must store every index exactly once valid, each valid
record equal to the undisturbed run's record of the same index (gait and speed, bit for bit,
although measured at other sim times after other histories), and end with the same best gait and
speed. The same graph also shows cancel (CANCELED at an evaluation boundary, then resumed to the
same result), a teleport inside a window (voided), and the bounds: a dead CPG in lockstep and a
dead tracker in realtime each end the run FAILED with a message naming the silent node, resumable.

The suite itself is a lockstep participant (``fault_suite`` in the CPG's list): it acknowledges a frame
only after it has checked its kill point on that frame, so the sim cannot run past a kill point
however slow the machine is, and every kill lands where the test says.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import time
from pathlib import Path

import pytest
import rclpy
from amphibot_msgs.action import Optimize
from amphibot_msgs.msg import GaitParameters, LockstepAck, TrackerObservation
from amphibot_msgs.srv import Reposition
from rclpy.action import ActionClient

from graph_util import descendants, processes, run_cli, wait_for
from lab_core.lockstep import Participant
from lab_core.robot import TICK_NS
from lab_core.ros import LATCHED, RELIABLE, ns_from_time

pytestmark = pytest.mark.graph

SETTLE_S, MEASURE_S, BUDGET = 1.0, 3.0, 6
SUITE = "fault_suite"
"""The test's node: a lockstep participant, so that the sim waits for its kill-point checks."""
PROTOCOL_SETTINGS = f"settle_s={SETTLE_S},measure_s={MEASURE_S}"


def _cmd(package: str, *params: str) -> list[str]:
    return ["ros2", "run", package, package, "--ros-args", *(a for p in params for a in ("-p", p))]


def _node_cmds(store: Path, **optimizer: object) -> dict[str, list[str]]:
    extra = [f"{k}:={v}" for k, v in optimizer.items()]
    return {
        "sim_bridge": _cmd("sim_bridge", "mode:=lockstep"),
        "cpg_node": _cmd("cpg_node", "mode:=lockstep", f"lockstep_participants:=[tracker_node, optimizer_node, {SUITE}]"),
        "tracker_node": _cmd("tracker_node", "lockstep:=true", "follow:=true"),
        "optimizer_node": _cmd("optimizer_node", f"store_path:={store}", "lockstep:=true", "hold_when_idle:=true",
                               "use_sim_time:=true", f"protocol_settings:={PROTOCOL_SETTINGS}", *extra),
    }


def _rows(store: Path, run_id: str) -> list[tuple]:
    """(index, attempt, voided, A, Phi, alpha_1, speed, sim_time_sent, sim_time_end, reason) of the run, in order."""
    if not store.exists():
        return []
    try:
        with sqlite3.connect(f"file:{store}?mode=ro", uri=True) as db:
            return db.execute(
                "SELECT eval_index, attempt, voided, amplitude_rad, phase_lag_cycles, amplitude_gain, speed_mps, "
                "sim_time_sent_s, sim_time_end_s, reason FROM evaluations WHERE run_id = ? "
                "ORDER BY eval_index, attempt", (run_id,)).fetchall()
    except sqlite3.Error:
        return []


def _run_row(store: Path, run_id: str) -> tuple:
    with sqlite3.connect(f"file:{store}?mode=ro", uri=True) as db:
        return db.execute("SELECT status, finished, message FROM runs WHERE run_id = ?", (run_id,)).fetchone()


def _valid(rows):
    return [r for r in rows if not r[2]]


def _client(procs, name: str, run_id: str, out: Path):
    return procs.start(name, ["amphibot", "optimize", "--attach", "--protocol", "simulation", "--budget",
                              str(BUDGET), "--run-id", run_id, "--out", str(out), "--json", "--no-video"])


class Graph:
    """The four lockstep nodes as separate processes, each restartable by name; a listener node."""

    def __init__(self, procs, cmds: dict[str, list[str]]) -> None:
        self.procs, self.cmds = procs, cmds
        self.current: dict[str, subprocess.Popen] = {}
        self.starts: dict[str, int] = {}
        self.obs_t = -1.0  # sim time [s] of the latest observation
        self.reset_t = -1.0  # sim time [s] of the latest restart report on /cpg/gait (a reset or a boot)

    def start(self, name: str, env: dict[str, str] | None = None) -> None:
        self.starts[name] = self.starts.get(name, 0) + 1
        self.current[name] = self.procs.start(f"{name}.{self.starts[name]}", self.cmds[name], env=env)

    def kill(self, name: str) -> None:
        proc = self.current[name]
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)

    def alive(self, name: str) -> bool:
        return self.current[name].poll() is None

    def listen(self, node) -> None:
        """Follow observations and restart reports; hold each frame until :meth:`release`."""
        self._ack_pub = node.create_publisher(LockstepAck, "/lockstep/ack", RELIABLE)
        self._side = Participant(SUITE)  # a frame is acknowledged once its kill point is checked

        def stamp(s) -> float:
            return s.sec + s.nanosec * 1e-9

        def on_obs(m) -> None:
            self.obs_t = stamp(m.header.stamp)
            self._publish(self._side.seen(ns_from_time(m.header.stamp) // TICK_NS))  # a re-announced frame again

        def on_gait(m) -> None:
            if m.restart:
                self.reset_t = stamp(m.header.stamp)

        node.create_subscription(TrackerObservation, "/tracker/observation", on_obs, RELIABLE)
        node.create_subscription(GaitParameters, "/cpg/gait", on_gait, LATCHED)

    def release(self) -> None:
        """The kill points were checked on the pending frame: acknowledge it, the sim moves on."""
        self._publish(self._side.done())

    def _publish(self, ack) -> None:
        if ack is not None:
            self._ack_pub.publish(LockstepAck(tick=ack.tick, participant=ack.participant))


def _spin_until(node, graph: Graph, predicate, timeout: float, what: str) -> None:
    """Spin until ``predicate()``; each frame is released only after the predicate saw it false,
    so the frame where it turns true is held for the caller (a kill lands on it)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.02)
        if predicate():
            return
        graph.release()
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def _in_window(graph: Graph, store: Path, run_id: str, index: int, into_s: float = 1.0):
    """Predicate: evaluation ``index`` is under way, ``into_s`` [s] of sim time into its measuring window."""

    def check() -> bool:
        rows = _rows(store, run_id)
        if len(_valid(rows)) > index:
            raise AssertionError(f"evaluation {index} ended before the kill point: {rows}")
        if len(_valid(rows)) != index or graph.reset_t < (rows[-1][8] if rows else 0.0):
            return False
        start = graph.reset_t + SETTLE_S
        return start + into_s <= graph.obs_t <= start + MEASURE_S - 0.5

    return check


def _finish(client, procs, name: str, node=None, graph: Graph | None = None, timeout: float = 240.0) -> dict:
    """The client's JSON summary once it exits; with ``node``, the suite keeps releasing frames meanwhile."""
    try:
        if node is None:
            client.wait(timeout=timeout)
        else:
            _spin_until(node, graph, lambda: client.poll() is not None, timeout, name)
    except (subprocess.TimeoutExpired, AssertionError):
        pytest.fail(f"{name} did not finish:\n" + procs.log(name)[-3000:])
    assert client.returncode == 0, procs.log(name)[-3000:]
    return json.loads(procs.log(name).strip().splitlines()[-1])


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory):
    """The undisturbed run, then in the same graph: a cancel and its resume, a teleport in a window,
    and a CPG that dies for good (the bound ends the run)."""
    tmp = tmp_path_factory.mktemp("undisturbed")
    store = tmp / "store.sqlite"
    out: dict = {"store": store}
    with processes(tmp) as procs:
        graph = Graph(procs, _node_cmds(store, observation_timeout_s=6.0))
        for name in ("sim_bridge", "cpg_node", "tracker_node", "optimizer_node"):
            graph.start(name)
        rclpy.init()
        node = rclpy.create_node(SUITE)
        try:
            graph.listen(node)
            out["summary"] = _finish(_client(procs, "client_u", "u", tmp / "runs"), procs, "client_u", node, graph)
            out["rows"] = _rows(store, "u")
            action = ActionClient(node, Optimize, "/optimize")
            reposition = node.create_client(Reposition, "/sim/reposition")
            assert action.wait_for_server(timeout_sec=30) and reposition.wait_for_service(timeout_sec=30)
            out["cancel"] = _cancel_and_resume(node, graph, action, store)
            out["teleport"] = _teleport(node, graph, action, reposition, store)
            out["dead_cpg"] = _dead_cpg(node, graph, action, store)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
    return out


def _goal(run_id: str) -> Optimize.Goal:
    return Optimize.Goal(world="flat", frequency_hz=1.0, optimizer="powell", protocol="simulation", budget=BUDGET,
                         run_id=run_id)


def _send(node, graph, action, goal):
    future = action.send_goal_async(goal)
    _spin_until(node, graph, future.done, 30, "goal accepted")
    handle = future.result()
    assert handle.accepted
    return handle, handle.get_result_async()


def _cancel_and_resume(node, graph, action, store) -> dict:
    handle, result = _send(node, graph, action, _goal("c"))
    _spin_until(node, graph, lambda: len(_rows(store, "c")) >= 2, 120, "two evaluations of run c")
    cancel = handle.cancel_goal_async()
    _spin_until(node, graph, result.done, 60, "the canceled run's result")
    canceled = result.result()
    rows_at_cancel = _rows(store, "c")
    run_at_cancel = _run_row(store, "c")
    _spin_until(node, graph, cancel.done, 10, "cancel answered")
    handle, result = _send(node, graph, action, _goal("c"))  # the same goal again: resumes
    _spin_until(node, graph, result.done, 180, "the resumed run's result")
    return {"canceled": canceled, "rows_at_cancel": rows_at_cancel, "run_at_cancel": run_at_cancel,
            "resumed": result.result(), "rows": _rows(store, "c")}


def _teleport(node, graph, action, reposition, store) -> dict:
    _, result = _send(node, graph, action, _goal("t"))
    _spin_until(node, graph, _in_window(graph, store, "t", 1), 120, "evaluation 1 of run t in its window")
    call = reposition.call_async(Reposition.Request())
    _spin_until(node, graph, call.done, 30, "the teleport's answer")
    _spin_until(node, graph, result.done, 180, "run t's result")
    return {"result": result.result(), "rows": _rows(store, "t"), "teleport_t": call.result().stamp.sec
            + call.result().stamp.nanosec * 1e-9}


def _dead_cpg(node, graph, action, store) -> dict:
    _, result = _send(node, graph, action, _goal("h"))
    _spin_until(node, graph, _in_window(graph, store, "h", 0), 120, "evaluation 0 of run h in its window")
    graph.kill("cpg_node")
    t0 = time.monotonic()
    _spin_until(node, graph, result.done, 60, "the bound on the dead CPG")
    return {"result": result.result(), "after_s": time.monotonic() - t0, "run": _run_row(store, "h"),
            "rows": _rows(store, "h")}


def _same_evaluations(rows, reference):
    """Valid records equal the reference's: index, gait and speed to the bit."""
    assert [r[0] for r in _valid(rows)] == list(range(BUDGET)), rows
    assert [r[0] for r in _valid(rows)] == [r[0] for r in _valid(reference)]
    assert [r[3:7] for r in _valid(rows)] == [r[3:7] for r in _valid(reference)], "same gaits, same speeds"
    assert len({(r[0], r[1]) for r in rows}) == len(rows), "no attempt twice"


def test_undisturbed_lockstep_run_equals_the_in_process_run(undisturbed, tmp_path):
    rows = undisturbed["rows"]
    assert [r[0] for r in rows] == list(range(BUDGET)) and not any(r[2] for r in rows), rows
    with_ip = run_cli(["amphibot", "optimize", "--mode", "inprocess", "--protocol", "simulation", "--budget",
                       str(BUDGET), "--protocol-settings", PROTOCOL_SETTINGS, "--json", "--no-video",
                       "--out", str(tmp_path), "--run-id", "u"], timeout=120)
    assert with_ip.returncode == 0, with_ip.stderr[-2000:]
    assert json.loads(with_ip.stdout)["best"] == undisturbed["summary"]["best"]
    _same_evaluations(_rows(tmp_path / "u" / "store.sqlite", "u"), rows)


def test_cancel_stops_at_an_evaluation_boundary_and_the_run_resumes(undisturbed):
    """Regression (issue 10): the Optimize action accepted a cancel, but the run went on to its end."""
    c = undisturbed["cancel"]
    assert c["canceled"].status == 5, c["canceled"]  # GoalStatus.STATUS_CANCELED
    assert c["canceled"].result.message.startswith("CANCELED:") and "resum" in c["canceled"].result.message
    assert len(c["rows_at_cancel"]) < BUDGET, "stopped early"
    assert c["run_at_cancel"][1] == 0, "unfinished in the store: resumable"
    assert c["resumed"].result.success, c["resumed"].result.message
    _same_evaluations(c["rows"], undisturbed["rows"])


def test_a_teleport_inside_a_window_voids_the_evaluation(undisturbed):
    """Regression (issue 10): repositioning the robot inside a measuring window left the evaluation VALID."""
    t = undisturbed["teleport"]
    voided = [r for r in t["rows"] if r[2]]
    assert len(voided) == 1 and voided[0][0] == 1 and "by someone else" in voided[0][9], t["rows"]
    assert voided[0][8] == pytest.approx(t["teleport_t"])
    assert t["result"].result.success
    _same_evaluations(t["rows"], undisturbed["rows"])


def test_a_cpg_that_stays_dead_ends_the_run_with_a_message_naming_it(undisturbed):
    """Regression (issue 10): in lockstep the graph waited for a dead CPG forever and told nobody."""
    h = undisturbed["dead_cpg"]
    message = h["result"].result.message
    assert h["result"].status == 6 and message.startswith("FAILED:"), message  # GoalStatus.STATUS_ABORTED
    assert "/tracker/observation" in message and "cpg_node" in message and "resume" in message
    assert h["after_s"] < 6.0 + 5.0
    assert h["run"][1] == 0, "unfinished in the store: resumable"


def test_kill_9_of_every_node_at_several_points_changes_nothing_in_the_result(undisturbed, tmp_path):
    """Kill points, in this order: optimizer_node inside the store write of evaluation 0; cpg_node 1 s into
    the window of evaluation 1; tracker_node at a frame 1 s into the window of evaluation 2; sim_bridge at
    the reset of evaluation 3 (settling); optimizer_node 1 s into the window of evaluation 4."""
    store = tmp_path / "store.sqlite"
    mark = tmp_path / "commit_mark"
    hook = {**os.environ, "AMPHIBOT_STORE_COMMIT_DELAY_S": "30", "AMPHIBOT_STORE_COMMIT_MARK": str(mark)}
    with processes(tmp_path) as procs:
        graph = Graph(procs, _node_cmds(store))
        for name in ("sim_bridge", "cpg_node", "tracker_node"):
            graph.start(name)
        graph.start("optimizer_node", env=hook)
        client = _client(procs, "client_d", "d", tmp_path / "runs")
        rclpy.init()
        node = rclpy.create_node(SUITE)
        try:
            graph.listen(node)
            _spin_until(node, graph, lambda: mark.exists() and mark.read_text().strip() == "0.0", 120,
                        "the optimizer inside the store write of evaluation 0")
            graph.kill("optimizer_node")
            assert _rows(store, "d") == [], "the killed write left nothing behind"
            graph.start("optimizer_node")

            _spin_until(node, graph, _in_window(graph, store, "d", 1), 120, "evaluation 1 in its window")
            graph.kill("cpg_node")
            graph.start("cpg_node")

            _spin_until(node, graph, _in_window(graph, store, "d", 2), 120, "evaluation 2 in its window")
            graph.kill("tracker_node")
            graph.start("tracker_node")

            def at_reset_of_3() -> bool:  # a frame after evaluation 2's end: evaluation 3's reset, still settling
                rows = _rows(store, "d")
                # The optimizer acknowledges evaluation 2's last frame only once it has sent the reset, so every
                # later frame is past it. Anywhere in the settling, and not keyed to the CPG's restart report: with
                # another graph on the machine that report reached this node after the settling's frames.
                return len(_valid(rows)) == 3 and rows[-1][8] < graph.obs_t < rows[-1][8] + SETTLE_S - 0.1

            _spin_until(node, graph, at_reset_of_3, 120, "the reset of evaluation 3")
            graph.kill("sim_bridge")
            graph.start("sim_bridge")

            _spin_until(node, graph, _in_window(graph, store, "d", 4), 120, "evaluation 4 in its window")
            graph.kill("optimizer_node")
            graph.start("optimizer_node")
            summary = _finish(client, procs, "client_d", node, graph)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
        logs = {name: procs.log(f"{name}.{graph.starts[name]}") for name in graph.starts}
        for name in ("sim_bridge", "cpg_node", "tracker_node", "optimizer_node"):
            assert graph.alive(name), logs[name][-2000:]
    rows = _rows(store, "d")
    _same_evaluations(rows, undisturbed["rows"])
    assert summary["best"] == undisturbed["summary"]["best"], "best gait and speed to the bit"
    voided = {r[0]: r[9] for r in rows if r[2]}
    assert "cpg_node" in voided.get(1, ""), rows  # the restarted CPG's power-on gait, reported on /cpg/gait
    assert "sim_bridge restarted" in voided.get(3, ""), rows
    assert 2 not in voided, "a dead tracker in lockstep freezes the sim: the window goes on, valid"
    assert set(voided) <= {1, 3}, rows
    assert "evaluations in the store" in logs["optimizer_node"]


REPORT_DELAY_S = 1.5
"""Wall time the test holds every /cpg/gait report before the optimizer gets it (a slow DDS discovery)."""


def test_a_restarted_cpg_whose_report_comes_seconds_late_never_gives_a_valid_record_of_another_gait(
        undisturbed, tmp_path):
    """Regression (issue 22): the CPG killed and restarted inside a lockstep window ran its power-on gait for
    the rest of the window, and the record was stored VALID when its report reached the optimizer after the
    window (seen 3 times in 4). Here every report reaches the optimizer 1.5 s of wall time late (its /cpg/gait
    is remapped to a relay in the test), and the CPG is killed and restarted inside the windows of evaluations
    1, 2 and 3: each is voided and repeated, and every valid record equals the undisturbed run's to the bit."""
    store = tmp_path / "store.sqlite"
    cmds = _node_cmds(store)
    cmds["optimizer_node"] = [*cmds["optimizer_node"], "-r", "/cpg/gait:=/cpg/gait_delayed"]
    with processes(tmp_path) as procs:
        graph = Graph(procs, cmds)
        for name in ("sim_bridge", "cpg_node", "tracker_node", "optimizer_node"):
            graph.start(name)
        client = _client(procs, "client_r", "r", tmp_path / "runs")
        rclpy.init()
        node = rclpy.create_node(SUITE)
        try:
            graph.listen(node)
            relay = node.create_publisher(GaitParameters, "/cpg/gait_delayed", LATCHED)
            held: list[tuple[float, GaitParameters]] = []
            node.create_subscription(GaitParameters, "/cpg/gait",
                                     lambda m: held.append((time.monotonic() + REPORT_DELAY_S, m)), LATCHED)

            def forward() -> None:
                while held and held[0][0] <= time.monotonic():
                    relay.publish(held.pop(0)[1])

            node.create_timer(0.02, forward)
            for index in (1, 2, 3):
                _spin_until(node, graph, _in_window(graph, store, "r", index, into_s=0.5), 180,
                            f"evaluation {index} in its window")
                graph.kill("cpg_node")
                graph.start("cpg_node")
            summary = _finish(client, procs, "client_r", node, graph)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
    rows = _rows(store, "r")
    _same_evaluations(rows, undisturbed["rows"])
    assert summary["best"] == undisturbed["summary"]["best"], "best gait and speed to the bit"
    voided = {r[0]: r[9] for r in rows if r[2]}
    assert set(voided) == {1, 2, 3} and all("cpg_node" in reason for reason in voided.values()), rows


@pytest.mark.serial
def test_a_realtime_tracker_that_dies_voids_the_evaluation_and_the_bound_ends_the_run(tmp_path):
    """Regression (issue 10): a realtime optimization whose tracker died waited forever, with no record,
    no void and no message (the driver's sim-clock check was never called)."""
    store = tmp_path / "store.sqlite"
    rt = {"mode:=realtime", "use_sim_time:=true"}
    with processes(tmp_path) as procs:
        procs.start("sim_bridge", _cmd("sim_bridge", "mode:=realtime"))
        procs.start("cpg_node", _cmd("cpg_node", *rt))
        tracker = procs.start("tracker_node", _cmd("tracker_node", "use_sim_time:=true"))
        procs.start("optimizer_node", _cmd("optimizer_node", f"store_path:={store}", "use_sim_time:=true",
                                           "observation_timeout_s:=5.0", "protocol_settings:=settle_s=0.5,measure_s=1.0"))
        client = procs.start("client", ["amphibot", "optimize", "--attach", "--mode", "realtime", "--budget", "3",
                                        "--run-id", "rt", "--out", str(tmp_path / "runs"), "--json", "--no-video"])
        wait_for(lambda: len(_valid(_rows(store, "rt"))) >= 1, 120.0, 0.2, "the first valid realtime evaluation")
        time.sleep(1.0)  # inside the second evaluation
        os.killpg(tracker.pid, signal.SIGKILL)
        killed = time.monotonic()
        summary = _finish(client, procs, "client", timeout=60.0)
        took = time.monotonic() - killed
    rows = _rows(store, "rt")
    # After the last valid evaluation: exactly one attempt, voided for the dead tracker, no more burnt.
    # (Before the kill a loaded machine may void a startup attempt as well, for a tracker not yet matched.)
    after = rows[max(i for i, r in enumerate(rows) if not r[2]) + 1:]
    assert len(after) == 1 and after[0][2] and "tracker_node silent on /tracker/observation" in after[0][9], rows
    assert summary["status"] == "FAILED" and "tracker_node" in summary["message"], summary
    assert "/tracker/observation" in summary["message"] and "resume" in summary["message"]
    assert took < 5.0 + 10.0, took
    assert _run_row(store, "rt")[1] == 0, "unfinished in the store: resumable"
    # Regression (issue 23): an --attach run said "mode": "lockstep" (the flag's default) and its sim
    # seconds were the graph's clock at the end, not how long the run took.
    assert summary["mode"] == "realtime" and summary["attached"] is True, summary
    first_sent, last_end = min(r[7] for r in rows), max(r[8] for r in rows)
    assert first_sent > 0 and summary["sim_s"] == pytest.approx(last_end - first_sent, abs=1e-6), (summary, rows)


def test_amphibot_optimize_names_a_node_that_died_in_one_line(tmp_path):
    """Regression (issue 10): a crashed node reached the user as a Python traceback."""
    proc = subprocess.Popen(["amphibot", "optimize", "--mode", "lockstep", "--protocol", "simulation",
                             "--protocol-settings", PROTOCOL_SETTINGS, "--budget", "50", "--no-video",
                             "--out", str(tmp_path), "--run-id", "dies"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        store = tmp_path / "dies" / "store.sqlite"
        wait_for(lambda: len(_rows(store, "dies")) >= 1, 120.0, 0.2, "the first evaluation")
        cpg = next(pid for pid in descendants(proc.pid) if b"lib/cpg_node/cpg_node" in _cmdline(pid))
        os.kill(cpg, signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 1, err[-2000:]
    assert "Traceback" not in err, err[-3000:]
    [line] = [ln for ln in err.splitlines() if ln.startswith("amphibot: error:")]
    assert "node cpg_node exited with code -9" in line and str(tmp_path / "dies" / "logs" / "cpg_node.log") in line


def _cmdline(pid: int) -> bytes:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read()
    except OSError:
        return b""

