"""The SH7145 board's program: walking setpoints with gyro stabilization, one call per 10 ms tick.

Per tick (seed 002, sec. 3.1-3.3) the board reads the hip's gyros and accelerometer, advances
the walking trajectory generator (``hr18.walking``: trajectories, then the analytic IK) and
adds the stabilizer's correction

    theta_new = theta + Kp·omega_gyro + Kd·d(omega_gyro)/dt

to the foot (ankle) pitch and roll, hip pitch and roll, waist pitch, shoulder pitch and
shoulder roll of both sides; pitch joints take the pitch-rate gyro, roll joints the
roll-rate gyro, and d/dt is the difference of two 10 ms samples.

Signs. With every axis along +x/+y of the pelvis (``hr18.kinematics``), a positive angle
change at the ankle or the hip of a leg on the floor turns the body above it the other way,
so a positive Kp there opposes the body's rotation rate: a pelvis pitching forward
(omega_y > 0) gets the ankles and hips pitched to bring it back. At the waist and the
shoulders the joint turns a mass that is not on the floor; turning it *with* the rotation
(positive gain) puts the reaction torque on the pelvis against it.

Gains (``StabilizerGains``; the seed's were "identified by expert knowledge and experiments",
ours by pushing and walking the MuJoCo model). What counts is the torque a rotation rate buys,
servo kp times Kp: at the model's 40 Nm/rad, Kp = 0.03 s at the ankles and hips gives
1.2 N·m per rad/s per joint. Pushed forward at the upper body for 0.1 s while standing, the
robot with these gains recovers from 1 N·s (7° of tilt; with the gyros ignored it falls);
with Kp = 0.05 s the loop through the servos' lag rings and it shakes itself over after
0.5 N·s. Kd = 0.2 ms² at the ankles adds a little phase lead (0.5 ms² behaves the same); at
the hips even 0.2 ms² makes the loop ring, so they have none (a 10 ms difference of a real
gyro would also be mostly noise). The waist and the shoulders get half the ankles' Kp: they
turn less mass and act through the upper body.

Parameters arrive with :meth:`Hr18Board.receive`, as over the seed's serial link, and take
effect at the next step boundary while walking (at once while standing). Before the first
walk the board holds the start pose (``hr18.model.start_pose_rad``); after a stop it holds
the stance the walk ended in. The accelerometer, low-pass filtered, tells the board when the
robot has fallen (tilt of the measured gravity past ``FALL_TILT_RAD``): it then stops the
gait and holds its last setpoints, as a real board must not keep stepping on its side.

Deterministic: the output depends only on the inputs and the calls made, bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hr18.kinematics import DEFAULT_GEOMETRY, LEG_JOINTS, LegGeometry
from hr18.model import JOINT_INDEX, start_pose_rad
from hr18.params import INITIAL_PARAMS, WalkParams
from hr18.walking import SIDES, GaitSample, WalkingGenerator
from lab_core.robot import CONTROL_PERIOD_S

Vector = NDArray[np.float64]

FALL_TILT_RAD: float = math.radians(45.0)
"""Tilt of the filtered gravity vector from the pelvis's z beyond which the board stops [rad]."""

ACCEL_FILTER_S: float = 0.1
"""Time constant of the accelerometer's low-pass filter [s]: long against the gait's
accelerations at 2.86 steps/s, short against a fall (about half a second)."""

_GAIN_LIMIT_KP_S = 1.0
_GAIN_LIMIT_KD_S2 = 0.05


