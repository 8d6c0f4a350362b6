"""ROS 2 node of the lab's tracking system (thin wrapper of the tracker core)."""

from __future__ import annotations

import math

from amphibot_msgs.msg import LockstepAck, SimTick, TrackerObservation
from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from lab_core.lockstep import MAX_FRAMES_AHEAD, TRACKER, Ack, Participant
from lab_core.robot import NS_PER_S, TICK_NS, TRACKER_RATE_HZ
from lab_core.ros import LATCHED, RELIABLE, ns_from_time, spin_node
from lab_core.worlds import get_world
from tracker_node.head import HeadTracker
from tracker_node.observation import SOURCES, Observation
from tracker_node.sim_camera import CameraFrontend
from tracker_node.tcp_server import IDLE_TIMEOUT_S, ObservationServer


def checked_stamp_ns(stamp, field: str) -> int:
    """A sim-time stamp in ns; raises ValueError naming ``field`` for a malformed one (nanosec >= 1e9, < 0 s)."""
    if not 0 <= stamp.nanosec < NS_PER_S:
        raise ValueError(f"{field}.nanosec = {stamp.nanosec}, allowed 0..{NS_PER_S - 1}")
    if stamp.sec < 0:
        raise ValueError(f"{field}.sec = {stamp.sec}, allowed >= 0 (sim time)")
    return ns_from_time(stamp)


def check_finite(field: str, values) -> None:
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{field} holds non-finite values: {list(values)}")


def observation_to_msg(obs: Observation) -> TrackerObservation:
    msg = TrackerObservation(visible=obs.visible)
    msg.source = TrackerObservation.SOURCE_CAMERA if obs.source == "camera" else TrackerObservation.SOURCE_HEAD
    ns = round(obs.stamp_s * NS_PER_S)
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns // NS_PER_S, ns % NS_PER_S
    msg.header.frame_id = "arena"
    if obs.visible:
        msg.position.x, msg.position.y = obs.x_m, obs.y_m
    else:
        msg.position.x = msg.position.y = math.nan
    return msg


