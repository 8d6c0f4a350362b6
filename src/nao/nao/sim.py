"""The simulated NAO, advanced one 5 ms controller period at a time.

The controller period: appendix A's joint controllers run with ``period="5"`` (ms) and
``kp="150"``: every 5 ms each joint's position controller sets its motor's voltage
V = kp·(setpoint - angle), kp = 150 V/rad (the unit is our reading: the XML gives none), clipped to ±V_max (SimTwo's "state" controller
with ki = kd = 0 is this P law; the motor's back-EMF is its damping). Between two periods the
voltage is held; MuJoCo runs five 1 ms physics steps, in each of which the actuator force is
``nao.motor``'s torque for that voltage at the joint's present speed (general actuators with
force = G·Kt/R·V - G²·Kt·Ke/R·omega, clipped to the current limit; the implicit-fast
integrator takes the back-EMF damping implicitly).

``NaoSim.step(setpoints)`` is one period. Time is the period count: ``time_s`` = tick · 5 ms;
no clock is read. All readings are of the state at the end of the period.
Units: m, rad, s, V, N·m.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lab_core.robot import NS_PER_S
from nao.model import JOINT_NAMES, MARKER_SITE, ROOT_BODY, START_KEY, NaoPhysical, build_spec, joint_motor

Vector = NDArray[np.float64]

CONTROL_PERIOD_S: float = 0.005
"""The joint controllers' period [s] (appendix A: ``period="5"`` ms)."""
TICK_NS: int = round(CONTROL_PERIOD_S * NS_PER_S)
"""The period in integer nanoseconds: the ROS graph stamps tick k with k * TICK_NS exactly."""
PHYSICS_DT_S: float = 0.001
"""MuJoCo's step [s]: five per controller period."""


class NaoSim:
    """NAO on the floor, one 5 ms controller period per :meth:`step`.

    Args:
        physical: the model's open parameters (None: ``nao.model.DEFAULT_PHYSICAL``).
    """

    def __init__(self, physical: NaoPhysical | None = None) -> None:
        self.physical = physical or NaoPhysical()
        self.model: mujoco.MjModel = build_spec(self.physical, PHYSICS_DT_S).compile()
        self.data: mujoco.MjData = mujoco.MjData(self.model)
        self.n_substeps = round(CONTROL_PERIOD_S / PHYSICS_DT_S)
        m = self.model
        joint_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in JOINT_NAMES]
        self._qpos_adr = np.array([m.jnt_qposadr[j] for j in joint_ids])
        self._dof_adr = np.array([m.jnt_dofadr[j] for j in joint_ids])
        self._actuator_ids = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in JOINT_NAMES])
        self._low = m.jnt_range[joint_ids, 0].copy()
        self._high = m.jnt_range[joint_ids, 1].copy()
        self._v_max = np.array([joint_motor(n).max_voltage_v for n in JOINT_NAMES])
        self._kp = self.physical.controller_kp_v_per_rad
        self._root_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, ROOT_BODY)
        self._marker_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, MARKER_SITE)
        self._key_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, START_KEY)
        self.tick = 0
        self.reset()

    @property
    def time_s(self) -> float:
        """Sim time [s]: tick · 5 ms."""
        return self.tick * CONTROL_PERIOD_S

    def reset(self) -> None:
        """The ``start`` keyframe (standing straight, voltages 0), tick 0."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key_id)
        mujoco.mj_forward(self.model, self.data)
        self.tick = 0

    def step(self, setpoints_rad: ArrayLike) -> None:
        """One controller period towards ``setpoints_rad`` (14 angles, ``JOINT_NAMES`` order [rad]).

        Setpoints outside a joint's range are clipped to it.

        Raises:
            ValueError: wrong shape or a non-finite setpoint.
        """
        goals = np.asarray(setpoints_rad, dtype=np.float64)
        if goals.shape != (len(JOINT_NAMES),):
            raise ValueError(f"setpoints_rad has shape {goals.shape}; needs ({len(JOINT_NAMES)},) in JOINT_NAMES order")
        if not np.all(np.isfinite(goals)):
            raise ValueError(f"setpoints_rad has non-finite entries at {np.flatnonzero(~np.isfinite(goals)).tolist()}")
        goals = np.clip(goals, self._low, self._high)
        error = goals - self.data.qpos[self._qpos_adr]
        self.data.ctrl[self._actuator_ids] = np.clip(self._kp * error, -self._v_max, self._v_max)
        for _ in range(self.n_substeps):
            mujoco.mj_step(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        self.tick += 1

    # --- readings -------------------------------------------------------------------------

    def joint_positions_rad(self) -> Vector:
        """Joint angles [rad], (14,), ``JOINT_NAMES`` order."""
        return self.data.qpos[self._qpos_adr].copy()

    def joint_velocities_rad_s(self) -> Vector:
        """Joint speeds [rad/s], (14,)."""
        return self.data.qvel[self._dof_adr].copy()

    def voltages_v(self) -> Vector:
        """The controllers' voltages of this period [V], (14,)."""
        return self.data.ctrl[self._actuator_ids].copy()

    def joint_torques_nm(self) -> Vector:
        """Motor torques at the joints [N·m], (14,), at the period's end state."""
        return self.data.actuator_force[self._actuator_ids].copy()

    def trunk_position(self) -> Vector:
        """The trunk's centre in the world [m], (3,)."""
        return self.data.xpos[self._root_id].copy()

    def trunk_tilt_rad(self) -> float:
        """Angle between the trunk's up axis and the world's z [rad], 0 upright."""
        up_z = float(self.data.xmat[self._root_id][8])
        return math.acos(min(1.0, max(-1.0, up_z)))

    def marker_position(self) -> Vector:
        """The ``marker`` site in the world [m], (3,)."""
        return self.data.site_xpos[self._marker_id].copy()
