"""ROS 2 node of the robot's body and the lab (thin wrapper of :class:`sim_bridge.sim.Simulation`)."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import mujoco
import numpy as np
from amphibot_msgs.msg import SetpointBatch, SimTick
from amphibot_msgs.srv import Reposition
from geometry_msgs.msg import PointStamped, PoseStamped, TransformStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Header, String
from tf2_msgs.msg import TFMessage

from lab_core.lockstep import SetpointBuffer
from lab_core.robot import JOINT_NAMES, NS_PER_S, RUN_MODES, TICK_NS
from lab_core.ros import (
    LATCHED,
    RELIABLE,
    SERVICE_QOS,
    SETPOINT_LIMIT_RAD,
    batch_from_msg,
    robot_node,
    spin_node,
    time_from_ns,
)
from lab_core.worlds import WORLD_NAMES
from sim_bridge.pacing import LockstepPacer
from sim_bridge.presets import DEFAULT_PRESET, load_preset, preset_names
from sim_bridge.sim import Simulation
from sim_bridge.urdf import urdf_from_model

ROBOT_NAME = "amphibot"
"""The URDF's robot name."""
ARENA_FRAME = "arena"
"""The world's frame: the root of /tf, the frame_id of /sim/head_pose and /sim/led."""
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
STALL_WARN_S = 5.0
"""Lockstep: after this much wall time without setpoints the re-announcements are logged as warnings [s]."""
HOLD_REMIND_S = 10.0
"""Realtime: while the servos hold for want of setpoints, a reminder at most this often [s]."""
PACE_TIMER_S = 0.002
"""Lockstep paced: how often a due announcement is looked for [s of wall time]."""


def setpoints_by_name(names, positions, limit_rad: float = SETPOINT_LIMIT_RAD,
                      joint_names: tuple[str, ...] = JOINT_NAMES) -> np.ndarray:
    """The servo targets [rad] in ``joint_names`` order (the AmphiBot's joint_1..joint_7 by default) of a
    JointState's ``names`` and ``positions``, in any order.

    Raises ValueError naming the field: unknown, repeated or missing joint names, a length
    mismatch, non-finite values or values beyond +/- ``limit_rad``.
    """
    names, positions = list(names), list(positions)
    if len(names) != len(positions):
        raise ValueError(f"name has {len(names)} entries and position {len(positions)}, expected equal lengths")
    unknown = [n for n in names if n not in joint_names]
    if unknown:
        raise ValueError(f"name holds unknown joints {unknown}, allowed {list(joint_names)}")
    if len(set(names)) != len(names):
        raise ValueError(f"name repeats joints: {names}")
    if len(names) != len(joint_names):
        missing = [n for n in joint_names if n not in names]
        raise ValueError(f"name lacks joints {missing}: every joint needs its setpoint")
    values = np.asarray(positions, dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"position holds non-finite values: {positions}")
    if np.any(np.abs(values) > limit_rad):
        raise ValueError(f"position beyond +/-{limit_rad:.4g} rad: {positions}")
    out = np.empty(len(joint_names))
    out[[joint_names.index(n) for n in names]] = values
    return out


def transform_msg(parent: str, child: str, xyz, quat, stamp) -> TransformStamped:
    """One /tf entry: ``child``'s frame in ``parent``'s (xyz [m], quat w x y z)."""
    msg = TransformStamped()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, parent, child
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = (float(v) for v in xyz)
    r.w, r.x, r.y, r.z = (float(v) for v in quat)
    return msg


