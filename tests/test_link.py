"""The emulated radio link in the graph (lab_core.link in the CPG node; `--link-*` of amphibot).

Lockstep: a lossy link costs wall time only: the optimizer resends until the CPG's
acknowledgement comes, and the result is bit-equal to the run without loss. The latency is
sim time: a gait applies that much later. Realtime: a real delay on both directions.
"""

from __future__ import annotations

import json
import math
import time

import pytest
import rclpy
from amphibot_msgs.msg import GaitParameters
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from graph_util import processes, run_cli, spin_until
from lab_core.gait import GaitParams
from lab_core.ros import gait_to_msg

pytestmark = pytest.mark.graph
NS = 1_000_000_000
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_lockstep_optimization_with_30_percent_loss_finds_the_same_best_gait(tmp_path):
    """The reference without loss is the in-process runner, which the lockstep graph equals to the bit
    (test_graph_lockstep): one graph start less. The in-process lab with the same link (lab_core.link's
    RadioInbox, the same hashed decisions) gives the lockstep graph's evaluations too, latency included."""
    runs = {}
    link = ["--link-loss", "0.3", "--link-latency-ms", "20", "--link-seed", "4"]
    for name, extra in (("clean", ["--mode", "inprocess"]), ("lossy", ["--mode", "lockstep", "--link-loss", "0.3"]),
                        ("late", ["--mode", "lockstep", *link]), ("late_inprocess", ["--mode", "inprocess", *link])):
        out = run_cli(["amphibot", "optimize", "--budget", "2", "--json", "--no-video",
                       "--out", str(tmp_path), "--run-id", name, *extra], timeout=240)
        assert out.returncode == 0, out.stderr[-3000:]
        runs[name] = json.loads(out.stdout)
    assert runs["clean"]["best"] == runs["lossy"]["best"]
    clean = json.loads((tmp_path / "clean" / "evaluations.json").read_text())
    lossy = json.loads((tmp_path / "lossy" / "evaluations.json").read_text())
    assert clean == lossy, "every evaluation bit-equal"
    late = json.loads((tmp_path / "late" / "evaluations.json").read_text())
    assert late == json.loads((tmp_path / "late_inprocess" / "evaluations.json").read_text())
    assert late != clean, "20 ms of latency changes the trajectories"
    log = (tmp_path / "lossy" / "logs" / "cpg_node.log").read_text()
    assert "radio link: loss 30 %" in log and "lost on the" in log, "copies were lost (link seed 0)"


@pytest.mark.parametrize("world, protocol", [("flat", "online"), ("flat", "reset"), ("flat", "simulation"),
                                             ("water", "swim")])
def test_a_lossy_delaying_link_voids_nothing_the_link_free_run_does_not(tmp_path, world, protocol):
    """Regression (issue 22): with --link-latency-ms 20 every `simulation` evaluation was voided as an
    unrequested restart (the protocol's own reset ran 20 ms late). With 30 % loss and 20 ms latency, every
    protocol voids nothing, as the link-free lockstep graph does (that one equals the in-process runner,
    which voids nothing on these gaits: test_graph_lockstep, test_faults)."""
    short = [] if protocol == "swim" else ["--protocol-settings", "settle_s=0.5,measure_s=1"]
    out = run_cli(["amphibot", "optimize", "--mode", "lockstep", "--world", world, "--protocol", protocol, *short,
                   "--budget", "2", "--json", "--no-video", "--out", str(tmp_path), "--run-id", "link",
                   "--link-loss", "0.3", "--link-latency-ms", "20"], timeout=240)
    assert out.returncode == 0, out.stderr[-3000:]
    summary = json.loads(out.stdout)
    assert summary["evaluations"] == 2, summary
    voided = [e for e in json.loads((tmp_path / "link" / "evaluations.json").read_text()) if e["voided"]]
    assert voided == [], voided


@pytest.mark.parametrize("args, message", [
    (["launch", "--link-loss", "1.5"], "--link-loss '1.5': expected a number 0..1"),
    (["launch", "--link-loss", "nan"], "--link-loss 'nan'"),
    (["launch", "--link-latency-ms", "-5"], "--link-latency-ms '-5': expected a number 0..10000 ms"),
    (["optimize", "--link-jitter-ms", "inf"], "--link-jitter-ms 'inf'"),
    (["optimize", "--attach", "--link-latency-ms", "20"], "--attach"),
])
def test_link_flags_are_validated(args, message, capsys):
    """Through the entry point's main in this process (argparse's errors exit 2 before any work)."""
    from amphibot.cli import main

    try:
        code = main(args)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err and "Traceback" not in err, err




