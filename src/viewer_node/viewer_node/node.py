"""ROS 2 node of the viewer (thin wrapper of :class:`viewer_node.scene.Scene` and :class:`viewer_node.foxglove_link.FoxgloveLink`)."""

from __future__ import annotations

import math

from amphibot_msgs.msg import EvaluationRecord, SimTick
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from lab_core.robot import NS_PER_S
from lab_core.ros import LATCHED, RELIABLE, ns_from_time, spin_node, time_from_ns
from viewer_node.scene import ARENA_FRAME, Box, Polyline, Scene, SceneSnapshot

VIEW_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
IDLE_REPUBLISH_S = 1.0
TIMER_S = 0.1


# --- conversions: scene -> messages ------------------------------------------------------------------
def _color(rgba) -> ColorRGBA:
    return ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _marker(stamp: Time, ns: str, marker_id: int, kind: int) -> Marker:
    m = Marker(ns=ns, id=marker_id, type=kind, action=Marker.ADD)
    m.header.stamp, m.header.frame_id = stamp, ARENA_FRAME
    m.pose.orientation.w = 1.0
    return m


def box_marker(stamp: Time, ns: str, marker_id: int, box: Box) -> Marker:
    m = _marker(stamp, ns, marker_id, Marker.CUBE)
    p, q = m.pose.position, m.pose.orientation
    p.x, p.y, p.z = box.center
    q.w, q.x, q.y, q.z = box.rotation
    m.scale.x, m.scale.y, m.scale.z = box.size
    m.color = _color(box.rgba)
    return m


def line_marker(stamp: Time, ns: str, line: Polyline) -> Marker:
    m = _marker(stamp, ns, 0, Marker.LINE_STRIP)
    points = line.points + line.points[:1] if line.closed else line.points
    m.points = [Point(x=x, y=y, z=z) for x, y, z in points]
    m.scale.x = line.width_m
    m.color = _color(line.rgba)
    return m


def markers_of(snap: SceneSnapshot) -> MarkerArray:
    """Namespaces ``elements`` (one cube per box, id = its index), ``led_trace``, ``arena``, ``water``."""
    stamp = time_from_ns(snap.stamp_ns)
    markers = [box_marker(stamp, "elements", i, b) for i, b in enumerate(snap.elements)]
    if len(snap.led_trace.points) >= 2:
        markers.append(line_marker(stamp, "led_trace", snap.led_trace))
    markers.append(line_marker(stamp, "arena", snap.arena))
    if snap.water is not None:
        markers.append(box_marker(stamp, "water", 0, snap.water))
    return MarkerArray(markers=markers)


def evaluation_dict(msg: EvaluationRecord) -> dict:
    """An evaluation record as the JSON object of ``foxglove_link.EVALUATION_SCHEMA``."""
    g = msg.parameters
    return {"run_id": msg.run_id, "index": msg.index, "attempt": msg.attempt, "frequency_hz": g.frequency_hz,
            "amplitude_deg": math.degrees(g.amplitude_left_rad + g.amplitude_right_rad),
            "phase_lag_cycles": g.phase_lag_cycles, "amplitude_gain": g.amplitude_gain,
            "distance_m": msg.distance_m, "duration_s": msg.duration_s,
            "speed_mps": None if math.isnan(msg.speed_mps) else msg.speed_mps,
            "speed_blps": None if math.isnan(msg.speed_blps) else msg.speed_blps,
            "voided": msg.voided, "reason": msg.reason,
            "sim_time_start_s": ns_from_time(msg.sim_time_start) / NS_PER_S,
            "sim_time_end_s": ns_from_time(msg.sim_time_end) / NS_PER_S}