@dataclasses.dataclass(frozen=True)
class StabilizerGains:
    """Gyro PD gains per joint group: Kp [rad per rad/s = s], Kd [rad per rad/s² = s²].

    Each |Kp| <= 1 s and |Kd| <= 0.05 s²; see the module docstring for values and signs.
    """

    ankle_pitch_kp_s: float = 0.03
    ankle_pitch_kd_s2: float = 0.0002
    ankle_roll_kp_s: float = 0.03
    ankle_roll_kd_s2: float = 0.0002
    hip_pitch_kp_s: float = 0.03
    hip_pitch_kd_s2: float = 0.0
    hip_roll_kp_s: float = 0.03
    hip_roll_kd_s2: float = 0.0
    waist_pitch_kp_s: float = 0.015
    waist_pitch_kd_s2: float = 0.0
    shoulder_pitch_kp_s: float = 0.015
    shoulder_pitch_kd_s2: float = 0.0
    shoulder_roll_kp_s: float = 0.015
    shoulder_roll_kd_s2: float = 0.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            limit = _GAIN_LIMIT_KP_S if field.name.endswith("_kp_s") else _GAIN_LIMIT_KD_S2
            unit = "s" if field.name.endswith("_kp_s") else "s^2"
            if isinstance(value, bool) or not isinstance(value, float | int) or not math.isfinite(value):
                raise ValueError(f"{field.name} = {value!r} is not a finite number; allowed [-{limit}, {limit}] {unit}")
            if abs(value) > limit:
                raise ValueError(f"{field.name} = {value!r} is outside [-{limit}, {limit}] {unit}")


# (joint in JOINT_NAMES, gyro axis: 0 roll rate, 1 pitch rate, gain field prefix)
def _feedback_table() -> tuple[tuple[int, int, str], ...]:
    rows = []
    for side in SIDES:
        rows += [
            (JOINT_INDEX[f"{side}_ankle_pitch"], 1, "ankle_pitch"),
            (JOINT_INDEX[f"{side}_ankle_roll"], 0, "ankle_roll"),
            (JOINT_INDEX[f"{side}_hip_pitch"], 1, "hip_pitch"),
            (JOINT_INDEX[f"{side}_hip_roll"], 0, "hip_roll"),
            (JOINT_INDEX[f"{side}_shoulder_pitch"], 1, "shoulder_pitch"),
            (JOINT_INDEX[f"{side}_shoulder_roll"], 0, "shoulder_roll"),
        ]
    rows.append((JOINT_INDEX["waist_pitch"], 1, "waist_pitch"))
    return tuple(rows)


_FEEDBACK = _feedback_table()
_LEG_SLOTS = {side: np.array([JOINT_INDEX[f"{side}_{joint}"] for joint in LEG_JOINTS]) for side in SIDES}
_WAIST_PITCH = JOINT_INDEX["waist_pitch"]


