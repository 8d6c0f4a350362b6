"""HR18's walking trajectory generator, one 10 ms tick at a time (seed 002, sec. 3.3, figs. 4-6).

The generator prescribes the hip (pelvis) and both feet in a walking frame fixed to the floor
(x forward, y left, z up; the origin below the robot's start position) and turns the feet's
poses relative to the hip into the 12 leg angles with the analytic IK (``hr18.kinematics``).
The pelvis is commanded upright and heading along x; the board's gyro feedback corrects for
the pelvis's real motion (``hr18.controller``).

Hip y: eq. 1 (the OCR's "x_ZMP" there is the lateral ZMP, y_ZMP; fig. 4's caption says so):

    y(t) = c1·exp(t/Tc) + c2·exp(-t/Tc) + y_ZMP,   Tc = sqrt(H_g / G),

the linear inverted pendulum's lateral motion over a ZMP held at y_ZMP. The ZMP moves on a
rectangle between the feet (fig. 4): during each step it sits at a fixed y under the stance
foot, ``ZMP_LATERAL_FRACTION`` of the way from the midline to the stance foot's centre, and
jumps to the other foot at the step boundary. The constants c1, c2 of each step follow from
its two end values of y (the midpoints between consecutive ZMP positions), so in steady
walking y is the periodic, velocity-continuous solution
y(t) = y_ZMP·(1 - cosh((t - T/2)/Tc) / cosh(T/(2·Tc))). H_g is the standing robot's centre
of gravity height (``COM_HEIGHT_M``, the model's value), G gravity.

Starting and stopping follow the same pendulum. From rest, the board first holds the ZMP
under the first swing foot (both feet down) for ``START_TICKS``, which accelerates the hip
toward the first stance foot; the first step is then shortened to ``FIRST_STEP_TICKS`` so
that it starts where that acceleration meets the periodic orbit (derived in
:func:`start_timing`). Stopping is the time reversal: a shortened closing step, then the ZMP
under the landed foot for ``START_TICKS``, which brings the hip to rest between the feet.

Hip x: a straight line in each step (sec. 3.3; the ZMP's x is neglected at constant speed).
The first step speeds up uniformly from rest and the closing step slows down uniformly to
rest (the seed has its robot "start ... and perform an abrupt stop"; a straight line there
would jump the hip's speed, which the feet cannot pass on). The closing step lands the swing
foot as far ahead of the hip's end point as the stance foot is behind it, so the robot
comes to rest centred between its feet.

Step length and the feet (sec. 4.1-4.2). "Step length" L is, we conclude, the stride: the
distance the swing foot travels over the floor in one steady step, i.e. between successive
prints of the same foot, twice the body's advance per step. Then the feet are L/2 apart
fore-aft when the swing foot lands and the speed is L/2 · 2.857 steps/s: 16 cm/s at the
ramp's 110 mm, 34 cm/s at its 240 mm. That matches the seed: its optimum walks the whole
ramp and "more than 30 cm/s", and its adapted gait 30 cm/s. Read as the distance between the
feet, the ramp would start at 31 cm/s and end at 69 cm/s, faster than the modified robot's
record 40 cm/s at 4 steps/s. At touch-down the front foot is x_front ahead of the hip and the
rear foot x_rear behind it, x_front - x_rear = L/2 and x_rear / x_front = p1
(``backward_forward_ratio``).

Foot lift (eqs. 2-3): the swing foot rises along z_up and falls along z_dw,

    z_up(t) = z_height·c4/pi · (pi/2 - arcsin(1 - t/t_f) - c3),   z_dw(t) = z_up(t_f - t),

both fastest near the ground (their slope is unbounded at the floor) as the seed wants.
Eq. 3's "z_up(1 - t)" is written in time normalised to t_f = 1. We take t_f as half the
swing (lift over the first half, drop over the second: "t_f ... final time of one step" must
be the time of one curve, else there would be no room for z_dw), c3 = 0 (no shift) and c4 = 2,
so that z_up(t_f) = z_height: then z_height is the "maximum desired height", p2, as the seed
defines it. The swing foot's fore-aft and lateral motion is a half-cosine from lift-off to
touch-down (zero velocity at both ends; the seed shows only fig. 5's shapes). Its roll is
p4 · z/z_height (largest at peak lift, zero on the ground); p4 < 0 turns the sole's outer
edge down, the right foot mirrored.

Upper body: the waist pitch joint holds p5 (``body_pitch_deg``), moving linearly across a step
to a new value when p5 changes. The waist yaw and the arms hold their start pose.

The numbers not in the seed (``HIP_HEIGHT_M``, ``ZMP_LATERAL_FRACTION``,
``DOUBLE_SUPPORT_FRACTION``) were tuned in the MuJoCo model until table 2's initial set walked
(see their docstrings); the seed's "other parameters ... assumed to be constant with suitable
values which are determined by expert knowledge and experiments" leaves them to us.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from hr18.kinematics import DEFAULT_GEOMETRY, LegGeometry, leg_ik, rot_x
from hr18.params import (
    RAMP_INCREMENT_MM,
    RAMP_N_STEPS,
    RAMP_START_STEP_LENGTH_MM,
    RAMP_STEPS_PER_LENGTH,
    TICKS_PER_STEP,
    WalkParams,
)
from lab_core.robot import CONTROL_PERIOD_S

Vector = NDArray[np.float64]

GRAVITY_M_S2: float = 9.81
"""G of eq. 1 [m/s^2]."""

HIP_HEIGHT_M: float = 0.245
"""Height of the hip centres above the floor while standing and walking [m]: 30 mm below the
straight leg's 275 mm (the knees bent 56° in the start pose). Lower costs knee torque (the
DX-117 knees carry up to 2.4 N·m on the ramp already), higher leaves no reach: at table 2's
widest stance (p3 = 100 mm) with the ramp's longest steps the leg is at full stretch, where
the IK clamps."""

COM_HEIGHT_M: float = 0.29
"""H_g of eq. 1, the standing robot's centre of gravity above the floor [m] (the model's start
pose; a test holds the two within 1 cm)."""

ZMP_LATERAL_FRACTION: float = 1.0
"""Where the ZMP sits between the midline (0) and the stance foot's centre (1) during a step:
under the foot's centre, the middle of the support it has. (At 0.55, tried first, the sway
was too small: the robot rolled over toward its swinging foot.)"""

DOUBLE_SUPPORT_FRACTION: float = 0.2
"""Part of a step with both feet on the floor, half at each end of the step (7 of 35 ticks):
the landing foot takes the load before the other lifts."""

LIFT_SHIFT_C3: float = 0.0
"""c3 of eq. 2: no shift, so that z_up(0) = 0 (the foot starts on the floor)."""
LIFT_SCALE_C4: float = 2.0
"""c4 of eq. 2: z_up(t_f) = z_height·c4/pi·pi/2 = z_height."""

FIRST_STANCE: str = "right"
"""The first stance foot (the left foot swings first)."""

SIDES: tuple[str, str] = ("left", "right")
_SIGN = {"left": 1.0, "right": -1.0}
_OTHER = {"left": "right", "right": "left"}


def time_constant_s(com_height_m: float = COM_HEIGHT_M) -> float:
    """Tc = sqrt(H_g / G) of eq. 1 [s]."""
    return math.sqrt(com_height_m / GRAVITY_M_S2)


def eq1_constants(y0_m: float, y1_m: float, zmp_y_m: float, duration_s: float, tc_s: float) -> tuple[float, float]:
    """c1, c2 of eq. 1 [m] for a step of ``duration_s`` from y(0) = y0 to y(duration) = y1."""
    grow = math.exp(duration_s / tc_s)
    a, b = y0_m - zmp_y_m, y1_m - zmp_y_m
    c1 = (b - a / grow) / (grow - 1.0 / grow)
    return c1, a - c1


def eq1_hip_y(t_s: float, c1: float, c2: float, zmp_y_m: float, tc_s: float) -> float:
    """Eq. 1: the hip's lateral position [m] at time ``t_s`` into a step."""
    return c1 * math.exp(t_s / tc_s) + c2 * math.exp(-t_s / tc_s) + zmp_y_m


