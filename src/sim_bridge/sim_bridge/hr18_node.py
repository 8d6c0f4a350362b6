"""ROS 2 node of the HR18 humanoid's body (seed 002): ``sim_bridge`` with ``robot:=hr18``.

A thin wrapper of :class:`hr18.sim.Hr18Sim` (the model, its position servos with the DC motor's
torque-speed line, the hip's gyro and accelerometer). Realtime: paced to the wall clock like the
AmphiBot's realtime bridge (``sim_bridge.node``), every 10 ms of sim time it holds the last
``/cpg/setpoints`` for one tick and publishes the state of the new one; but the closed loop of a
walking humanoid does not survive a starved emulator process (goals of a tick the board has not
answered yet are stale), so once the board speaks the sim never steps past a tick it has not
answered: sim time slips behind the wall clock instead (not at all on an idle machine), until the
answer comes or the watchdog (``watchdog_s`` of sim time, as wall time) gives up on the board. Lockstep: the bridge
owns time and the board is the one participant it waits for — it publishes the IMU sample of
tick k and steps to k + 1 only with the setpoints stamped k, so the graph computes, to the bit,
what one Python loop over the same board and body computes (``hr18.experiment``).
"""

from __future__ import annotations

import math
import time

import mujoco
from geometry_msgs.msg import PointStamped, PoseStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from hr18.model import JOINT_NAMES, ROOT_BODY, build_spec
from hr18.sim import Hr18Sim
from lab_core.robot import NS_PER_S, RUN_MODES, TICK_NS
from lab_core.ros import LATCHED, RELIABLE, ns_from_time, time_from_ns
from sim_bridge.node import ARENA_FRAME, CLOCK_QOS, setpoints_by_name, transform_msg
from sim_bridge.urdf import urdf_from_model