class Hr18Board:
    """HR18's controller board (see the module docstring).

    Args:
        params: the walking parameters to walk with (they can change later by :meth:`receive`).
        gains: the gyro stabilizer's gains (None: ``StabilizerGains()``).
        geometry: the leg lengths the board's IK assumes.
    """

    def __init__(
        self,
        params: WalkParams = INITIAL_PARAMS,
        gains: StabilizerGains | None = None,
        geometry: LegGeometry = DEFAULT_GEOMETRY,
    ) -> None:
        self._gains = gains or StabilizerGains()
        self._generator = WalkingGenerator(INITIAL_PARAMS, geometry)
        self._generator.request_params(params)
        self._pose = start_pose_rad(geometry)
        index = np.array([row[0] for row in _FEEDBACK])
        axis = np.array([row[1] for row in _FEEDBACK])
        kp = np.array([getattr(self._gains, f"{row[2]}_kp_s") for row in _FEEDBACK])
        kd = np.array([getattr(self._gains, f"{row[2]}_kd_s2") for row in _FEEDBACK])
        self._fb_index, self._fb_axis, self._fb_kp, self._fb_kd = index, axis, kp, kd
        self._last_tick: int | None = None
        self._last_gyro = np.zeros(3)
        self._gravity = np.array([0.0, 0.0, 1.0])
        self._fallen = False
        self._last_setpoints = self._pose.copy()
        self._sample: GaitSample | None = None

    # --- inputs ---------------------------------------------------------------------------

    def receive(self, params: WalkParams) -> None:
        """New walking parameters: used from the next step boundary (at once while standing)."""
        self._generator.request_params(params)

    def set_step_length_m(self, step_length_m: float) -> None:
        """Step length (stride, ``hr18.walking``) of the steps begun from now on [m], 0..0.3."""
        self._generator.set_step_length_m(step_length_m)

    def start_walking(self, step_lengths_m: Sequence[float] | None = None) -> None:
        """Start walking at the next tick: the given strides one per step, then stop; or, with None,
        at :meth:`set_step_length_m`'s length until :meth:`stop`."""
        if self._fallen:
            raise RuntimeError("the robot has fallen; the board does not walk again")
        self._generator.start(step_lengths_m)

    def stop(self) -> None:
        """Finish the step under way, close the stance and stand."""
        self._generator.request_stop()

    # --- state ----------------------------------------------------------------------------

    @property
    def params(self) -> WalkParams:
        """The parameters of the step being walked."""
        return self._generator.params

    @property
    def walking(self) -> bool:
        """True from :meth:`start_walking` until the robot stands again (or has fallen)."""
        return self._generator.walking and not self._fallen

    @property
    def fallen(self) -> bool:
        """True once the filtered accelerometer tilt passed ``FALL_TILT_RAD``."""
        return self._fallen

    @property
    def steps_completed(self) -> int:
        """Steps of the walk completed (the closing step not counted)."""
        return self._generator.steps_completed

    @property
    def last_sample(self) -> GaitSample | None:
        """The generator's output of the last tick (None before the first)."""
        return self._sample

    # --- the tick ---------------------------------------------------------------------------

    def step(self, tick: int, gyro_rad_s: ArrayLike, accel_m_s2: ArrayLike) -> Vector:
        """The setpoints of tick ``tick`` [rad], (22,) in ``JOINT_NAMES`` order.

        Args:
            tick: the control tick; each call's must be the previous one's plus one.
            gyro_rad_s: the hip gyros (roll, pitch, yaw rate) in the pelvis frame [rad/s], (3,).
            accel_m_s2: the hip accelerometer's specific force in the pelvis frame [m/s²], (3,).
        """
        if self._last_tick is not None and tick != self._last_tick + 1:
            raise ValueError(f"tick = {tick} does not follow the last tick {self._last_tick}; the board runs every tick")
        gyro = _three("gyro_rad_s", gyro_rad_s)
        accel = _three("accel_m_s2", accel_m_s2)
        gyro_rate = np.zeros(3) if self._last_tick is None else (gyro - self._last_gyro) / CONTROL_PERIOD_S
        self._last_tick = tick
        self._last_gyro = gyro
        self._update_fall(accel)
        if self._fallen:
            return self._last_setpoints.copy()
        sample = self._generator.advance()
        self._sample = sample
        setpoints = self._pose.copy()
        for side in SIDES:
            setpoints[_LEG_SLOTS[side]] = sample.legs_rad[side]
        setpoints[_WAIST_PITCH] = sample.waist_pitch_rad
        correction = self._fb_kp * gyro[self._fb_axis] + self._fb_kd * gyro_rate[self._fb_axis]
        setpoints[self._fb_index] += correction
        self._last_setpoints = setpoints
        return setpoints.copy()

    def _update_fall(self, accel: Vector) -> None:
        norm = float(np.linalg.norm(accel))
        if norm == 0.0:
            return  # free fall or no reading: no direction to filter
        alpha = CONTROL_PERIOD_S / (ACCEL_FILTER_S + CONTROL_PERIOD_S)
        self._gravity = self._gravity + alpha * (accel / norm - self._gravity)
        up = self._gravity[2] / float(np.linalg.norm(self._gravity))
        if math.acos(min(1.0, max(-1.0, up))) > FALL_TILT_RAD:
            self._fallen = True


def _three(name: str, values: ArrayLike) -> Vector:
    array = np.asarray(values, dtype=np.float64)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be 3 finite numbers, got {values!r}")
    return array