def lift_up(t_s: float, t_f_s: float, height_m: float) -> float:
    """Eq. 2, z_up: the swing foot's height [m] at ``t_s`` of a lift lasting ``t_f_s``."""
    u = min(max(t_s / t_f_s, 0.0), 1.0)
    return height_m * LIFT_SCALE_C4 / math.pi * (math.pi / 2.0 - math.asin(1.0 - u) - LIFT_SHIFT_C3)


def drop_down(t_s: float, t_f_s: float, height_m: float) -> float:
    """Eq. 3, z_dw(t) = z_up(t_f - t): the swing foot's height [m] at ``t_s`` of its drop."""
    return lift_up(t_f_s - t_s, t_f_s, height_m)


def start_timing(step_ticks: int = TICKS_PER_STEP, tc_s: float | None = None) -> tuple[int, int]:
    """Ticks of the start phase and of the shortened first step (also those of the stop).

    From rest at y = 0 with the ZMP at +A (under the first swing foot), eq. 1 gives
    y = A·(1 - cosh(t/Tc)): the hip accelerates toward the stance foot at -A. The steady orbit
    of a stance at -A is y = -A·(1 - cosh(s)/cosh(h)), s = (t - T/2)/Tc in [-h, h], h = T/(2Tc).
    Both are hyperbolas in the phase plane, (y - A)² - (Tc·v)² = A² and
    (y + A)² - (Tc·v)² = A²/cosh²h, which meet at y* = -A·tanh²(h)/4, independent of A: after
    tau = Tc·acosh(1 + tanh²(h)/4) the stance begins, at orbit phase s* < 0 with
    cosh s* = cosh h·(1 - tanh²(h)/4), and lasts (h - s*)·Tc. Both durations are rounded to
    whole ticks.
    """
    tc = time_constant_s() if tc_s is None else tc_s
    h = step_ticks * CONTROL_PERIOD_S / (2.0 * tc)
    quarter = math.tanh(h) ** 2 / 4.0
    tau = tc * math.acosh(1.0 + quarter)
    s_star = -math.acosh(math.cosh(h) * (1.0 - quarter))
    return round(tau / CONTROL_PERIOD_S), round((h - s_star) * tc / CONTROL_PERIOD_S)


