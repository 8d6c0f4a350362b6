"""The simulated AmphiBot II in one world, advanced one 10 ms control tick at a time.

``Simulation`` owns sim time: ``step(setpoints)`` applies the seven joint
setpoints and runs exactly ``control_period_s / physics_dt_s`` MuJoCo steps, the
PD servos acting at every one of them (MuJoCo position actuators, so the
substeps are one ``mj_step(nstep)`` call). Per tick, in Python, it only
refreshes the wheel law's speed normalisation (``sim_bridge.friction``) and, in
the ground-to-water world, which part of each element is in the water. That is
the only Python work of a tick besides the call into MuJoCo (``amphibot bench``
holds it against bare ``mj_step``), and it runs right after the last tick's
physics, with numpy's code out of the CPU caches, where each numpy call costs
microseconds: so it is a few float operations on the eight elements, read and
written through memoryviews of MuJoCo's buffers, with one numpy call (the
wheels' ``np.hypot``). The kinematics of the new state are computed only when
read (``led_position`` etc.).

Water. MuJoCo's ellipsoid fluid model (global ``density``/``viscosity``) acts on
the element casings and supplies drag, lift and added mass; it has no
buoyancy, which the planar model does not need: the weight is carried by the
surface constraint, and the water's only effect on it is to take the load off
the wheels. Where the water covers only part of the world (ground_to_water),
each element's immersed fraction f in [0, 1] (its length inside the pool, from
its centre's x) scales, once per tick, its casing's fluid forces (MuJoCo's
per-geom ``geom_fluid[0]`` multiplies all of them) and its wheel friction by
(1 - f): a neutrally buoyant element in water carries no load on its wheels.

Frames: everything is in the world's surface frame (``lab_core.worlds``).
Units: m, rad, s, Nm.
"""

from __future__ import annotations

import math
import os
from array import array as _array
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from lab_core.robot import JOINT_NAMES, LED_SITE, N_ELEMENTS, N_JOINTS, START_KEY
from lab_core.worlds import World, get_world
from sim_bridge.friction import WheelFriction
from sim_bridge.mjcf import PHYSICS_DT_S, build_mjcf, has_viscous_wheels, root_joint_values, wheel_regularization_m_s
from sim_bridge.robot import BODY_NAMES, ROOT_JOINT_NAMES, RobotSpec, viscous_actuator_names

# MuJoCo switches a body whose geoms all have geom_fluid[0] == 0 from the
# ellipsoid model to the inertia-box model, which would then apply the global
# water density to a dry element; a vanishing positive scale keeps the
# ellipsoid model and makes its forces zero to machine precision.
_DRY_FLUID_SCALE = 1e-12

# Bound once: the per-tick calls skip the module attribute look-ups.
_mj_step = mujoco.mj_step

try:  # built with the package (setup.py); without it step_rows steps row by row in Python, the same bits
    from sim_bridge import _step_c
except ImportError:  # pragma: no cover - a source tree without its build
    _step_c = None


def _bind_libmujoco() -> bool:
    """Let ``_step_c`` call the loaded libmujoco's ``mj_step`` itself (``AMPHIBOT_DIRECT_MJ_STEP=0``: never)."""
    if _step_c is None or os.environ.get("AMPHIBOT_DIRECT_MJ_STEP", "1") == "0":
        return False
    libraries = sorted(Path(mujoco.__file__).parent.glob("libmujoco.so*"))
    return bool(libraries) and bool(_step_c.bind(str(libraries[0]), mujoco.FatalError))


DIRECT_MJ_STEP = _bind_libmujoco()
"""``Simulation.step_rows`` calls libmujoco's ``mj_step`` from C, without the Python binding (``sim_bridge._step_c``:
the same function on the same state, MuJoCo's errors intercepted as the binding does), rather than
``mujoco.mj_step`` once per row."""
_mj_kinematics = mujoco.mj_kinematics
_mj_com_pos = mujoco.mj_comPos
_SETPOINTS_SHAPE = (N_JOINTS,)
_FLOAT64 = np.dtype(np.float64)
_isfinite = math.isfinite


