"""The simulated HR18, advanced one 10 ms control tick at a time (the core a sim bridge wraps).

``Hr18Sim.step(setpoints)`` gives the 22 servos their new goal angles (the board sends them
every 10 ms, seed sec. 3.1) and runs a whole number of MuJoCo steps. Before each physics step
it narrows each servo's force range to what a DC motor at full voltage can give at the
joint's present speed, tau in [-T·min(1, 1 + omega/W), T·min(1, 1 - omega/W)] with T the peak
torque and W the no-load speed (clipped at zero): the PD law of the position actuator asks,
the motor's torque-speed line limits (see ``hr18.model``). All readings (joint states, servo
torques, gyro, accelerometer, marker, tilt) are of the state at the end of the tick.

Time is the tick count: ``time_s`` = tick · 10 ms exactly (``lab_core.robot.TICK_NS``).
Units: m, rad, s, N·m.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from hr18.model import (
    ACCEL_SENSOR,
    GYRO_SENSOR,
    JOINT_NAMES,
    MARKER_SITE,
    ROOT_BODY,
    START_KEY,
    Hr18Physical,
    build_spec,
)
from lab_core.robot import CONTROL_PERIOD_S, NS_PER_S, TICK_NS

Vector = NDArray[np.float64]


def substeps_per_tick(physics_dt_s: float, control_period_s: float = CONTROL_PERIOD_S) -> int:
    """MuJoCo steps per control tick.

    Raises:
        ValueError: a non-positive step, or a period that is not an integer multiple of it
            (to 1e-9 relative).
    """
    if not (math.isfinite(physics_dt_s) and physics_dt_s > 0.0):
        raise ValueError(f"physics_dt_s = {physics_dt_s!r} must be a positive number of seconds")
    n = round(control_period_s / physics_dt_s)
    if n < 1 or abs(n * physics_dt_s - control_period_s) > 1e-9 * control_period_s:
        raise ValueError(
            f"physics_dt_s = {physics_dt_s!r} s does not divide the {control_period_s} s control period into "
            "a whole number of steps"
        )
    return n


class Hr18Sim:
    """HR18 on the carpet, one control tick per :meth:`step`.

    Args:
        params: the physical parameters (None: ``hr18.model.DEFAULT_PHYSICAL``).
        physics_dt_s: MuJoCo's step [s]; 2 ms (5 per tick) keeps the 10 ms foot contacts and
            the servos' 20 Nm/rad loops well resolved with the implicit-fast integrator.
    """

    def __init__(self, params: Hr18Physical | None = None, physics_dt_s: float = 0.002) -> None:
        self._n_substeps = substeps_per_tick(physics_dt_s)
        self.physical = params or Hr18Physical()
        self.model: mujoco.MjModel = build_spec(self.physical, physics_dt_s).compile()
        self.data: mujoco.MjData = mujoco.MjData(self.model)
        m = self.model
        joint_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in JOINT_NAMES]
        self._qpos_adr = np.array([m.jnt_qposadr[j] for j in joint_ids])
        self._dof_adr = np.array([m.jnt_dofadr[j] for j in joint_ids])
        actuator_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name) for name in JOINT_NAMES]
        self._actuator_ids = np.array(actuator_ids)
        self._ctrl_low = m.actuator_ctrlrange[self._actuator_ids, 0].copy()
        self._ctrl_high = m.actuator_ctrlrange[self._actuator_ids, 1].copy()
        self._root_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, ROOT_BODY)
        self._marker_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, MARKER_SITE)
        self._key_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, START_KEY)
        self._gyro = self._sensor_slice(GYRO_SENSOR)
        self._accel = self._sensor_slice(ACCEL_SENSOR)
        self._peak_torque = self.physical.servo_peak_torque_nm
        self._max_speed = self.physical.servo_max_speed_rad_s
        self.tick = 0
        self.reset()

    def _sensor_slice(self, name: str) -> slice:
        sensor = self.model.sensor(name)
        start = int(sensor.adr[0])
        return slice(start, start + int(sensor.dim[0]))

    @property
    def n_substeps(self) -> int:
        """MuJoCo steps per 10 ms tick."""
        return self._n_substeps

    @property
    def time_s(self) -> float:
        """Sim time [s]: tick · 10 ms."""
        return self.tick * TICK_NS / NS_PER_S

    def reset(self) -> None:
        """The ``start`` keyframe (standing, servos holding the start pose), tick 0."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key_id)
        mujoco.mj_forward(self.model, self.data)
        self.tick = 0

    def step(self, setpoints_rad: ArrayLike) -> None:
        """Hold ``setpoints_rad`` (22 angles in ``JOINT_NAMES`` order [rad]) for one 10 ms tick.

        Goals outside a joint's range are clipped to it, as a servo's angle limits do.

        Raises:
            ValueError: wrong shape or a non-finite setpoint.
        """
        goals = np.asarray(setpoints_rad, dtype=np.float64)
        if goals.shape != (len(JOINT_NAMES),):
            raise ValueError(f"setpoints_rad has shape {goals.shape}; needs ({len(JOINT_NAMES)},) in JOINT_NAMES order")
        if not np.all(np.isfinite(goals)):
            raise ValueError(f"setpoints_rad has non-finite entries at {np.flatnonzero(~np.isfinite(goals)).tolist()}")
        m, d = self.model, self.data
        d.ctrl[self._actuator_ids] = np.clip(goals, self._ctrl_low, self._ctrl_high)
        for _ in range(self._n_substeps):
            self._limit_torques()
            mujoco.mj_step(m, d)
        # Recompute the readings (sensors, sites, servo torques) at the tick's final state; the
        # next tick's first physics step starts from the same state, so this changes nothing else.
        self._limit_torques()
        mujoco.mj_forward(m, d)
        self.tick += 1

    def _limit_torques(self) -> None:
        """Narrow each servo's force range to the DC motor's torque-speed line at its joint speed."""
        forcerange = self.model.actuator_forcerange
        speed_ratio = self.data.qvel[self._dof_adr] / self._max_speed
        forcerange[self._actuator_ids, 1] = self._peak_torque * np.clip(1.0 - speed_ratio, 0.0, 1.0)
        forcerange[self._actuator_ids, 0] = -self._peak_torque * np.clip(1.0 + speed_ratio, 0.0, 1.0)

    # --- readings -------------------------------------------------------------------------

    def joint_positions_rad(self) -> Vector:
        """Joint angles [rad], (22,), ``JOINT_NAMES`` order."""
        return self.data.qpos[self._qpos_adr].copy()

    def joint_velocities_rad_s(self) -> Vector:
        """Joint speeds [rad/s], (22,)."""
        return self.data.qvel[self._dof_adr].copy()

    def joint_torques_nm(self) -> Vector:
        """Servo torques of the last physics step [N·m], (22,)."""
        return self.data.actuator_force[self._actuator_ids].copy()

    def gyro_rad_s(self) -> Vector:
        """The hip gyros' angular velocity in the pelvis frame [rad/s], (3,): roll, pitch, yaw rates."""
        return self.data.sensordata[self._gyro].copy()

    def accel_m_s2(self) -> Vector:
        """The hip accelerometer's specific force in the pelvis frame [m/s^2], (3,) (+9.81 on z at rest)."""
        return self.data.sensordata[self._accel].copy()

    def trunk_tilt_rad(self) -> float:
        """Angle between the pelvis's up axis and the world's z [rad], 0 upright."""
        up_z = float(self.data.xmat[self._root_id][8])
        return math.acos(min(1.0, max(-1.0, up_z)))

    def marker_position(self) -> Vector:
        """The ``marker`` site in the world [m], (3,)."""
        return self.data.site_xpos[self._marker_id].copy()
