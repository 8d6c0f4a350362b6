"""The tracker renders the model the sim bridge runs, received on /sim/description (MJCF), never a copy of its
own; /robot_description carries its URDF for ROS tools and /tf its frames (issue 23)."""

from __future__ import annotations

import io
import math
import time

import mujoco
import numpy as np
import pytest
import rclpy
import yaml
from amphibot_msgs.msg import TrackerObservation
from geometry_msgs.msg import PointStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from graph_util import processes, run_cli
from lab_core.robot import LED_SITE
from lab_core.worlds import get_world
from sim_bridge.robot import RobotSpec
from sim_bridge.sim import Simulation
from tracker_node.observation import ArenaBounds
from tracker_node.sim_camera import CameraFrontend

yourdfpy = pytest.importorskip("yourdfpy")


def _bounds(world: str) -> ArenaBounds:
    w = get_world(world)
    return ArenaBounds(w.arena_x_m[0], w.arena_x_m[1], w.arena_y_m[0], w.arena_y_m[1])


def test_camera_built_from_the_sims_mjcf_finds_the_led_of_a_changed_robot():
    """A longer robot than the default: the camera on the sim's own MJCF sees its LED where the sim has it."""
    # as the bridge: it steps the model without visual-only geoms, renderers get the one with them
    sim = Simulation("flat", RobotSpec(total_length_m=1.1), visuals=False)
    for _ in range(150):
        sim.step(np.radians(30.0) * np.sin(np.arange(7) + sim.tick * 0.06))
    camera = CameraFrontend(sim.description_mjcf, bounds=_bounds("flat"))
    try:
        assert camera.model.nq == sim.model.nq
        names = [mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(sim.model.njnt)]
        assert names == [mujoco.mj_id2name(camera.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(camera.model.njnt)]
        obs = camera.observe_qpos(sim.data.qpos.tolist(), sim.time_s)
        x, y, _ = sim.led_position()
        assert obs.visible
        assert math.hypot(obs.x_m - x, obs.y_m - y) < 0.02, (obs, (x, y))
        with pytest.raises(ValueError, match="nq"):
            camera.observe_qpos([0.0, 1.0], sim.time_s)
    finally:
        camera.close()


@pytest.mark.graph
def test_lockstep_camera_tracker_tracks_the_bridges_model(tmp_path):
    """Bridge, CPG, camera tracker in lockstep: the latched description reaches late joiners, frames sit on the LED."""
    with processes(tmp_path) as procs:
        procs.start("sim_bridge", ["ros2", "run", "sim_bridge", "sim_bridge", "--ros-args", "-p", "mode:=lockstep"])
        procs.start("cpg_node", ["ros2", "run", "cpg_node", "cpg_node", "--ros-args", "-p", "mode:=lockstep",
                                 "-p", "lockstep_participants:=[tracker_node]"])
        procs.start("tracker_node", ["ros2", "run", "tracker_node", "tracker_node", "--ros-args",
                                     "-p", "source:=camera", "-p", "lockstep:=true"])
        rclpy.init()
        node = rclpy.create_node("description_probe")
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        description: list[str] = []
        urdf: list[str] = []
        leds: dict[int, tuple[float, float]] = {}
        frames: list[TrackerObservation] = []

        def ns(stamp) -> int:
            return stamp.sec * 1_000_000_000 + stamp.nanosec

        node.create_subscription(String, "/sim/description", lambda m: description.append(m.data), latched)
        node.create_subscription(String, "/robot_description", lambda m: urdf.append(m.data), latched)
        node.create_subscription(PointStamped, "/sim/led", lambda m: leds.__setitem__(ns(m.header.stamp),
                                                                                       (m.point.x, m.point.y)), reliable)
        node.create_subscription(TrackerObservation, "/tracker/observation", frames.append, reliable)

        def with_led() -> int:  # frames whose tick's LED this probe has: none before /sim/led is matched
            return sum(ns(f.header.stamp) in leds for f in frames)

        try:
            deadline = time.monotonic() + 90.0
            while (with_led() < 30 or not description or not urdf) and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            # the project's ros2 on the running graph: one /tf message with the body frames
            echo = run_cli(["ros2", "topic", "echo", "--once", "/tf"], timeout=60)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
        for name in ("sim_bridge", "cpg_node", "tracker_node"):
            assert procs.alive(name), procs.log(name)
        assert "camera built from /sim/description" in procs.log("tracker_node")
    assert description, "a late subscriber gets the latched /sim/description"
    # Regression (issue 23): /robot_description carried MJCF where ROS tools expect URDF, and there was no
    # /tf with the PyPI wheels. Now a URDF parser loads it, and /tf names every body's frame.
    robot = yourdfpy.URDF.load(io.StringIO(urdf[0]), load_meshes=False, build_collision_scene_graph=False,
                               load_collision_meshes=False)
    assert {f"joint_{i}" for i in range(1, 8)} <= set(robot.joint_map) and "head" in robot.link_map
    assert echo.returncode == 0, echo.stderr
    doc = yaml.safe_load(echo.stdout.split("\n---")[0])
    children = {t["child_frame_id"] for t in doc["transforms"]}
    assert {"head", "element_1", "element_7"} <= children, children
    assert all(t["header"]["frame_id"] for t in doc["transforms"])
    model = mujoco.MjModel.from_xml_string(description[0])
    assert model.site(LED_SITE).id >= 0
    assert len(frames) >= 30
    compared = 0
    for frame in frames:
        led = leds.get(ns(frame.header.stamp))
        if led is None:  # frames before this probe's /sim/led subscription was matched
            continue
        assert frame.source == TrackerObservation.SOURCE_CAMERA and frame.visible
        assert math.hypot(frame.position.x - led[0], frame.position.y - led[1]) < 0.02
        compared += 1
    assert compared >= 30, f"{compared} of {len(frames)} frames have the LED of their tick"
