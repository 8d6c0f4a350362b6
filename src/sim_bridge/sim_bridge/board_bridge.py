"""The sim bridge of a robot whose onboard board answers every tick's sample: the HR18's and the NAO's.

One definition of their protocol, each robot's bridge a subclass that builds its body and fills its
sample (:meth:`BoardBridgeNode._build_sim`, :meth:`BoardBridgeNode._fill_imu`). Every tick (the robot's
control period, ``tick_ns``) the bridge publishes the sample the board answers (``/sim/imu``), and the
board's answer is the servo goals of that tick (``/cpg/setpoints``, stamped with the sample's sim time).

Realtime: paced to the wall clock like the AmphiBot's realtime bridge (``sim_bridge.node``), every
tick of sim time it holds the last ``/cpg/setpoints`` for one tick and publishes the state of the new
one; but the closed loop of a walking humanoid does not survive a starved emulator process (goals of
a tick the board has not answered yet are stale), so once the board speaks the sim never steps past a
tick it has not answered: sim time slips behind the wall clock instead (not at all on an idle
machine), until the answer comes or the watchdog (``watchdog_s`` of sim time, as wall time) gives up
on the board. Lockstep: the bridge owns time and the board is the one participant it waits for — it
publishes the sample of tick k and steps to k + 1 only with the setpoints stamped k, so the graph
computes, to the bit, what one Python loop over the same board and body computes.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod

import mujoco
from geometry_msgs.msg import PointStamped, PoseStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from lab_core.robot import NS_PER_S, RUN_MODES
from lab_core.ros import LATCHED, RELIABLE, ns_from_time, time_from_ns
from sim_bridge.node import ARENA_FRAME, CLOCK_QOS, setpoints_by_name, transform_msg
from sim_bridge.urdf import urdf_from_model

BACKLOG_S = 0.1
"""Realtime: a sim this far behind the wall clock (suspended, overloaded) drops the backlog instead of racing."""


class BoardBridgeNode(Node, ABC):
    """MuJoCo body of ``robot`` with its servos; owns sim time. The subclass's docstring lists its topics.

    Publishes (stamped with the sim time of tick k = k * ``tick_ns``):
        /sim/description (std_msgs/String, latched): the MJCF of the model.
        /robot_description (std_msgs/String, latched): its URDF (``sim_bridge.urdf``); /tf every tick while
            someone subscribes, /tf_static (latched) the fixed frames.
        /clock (rosgraph_msgs/Clock), /joint_states (sensor_msgs/JointState: position rad, velocity rad/s,
            effort Nm), /sim/led (geometry_msgs/PointStamped, frame ``arena``: the marker the tracker follows),
            /sim/head_pose (geometry_msgs/PoseStamped, frame ``arena``: the root body).
        /sim/imu (sensor_msgs/Imu): the board's sample, one per tick.
    Subscribes:
        /cpg/setpoints (JointState, rad): the servo goals by joint name (all, each once, finite, within
            +/-pi rad, else rejected with the reason; the servos keep the last good goals). Lockstep: the
            goals for the tick of their stamp; others are ignored.
    Parameters:
        robot, mode (realtime | lockstep), realtime_factor (1.0), watchdog_s (0.1 s of sim time without
        setpoints: hold and log), lockstep_resend_s (1.0 s wall: re-announce a tick nobody answered).
    """

    def __init__(self, robot: str, joint_names: tuple[str, ...], tick_ns: int, root_body: str) -> None:
        super().__init__("sim_bridge")
        d = self._declare
        d("robot", robot, "the robot this bridge simulates (lab_core.robots)")
        mode = d("mode", "realtime", "realtime: paced to the wall clock; lockstep: one tick per answer of the board")
        self._factor = d("realtime_factor", 1.0, "sim seconds per wall second")
        self._watchdog_ns = round(d("watchdog_s", 0.1, "hold the last goals after this much sim time without "
                                                       "setpoints [s]") * NS_PER_S)
        self._resend_s = d("lockstep_resend_s", 1.0, "lockstep: re-announce an unanswered tick after this wall "
                                                      "time [s]")
        if mode not in RUN_MODES:
            raise ValueError(f"mode = {mode!r}, allowed: {', '.join(RUN_MODES)}")
        self._lockstep = mode == "lockstep"
        if not (math.isfinite(self._factor) and 0.01 <= self._factor <= 100.0):
            raise ValueError(f"realtime_factor = {self._factor!r}, allowed 0.01..100")
        self.sim, mjcf, ready = self._build_sim()
        self._joint_names, self._tick_ns = joint_names, tick_ns
        self._root_id = mujoco.mj_name2id(self.sim.model, mujoco.mjtObj.mjOBJ_BODY, root_body)
        self._command = self.sim.joint_positions_rad()  # hold the start pose until the board speaks
        self._last_setpoint_ns = 0
        self._holding = False
        self._answered = -1  # the last tick the board sent goals for (-1: none yet)
        self._waiting_since: float | None = None
        self.create_publisher(String, "/sim/description", LATCHED).publish(String(data=mjcf))
        self._urdf = urdf_from_model(mujoco.MjModel.from_xml_string(mjcf), robot, root_link=ARENA_FRAME)
        self.create_publisher(String, "/robot_description", LATCHED).publish(String(data=self._urdf.xml))
        self._tf_pub = self.create_publisher(TFMessage, "/tf", RELIABLE)
        self.create_publisher(TFMessage, "/tf_static", LATCHED).publish(TFMessage(transforms=[
            transform_msg(parent, child, xyz, quat, time_from_ns(0))
            for parent, child, xyz, quat in self._urdf.static_transforms()]))
        self._clock_pub = self.create_publisher(ClockMsg, "/clock", CLOCK_QOS)
        self._joint_pub = self.create_publisher(JointState, "/joint_states", RELIABLE)
        self._imu_pub = self.create_publisher(Imu, "/sim/imu", RELIABLE)
        self._led_pub = self.create_publisher(PointStamped, "/sim/led", RELIABLE)
        self._pose_pub = self.create_publisher(PoseStamped, "/sim/head_pose", RELIABLE)
        self.create_subscription(JointState, "/cpg/setpoints", self._on_setpoints, RELIABLE)
        self._wall_start, self._tick_start = time.monotonic(), 0
        self._announced_at = time.monotonic()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._lockstep:
            self.create_timer(0.25, self._on_resend_timer, clock=steady)
        else:
            self.create_timer(tick_ns / NS_PER_S / 2, self._on_timer, clock=steady)
        self._publish_state()
        self._publish_imu()
        self.get_logger().info(f"sim ready: robot={robot}, mode={mode}, {ready}")

    def _declare(self, name: str, default, text: str):
        """A read-only parameter's value."""
        return self.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value

    @abstractmethod
    def _build_sim(self):
        """``(sim, its MJCF, a phrase for the ready line)``; the robot's own parameters are declared here."""

    @abstractmethod
    def _fill_imu(self, imu: Imu) -> None:
        """The sample of the present tick into ``imu`` (its stamp is set)."""

    def _on_setpoints(self, msg: JointState) -> None:
        if self._lockstep and ns_from_time(msg.header.stamp) != self.sim.tick * self._tick_ns:
            return  # an answer to an earlier announcement of a tick already stepped
        try:
            self._command = setpoints_by_name(msg.name, msg.position, joint_names=self._joint_names)
        except ValueError as exc:
            self.get_logger().warning(f"rejected /cpg/setpoints, the servos keep the last good goals: {exc}",
                                      throttle_duration_sec=2.0)
            return
        if self._lockstep:
            self.sim.step(self._command)
            self._publish_state()
            self._publish_imu()
            self._announced_at = time.monotonic()
            return
        self._last_setpoint_ns = self.sim.tick * self._tick_ns
        self._answered = max(self._answered, ns_from_time(msg.header.stamp) // self._tick_ns)
        if self._holding:
            self._holding = False
            self.get_logger().info("setpoints are back")
        if self._waiting_since is not None:  # the tick waited for this answer: sim time slips by the wait
            self._wall_start += time.monotonic() - self._waiting_since
            self._waiting_since = None
            self._on_timer()

    def _on_timer(self) -> None:
        tick_s = self._tick_ns / NS_PER_S
        target = self._tick_start + int((time.monotonic() - self._wall_start) * self._factor / tick_s)
        steps = target - self.sim.tick
        if steps > round(BACKLOG_S / tick_s):
            self.get_logger().warning(f"sim fell {steps} ticks behind the wall clock; skipping ahead")
            self._wall_start, self._tick_start, steps = time.monotonic(), self.sim.tick, 1
        for _ in range(max(0, steps)):
            if self._answered >= 0 and self._answered < self.sim.tick and not self._holding:
                # The board has not answered this tick's sample yet: the real board never misses its
                # interrupt, a starved emulator process must not make the robot walk on stale goals. Sim time
                # slips by the wait (see _on_setpoints) until the answer comes, or the watchdog gives up on it.
                now = time.monotonic()
                self._waiting_since = self._waiting_since or now
                if (now - self._waiting_since) * self._factor * NS_PER_S < self._watchdog_ns:
                    break
                self._waiting_since = None
            if not self._holding and self.sim.tick * self._tick_ns - self._last_setpoint_ns > self._watchdog_ns:
                self._holding = True
                self.get_logger().warning(f"no /cpg/setpoints (cpg_node) for {self._watchdog_ns / 1e6:.0f} ms of sim "
                                          f"time at tick {self.sim.tick}: the servos hold the last goals")
            self.sim.step(self._command)
            self._publish_imu()  # the board samples every tick
        if steps > 0:
            self._publish_state()

    def _on_resend_timer(self) -> None:
        """Lockstep: a tick nobody answered is announced again (its state, for subscribers that joined since,
        and its sample)."""
        if time.monotonic() - self._announced_at >= self._resend_s:
            self.get_logger().info(f"lockstep: waiting at tick {self.sim.tick} for /cpg/setpoints from cpg_node; "
                                   "re-announcing the tick", throttle_duration_sec=10.0)
            self._publish_state()
            self._publish_imu()
            self._announced_at = time.monotonic()

    def _publish_state(self) -> None:
        sim, stamp = self.sim, time_from_ns(self.sim.tick * self._tick_ns)
        self._clock_pub.publish(ClockMsg(clock=stamp))
        js = JointState(name=list(self._joint_names), position=sim.joint_positions_rad().tolist(),
                        velocity=sim.joint_velocities_rad_s().tolist(), effort=sim.joint_torques_nm().tolist())
        js.header.stamp = stamp
        self._joint_pub.publish(js)
        led = PointStamped()
        led.header.stamp, led.header.frame_id = stamp, ARENA_FRAME
        led.point.x, led.point.y, led.point.z = (float(v) for v in sim.marker_position())
        self._led_pub.publish(led)
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, ARENA_FRAME
        p, q = pose.pose.position, pose.pose.orientation
        p.x, p.y, p.z = (float(v) for v in sim.data.xpos[self._root_id])
        q.w, q.x, q.y, q.z = (float(v) for v in sim.data.xquat[self._root_id])
        self._pose_pub.publish(pose)
        if self._tf_pub.get_subscription_count() > 0:
            self._tf_pub.publish(TFMessage(transforms=[transform_msg(parent, child, xyz, quat, stamp) for
                                                       parent, child, xyz, quat in self._urdf.transforms(sim.data.qpos)]))

    def _publish_imu(self) -> None:
        imu = Imu()
        imu.header.stamp = time_from_ns(self.sim.tick * self._tick_ns)
        self._fill_imu(imu)
        self._imu_pub.publish(imu)