class ViewerNode(Node):
    """The lab as a viewer sees it: the bridge's model, posed from its state.

    Publishes (stamped with the sim time of the state shown):
        /viewer/markers (visualization_msgs/MarkerArray): namespaces ``elements`` (the casings,
            cubes), ``led_trace`` (line strip), ``arena`` (its outline), ``water`` (the volume,
            where the world has water); all in ``arena``.
        Both at most ``rate_hz`` per second of sim time and ``max_wall_hz`` per second of wall
        time (a lockstep graph runs several times faster than real time; the LED trace still sees
        every state); the latest state 0.1 s after the states pause (a lockstep wait), and again
        once a second of wall time while no new state comes (for late joiners).
    Subscribes:
        /sim/description (std_msgs/String, latched): the MJCF to draw (never sim_bridge's code).
    /tf on DDS is the sim bridge's (the URDF's joint tree); this node's own transforms, each body in
    ``arena``, go to Foxglove only, where no URDF is loaded.
        /sim/state (sensor_msgs/JointState, every dof): realtime (``lockstep`` false).
        /sim/tick (amphibot_msgs/SimTick): lockstep; /sim/state is then never subscribed, so the
            bridge does not publish it every tick.
        With Foxglove on: /cpg/setpoints, /joint_states (JointState), /optimizer/evaluations
            (amphibot_msgs/EvaluationRecord), forwarded to Foxglove (in lockstep, subscribing
            to the first two makes the CPG and the bridge publish them every tick).
    Parameters:
        lockstep (false), rate_hz (15 per s of sim time), max_wall_hz (30 per s of wall time),
        trace_points (2000),
        foxglove_port (-1: off; 0: any free port), foxglove_host (127.0.0.1).
    Foxglove (``foxglove_port`` >= 0): a WebSocket server with ``/viewer/scene``, ``/tf``, the
    joint topics and the evaluations (:mod:`viewer_node.foxglove_link`); its URL is logged.
    """

    def __init__(self) -> None:
        super().__init__("viewer_node")

        def d(name, default, text, **extra):
            return self.declare_parameter(name, default, ParameterDescriptor(
                description=text, read_only=True, **extra)).value

        self._lockstep = d("lockstep", False, "pose from /sim/tick (lockstep graph) instead of /sim/state")
        rate_hz = d("rate_hz", 15.0, "scene updates per second of sim time, at most [Hz]")
        wall_hz = d("max_wall_hz", 30.0, "scene updates per second of wall time, at most [Hz]")
        self._trace_points = d("trace_points", 2000, "LED trace length [points]",
                               integer_range=[IntegerRange(from_value=2, to_value=1_000_000, step=1)])
        port = d("foxglove_port", -1, "Foxglove WebSocket port; -1: no server, 0: any free port",
                 integer_range=[IntegerRange(from_value=-1, to_value=65535, step=1)])
        host = d("foxglove_host", "127.0.0.1", "address the Foxglove server binds to (127.0.0.1: this machine only)")
        for name, value in (("rate_hz", rate_hz), ("max_wall_hz", wall_hz)):
            if not (math.isfinite(value) and 0.1 <= value <= 1000.0):
                raise ValueError(f"{name} = {value!r}, allowed 0.1..1000 Hz")
        self._period_ns = round(NS_PER_S / rate_hz)
        self._wall_period_s = 1.0 / wall_hz
        self._dirty = False  # the scene has a state not yet published
        self._scene: Scene | None = None
        self._snapshot: SceneSnapshot | None = None
        self._last_stamp_ns: int | None = None
        self._published_at = 0.0
        self._posed_at = 0.0
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._fox = None
        if port >= 0:
            from viewer_node.foxglove_link import FoxgloveLink

            self._fox = FoxgloveLink(port, host)
            self.get_logger().info(f"Foxglove WebSocket server on ws://{host}:{self._fox.port}; open {self._fox.url}")
            for topic in ("/cpg/setpoints", "/joint_states"):
                self.create_subscription(JointState, topic, lambda msg, t=topic: self._on_joints(t, msg), RELIABLE)
            self.create_subscription(EvaluationRecord, "/optimizer/evaluations", self._on_evaluation, RELIABLE)
        self._marker_pub = self.create_publisher(MarkerArray, "/viewer/markers", VIEW_QOS)
        self.create_subscription(String, "/sim/description", self._on_description, LATCHED)
        if self._lockstep:
            self.create_subscription(SimTick, "/sim/tick", self._on_tick, RELIABLE)
        else:
            self.create_subscription(JointState, "/sim/state", self._on_state, RELIABLE)
        self.create_timer(TIMER_S, self._on_timer, clock=self._steady)
        self.get_logger().info(f"viewer ready: {'lockstep (/sim/tick)' if self._lockstep else 'realtime (/sim/state)'}")

    # --- inputs ------------------------------------------------------------------------------------
    def _on_description(self, msg: String) -> None:
        self._scene = Scene(msg.data, trace_points=self._trace_points)
        self._last_stamp_ns = None
        world = self._scene.world.name if self._scene.world else "unknown world"
        self.get_logger().info(f"scene built from /sim/description ({world}, {len(self._scene.element_names)} bodies)")
        self._publish(self._scene.snapshot())

    def _ready(self) -> bool:
        if self._scene is None:
            self.get_logger().warning("no /sim/description yet: nothing to draw", throttle_duration_sec=5.0)
            return False
        return True

    def _on_tick(self, msg: SimTick) -> None:
        if self._ready():
            stamp_ns = ns_from_time(msg.stamp)
            try:
                self._scene.pose_qpos(msg.qpos, stamp_ns)
            except ValueError as exc:
                self.get_logger().warning(f"rejected /sim/tick, the scene keeps its last pose: {exc}",
                                          throttle_duration_sec=2.0)
                return
            self._posed(stamp_ns)

    def _on_state(self, msg: JointState) -> None:
        if self._ready():
            stamp_ns = ns_from_time(msg.header.stamp)
            try:
                self._scene.pose_joints(msg.name, msg.position, stamp_ns)
            except ValueError as exc:
                self.get_logger().warning(f"rejected /sim/state, the scene keeps its last pose: {exc}",
                                          throttle_duration_sec=2.0)
                return
            self._posed(stamp_ns)

    def _posed(self, stamp_ns: int) -> None:
        """The scene took a new state (every one: the LED trace sees them all); publish it if due."""
        self._dirty = True
        self._posed_at = self._now_s()
        last = self._last_stamp_ns
        if (last is None or stamp_ns < last or stamp_ns - last >= self._period_ns) and self._wall_due():
            self._last_stamp_ns = stamp_ns
            self._publish(self._scene.snapshot())

    def _wall_due(self) -> bool:
        return self._now_s() - self._published_at >= self._wall_period_s

    def _now_s(self) -> float:
        return self._steady.now().nanoseconds / NS_PER_S

    def _on_joints(self, topic: str, msg: JointState) -> None:
        self._fox.log_joints(topic, ns_from_time(msg.header.stamp), msg.name, msg.position, msg.velocity, msg.effort)

    def _on_evaluation(self, msg: EvaluationRecord) -> None:
        self._fox.log_evaluation(ns_from_time(msg.sim_time_end), evaluation_dict(msg))

    def _on_timer(self) -> None:
        if self._dirty and self._now_s() - self._posed_at >= TIMER_S:  # states paused: show the latest
            snap = self._scene.snapshot()
            self._last_stamp_ns = snap.stamp_ns
            self._publish(snap)
        elif self._snapshot is not None and self._now_s() - self._published_at >= IDLE_REPUBLISH_S:
            self._publish(self._snapshot)

    # --- outputs -----------------------------------------------------------------------------------
    def _publish(self, snap: SceneSnapshot) -> None:
        self._snapshot = snap
        self._dirty = False
        self._published_at = self._now_s()
        self._marker_pub.publish(markers_of(snap))
        if self._fox is not None:
            self._fox.log_scene(snap)

    def destroy_node(self) -> None:
        if self._fox is not None:
            self._fox.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    spin_node(ViewerNode, args)
