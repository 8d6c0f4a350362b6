"""ROS 2 node of the NAO humanoid's body (seed 001): ``sim_bridge`` with ``robot:=nao``.

A thin wrapper of :class:`nao.sim.NaoSim` (12 cuboids, each joint's P controller setting its DC
motor's voltage every 5 ms) in the protocol of every board's bridge (``sim_bridge.board_bridge``), at
the NAO's own 5 ms controller period (``nao.sim.TICK_NS``): realtime, the sim never steps past a tick
the board has not answered (until the watchdog gives up on it); lockstep, the bridge publishes the
sample of tick k and steps to k + 1 only with the setpoints stamped k, so the graph computes, to the
bit, what ``nao.experiment.walk`` computes in one Python loop over the same board and body.

The NAO's gait program reads no sensor; the sample is what paces its board (one per tick) and what
an inertial unit in the trunk would read, for ROS tools.
"""

from __future__ import annotations

import mujoco
import numpy as np
from sensor_msgs.msg import Imu

from nao.model import JOINT_NAMES, ROOT_BODY, build_spec
from nao.sim import PHYSICS_DT_S, TICK_NS, NaoSim
from sim_bridge.board_bridge import BoardBridgeNode


class NaoBridgeNode(BoardBridgeNode):
    """MuJoCo NAO with its joint controllers; owns sim time (realtime mode).

    Publishes (stamped with the sim time of tick k = k * 5 ms):
        /sim/description (std_msgs/String, latched): the MJCF of the model (robot and floor).
        /robot_description (std_msgs/String, latched): its URDF (``sim_bridge.urdf``); /tf every tick while
            someone subscribes, /tf_static (latched) the fixed frames.
        /clock (rosgraph_msgs/Clock): every tick.
        /joint_states (sensor_msgs/JointState): the 14 joints, position rad, velocity rad/s, motor torque Nm.
        /sim/imu (sensor_msgs/Imu, frame ``trunk``): one sample per 5 ms tick, what paces the board: the
            trunk's orientation in the arena and its angular velocity [rad/s] in its own frame (no
            accelerometer: linear_acceleration_covariance[0] = -1, REP 145).
        /sim/led (geometry_msgs/PointStamped, frame ``arena``): the trunk's marker the tracker follows.
        /sim/head_pose (geometry_msgs/PoseStamped, frame ``arena``): the trunk.
    Subscribes:
        /cpg/setpoints (JointState, rad): the setpoints by joint name (all 14, each once, finite, within
            +/-pi rad, else rejected with the reason; the controllers keep the last good ones; the sim
            clips each to its joint's range). Lockstep: the setpoints for the tick of their stamp; others
            are ignored.
    Parameters:
        robot (nao), mode (realtime | lockstep), realtime_factor (1.0), watchdog_s (0.1 s of sim time
        without setpoints: hold and log), lockstep_resend_s (1.0 s wall: re-announce a tick nobody answered).
    """

    def __init__(self) -> None:
        super().__init__("nao", JOINT_NAMES, TICK_NS, ROOT_BODY)

    def _build_sim(self):
        self._velocity = np.zeros(6)  # the trunk's (angular, linear) velocity in its frame
        return NaoSim(), build_spec().to_xml(), f"physics dt={PHYSICS_DT_S * 1e3:g} ms"

    def _fill_imu(self, imu: Imu) -> None:
        data = self.sim.data
        imu.header.frame_id = ROOT_BODY
        q = imu.orientation
        q.w, q.x, q.y, q.z = (float(v) for v in data.xquat[self._root_id])
        mujoco.mj_objectVelocity(self.sim.model, data, mujoco.mjtObj.mjOBJ_BODY, self._root_id, self._velocity, 1)
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = (float(v) for v in self._velocity[:3])
        imu.linear_acceleration_covariance[0] = -1.0