def test_lockstep_latency_delays_the_apply_time_in_sim_time(tmp_path):
    """A gait stamped T runs from T + latency exactly (jitter 0), in sim time."""
    with processes(tmp_path) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args", "-p", "mode:=lockstep"])
        procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "mode:=lockstep",
                                 "-p", "link_latency_ms:=50"])
        rclpy.init()
        node = rclpy.create_node("latency_probe")
        clock: list[int] = []
        gaits: list[GaitParameters] = []
        acks: list[GaitParameters] = []
        node.create_subscription(Clock, "/clock", lambda m: clock.append(m.clock.sec * NS + m.clock.nanosec),
                                 QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        node.create_subscription(GaitParameters, "/cpg/gait", gaits.append, LATCHED)
        node.create_subscription(GaitParameters, "/cpg/gait_ack", acks.append, RELIABLE)
        pub = node.create_publisher(GaitParameters, "/gait", RELIABLE)
        try:
            spin_until(node, lambda: clock and clock[-1] > NS, 60.0, "1 s of sim time", procs)
            spin_until(node, lambda: pub.get_subscription_count() > 0, 10.0, "the CPG's /gait", procs)
            # Ahead of the free-running sim (about 15 s of sim per wall second) by 50 s of sim, a few wall
            # seconds (the default max_gait_lead_s is 60 s). 5 s was not enough on a loaded CI machine:
            # the gait arrived 7 s of sim late.
            apply_at = (clock[-1] // NS + 50) * NS
            msg = gait_to_msg(GaitParams.straight(1.0, math.radians(40.0), 0.6, 0.7), apply_at)
            pub.publish(msg)
            spin_until(node, lambda: acks, 10.0, "the acknowledgement", procs)
            acked_at = clock[-1]
            assert acks == [msg]
            spin_until(node, lambda: any(g.phase_lag_cycles == 0.6 for g in gaits), 60.0, "the gait running", procs)
            [running] = [g for g in gaits if g.phase_lag_cycles == 0.6]
            runs_at = running.header.stamp.sec * NS + running.header.stamp.nanosec
            assert runs_at == apply_at + 50_000_000, (
                f"stamped {apply_at / NS} s, runs from {runs_at / NS} s; sim at {acked_at / NS} s at the acknowledgement")
        finally:
            node.destroy_node()
            rclpy.try_shutdown()


@pytest.mark.serial
def test_realtime_link_delays_both_directions_and_a_dead_link_acknowledges_nothing(tmp_path):
    with processes(tmp_path) as procs:
        procs.start("slow", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-r", "__node:=cpg_slow",
                             "-r", "/gait:=/gait_slow", "-r", "/cpg/gait_ack:=/ack_slow", "-p", "link_latency_ms:=300"])
        procs.start("dead", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-r", "__node:=cpg_dead",
                             "-r", "/gait:=/gait_dead", "-r", "/cpg/gait_ack:=/ack_dead", "-p", "link_loss:=1.0"])
        rclpy.init()
        node = rclpy.create_node("realtime_link_probe")
        acks: dict[str, list[float]] = {"slow": [], "dead": []}
        for name in acks:
            node.create_subscription(GaitParameters, f"/ack_{name}",
                                     lambda _m, n=name: acks[n].append(time.monotonic()), RELIABLE)
        pubs = {name: node.create_publisher(GaitParameters, f"/gait_{name}", RELIABLE) for name in acks}
        try:
            spin_until(node, lambda: all(p.get_subscription_count() for p in pubs.values()), 60.0, "both CPGs", procs)
            msg = gait_to_msg(GaitParams.straight(1.0, math.radians(40.0), 0.6, 0.7))
            sent = time.monotonic()
            pubs["slow"].publish(msg)
            pubs["dead"].publish(msg)
            spin_until(node, lambda: acks["slow"], 10.0, "the slow link's acknowledgement", procs)
            assert acks["slow"][0] - sent >= 0.6, "300 ms up and 300 ms down"
            deadline = time.monotonic() + 1.5
            while time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            assert acks["dead"] == []
            assert "lost on the uplink" in procs.log("dead")
        finally:
            node.destroy_node()
            rclpy.try_shutdown()


def test_the_cli_hands_the_link_to_the_cpg_node_only():
    from amphibot.cli import _link_parameters, build_parser
    from amphibot.graph.launch import graph_specs

    args = build_parser().parse_args(["launch", "--mode", "lockstep", "--link-loss", "0.3", "--link-latency-ms", "20"])
    link = _link_parameters(args)
    assert link == {"link_loss": 0.3, "link_latency_ms": 20.0, "link_jitter_ms": 0.0, "link_seed": 0}
    specs = {s.name: s.parameters for s in graph_specs("lockstep", link=link)}
    assert {k: v for k, v in specs["cpg_node"].items() if k.startswith("link_")} == link
    assert not any(k.startswith("link_") for name, p in specs.items() if name != "cpg_node" for k in p)
    assert "link_loss" not in graph_specs("lockstep")[1].parameters
    assert _link_parameters(build_parser().parse_args(["launch"])) == {}, "a perfect link changes no command line"