START_TICKS, FIRST_STEP_TICKS = start_timing()
"""Ticks of the start (and stop) phase with both feet down, and of the shortened first (and
closing) step."""


def ramp_step_lengths_m() -> tuple[float, ...]:
    """The speed ramp's step lengths (strides) [m], one per step: 0.110, 0.110, 0.115, ..., 0.240, 0.240."""
    return tuple(
        (RAMP_START_STEP_LENGTH_MM + RAMP_INCREMENT_MM * (k // RAMP_STEPS_PER_LENGTH)) / 1000.0
        for k in range(RAMP_N_STEPS)
    )


@dataclasses.dataclass(frozen=True)
class GaitSample:
    """What the generator commands for one tick.

    Attributes:
        legs_rad: {"left": (6,), "right": (6,)} leg angles in ``LEG_JOINTS`` order [rad].
        waist_pitch_rad: the upper body's forward pitch [rad].
        hip_m: the pelvis origin in the walking frame [m], (3,).
        feet_m: {"left": (3,), "right": (3,)} sole centres in the walking frame [m].
        zmp_y_m: the planned lateral ZMP [m].
        phase: "standing", "start", "step" or "stop".
        step_index: index of the step being walked (0 = first), -1 outside steps.
        tick_in_step: 0-based tick within the phase.
        stance: the stance foot during a step ("left"/"right"), "" outside steps.
    """

    legs_rad: dict[str, Vector]
    waist_pitch_rad: float
    hip_m: Vector
    feet_m: dict[str, Vector]
    zmp_y_m: float
    phase: str
    step_index: int
    tick_in_step: int
    stance: str


@dataclasses.dataclass(frozen=True)
class _Step:
    """One planned step: where everything starts and ends."""

    index: int
    n_ticks: int
    stance: str
    params: WalkParams
    swing_from: Vector  # (x, y) of the swing sole at lift-off [m]
    swing_to: Vector  # (x, y) at touch-down [m]
    hip_x: tuple[float, float]  # start and end [m]
    hip_v0: float  # speed at the start [m/s]
    hip_acc: float  # uniform acceleration [m/s^2]
    c1: float
    c2: float
    zmp_y: float
    waist: tuple[float, float]
    closing: bool


class WalkingGenerator:
    """The board's walking program: hip and feet trajectories and their IK, one tick per call.

    Parameters and the step length are adopted at step boundaries only (each step is planned
    whole when it begins); see :meth:`request_params`.

    Args:
        params: the set whose standing pose the robot starts in (feet at ±p3 beside the hip
            line, the upper body at p5); it is also the set walked with until
            :meth:`request_params` names another.
        geometry: the leg lengths the IK assumes.
    """

    def __init__(self, params: WalkParams, geometry: LegGeometry = DEFAULT_GEOMETRY) -> None:
        self._geometry = geometry
        self._tc = time_constant_s()
        self._params = params
        self._requested = params
        self._feet = {side: np.array([0.0, _SIGN[side] * params.lateral_position_m]) for side in SIDES}
        self._hip = np.array([0.0, 0.0])
        self._hip_speed = 0.0
        self._waist = params.body_pitch_rad
        self._phase = "standing"
        self._tick = 0  # ticks into the current phase
        self._step: _Step | None = None
        self._next_index = 0
        self._schedule: list[float] | None = None
        self._step_length_m = 0.0
        self._stop_requested = False
        self._phase_zmp = 0.0  # the ZMP held in the start or the stop phase
        self._stop_c = (0.0, 0.0)
        self._steps_completed = 0

    # --- inputs ---------------------------------------------------------------------------

    @property
    def params(self) -> WalkParams:
        """The parameters of the step being walked (or of the stance held)."""
        return self._params

    @property
    def steps_completed(self) -> int:
        """Steps completed since :meth:`start` (the closing step not counted)."""
        return self._steps_completed

    @property
    def walking(self) -> bool:
        """True from :meth:`start` until the stop phase has ended."""
        return self._phase != "standing"

    def request_params(self, params: WalkParams) -> None:
        """Use ``params`` from the next step on (at once while standing: nothing is in motion)."""
        self._requested = params
        if self._phase == "standing":
            self._params = params

    def set_step_length_m(self, step_length_m: float) -> None:
        """The stride of steps planned from now on when walking without a schedule [m], 0..0.3."""
        if not (math.isfinite(step_length_m) and 0.0 <= step_length_m <= 0.3):
            raise ValueError(f"step_length_m = {step_length_m!r} is outside [0, 0.3] m")
        self._step_length_m = float(step_length_m)

    def start(self, step_lengths_m: Sequence[float] | None = None) -> None:
        """Begin walking from standing.

        Args:
            step_lengths_m: the strides of the steps to walk, one per step [m]; after the last
                the robot stops by itself. None: walk at :meth:`set_step_length_m`'s length
                until :meth:`request_stop`.
        """
        if self._phase != "standing":
            raise RuntimeError("start() while walking; request_stop() and wait for standing first")
        if step_lengths_m is not None:
            for k, length in enumerate(step_lengths_m):
                if not (math.isfinite(length) and 0.0 <= length <= 0.3):
                    raise ValueError(f"step_lengths_m[{k}] = {length!r} is outside [0, 0.3] m")
        self._schedule = None if step_lengths_m is None else [float(v) for v in step_lengths_m]
        self._stop_requested = False
        self._next_index = 0
        self._steps_completed = 0
        self._phase = "start"
        self._tick = 0
        first_swing = _OTHER[FIRST_STANCE]
        self._phase_zmp = ZMP_LATERAL_FRACTION * float(self._feet[first_swing][1])

    def request_stop(self) -> None:
        """Finish the current step, walk the closing step and come to rest."""
        self._stop_requested = True

    # --- the tick ---------------------------------------------------------------------------

    def advance(self) -> GaitSample:
        """The setpoints of the next 10 ms tick (the trajectories sampled at the tick's end)."""
        dt = CONTROL_PERIOD_S
        if self._phase == "standing":
            return self._sample(self._hip[1], self._waist, self._feet_3d(), 0.0, "standing", -1, 0, "")
        if self._phase == "start":
            t = (self._tick + 1) * dt
            hip_y = self._phase_zmp * (1.0 - math.cosh(t / self._tc))
            sample = self._sample(hip_y, self._waist, self._feet_3d(), self._phase_zmp, "start", -1, self._tick, "")
            self._tick += 1
            if self._tick == START_TICKS:
                self._hip[1] = hip_y
                self._begin_step()
            return sample
        if self._phase == "step":
            return self._advance_step()
        # the stop phase: the time reversal of the start, the ZMP under the landed foot
        t = (self._tick + 1) * dt
        c1, c2 = self._stop_c
        hip_y = eq1_hip_y(t, c1, c2, self._phase_zmp, self._tc)
        sample = self._sample(hip_y, self._waist, self._feet_3d(), self._phase_zmp, "stop", -1, self._tick, "")
        self._tick += 1
        if self._tick == START_TICKS:
            self._hip[1] = 0.0
            self._phase = "standing"
            self._tick = 0
        return sample

    # --- planning ---------------------------------------------------------------------------

    def _next_length(self) -> float | None:
        """The stride of the next step, None to close."""
        if self._stop_requested:
            return None
        if self._schedule is None:
            return self._step_length_m
        if self._next_index < len(self._schedule):
            return self._schedule[self._next_index]
        return None

    def _begin_step(self) -> None:
        self._params = self._requested
        p = self._params
        index = self._next_index
        previous = self._step
        stance = FIRST_STANCE if previous is None else _OTHER[previous.stance]
        swing = _OTHER[stance]
        length = self._next_length()
        closing = length is None
        stance_xy = self._feet[stance]
        first = previous is None
        n_ticks = FIRST_STEP_TICKS if (first or closing) else TICKS_PER_STEP
        duration = n_ticks * CONTROL_PERIOD_S
        hip_x0 = float(self._hip[0])
        if closing:
            # slow down uniformly from the last step's speed to rest, and land the swing foot as
            # far ahead of the hip's end point as the stance foot is behind it (or ahead of it)
            hip_v0 = self._hip_speed
            hip_x1 = hip_x0 + hip_v0 * duration / 2.0
            swing_x = 2.0 * hip_x1 - float(stance_xy[0])
        else:
            gap = length / 2.0  # the feet's fore-aft distance at touch-down, x_front - x_rear
            r = p.backward_forward_ratio
            to_front = gap / (1.0 - r)
            hip_x1 = float(stance_xy[0]) - r * to_front  # the stance foot ends |x_rear| behind the hip
            swing_x = hip_x1 + to_front
            # from rest the hip speeds up uniformly; in steady walking it moves at constant speed
            hip_v0 = 0.0 if first else (hip_x1 - hip_x0) / duration
        hip_acc = 2.0 * (hip_x1 - hip_x0 - hip_v0 * duration) / duration**2
        swing_to = np.array([swing_x, _SIGN[swing] * p.lateral_position_m])
        zmp_y = ZMP_LATERAL_FRACTION * float(stance_xy[1])
        next_zmp = ZMP_LATERAL_FRACTION * float(swing_to[1])
        if closing:
            # end where the stop phase's pendulum, run backward from rest, starts
            y1 = next_zmp * (1.0 - math.cosh(START_TICKS * CONTROL_PERIOD_S / self._tc))
        else:
            y1 = 0.5 * (zmp_y + next_zmp)
        c1, c2 = eq1_constants(float(self._hip[1]), y1, zmp_y, n_ticks * CONTROL_PERIOD_S, self._tc)
        self._step = _Step(
            index=index,
            n_ticks=n_ticks,
            stance=stance,
            params=p,
            swing_from=self._feet[swing].copy(),
            swing_to=swing_to,
            hip_x=(hip_x0, hip_x1),
            hip_v0=hip_v0,
            hip_acc=hip_acc,
            c1=c1,
            c2=c2,
            zmp_y=zmp_y,
            waist=(self._waist, p.body_pitch_rad),
            closing=closing,
        )
        self._phase = "step"
        self._tick = 0
        if not closing:
            self._next_index += 1

    def _advance_step(self) -> GaitSample:
        step = self._step
        assert step is not None  # the "step" phase always has one
        dt = CONTROL_PERIOD_S
        t = (self._tick + 1) * dt
        duration = step.n_ticks * dt
        u = t / duration
        hip_x = step.hip_x[0] + (step.hip_v0 + 0.5 * step.hip_acc * t) * t
        hip_y = eq1_hip_y(t, step.c1, step.c2, step.zmp_y, self._tc)
        waist = step.waist[0] + (step.waist[1] - step.waist[0]) * u
        swing = _OTHER[step.stance]
        double_support = round(DOUBLE_SUPPORT_FRACTION * TICKS_PER_STEP) * dt
        lift_off, touch_down = double_support / 2.0, duration - double_support / 2.0
        swing_time = touch_down - lift_off
        s = min(max((t - lift_off) / swing_time, 0.0), 1.0)
        blend = 0.5 * (1.0 - math.cos(math.pi * s))
        xy = step.swing_from + (step.swing_to - step.swing_from) * blend
        half = swing_time / 2.0
        height = step.params.step_height_m
        in_swing = s * swing_time
        z = lift_up(in_swing, half, height) if s <= 0.5 else drop_down(in_swing - half, half, height)
        feet = self._feet_3d()
        feet[swing] = np.array([xy[0], xy[1], z])
        roll = 0.0 if height == 0.0 else _SIGN[swing] * step.params.swing_roll_rad * z / height
        sample = self._sample(
            hip_y, waist, feet, step.zmp_y, "step", step.index, self._tick, step.stance, hip_x=hip_x,
            rolls={swing: roll},
        )
        self._tick += 1
        if self._tick == step.n_ticks:
            self._feet[swing] = step.swing_to.copy()
            self._hip = np.array([step.hip_x[1], hip_y])
            self._hip_speed = step.hip_v0 + step.hip_acc * duration
            self._waist = step.waist[1]
            if step.closing:
                self._finish_walk(swing)
            else:
                self._steps_completed += 1
                self._begin_step()
        return sample

    def _finish_walk(self, landed: str) -> None:
        self._step = None
        self._phase = "stop"
        self._tick = 0
        self._phase_zmp = ZMP_LATERAL_FRACTION * float(self._feet[landed][1])
        self._stop_c = eq1_constants(
            float(self._hip[1]), 0.0, self._phase_zmp, START_TICKS * CONTROL_PERIOD_S, self._tc
        )

    # --- output -----------------------------------------------------------------------------

    def _feet_3d(self) -> dict[str, Vector]:
        return {side: np.array([xy[0], xy[1], 0.0]) for side, xy in self._feet.items()}

    def _sample(
        self,
        hip_y: float,
        waist: float,
        feet: dict[str, Vector],
        zmp_y: float,
        phase: str,
        step_index: int,
        tick_in_step: int,
        stance: str,
        *,
        hip_x: float | None = None,
        rolls: dict[str, float] | None = None,
    ) -> GaitSample:
        hip = np.array([self._hip[0] if hip_x is None else hip_x, hip_y, HIP_HEIGHT_M])
        legs = {
            side: foot_to_leg_angles(feet[side], (rolls or {}).get(side, 0.0), hip, side, self._geometry)
            for side in SIDES
        }
        return GaitSample(legs, waist, hip, feet, zmp_y, phase, step_index, tick_in_step, stance)


def foot_to_leg_angles(
    sole_m: Vector, roll_rad: float, hip_m: Vector, side: str, geometry: LegGeometry = DEFAULT_GEOMETRY
) -> Vector:
    """Leg angles [rad] (6,) that put ``side``'s sole centre at ``sole_m`` (walking frame), rolled
    by ``roll_rad`` about x, with the pelvis origin at ``hip_m`` and the pelvis level."""
    rotation = rot_x(roll_rad)
    ankle = np.asarray(sole_m, dtype=np.float64) + rotation @ np.array([0.0, 0.0, geometry.ankle_height_m])
    hip_centre = np.asarray(hip_m, dtype=np.float64) + np.array([0.0, _SIGN[side] * geometry.hip_offset_y_m, 0.0])
    return leg_ik(ankle - hip_centre, rotation, geometry, clamp=True)


def standing_legs_rad(params: WalkParams, geometry: LegGeometry = DEFAULT_GEOMETRY) -> dict[str, Vector]:
    """The standing pose's leg angles: feet flat at ±p3 below the hip line, hips at ``HIP_HEIGHT_M``."""
    hip = np.array([0.0, 0.0, HIP_HEIGHT_M])
    return {
        side: foot_to_leg_angles(
            np.array([0.0, _SIGN[side] * params.lateral_position_m, 0.0]), 0.0, hip, side, geometry
        )
        for side in SIDES
    }