class TrackerNode(Node):
    """Overhead camera (or head position) tracking of the head LED at 15 Hz of sim time.

    Publishes:
        /tracker/observation (amphibot_msgs/TrackerObservation): position in the arena plane [m]
            and visibility, stamped with the frame's sim time.
        /lockstep/ack (amphibot_msgs/LockstepAck): when `lockstep` is true, after each frame,
            with the tick of the next frame.
    Subscribes:
        /sim/tick (amphibot_msgs/SimTick): lockstep, the state where the bridge waits (LED, qpos).
        /sim/led (geometry_msgs/PointStamped): realtime head source, the LED position from the bridge.
        /sim/state (sensor_msgs/JointState, every dof of the model): realtime camera source.
        /sim/description (std_msgs/String, latched): camera source, the model the bridge runs;
            the tracker renders its own copy of exactly that model.
    Parameters:
        source (head|camera: TrackerObservation's SOURCE_HEAD / SOURCE_CAMERA), world, rate_hz (15),
        noise_std_m (head source, 0), seed (0), width/height/threshold (camera: 800, 600, 192),
        tcp_port (-1 off, 0 ephemeral), tcp_host (127.0.0.1), tcp_idle_timeout_s (10 s: idle TCP
        clients are dropped), lockstep (false), follow (false: head source, no arena edge).
        The former name of ``source``, ``mode``, is refused with a hint (``mode`` is realtime|lockstep
        in the sim bridge and the CPG node).
    Also serves the seed's TCP line protocol (tracker_node.tcp_server) when tcp_port >= 0.
    """

    def __init__(self) -> None:
        super().__init__("tracker_node")

        def d(name, default, text):
            return self.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value

        renamed = self.declare_parameter("mode", None, ParameterDescriptor(
            description="renamed to 'source' (head|camera); any value stops the node", dynamic_typing=True,
            read_only=True)).value
        if renamed is not None:
            raise ValueError(f"parameter 'mode' is now 'source' ({'|'.join(SOURCES)})")
        source = d("source", SOURCES[0], "head: LED position from the bridge; camera: rendered overhead camera")
        world_name = d("world", "flat", "world name (lab_core.worlds), for the arena and the camera")
        rate_hz = d("rate_hz", TRACKER_RATE_HZ, "frame rate [Hz of sim time]")
        noise = d("noise_std_m", 0.0, "head source: Gaussian noise per axis [m]")
        seed = d("seed", 0, "head source: noise seed")
        width = d("width", 800, "camera source: image width [px]")
        height = d("height", 600, "camera source: image height [px]")
        threshold = d("threshold", 192, "camera source: LED pixels are brighter than this grey level")
        tcp_port = d("tcp_port", -1, "TCP server port; -1 off, 0 any free port")
        tcp_host = d("tcp_host", "127.0.0.1", "TCP server address (loopback by default)")
        tcp_idle_s = d("tcp_idle_timeout_s", IDLE_TIMEOUT_S,
                       "TCP server: drop a client that neither streams nor sends a command for this long [s], > 0")
        self._lockstep = d("lockstep", False, "acknowledge every frame on /lockstep/ack")
        follow = d("follow", False, "head source: follow the robot beyond the arena's edge (simulation protocol)")
        if source not in SOURCES:
            raise ValueError(f"source = {source!r}, allowed: {', '.join(SOURCES)}")
        if not (isinstance(tcp_idle_s, (int, float)) and math.isfinite(tcp_idle_s) and tcp_idle_s > 0):
            raise ValueError(f"tcp_idle_timeout_s = {tcp_idle_s!r}, allowed a finite number > 0 s")
        if follow and source != "head":
            raise ValueError("follow = true needs source = head: the overhead camera is fixed to the arena")


        world = get_world(world_name)
        bounds = world.arena
        self._pub = self.create_publisher(TrackerObservation, "/tracker/observation", RELIABLE)
        self._ack_pub = self.create_publisher(LockstepAck, "/lockstep/ack", RELIABLE)
        self._last: tuple[int, TrackerObservation] | None = None  # (stamp ns, msg) of the last frame
        self._side = Participant(TRACKER)  # lockstep: the acknowledgement of each frame
        self._sim_ns = -1  # the latest sim time seen [ns]: earlier stamps mean a restarted sim bridge
        self._camera: CameraFrontend | None = None
        self._camera_args = (width, height, threshold, rate_hz, bounds)
        self._server = ObservationServer(tcp_host, tcp_port, idle_timeout_s=tcp_idle_s) if tcp_port >= 0 else None
        if self._server is not None:
            host, port = self._server.address
            self.get_logger().info(f"TCP observation server on {host}:{port}")
        self._source = source
        if source == "head":
            self._tracker = HeadTracker(rate_hz, noise, seed, None if follow else bounds)
        else:
            self.create_subscription(String, "/sim/description", self._on_description, LATCHED)
        if self._lockstep:
            self.create_subscription(SimTick, "/sim/tick", self._on_wait, RELIABLE)
        elif source == "head":
            self.create_subscription(PointStamped, "/sim/led", self._on_led, RELIABLE)
        else:
            self.create_subscription(JointState, "/sim/state", self._on_state, RELIABLE)
        self.get_logger().info(f"tracker ready: source={source}, world={world.name}, {rate_hz} Hz")

    def _on_description(self, msg: String) -> None:
        if self._camera is not None:
            return  # one model per run: the bridge publishes it once
        self._camera = CameraFrontend(msg.data, *self._camera_args)
        self._tracker = self._camera.tracker
        self.get_logger().info(f"camera built from /sim/description ({len(msg.data)} characters of MJCF)")

    def _follow_sim_time(self, stamp_ns: int) -> None:
        """Sim time went backwards (a restarted bridge starts again at tick 0): frame it from there.

        Without this the frame clock, ahead of the new sim time, would yield no frame (and, in
        lockstep, no acknowledgement) until the sim caught up with it: the graph would stall.
        """
        if stamp_ns < self._sim_ns:
            self.get_logger().warning(
                f"sim time went back from {self._sim_ns / NS_PER_S:.2f} s to {stamp_ns / NS_PER_S:.2f} s "
                "(sim bridge restarted?): frame clock reset, framing from there")
            if self._source == "head" or self._camera is not None:
                self._tracker.clock.reset()
            self._last = None
        self._sim_ns = stamp_ns

    def _repeat(self, stamp_ns: int) -> bool:
        """A re-sent state of the frame just processed: answer it again (lockstep retransmission)."""
        if self._last is not None and self._last[0] == stamp_ns:
            self._pub.publish(self._last[1])
            self._ack(self._side.seen(stamp_ns // TICK_NS))
            return True
        return False

    def _camera_ready(self) -> bool:
        if self._camera is None:
            self.get_logger().warning("no /sim/description yet: cannot render a frame", throttle_duration_sec=5.0)
        return self._camera is not None

    def _emit(self, stamp_ns: int, obs: Observation) -> None:
        msg = observation_to_msg(obs)
        next_tick = self._tracker.clock.first_tick_of_frame(self._tracker.clock.last_index + 1, TICK_NS)
        self._last = (stamp_ns, msg)
        self._pub.publish(msg)
        if self._server is not None:
            self._server.update(obs)
        self._ack(self._side.handled(stamp_ns // TICK_NS, next_tick))

    def _ack(self, ack: Ack | None) -> None:
        if self._lockstep and ack is not None:
            # the frames after the next one too: the CPG may release ticks up to its lockstep_frames_ahead
            # frames past this one before this tracker frames them (lab_core.lockstep.CpgGate)
            clock = self._tracker.clock
            ahead = clock.first_ticks_of_frames(clock.last_index + 2, MAX_FRAMES_AHEAD - 1, TICK_NS)
            self._ack_pub.publish(LockstepAck(tick=ack.tick, participant=ack.participant, next_tick=ack.next_tick,
                                              ahead_ticks=ahead))

    def _reject(self, topic: str, exc: ValueError) -> None:
        self.get_logger().warning(f"rejected {topic}, no frame from it (the frame clock is untouched): {exc}",
                                  throttle_duration_sec=2.0)

    def _on_wait(self, msg: SimTick) -> None:
        """Lockstep step 2: the frame due where the bridge waits, then the acknowledgement."""
        try:
            stamp_ns = checked_stamp_ns(msg.stamp, "stamp")
            if msg.tick * TICK_NS != stamp_ns:
                raise ValueError(f"tick = {msg.tick} is not at stamp = {stamp_ns} ns (tick x {TICK_NS} ns)")
            if self._source == "head":
                check_finite("led", (msg.led.x, msg.led.y))
            elif self._camera is not None:
                self._camera.check_qpos(msg.qpos)
        except ValueError as exc:
            self._reject("/sim/tick", exc)
            return
        self._follow_sim_time(stamp_ns)
        if self._repeat(stamp_ns):
            return
        t_s = stamp_ns / NS_PER_S
        if self._source == "head":
            obs = self._tracker.sample(t_s, msg.led.x, msg.led.y)
        elif self._camera_ready() and self._tracker.due(t_s):
            obs = self._camera.observe_qpos(msg.qpos, t_s)
        else:
            obs = None
        if obs is not None:
            self._emit(stamp_ns, obs)

    def _on_led(self, msg: PointStamped) -> None:
        try:
            stamp_ns = checked_stamp_ns(msg.header.stamp, "header.stamp")
            check_finite("point", (msg.point.x, msg.point.y))
        except ValueError as exc:
            self._reject("/sim/led", exc)
            return
        self._follow_sim_time(stamp_ns)
        obs = self._tracker.sample(stamp_ns / NS_PER_S, msg.point.x, msg.point.y)
        if obs is not None:
            self._emit(stamp_ns, obs)

    def _on_state(self, msg: JointState) -> None:
        if not self._camera_ready():
            return
        try:
            stamp_ns = checked_stamp_ns(msg.header.stamp, "header.stamp")
            self._camera.check_state(msg.name, msg.position)
        except ValueError as exc:
            self._reject("/sim/state", exc)
            return
        self._follow_sim_time(stamp_ns)
        if self._tracker.due(stamp_ns / NS_PER_S):
            self._emit(stamp_ns, self._camera.observe(msg.name, msg.position, stamp_ns / NS_PER_S))

    def destroy_node(self) -> None:
        if self._server is not None:
            self._server.close()
        if self._camera is not None:
            self._camera.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    spin_node(TrackerNode, args)
