"""ROS 2 node of the HR18's controller board (seed 002's SH7145): ``cpg_node`` with ``robot:=hr18``.

A thin wrapper of :class:`hr18.controller.Hr18Board`: at every 10 ms sample of the hip's gyro and
accelerometer (``/sim/imu``, one per tick of sim time, as the board samples them at its 100 Hz
interrupt) it runs the walking generator with its gyro stabilization and publishes the 22 servo
goals for the next tick: so the graph computes what the in-process experiment computes, tick for
tick, whenever the goals reach the bridge within the tick. The walking
parameters (table 1's five, in table 2's box) are node parameters; a new set takes effect at the
next step boundary while the robot walks, as the seed's PC sends them.
"""

from __future__ import annotations

import threading

import numpy as np
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState

from hr18.controller import Hr18Board
from hr18.model import JOINT_NAMES
from hr18.params import INITIAL, LOWER, PARAM_NAMES, PARAM_UNITS, UPPER, WalkParams
from lab_core.robot import RUN_MODES, TICK_NS
from lab_core.ros import RELIABLE, TickAnswers, ns_from_time

STEP_LENGTH_M = 0.21
"""The stride the board walks by default [m]: the one the seed's 30 cm/s implies (``hr18.experiment``)."""
STEP_LENGTH_MAX_M = 0.3


class Hr18BoardNode(Node):
    """The HR18's SH7145 board: walking trajectories and gyro stabilization every 10 ms.

    Publishes:
        /cpg/setpoints (sensor_msgs/JointState): the 22 servo goals [rad] for the tick after the sample's,
            stamped with the sample's sim time.
    Subscribes:
        /sim/imu (sensor_msgs/Imu): the hip's gyro [rad/s] and accelerometer [m/s^2], one sample per tick.
    Parameters:
        robot (hr18), mode (realtime), walk (true: start walking at power-on), step_length_m (0.21 m, 0..0.3),
        and table 1's five walking parameters with table 2's box (backward_forward_ratio [1],
        step_height_mm, lateral_position_mm, swing_roll_deg, body_pitch_deg; default: p^(ini)),
        settable while it walks (refused with the name and the box when outside it).
    """

    def __init__(self) -> None:
        super().__init__("cpg_node")
        self.declare_parameter("robot", "hr18", ParameterDescriptor(description="the robot (lab_core.robots)",
                                                                    read_only=True))
        mode = self.declare_parameter("mode", "realtime", ParameterDescriptor(
            description="realtime | lockstep: either way one step per 10 ms IMU sample (in lockstep the bridge "
                        "waits for the answer)", read_only=True)).value
        if mode not in RUN_MODES:
            raise ValueError(f"mode = {mode!r}, allowed: {', '.join(RUN_MODES)}")
        walk = self.declare_parameter("walk", True, ParameterDescriptor(description="walk from power-on")).value
        length = self.declare_parameter("step_length_m", STEP_LENGTH_M, ParameterDescriptor(
            description="stride of the steps begun from now on [m]",
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=STEP_LENGTH_MAX_M)])).value
        values = {}
        for name, unit, lo, hi, start in zip(PARAM_NAMES, PARAM_UNITS, LOWER, UPPER, INITIAL, strict=True):
            values[name] = self.declare_parameter(name, float(start), ParameterDescriptor(
                description=f"table 1's {name} [{unit}], table 2's box",
                floating_point_range=[FloatingPointRange(from_value=lo, to_value=hi)])).value
        self._lock = threading.Lock()  # the board is shared with the 10 ms timer
        self._board = Hr18Board(WalkParams(**values))
        self._board.set_step_length_m(length)
        if walk:
            self._board.start_walking()
        self._answers = TickAnswers()
        self.add_on_set_parameters_callback(self._check)
        self.add_post_set_parameters_callback(self._apply)
        self.create_subscription(Imu, "/sim/imu", self._on_imu, RELIABLE)
        self._pub = self.create_publisher(JointState, "/cpg/setpoints", RELIABLE)
        self.get_logger().info(f"HR18 board ready: {'walking' if walk else 'standing'}, stride {length:g} m, "
                               + ", ".join(f"{n} {v:g}" for n, v in values.items()))

    def _check(self, params) -> SetParametersResult:
        """Validate only (ros2/demos' set_parameters_callback): the box is in the descriptors, the set here."""
        current = dict(zip(PARAM_NAMES, self._board.params.as_vector().tolist(), strict=True))
        for p in params:
            if p.name in current:
                current[p.name] = p.value
        try:
            WalkParams(**current)
        except (TypeError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply(self, params) -> None:
        names = {p.name: p.value for p in params}
        with self._lock:
            if set(names) & set(PARAM_NAMES):
                current = dict(zip(PARAM_NAMES, self._board.params.as_vector().tolist(), strict=True))
                current.update({k: float(v) for k, v in names.items() if k in PARAM_NAMES})
                self._board.receive(WalkParams(**current))
            if "step_length_m" in names:
                self._board.set_step_length_m(float(names["step_length_m"]))
            if names.get("walk") is True and not self._board.walking and not self._board.fallen:
                self._board.start_walking()
            elif names.get("walk") is False:
                self._board.stop()

    def _on_imu(self, msg: Imu) -> None:
        w, a = msg.angular_velocity, msg.linear_acceleration
        tick = ns_from_time(msg.header.stamp) // TICK_NS
        if self._answers.handled(tick, self._pub.publish):  # re-announced (the answer was lost) or reordered
            return
        gyro, accel = np.array([w.x, w.y, w.z]), np.array([a.x, a.y, a.z])
        with self._lock:
            # A sample lost on the way: the board's interrupt still ran at every tick, on the last sample it had.
            first = tick if self._answers.last_tick < 0 else self._answers.last_tick + 1
            for k in range(first, tick + 1):
                setpoints = self._board.step(k, gyro, accel)
        out = JointState(name=list(JOINT_NAMES), position=setpoints.tolist())
        out.header.stamp = msg.header.stamp
        self._answers.answered(tick, out)
        self._pub.publish(out)
