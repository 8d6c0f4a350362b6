"""ROS 2 node of the NAO's onboard controller (seed 001): ``cpg_node`` with ``robot:=nao``.

A thin wrapper of :class:`nao.controller.NaoBoard`: at every 5 ms sample from the bridge
(``/sim/imu``, one per tick of sim time) the board runs its gait program one period and publishes
the 14 joint setpoints of that period. The gait reads no sensor: the sample is the board's clock, so
the graph computes what ``nao.experiment.walk`` computes, tick for tick. The gait is the board's
program from power-on: a gait file (``nao.gait.load_gait``: the GA's ``best_gait.json``, a
trajectory or a Matsuoka CPG) or the hand-designed ``nao.gait.sinusoid_gait()``.
"""

from __future__ import annotations

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState

from lab_core.robot import RUN_MODES
from lab_core.ros import RELIABLE, TickAnswers, ns_from_time
from nao.controller import NaoBoard
from nao.gait import load_gait, sinusoid_gait
from nao.model import JOINT_NAMES
from nao.sim import TICK_NS


class NaoBoardNode(Node):
    """The NAO's board: the gait program's 14 setpoints every 5 ms.

    Publishes:
        /cpg/setpoints (sensor_msgs/JointState): the 14 joint setpoints [rad] of the period starting at the
            sample's tick, stamped with the sample's sim time.
    Subscribes:
        /sim/imu (sensor_msgs/Imu): one sample per 5 ms tick (its values are not read: the gait is open loop).
    Parameters:
        robot (nao), mode (realtime | lockstep), gait_file ("" = ``nao.gait.sinusoid_gait()``; else a gait
        JSON file read with ``nao.gait.load_gait``; one that is not refuses the node with the reason).
    """

    def __init__(self) -> None:
        super().__init__("cpg_node")

        def d(name, default, text):
            return self.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value

        d("robot", "nao", "the robot (lab_core.robots)")
        mode = d("mode", "realtime", "realtime | lockstep: either way one period per 5 ms sample (in lockstep the "
                                     "bridge waits for the answer)")
        gait_file = d("gait_file", "", "the gait program: a gait JSON file (nao.gait.load_gait); empty: the "
                                       "hand-designed sinusoid gait")
        if mode not in RUN_MODES:
            raise ValueError(f"mode = {mode!r}, allowed: {', '.join(RUN_MODES)}")
        try:
            gait = load_gait(gait_file) if gait_file else sinusoid_gait()
        except ValueError as exc:
            raise ValueError(f"gait_file: {exc}") from None  # the message names the file
        self._board = NaoBoard(gait)
        self._answers = TickAnswers()
        self.create_subscription(Imu, "/sim/imu", self._on_sample, RELIABLE)
        self._pub = self.create_publisher(JointState, "/cpg/setpoints", RELIABLE)
        self.get_logger().info(f"NAO board ready: {type(gait).__name__} from {gait_file or 'sinusoid_gait()'}, "
                               f"init {gait.init_duration_s:g} s")

    def _on_sample(self, msg: Imu) -> None:
        tick = ns_from_time(msg.header.stamp) // TICK_NS
        if self._answers.handled(tick, self._pub.publish):  # re-announced (the answer was lost) or reordered
            return
        # A sample lost on the way: the board's program still ran at every tick.
        for _ in range(1 if self._answers.last_tick < 0 else tick - self._answers.last_tick):
            setpoints = self._board.step()
        out = JointState(name=list(JOINT_NAMES), position=setpoints.tolist())
        out.header.stamp = msg.header.stamp
        self._answers.answered(tick, out)
        self._pub.publish(out)