def compute_n_substeps(control_period_s: float, physics_dt_s: float) -> int:
    """Physics steps per control tick; the period must be an integer multiple of the step.

    Raises:
        ValueError: non-positive values, or a period that is not an integer
            multiple of the step (to 1e-9 relative), as dm_control's ``compute_n_steps``.
    """
    if not (physics_dt_s > 0.0 and math.isfinite(physics_dt_s)):
        raise ValueError(f"physics_dt_s must be a positive finite number of seconds, got {physics_dt_s!r}")
    if not (control_period_s > 0.0 and math.isfinite(control_period_s)):
        raise ValueError(f"control_period_s must be a positive finite number of seconds, got {control_period_s!r}")
    n = round(control_period_s / physics_dt_s)
    if n < 1 or abs(n * physics_dt_s - control_period_s) > 1e-9 * control_period_s:
        raise ValueError(
            f"control_period_s={control_period_s!r} s is not an integer multiple of physics_dt_s={physics_dt_s!r} s"
        )
    return n


class Simulation:
    """AmphiBot II in one world; one ``step`` = one control tick.

    Args:
        world: a ``World`` or the name of one in ``lab_core.worlds.WORLDS``.
        spec: robot parameters; None for the defaults.
        physics_dt_s: MuJoCo time step, s. 1 ms is converged: the test gait's
            crawl, climb and swim speeds are within 1.3 % of those at 0.25 ms.
        control_period_s: control tick, s (the head MCU's 10 ms); an integer
            multiple of ``physics_dt_s``.
        visuals: build the geoms only a renderer sees (``build_mjcf``); False for
            runs nobody renders: the same trajectory to the bit, cheaper steps.

    Raises:
        ValueError: unknown world, or a control period that the physics step does not divide.
    """

    def __init__(
        self,
        world: str | World,
        spec: RobotSpec | None = None,
        physics_dt_s: float = PHYSICS_DT_S,
        control_period_s: float = 0.01,
        visuals: bool = True,
    ) -> None:
        self._world = get_world(world)
        self._spec = spec if spec is not None else RobotSpec()
        self._n_substeps = compute_n_substeps(control_period_s, physics_dt_s)
        self._physics_dt_s = physics_dt_s
        self._control_period_s = control_period_s
        self.mjcf = build_mjcf(self._spec, self._world, physics_dt_s, visuals)
        """The MJCF this sim steps."""
        self.description_mjcf = self.mjcf if visuals else build_mjcf(self._spec, self._world, physics_dt_s, True)
        """The MJCF of this sim with its visual-only geoms, for renderers (/sim/description): the same
        bodies, joints, qpos layout and dynamics as the model stepped."""
        self._model = mujoco.MjModel.from_xml_string(self.mjcf)
        self._data = mujoco.MjData(self._model)
        m = self._model
        body_ids = [m.body(b).id for b in BODY_NAMES]
        # build_mjcf nests the elements tail first, so head-first their ids count
        # down by one: per-tick reads are slices (views), not gathers.
        if body_ids != list(range(body_ids[0], body_ids[0] - N_ELEMENTS, -1)):
            raise RuntimeError(f"element bodies must have consecutive ids, tail first, got {body_ids}")
        self._bodies = slice(body_ids[0], body_ids[-1] - 1, -1)
        self._head_id = body_ids[0]
        self._root_id = body_ids[-1]
        joint_ids = [m.joint(j).id for j in JOINT_NAMES]
        self._qadr = np.array([m.jnt_qposadr[j] for j in joint_ids], dtype=np.intp)
        self._dadr = np.array([m.jnt_dofadr[j] for j in joint_ids], dtype=np.intp)
        self._root_qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in ROOT_JOINT_NAMES], dtype=np.intp)
        self._led_id = m.site(LED_SITE).id
        self._key_id = m.key(START_KEY).id
        d = self._data
        # Views of the state the readers return (MuJoCo never reallocates its buffers), as
        # memoryviews: their tolist() gives the same floats without a call into numpy.
        self._led_xpos = memoryview(d.site_xpos[self._led_id])
        self._head_xy = memoryview(d.xpos[self._head_id, :2])
        self._head_xmat = memoryview(d.xmat[self._head_id])
        self._root_com = memoryview(d.subtree_com[self._root_id])
        self._wheels = (
            WheelFriction(m, d, BODY_NAMES, wheel_regularization_m_s(self._spec, self._world, physics_dt_s))
            if self._world.floor_contact
            else None
        )
        self._servo_ctrl = memoryview(d.ctrl[:N_JOINTS])  # float64, written once per tick
        # The viscous wheel terms' scale: each element's dry share (1 on the ground), along and across.
        self._viscous_ctrl = None
        if self._wheels is not None and has_viscous_wheels(self._spec):
            ids = [m.actuator(n).id for b in BODY_NAMES for n in viscous_actuator_names(b)]
            if ids != list(range(ids[0], ids[0] + len(ids))):
                raise RuntimeError(f"the viscous wheel terms must be consecutive actuators, got {ids}")
            self._viscous_ctrl = memoryview(d.ctrl[ids[0]:ids[0] + len(ids)])
        # Only a world with both ground and water needs per-element immersion.
        self._pool = self._world.water_x_m if self._world.floor_contact else None
        # Views kept for the per-tick immersion update (MuJoCo never reallocates its buffers).
        self._element_x = memoryview(d.xpos[self._bodies, 0])
        self._geom_fluid_flat = memoryview(m.geom_fluid.reshape(-1))
        self._fluid_scale_idx = [m.geom(f"{b}_casing").id * m.geom_fluid.shape[1] for b in BODY_NAMES]
        # A floor whose friction changes at a sim time (lab_core.worlds.FrictionChange), from that tick on.
        change = self._world.friction_change
        self._friction_change = change
        self._friction_change_tick = (math.inf if change is None or self._wheels is None
                                      else round(change.at_s / control_period_s))
        # Damaged modules: their servos get 0 rad whatever the setpoints say.
        self._blocked = tuple(j - 1 for j in self._spec.blocked_joints)
        self._blocked_mask = bytes(int(j in self._blocked) for j in range(N_JOINTS))
        # step_rows' C call takes these before the rows, the same on every call (MuJoCo keeps its buffers): built
        # once, as each read of d.ctrl makes a new array. None where the C path does not apply (water on the way).
        wheels = self._wheels
        stepper = (None, m._address, d._address) if DIRECT_MJ_STEP else (_mj_step, m, d)
        wheel_law = ((-1, 0, 0.0) if wheels is None
                     else (wheels.first_actuator, wheels.n_elements, wheels.regularization_m_s))
        self._step_c_args = None if _step_c is None or self._pool is not None else (
            *stepper, self._n_substeps, d.ctrl, d.actuator_velocity, *wheel_law, self._blocked_mask)
        self._tick = 0
        # The kinematics (mj_kinematics: poses) and the centres of mass (mj_comPos) lag the
        # state until a reader asks for them (see step); the poses alone are enough for most.
        self._stale = False
        self._com_stale = False
        self.reset(time=True)

    # --- configuration -------------------------------------------------------------------------

    @property
    def world(self) -> World:
        """The world simulated."""
        return self._world

    @property
    def spec(self) -> RobotSpec:
        """The robot's parameters."""
        return self._spec

    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo model (e.g. for a renderer); in ground_to_water its casings' ``geom_fluid`` change each tick."""
        return self._model

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo state; its kinematics match the current state after every ``step``/``reset``."""
        return self._current()

    def _poses(self) -> mujoco.MjData:
        """The data with body and site poses (``xpos``, ``xmat``, ``site_xpos``, ...) of the current state.

        Computed on the first read after a step: mj_step leaves the kinematics of
        the state before its last integration. Neither this nor ``_current``
        changes the trajectory: every mj_step recomputes them from the state.
        """
        if self._stale:
            _mj_kinematics(self._model, self._data)
            self._stale = False
            self._com_stale = True
        return self._data

    def _current(self) -> mujoco.MjData:
        """The data with all the kinematics of the current state: the poses and the centres of mass."""
        self._poses()
        if self._com_stale:
            _mj_com_pos(self._model, self._data)
            self._com_stale = False
        return self._data

    @property
    def physics_dt_s(self) -> float:
        """MuJoCo time step, s."""
        return self._physics_dt_s

    @property
    def control_period_s(self) -> float:
        """Control tick, s."""
        return self._control_period_s

    @property
    def n_substeps(self) -> int:
        """Physics steps per control tick."""
        return self._n_substeps

    @property
    def body_length_m(self) -> float:
        """Robot length, m (0.77 by default), the unit of 'body lengths per second'."""
        return self._spec.total_length_m

    # --- time ----------------------------------------------------------------------------------

    @property
    def tick(self) -> int:
        """Control ticks done since construction or the last ``reset(time=True)``."""
        return self._tick

    @property
    def time_s(self) -> float:
        """Sim time, s: ``tick * control_period_s`` (exact; MuJoCo's ``data.time`` agrees to rounding)."""
        return self._tick * self._control_period_s

    # --- control -------------------------------------------------------------------------------

    def reset(self, time: bool = False, pose: tuple[float, float, float] | None = None) -> None:
        """Put the robot at rest, straight, at the world's start pose (or ``pose``).

        Sim time and the tick counter keep running by default: repositioning
        the robot mid-run (seed sec. VII: "restarted after a manual
        repositioning") must not move the clock backwards.

        Args:
            time: also restart the clock (tick 0, time 0): a fresh run.
            pose: (x m, y m, yaw rad) of the head in the surface frame instead of the start pose.
        """
        d = self._data
        keep = d.time
        mujoco.mj_resetDataKeyframe(self._model, d, self._key_id)
        if pose is not None:
            x, y, yaw = (float(v) for v in pose)
            if not all(math.isfinite(v) for v in (x, y, yaw)):
                raise ValueError(f"pose must be finite (x m, y m, yaw rad), got {pose!r}")
            d.qpos[self._root_qadr] = root_joint_values(self._spec, self._world, (x, y, yaw))
        if time:
            self._tick = 0
            d.time = 0.0
        else:
            d.time = keep
        if self._viscous_ctrl is not None:
            self._viscous_ctrl[:] = _array("d", [1.0] * len(self._viscous_ctrl))
        mujoco.mj_forward(self._model, d)
        self._stale = self._com_stale = False
        self._update_environment()

    def step(self, setpoints_rad: NDArray[np.float64]) -> None:
        """Advance one control tick with joint setpoints ``setpoints_rad`` (7, rad, head to tail).

        The servos track them with ``tau = clip(kp (q* - q) - kd dq/dt, +/-tau_max)``
        at every physics step; setpoints beyond the joint limit are clamped to it.

        Raises:
            ValueError: not 7 finite numbers.
        """
        # This runs right after the last tick's mj_step, when numpy's code is out of the
        # CPU caches and each numpy call costs microseconds: the setpoints travel as
        # Python floats (the same bits) into a buffer copy.
        sp = setpoints_rad
        if type(sp) is not np.ndarray or sp.dtype is not _FLOAT64:
            sp = np.asarray(sp, np.float64)
        if sp.shape != _SETPOINTS_SHAPE:
            raise ValueError(f"setpoints_rad must be {N_JOINTS} finite angles (rad), got {setpoints_rad!r}")
        values = sp.tolist()
        # The sum is finite iff every entry is (short of a sum beyond ~1e308, no angle).
        if not _isfinite(sum(values)):
            raise ValueError(f"setpoints_rad must be {N_JOINTS} finite angles (rad), got {setpoints_rad!r}")
        for j in self._blocked:
            values[j] = 0.0
        self._servo_ctrl[:] = _array("d", values)
        if self._pool is not None or self._tick >= self._friction_change_tick:
            self._update_environment()
        elif self._wheels is not None:
            self._wheels.update()
        _mj_step(self._model, self._data, self._n_substeps)
        # Kinematics are brought to the new state only when read (most ticks nobody
        # reads them: the tracker samples 15 of 100 ticks per second).
        self._stale = True
        self._tick += 1

    def step_rows(self, rows: NDArray[np.float64]) -> None:
        """:meth:`step` for each row of ``rows`` ((n, 7) rad, tick by tick) in turn, bit for bit; on dry ground
        with a fixed floor (no pool, no friction change ahead), in one C call (``sim_bridge._step_c``: the
        servos' setpoints, the wheel law and ``mj_step`` per row), which leaves bare ``mj_step``'s cost per tick.

        Raises:
            ValueError: a row that is not 7 finite numbers (the rows before it are stepped, as by :meth:`step`).
        """
        rows = np.ascontiguousarray(rows, dtype=np.float64)
        if rows.ndim != 2 or rows.shape[1] != N_JOINTS:
            raise ValueError(f"setpoint rows must be (n, {N_JOINTS}) angles (rad), got shape {rows.shape}")
        n = len(rows)
        if self._step_c_args is None or self._tick + n > self._friction_change_tick:
            for row in rows:
                self.step(row)
            return
        done = _step_c.step_rows(*self._step_c_args, rows)
        if done:
            self._stale = True
            self._tick += done
        if done < n:
            self.step(rows[done])  # raises step's error for the row

    def skip_ticks(self, n: int = 1) -> None:
        """Advance the clock by ``n`` control ticks without any physics, as :meth:`step` advances it (``time`` by
        the same additions of the time step, in Python floats: the same IEEE operations as ``mj_step``'s): a
        full-reset evaluation replayed from the evaluation cache. The state is stale until the next :meth:`reset`,
        which the next evaluation begins with."""
        d, dt = self._data, self._model.opt.timestep
        t = d.time
        for _ in range(n * self._n_substeps):
            t += dt
        d.time = t
        self._stale = True
        self._tick += n

    def _update_environment(self) -> None:
        """Per-tick refresh of the wheel law and, with a pool, the per-element immersion.

        In Python floats, as the wheel law (``sim_bridge.friction``): the same IEEE
        operations as ``np.maximum(f, _DRY_FLUID_SCALE)`` and ``1.0 - f``, no numpy call.
        """
        if self._pool is not None:
            f = self._submerged()
            fluid = self._geom_fluid_flat
            for i, share in zip(self._fluid_scale_idx, f, strict=True):
                fluid[i] = share if share >= _DRY_FLUID_SCALE or share != share else _DRY_FLUID_SCALE
            dry = [1.0 - share for share in f]
            self._wheels.update(dry)
            if self._viscous_ctrl is not None:
                self._viscous_ctrl[:] = _array("d", [v for share in dry for v in (share, share)])
        elif self._wheels is not None and self._tick >= self._friction_change_tick:
            c = self._friction_change
            self._wheels.update_scaled(c.mu_parallel_scale, c.mu_perpendicular_scale)
        elif self._wheels is not None:
            self._wheels.update()

    @property
    def friction_changed(self) -> bool:
        """True once the world's floor friction has changed (``World.friction_change``)."""
        return self._tick >= self._friction_change_tick

    # --- state ---------------------------------------------------------------------------------

    def joint_positions_rad(self) -> NDArray[np.float64]:
        """Joint angles (7, rad, head to tail): the encoders."""
        return self._data.qpos[self._qadr].copy()

    def joint_velocities_rad_s(self) -> NDArray[np.float64]:
        """Joint velocities (7, rad/s, head to tail)."""
        return self._data.qvel[self._dadr].copy()

    def joint_torques_nm(self) -> NDArray[np.float64]:
        """Servo torques of the last physics step (7, Nm, head to tail), after the torque limit."""
        return self._data.actuator_force[:N_JOINTS].copy()

    def head_pose(self) -> tuple[float, float, float]:
        """Head element centre and heading (x m, y m, yaw rad in (-pi, pi]) in the surface frame."""
        self._poses()
        x, y = self._head_xy.tolist()
        r = self._head_xmat.tolist()
        return (x, y, math.atan2(r[3], r[0]))

    def led_position(self) -> tuple[float, float, float]:
        """Tracking LED on top of the head (x, y, z), m, in the surface frame (z above the floor)."""
        self._poses()
        return tuple(self._led_xpos.tolist())

    def com_position(self) -> tuple[float, float, float]:
        """Whole-robot centre of mass (x, y, z), m, in the surface frame."""
        self._current()
        return tuple(self._root_com.tolist())

    def element_positions(self) -> NDArray[np.float64]:
        """Element centres (8, 2), m, head first, in the surface frame."""
        return self._poses().xpos[self._bodies, :2].copy()

    def in_arena(self) -> bool:
        """True while every element centre is inside the arena rectangle."""
        arena = self._world.arena
        return all(arena.contains(x, y) for x, y in self._poses().xpos[self._bodies, :2].tolist())

    def submerged_fraction(self) -> NDArray[np.float64]:
        """Per element (8, head first), the share of its length inside the water, from its centre's x; zeros when dry."""
        if self._world.water_x_m is None:
            return np.zeros(N_ELEMENTS)
        return np.array(self._submerged())

    def _submerged(self) -> list[float]:
        """``submerged_fraction`` as Python floats, the per-tick path (no numpy call).

        Share of [x - L/2, x + L/2] past the pool's near edge minus the share past its
        far edge, i.e. ``clip((x - near) / L + 0.5, 0, 1) - clip((x - far) / L + 0.5, 0, 1)``
        with numpy's clip (a bound replaces what lies beyond it, NaN stays); clipping
        makes both exactly 0 or 1 away from the edges.
        """
        near, far = self._world.water_x_m
        length = self._spec.element_length_m
        self._poses()
        shares = []
        for x in self._element_x.tolist():
            entered = (x - near) / length + 0.5
            entered = entered if entered >= 0.0 or entered != entered else 0.0
            entered = entered if entered <= 1.0 or entered != entered else 1.0
            left = (x - far) / length + 0.5
            left = left if left >= 0.0 or left != left else 0.0
            left = left if left <= 1.0 or left != left else 1.0
            shares.append(entered - left)
        return shares

    def in_water(self) -> NDArray[np.bool_]:
        """Per element (8, head first), True if its centre is in the water."""
        water = self._world.water_x_m
        if water is None:
            return np.zeros(N_ELEMENTS, dtype=bool)
        p = self._poses().xpos[self._bodies]
        y0, y1 = self._world.arena_y_m
        return (p[:, 0] >= water[0]) & (p[:, 0] <= water[1]) & (p[:, 1] >= y0) & (p[:, 1] <= y1)