class SimBridgeNode(Node):
    """MuJoCo AmphiBot II with per-joint PD servos; owns sim time.

    Publishes (stamped with the sim time of control tick k = k * 10 ms):
        /robot_description (std_msgs/String, latched): the URDF of that model (sim_bridge.urdf: every
            body a link, every joint with its axis and limits, inertials, geoms as primitives), for ROS
            tools (RViz, Foxglove's URDF layer, robot_state_publisher, URDF parsers); root link ``arena``.
        /sim/description (std_msgs/String, latched): the MJCF of the model this bridge runs
            (robot and world, with the visual-only geoms it does not step); renderers and the
            camera tracker build from it.
        /tf (tf2_msgs/TFMessage): every moving joint's transform (parent link -> child link) at
            the tick, stamped with its sim time; /tf_static (latched) the fixed ones. Each tick,
            only while someone subscribes to /tf (like the state topics).
        /clock (rosgraph_msgs/Clock): every tick in realtime mode; in lockstep at every tick
            where the bridge waits (the frame ticks).
        /joint_states (sensor_msgs/JointState: encoders of joint_1..joint_7, position rad,
            velocity rad/s, effort Nm), /sim/state (JointState of every dof of the model),
            /sim/head_pose (geometry_msgs/PoseStamped, head body in the arena frame), /sim/led
            (geometry_msgs/PointStamped, LED in the arena frame): every tick, each only while
            someone subscribes to it;
        /sim/tick (amphibot_msgs/SimTick): lockstep, "waiting at tick k" with the LED and qpos.
        /sim/repositioned (std_msgs/Header, reliable): after every reposition, stamp = the sim time
            at which the robot was placed, frame_id = who asked ("service": a /sim/reposition call);
            an evaluation whose window holds one was not moved by its gait alone.
    Subscribes:
        /cpg/setpoints (JointState, rad): realtime mode, the servo targets, mapped by joint name (any
            order; all of joint_1..joint_7, each once, finite, within +/-pi rad, else the message is
            rejected with the reason and the servos keep the last good command).
        /lockstep/setpoints (amphibot_msgs/SetpointBatch): lockstep mode, setpoints by tick (names,
            finite values within +/-pi rad, first_tick at most 6000 ticks ahead, else rejected).
    Services:
        /sim/reposition (amphibot_msgs/srv/Reposition): robot to the world's start pose (sim time
        and the CPG untouched); a queue of 1000 requests, so a burst of callers is answered.
    Parameters:
        world, mode (realtime|lockstep), physics_dt_s (0.001), preset (sim: the robot's physical
        parameters, sim_bridge.presets: sim | real | a preset .yaml file), mu_parallel and
        mu_perpendicular (the preset's unless given), blocked_joint (0: none; 1..7: that servo holds 0 rad), watchdog_s (0.1 s of sim time without setpoints: hold and log),
        realtime_factor (1.0), lockstep_resend_s (1.0 s wall: re-announce a tick nobody answered),
        lockstep_realtime_factor (0: unpaced; F > 0: sim time at most F times the wall clock, each tick
        announced no earlier than its time, sim_bridge.pacing; what a person steering needs).
    The lockstep barrier itself is the CPG's (lab_core.lockstep.CpgGate): this bridge steps
    through every tick it has setpoints for and waits where it has none.
    """

    def __init__(self) -> None:
        super().__init__("sim_bridge")

        def d(name, default, text):
            return self.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value

        world = d("world", "flat", " | ".join(WORLD_NAMES))
        self._mode = d("mode", "realtime", "realtime: paced to the wall clock; lockstep: one tick per setpoint row")
        physics_dt = d("physics_dt_s", 0.001, "physics step [s]; must divide the 10 ms control period")
        preset = load_preset(d("preset", DEFAULT_PRESET, f"robot parameters: {' | '.join(preset_names())} | a "
                                                          "preset .yaml file (sim_bridge.presets)"))
        mu_par = d("mu_parallel", preset.spec.mu_parallel, "wheel friction along each element [1]")
        mu_perp = d("mu_perpendicular", preset.spec.mu_perpendicular, "wheel friction across each element [1]")
        blocked = d("blocked_joint", 0, "a damaged module: this joint's servo holds 0 rad (1..7; 0 = none)")
        if not (isinstance(blocked, int) and 0 <= blocked <= len(JOINT_NAMES)):
            raise ValueError(f"blocked_joint = {blocked!r}, allowed 0 (none) or 1..{len(JOINT_NAMES)}")
        self._watchdog_ns = round(d("watchdog_s", 0.1, "hold the last command after this much sim time without setpoints [s]") * NS_PER_S)
        self._factor = d("realtime_factor", 1.0, "realtime mode: sim seconds per wall second")
        self._resend_s = d("lockstep_resend_s", 1.0, "lockstep: re-announce an unanswered tick after this wall time [s]")
        pace = d("lockstep_realtime_factor", 0.0, "lockstep: at most this many sim seconds per wall second "
                 "(0: as fast as the graph answers; amphibot drive paces at 1)")
        if not (isinstance(pace, (int, float)) and math.isfinite(pace) and 0.0 <= pace <= 100.0):
            raise ValueError(f"lockstep_realtime_factor = {pace!r}, allowed 0 (unpaced) or up to 100")
        self._pacer = LockstepPacer(float(pace)) if pace > 0 else None
        self._wait_due_ns: int | None = None  # paced: the wall time the next announcement is due at
        if self._mode not in RUN_MODES:
            raise ValueError(f"mode = {self._mode!r}, allowed: {', '.join(RUN_MODES)}")
        if not (math.isfinite(self._factor) and 0.01 <= self._factor <= 100.0):
            raise ValueError(f"realtime_factor = {self._factor!r}, allowed 0.01..100")
        # Nobody renders the bridge's own model: it steps the model without the visual-only geoms
        # (the same dynamics to the bit) and publishes the one with them for renderers.
        spec = replace(preset.spec, mu_parallel=mu_par, mu_perpendicular=mu_perp,
                       blocked_joints=(blocked,) if blocked else ())
        self.sim = Simulation(world, spec, physics_dt_s=physics_dt, visuals=False)
        model = self.sim.model
        # every joint of the model, in qpos order (all are 1-dof: slides and hinges)
        self._dof_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
        self._qpos_adr = np.array([model.jnt_qposadr[j] for j in range(model.njnt)])
        self._qvel_adr = np.array([model.jnt_dofadr[j] for j in range(model.njnt)])
        self._head_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "head")
        self._command = np.zeros(len(JOINT_NAMES))
        self._last_setpoint_ns = 0
        self._holding = False
        self._buffer = SetpointBuffer()  # lockstep: setpoints received, by tick

        self.create_publisher(String, "/sim/description", LATCHED).publish(String(data=self.sim.description_mjcf))
        self._urdf = urdf_from_model(mujoco.MjModel.from_xml_string(self.sim.description_mjcf), ROBOT_NAME,
                                     root_link=ARENA_FRAME)
        self.create_publisher(String, "/robot_description", LATCHED).publish(String(data=self._urdf.xml))
        self._tf_pub = self.create_publisher(TFMessage, "/tf", RELIABLE)
        self.create_publisher(TFMessage, "/tf_static", LATCHED).publish(TFMessage(transforms=[
            transform_msg(parent, child, xyz, quat, time_from_ns(0)) for parent, child, xyz, quat in
            self._urdf.static_transforms()]))
        self._clock_pub = self.create_publisher(ClockMsg, "/clock", CLOCK_QOS)
        self._joint_pub = self.create_publisher(JointState, "/joint_states", RELIABLE)
        self._state_pub = self.create_publisher(JointState, "/sim/state", RELIABLE)
        self._pose_pub = self.create_publisher(PoseStamped, "/sim/head_pose", RELIABLE)
        self._led_pub = self.create_publisher(PointStamped, "/sim/led", RELIABLE)
        self._tick_pub = self.create_publisher(SimTick, "/sim/tick", RELIABLE)
        self._repositioned_pub = self.create_publisher(Header, "/sim/repositioned", RELIABLE)
        self._count_subscribers()
        self.create_service(Reposition, "/sim/reposition", self._on_reposition, qos_profile=SERVICE_QOS)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._mode == "realtime":
            self.create_subscription(JointState, "/cpg/setpoints", self._on_setpoints, RELIABLE)
            self._wall_start = time.monotonic()
            self._tick_start = 0
            self.create_timer(self.sim.control_period_s / 2, self._on_realtime_timer, clock=steady)
            self._publish_state()
        else:
            self.create_subscription(SetpointBatch, "/lockstep/setpoints", self._on_batch, RELIABLE)
            self._progress_at = self._stepped_at = time.monotonic()
            self.create_timer(0.25, self._on_resend_timer, clock=steady)
            if self._pacer is not None:
                self.create_timer(PACE_TIMER_S, self._on_pace_timer, clock=steady)
            self._publish_state()
            self._wait()
        self.get_logger().info(
            f"sim ready: world={self.sim.world.name}, mode={self._mode}, physics dt={physics_dt * 1e3:g} ms")

    # --- state out -----------------------------------------------------------------
    def _now_ns(self) -> int:
        return self.sim.tick * TICK_NS

    def _publish_state(self) -> None:
        """State of the current tick on every state topic someone subscribes to (/clock too in realtime)."""
        sim, stamp = self.sim, time_from_ns(self._now_ns())
        if self._mode == "realtime":
            self._clock_pub.publish(ClockMsg(clock=stamp))
            self._count_subscribers()
        joints, state, pose, led, tf = self._subscribed
        if joints:
            js = JointState(name=list(JOINT_NAMES), position=sim.joint_positions_rad().tolist(),
                            velocity=sim.joint_velocities_rad_s().tolist(), effort=sim.joint_torques_nm().tolist())
            js.header.stamp = stamp
            self._joint_pub.publish(js)
        if state:
            full = JointState(name=self._dof_names, position=sim.data.qpos[self._qpos_adr].tolist(),
                              velocity=sim.data.qvel[self._qvel_adr].tolist())
            full.header.stamp = stamp
            self._state_pub.publish(full)
        if pose:
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = stamp, ARENA_FRAME
            p, q = msg.pose.position, msg.pose.orientation
            p.x, p.y, p.z = (float(v) for v in sim.data.xpos[self._head_id])
            q.w, q.x, q.y, q.z = (float(v) for v in sim.data.xquat[self._head_id])
            self._pose_pub.publish(msg)
        if led:
            point = PointStamped()
            point.header.stamp, point.header.frame_id = stamp, ARENA_FRAME
            point.point.x, point.point.y, point.point.z = sim.led_position()
            self._led_pub.publish(point)
        if tf:
            self._tf_pub.publish(TFMessage(transforms=[transform_msg(parent, child, xyz, quat, stamp) for
                                                       parent, child, xyz, quat in self._urdf.transforms(sim.data.qpos)]))

    def _count_subscribers(self) -> None:
        """Which state topics have subscribers: asked once per batch and wait in lockstep, per publication in realtime."""
        self._subscribed = tuple(pub.get_subscription_count() > 0 for pub in
                                 (self._joint_pub, self._state_pub, self._pose_pub, self._led_pub, self._tf_pub))

    def _wait(self) -> None:
        """Lockstep step 1: no setpoints for this tick; announce it with the state the lab needs."""
        self._count_subscribers()
        stamp = time_from_ns(self._now_ns())
        self._clock_pub.publish(ClockMsg(clock=stamp))
        msg = SimTick(tick=self.sim.tick, stamp=stamp, qpos=self.sim.data.qpos.tolist())
        msg.led.x, msg.led.y, msg.led.z = self.sim.led_position()
        self._tick_pub.publish(msg)
        self._progress_at = time.monotonic()

    # --- inputs --------------------------------------------------------------------
    def _on_setpoints(self, msg: JointState) -> None:
        """Realtime mode: the latest setpoints drive the servos until the next ones (mapped by joint name)."""
        try:
            positions = setpoints_by_name(msg.name, msg.position)
        except ValueError as exc:
            self.get_logger().warning(f"rejected /cpg/setpoints, the servos keep the last good command: {exc}",
                                      throttle_duration_sec=2.0)
            return
        self._command = positions
        self._last_setpoint_ns = self._now_ns()
        if self._holding:
            self._holding = False
            self.get_logger().info("setpoints are back")

    def _on_batch(self, msg: SetpointBatch) -> None:
        """Lockstep step 5: step through every tick we have setpoints for, then wait."""
        try:
            self._buffer.receive(batch_from_msg(msg), self.sim.tick)
        except ValueError as exc:
            self.get_logger().warning(f"rejected /lockstep/setpoints batch from tick {msg.first_tick}: {exc}",
                                      throttle_duration_sec=2.0)
            return
        self._count_subscribers()
        if self._wait_due_ns is None:  # paced and not due yet: the pace timer steps on
            self._step_through()

    def _step_through(self) -> None:
        """Step through every tick we have setpoints for; announce each batch end passed (frames ahead: the
        CPG sent the next batch before the tracker framed this one), then wait at the first tick without."""
        stepped = False
        while True:
            if any(self._subscribed):  # someone watches every tick
                row = self._buffer.pop(self.sim.tick)
                if row is None:
                    break
                self._command = row
                self.sim.step(row)
                self._publish_state()
            else:  # nobody does: up to the batch's end in one call (Simulation.step_rows, the same ticks)
                rows = self._buffer.pop_run(self.sim.tick)
                if rows is None:
                    break
                self._command = rows[-1]
                self.sim.step_rows(rows)
            stepped = True
            if self._buffer.passes_end(self.sim.tick) and not self._paced_wait():
                return  # paced: announced, and stepped on, once the wall clock has caught up
        if stepped:
            self._stepped_at = time.monotonic()
            self._paced_wait()

    def _paced_wait(self) -> bool:
        """Announce the tick now (True), or, paced (lockstep_realtime_factor), once the wall clock has caught up."""
        if self._pacer is None:
            self._wait()
            return True
        now = time.monotonic_ns()
        due = self._pacer.due_ns(self.sim.tick, now)
        if due <= now:
            self._wait()
            return True
        self._wait_due_ns = due
        return False

    def _on_pace_timer(self) -> None:
        # one periodic timer, not one per wait: timers made and destroyed in callbacks are unsafe with
        # rclpy's EventsExecutor
        if self._wait_due_ns is not None and time.monotonic_ns() >= self._wait_due_ns:
            self._wait_due_ns = None
            self._wait()
            self._step_through()  # the next batch may be here already (frames ahead)

    def _on_reposition(self, _request, response):
        self.sim.reset()
        x, y, yaw = self.sim.head_pose()
        response.success, response.message = True, f"robot at the start pose of {self.sim.world.name}"
        response.x_m, response.y_m, response.yaw_rad = float(x), float(y), float(yaw)
        response.stamp = time_from_ns(self._now_ns())
        self._repositioned_pub.publish(Header(stamp=response.stamp, frame_id="service"))
        self.get_logger().info(f"repositioned at sim time {self._now_ns() / NS_PER_S:.2f} s")
        return response

    # --- time ----------------------------------------------------------------------
    def _on_realtime_timer(self) -> None:
        target = self._tick_start + int((time.monotonic() - self._wall_start) * self._factor / self.sim.control_period_s)
        steps = target - self.sim.tick
        if steps > 10:  # fell far behind (suspended, overloaded): drop the backlog instead of racing
            self.get_logger().warning(f"sim fell {steps} ticks behind the wall clock; skipping ahead")
            self._wall_start, self._tick_start = time.monotonic(), self.sim.tick
            steps = 1
        for _ in range(max(0, steps)):
            if not self._holding and self._now_ns() - self._last_setpoint_ns > self._watchdog_ns:
                self._holding = True
                self.get_logger().warning(
                    f"no /cpg/setpoints (cpg_node) for {self._watchdog_ns / 1e6:.0f} ms of sim time, at tick "
                    f"{self.sim.tick}: servos hold the last command {np.degrees(self._command).round(1).tolist()} deg")
            self.sim.step(self._command)
        if self._holding and steps > 0:  # then a reminder at most every 10 s for as long as it lasts
            silent_s = (self._now_ns() - self._last_setpoint_ns) / NS_PER_S
            if silent_s >= HOLD_REMIND_S:
                self.get_logger().warning(f"still no /cpg/setpoints (cpg_node) after {silent_s:.0f} s of sim time; "
                                          "servos hold the last command: is cpg_node running?",
                                          throttle_duration_sec=HOLD_REMIND_S)
        if steps > 0:
            self._publish_state()

    def _on_resend_timer(self) -> None:
        if self._wait_due_ns is not None or time.monotonic() - self._progress_at < self._resend_s:
            return
        silent_s = time.monotonic() - self._stepped_at
        text = (f"lockstep: waiting at tick {self.sim.tick} for /lockstep/setpoints from cpg_node "
                f"(none for {silent_s:.0f} s); re-announcing the tick")
        if silent_s < STALL_WARN_S:  # a graph that is still starting
            self.get_logger().info(text, throttle_duration_sec=10.0)
        else:
            self.get_logger().warning(text, throttle_duration_sec=10.0)
        self._count_subscribers()
        self._publish_state()  # for subscribers that joined since (the state of tick 0 goes out before anyone)
        self._wait()


NODES = {"amphibot": "sim_bridge.node:SimBridgeNode", "hr18": "sim_bridge.hr18_node:Hr18BridgeNode",
         "nao": "sim_bridge.nao_node:NaoBridgeNode"}
"""Each robot's body (``lab_core.robots``)."""


def main(args: list[str] | None = None) -> None:
    spin_node(robot_node(NODES, args), args)
