"""The viewer: its scene is the sim's bodies; its node serves markers and a Foxglove WebSocket on loopback only."""

from __future__ import annotations

import base64
import json
import os
import re
import struct
import time

import numpy as np
import pytest

from amphibot.graph.launch import graph_specs
from graph_util import processes, wait_for
from lab_core.worlds import get_world
from sim_bridge.sim import Simulation
from viewer_node.scene import Scene

DOMAIN_ID = 170 + os.getpid() % 40  # away from the other graph tests and from other engineers' graphs
SUBPROTOCOL = "foxglove.sdk.v1"
ENV = {**os.environ, "ROS_DOMAIN_ID": str(DOMAIN_ID), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


def _moved_sim(world: str) -> Simulation:
    sim = Simulation(world)
    for k in range(60):  # bend the body so that every element has its own pose
        sim.step(np.full(7, 0.4 * np.sin(0.1 * k)))
    return sim


def _body_of(sim: Simulation, geom_name: str) -> str:
    m = sim.model
    return m.body(m.geom_bodyid[m.geom(geom_name).id]).name


def test_scene_has_one_box_per_element_at_the_sims_body_positions():
    sim = _moved_sim("flat")
    scene = Scene(sim.mjcf)
    scene.pose_qpos(sim.data.qpos.tolist(), sim.tick * 10_000_000)
    snap = scene.snapshot()
    m, d = sim.model, sim.data
    assert snap.stamp_ns == 600_000_000
    assert len(snap.elements) == 8 and len(snap.frames) == 8
    assert {_body_of(sim, b.name) for b in snap.elements} == {f.name for f in snap.frames} == {
        "head", *(f"element_{i}" for i in range(1, 8))}
    for box in snap.elements:
        body = m.body(_body_of(sim, box.name)).id
        np.testing.assert_allclose(box.center, d.xpos[body], atol=1e-12)
        assert box.size == pytest.approx((0.09025, 0.045, 0.033))
    for frame in snap.frames:
        np.testing.assert_allclose(frame.translation, d.xpos[m.body(frame.name).id], atol=1e-12)
        np.testing.assert_allclose(frame.rotation, d.xquat[m.body(frame.name).id], atol=1e-12)
    # Posing by joint name (/sim/state) gives the same scene as by qpos (/sim/tick).
    names = [m.joint(j).name for j in range(m.njnt)]
    by_name = Scene(sim.mjcf)
    by_name.pose_joints(names, [float(d.qpos[m.jnt_qposadr[j]]) for j in range(m.njnt)], sim.tick * 10_000_000)
    assert by_name.snapshot().elements == snap.elements
    # The arena of the world the model names, no water on dry ground.
    w = get_world("flat")
    xs, ys = zip(*[(p[0], p[1]) for p in snap.arena.points], strict=True)
    assert (min(xs), max(xs), min(ys), max(ys)) == (*w.arena_x_m, *w.arena_y_m) and snap.arena.closed
    assert snap.water is None and scene.world is w


def test_scene_has_the_water_volume_and_traces_the_led():
    sim = Simulation("water")
    scene = Scene(sim.mjcf, trace_spacing_m=0.0)
    for _ in range(5):
        sim.step(np.zeros(7))
        scene.pose_qpos(sim.data.qpos.tolist(), sim.tick * 10_000_000)
    snap = scene.snapshot()
    assert snap.water.size == pytest.approx((2.5, 0.8, 0.3)) and snap.water.center == pytest.approx((1.25, 0.0, 0.15))
    assert len(snap.led_trace.points) == 6  # the start pose and five ticks
    np.testing.assert_allclose(snap.led_trace.points[-1], sim.led_position(), atol=1e-12)
    # A reposition (a jump of the LED) restarts the trace.
    sim.reset()
    scene.pose_qpos((sim.data.qpos + np.r_[1.0, np.zeros(sim.model.nq - 1)]).tolist(), sim.tick * 10_000_000)
    assert len(scene.snapshot().led_trace.points) == 1


def test_markers_are_one_cube_per_element_plus_trace_arena_and_water():
    from visualization_msgs.msg import Marker

    from viewer_node.node import markers_of

    sim = _moved_sim("water")
    scene = Scene(sim.mjcf)
    scene.pose_qpos(sim.data.qpos.tolist(), sim.tick * 10_000_000)
    markers = markers_of(scene.snapshot()).markers
    by_ns = {}
    for mk in markers:
        by_ns.setdefault(mk.ns, []).append(mk)
        assert mk.header.frame_id == "arena"
    assert sorted(by_ns) == ["arena", "elements", "led_trace", "water"]
    assert [mk.type for mk in by_ns["elements"]] == [Marker.CUBE] * 8
    assert len(by_ns["arena"][0].points) == 5  # closed rectangle
    assert by_ns["water"][0].type == Marker.CUBE


def test_evaluation_records_become_the_json_of_the_foxglove_schema():
    from amphibot_msgs.msg import EvaluationRecord

    from viewer_node.foxglove_link import EVALUATION_SCHEMA
    from viewer_node.node import evaluation_dict

    msg = EvaluationRecord(run_id="r", index=3, speed_mps=float("nan"), speed_blps=float("nan"), voided=True,
                           reason="left the arena")
    msg.parameters.amplitude_left_rad = msg.parameters.amplitude_right_rad = np.radians(15.0)
    msg.sim_time_end.sec = 12
    record = evaluation_dict(msg)
    assert set(record) == set(EVALUATION_SCHEMA["properties"])
    assert record["amplitude_deg"] == pytest.approx(30.0) and record["speed_mps"] is None
    assert record["sim_time_end_s"] == 12.0 and json.loads(json.dumps(record)) == record


def test_launch_starts_the_viewer_with_the_graphs_mode():
    names = [s.name for s in graph_specs("realtime")]
    assert "viewer_node" not in names
    (viewer,) = [s for s in graph_specs("lockstep", foxglove_port=0) if s.name == "viewer_node"]
    assert viewer.parameters["lockstep"] is True and viewer.parameters["foxglove_port"] == 0
    (viewer,) = [s for s in graph_specs("realtime", viewer=True) if s.name == "viewer_node"]
    assert viewer.parameters["lockstep"] is False and viewer.parameters["foxglove_port"] == -1
    from amphibot.cli import build_parser

    parse = build_parser().parse_args
    assert parse(["launch", "--foxglove"]).foxglove == 8765 and parse(["launch"]).foxglove is None
    args = parse(["launch", "--foxglove", "0", "--mode", "lockstep"])
    assert args.foxglove == 0 and args.mode == "lockstep" and not args.viewer


# --- the node in a graph ----------------------------------------------------------------------------


def _listening(port: int) -> list[str]:
    """Local addresses (hex, as /proc/net/tcp{,6} write them) of the sockets listening on ``port``."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as fh:
            for line in fh.readlines()[1:]:
                local, state = line.split()[1], line.split()[3]
                addr, hex_port = local.split(":")
                if state == "0A" and int(hex_port, 16) == port:
                    found.append(addr)
    return found


def _message_class(schema_b64: str, name: str):
    """The protobuf class of ``name`` from a base64 FileDescriptorSet (the advertised schema)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    files = list(descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64)).file)
    pool, added = descriptor_pool.DescriptorPool(), set()
    while files:  # dependencies first
        ready = [f for f in files if set(f.dependency) <= added]
        assert ready, f"unresolvable dependencies in {[f.name for f in files]}"
        for f in ready:
            pool.Add(f)
            added.add(f.name)
            files.remove(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


@pytest.mark.graph
def test_viewer_node_serves_markers_and_a_foxglove_scene_on_loopback(tmp_path):
    import rclpy
    from visualization_msgs.msg import MarkerArray
    from websockets.sync.client import connect

    sim = Simulation("flat")  # the lockstep bridge without a CPG waits at tick 0, in the start pose
    expected = {sim.model.body(b).name: sim.data.xpos[b].copy() for b in range(1, sim.model.nbody)}
    with processes(tmp_path) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args", "-p", "mode:=lockstep"],
                    env=ENV)
        procs.start("viewer_node", ["ros2", "run", "viewer_node", "viewer_node", "--ros-args", "-p", "lockstep:=true",
                                    "-p", "foxglove_port:=0"], env=ENV)
        found = {}

        def url_logged() -> bool:
            match = re.search(r"Foxglove WebSocket server on ws://127\.0\.0\.1:(\d+); open (\S+)",
                              procs.log("viewer_node"))
            if match:
                found["port"], found["url"] = int(match[1]), match[2]
            return bool(match) or not procs.alive("viewer_node")

        wait_for(url_logged, 60.0, what="the viewer's Foxglove URL in its log")
        assert "port" in found, procs.log("viewer_node")
        port = found["port"]
        assert found["url"] == f"https://app.foxglove.dev/?ds=foxglove-websocket&ds.url=ws://127.0.0.1:{port}"
        assert _listening(port) == ["0100007F"], f"listening on {_listening(port)}: loopback only"

        # ROS side: the markers, and no /sim/state subscription in lockstep.
        rclpy.init(domain_id=DOMAIN_ID)
        node = rclpy.create_node("viewer_probe")
        arrays: list = []
        node.create_subscription(MarkerArray, "/viewer/markers", arrays.append, 10)
        try:
            deadline = time.monotonic() + 60.0
            while not arrays and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.1)
            assert arrays, procs.log("viewer_node")
            assert node.count_subscribers("/sim/tick") >= 1 and node.count_subscribers("/sim/state") == 0
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
        cubes = [mk for mk in arrays[-1].markers if mk.ns == "elements"]
        assert len(cubes) == 8
        assert sorted(round(mk.pose.position.x, 6) for mk in cubes) == sorted(
            round(float(p[0]), 6) for p in expected.values())

        # Foxglove side: the WebSocket protocol by hand. foxglove-sdk 0.30 speaks "foxglove.sdk.v1", the
        # successor of "foxglove.websocket.v1" (which it refuses with HTTP 400): the same JSON control
        # messages and binary message data frames.
        with connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=10) as ws:
            assert ws.subprotocol == SUBPROTOCOL
            channels: dict[str, dict] = {}
            server_info = None
            deadline = time.monotonic() + 20.0
            while "/viewer/scene" not in channels and time.monotonic() < deadline:
                msg = json.loads(ws.recv(timeout=10))
                if msg["op"] == "serverInfo":
                    server_info = msg
                elif msg["op"] == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
            assert server_info is not None and server_info["name"] == "amphibot viewer"
            assert {"/viewer/scene", "/tf", "/cpg/setpoints", "/joint_states", "/optimizer/evaluations"} <= set(channels)
            scene_channel = channels["/viewer/scene"]
            assert scene_channel["encoding"] == "protobuf" and scene_channel["schemaName"] == "foxglove.SceneUpdate"
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": scene_channel["id"]}]}))
            deadline = time.monotonic() + 20.0
            frame = None
            while frame is None and time.monotonic() < deadline:
                data = ws.recv(timeout=10)
                if isinstance(data, bytes) and data[0] == 0x01:
                    frame = data
            assert frame is not None, "no message data frame within 20 s"
        opcode, subscription, log_time_ns = struct.unpack_from("<BIQ", frame)
        assert (opcode, subscription, log_time_ns) == (1, 7, 0)  # tick 0 of sim time
        update = _message_class(scene_channel["schema"], "foxglove.SceneUpdate").FromString(frame[13:])
        entities = {e.id: e for e in update.entities}
        assert {"elements", "arena"} <= set(entities) and "water" not in entities
        assert all(e.frame_id == "arena" for e in update.entities)
        xs = sorted(round(c.pose.position.x, 6) for c in entities["elements"].cubes)
        assert xs == sorted(round(float(p[0]), 6) for p in expected.values())
        assert procs.alive("sim_bridge") and procs.alive("viewer_node")