class Hr18BridgeNode(Node):
    """MuJoCo HR18 with its position servos; owns sim time (realtime mode).

    Publishes (stamped with the sim time of tick k = k * 10 ms):
        /sim/description (std_msgs/String, latched): the MJCF of the model (robot and carpet).
        /robot_description (std_msgs/String, latched): its URDF (``sim_bridge.urdf``); /tf every tick while
            someone subscribes, /tf_static (latched) the fixed frames.
        /clock (rosgraph_msgs/Clock): every tick.
        /joint_states (sensor_msgs/JointState): the 22 servos' encoders, position rad, velocity rad/s,
            effort Nm.
        /sim/imu (sensor_msgs/Imu, frame ``pelvis``): the hip's gyro [rad/s] and accelerometer [m/s^2],
            what the board samples every 10 ms (no orientation: covariance[0] = -1, REP 145).
        /sim/led (geometry_msgs/PointStamped, frame ``arena``): the trunk's marker the tracker follows.
        /sim/head_pose (geometry_msgs/PoseStamped, frame ``arena``): the pelvis.
    Subscribes:
        /cpg/setpoints (JointState, rad): the servo goals by joint name (all 22, each once, finite,
            within +/-pi rad, else rejected with the reason; the servos keep the last good goals).
            Lockstep: the goals for the tick of their stamp; others are ignored.
    Parameters:
        robot (hr18), mode (realtime | lockstep), physics_dt_s (0.002; must divide the 10 ms period),
        realtime_factor (1.0), watchdog_s (0.1 s of sim time without setpoints: hold and log),
        lockstep_resend_s (1.0 s wall: re-announce a tick nobody answered).
    """

    def __init__(self) -> None:
        super().__init__("sim_bridge")

        def d(name, default, text):
            return self.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value

        d("robot", "hr18", "the robot this bridge simulates (lab_core.robots)")
        mode = d("mode", "realtime", "realtime: paced to the wall clock; lockstep: one tick per answer of the board")
        physics_dt = d("physics_dt_s", 0.002, "physics step [s]; must divide the 10 ms control period")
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
        self.sim = Hr18Sim(physics_dt_s=physics_dt)
        self._root_id = mujoco.mj_name2id(self.sim.model, mujoco.mjtObj.mjOBJ_BODY, ROOT_BODY)
        self._command = self.sim.joint_positions_rad()  # hold the start pose until the board speaks
        self._last_setpoint_ns = 0
        self._holding = False
        self._answered = -1  # the last tick the board sent goals for (-1: none yet)
        self._waiting_since: float | None = None
        mjcf = build_spec().to_xml()
        self.create_publisher(String, "/sim/description", LATCHED).publish(String(data=mjcf))
        self._urdf = urdf_from_model(mujoco.MjModel.from_xml_string(mjcf), "hr18", root_link=ARENA_FRAME)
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
            self.create_timer(0.005, self._on_timer, clock=steady)
        self._publish_state()
        self._publish_imu()
        self.get_logger().info(f"sim ready: robot=hr18, mode={mode}, physics dt={physics_dt * 1e3:g} ms")

    def _on_setpoints(self, msg: JointState) -> None:
        if self._lockstep and ns_from_time(msg.header.stamp) != self.sim.tick * TICK_NS:
            return  # an answer to an earlier announcement of a tick already stepped
        try:
            self._command = setpoints_by_name(msg.name, msg.position, joint_names=JOINT_NAMES)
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
        self._last_setpoint_ns = self.sim.tick * TICK_NS
        self._answered = max(self._answered, ns_from_time(msg.header.stamp) // TICK_NS)
        if self._holding:
            self._holding = False
            self.get_logger().info("setpoints are back")
        if self._waiting_since is not None:  # the tick waited for this answer: sim time slips by the wait
            self._wall_start += time.monotonic() - self._waiting_since
            self._waiting_since = None
            self._on_timer()

    def _on_timer(self) -> None:
        target = self._tick_start + int((time.monotonic() - self._wall_start) * self._factor / 0.01)
        steps = target - self.sim.tick
        if steps > 10:  # fell far behind (suspended, overloaded): drop the backlog instead of racing
            self.get_logger().warning(f"sim fell {steps} ticks behind the wall clock; skipping ahead")
            self._wall_start, self._tick_start, steps = time.monotonic(), self.sim.tick, 1
        for _ in range(max(0, steps)):
            if self._answered >= 0 and self._answered < self.sim.tick and not self._holding:
                # The board has not answered this tick's sample yet: the real board never misses its 10 ms
                # interrupt, a starved emulator process must not make the robot walk on stale goals. Sim time
                # slips by the wait (see _on_setpoints) until the answer comes, or the watchdog gives up on it.
                now = time.monotonic()
                self._waiting_since = self._waiting_since or now
                if (now - self._waiting_since) * self._factor * NS_PER_S < self._watchdog_ns:
                    break
                self._waiting_since = None
            if not self._holding and self.sim.tick * TICK_NS - self._last_setpoint_ns > self._watchdog_ns:
                self._holding = True
                self.get_logger().warning(f"no /cpg/setpoints (cpg_node) for {self._watchdog_ns / 1e6:.0f} ms of sim "
                                          f"time at tick {self.sim.tick}: the servos hold the last goals")
            self.sim.step(self._command)
            self._publish_imu()  # the board samples every tick
        if steps > 0:
            self._publish_state()

    def _on_resend_timer(self) -> None:
        """Lockstep: a tick nobody answered is announced again (its state, for subscribers that joined since,
        and its IMU sample)."""
        if time.monotonic() - self._announced_at >= self._resend_s:
            self.get_logger().info(f"lockstep: waiting at tick {self.sim.tick} for /cpg/setpoints from cpg_node; "
                                   "re-announcing the tick", throttle_duration_sec=10.0)
            self._publish_state()
            self._publish_imu()
            self._announced_at = time.monotonic()

    def _publish_state(self) -> None:
        sim, stamp = self.sim, time_from_ns(self.sim.tick * TICK_NS)
        self._clock_pub.publish(ClockMsg(clock=stamp))
        js = JointState(name=list(JOINT_NAMES), position=sim.joint_positions_rad().tolist(),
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
        sim = self.sim
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = time_from_ns(sim.tick * TICK_NS), "pelvis"
        imu.orientation_covariance[0] = -1.0
        w, a = sim.gyro_rad_s(), sim.accel_m_s2()
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = (float(v) for v in w)
        imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = (float(v) for v in a)
        self._imu_pub.publish(imu)
