"""ROS 2 node of the HR18 humanoid's body (seed 002): ``sim_bridge`` with ``robot:=hr18``.

A thin wrapper of :class:`hr18.sim.Hr18Sim` (the model, its position servos with the DC motor's
torque-speed line, the hip's gyro and accelerometer) in the protocol of every board's bridge
(``sim_bridge.board_bridge``), at the board's 10 ms tick: realtime, the sim never steps past a tick the
board has not answered (until the watchdog gives up on it); lockstep, the bridge publishes the IMU
sample of tick k and steps to k + 1 only with the setpoints stamped k, so the graph computes, to the
bit, what one Python loop over the same board and body computes (``hr18.experiment``).
"""

from __future__ import annotations

from rcl_interfaces.msg import ParameterDescriptor
from sensor_msgs.msg import Imu

from hr18.model import JOINT_NAMES, ROOT_BODY, build_spec
from hr18.sim import Hr18Sim
from lab_core.robot import TICK_NS
from sim_bridge.board_bridge import BoardBridgeNode


class Hr18BridgeNode(BoardBridgeNode):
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
        super().__init__("hr18", JOINT_NAMES, TICK_NS, ROOT_BODY)

    def _build_sim(self):
        physics_dt = self.declare_parameter("physics_dt_s", 0.002, ParameterDescriptor(
            description="physics step [s]; must divide the 10 ms control period", read_only=True)).value
        return Hr18Sim(physics_dt_s=physics_dt), build_spec().to_xml(), f"physics dt={physics_dt * 1e3:g} ms"

    def _fill_imu(self, imu: Imu) -> None:
        imu.header.frame_id = "pelvis"
        imu.orientation_covariance[0] = -1.0
        w, a = self.sim.gyro_rad_s(), self.sim.accel_m_s2()
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = (float(v) for v in w)
        imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = (float(v) for v in a)
