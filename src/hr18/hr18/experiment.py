"""HR18's walking experiment as the seed ran it, in one Python loop (seed 002, sec. 4.1, 6.1).

One experiment: the robot stands at the start line, the board gets the parameter set p and
walks the speed ramp (110 mm growing by 5 mm every 2 steps to 240 mm, 54 steps at
2.857 steps/s, ``hr18.walking.ramp_step_lengths_m``) and stops; the objective is "the
distance the robot covers on the experimental field until it stops or falls".

Per 10 ms tick the loop does what the robot does: the board reads the hip's gyros and
accelerometer (as the simulation left them after the last tick), computes the setpoints, and
the servos hold them for the tick (``Hr18Sim.step``). No clock is read; time is the tick count.

Measurement. The covered distance is the ``marker`` site's travel along +x (the walking
direction at the start) from the moment walking starts to the end: one second after the robot
has come to rest, or the tick it is judged fallen. Fallen: the pelvis tilted more than
``FALL_TILT_RAD`` = 45° from upright (a 55 cm robot with its centre of mass 29 cm up is then
far past the edge of its 125 mm feet and its servos cannot bring it back; on the real robot
the helper's belt catches it). The seed's operator read the distance "by visual inspection
... in an accuracy of about ±5 cm"; the score adds a reading error drawn uniformly from
[-5, +5] cm with ``numpy.random.default_rng(seed)``, so equal seeds give equal scores. A
parameter set that does not walk forward (it falls before completing one step, or the marker
ends up not ahead of where it started) scores 0, as in the seed ("we assign zero"); the
reading error never makes a score negative.

Measured with the defaults (``hr18.model``, ``hr18.controller``; seed 0, this package's tests
hold the first two rows' gist):

===================  ===========  =====  ===========  ==============  ==================
parameter set        ramp score   fell   steps        lateral drift   speed at 0.21 m
===================  ===========  =====  ===========  ==============  ==================
p^(ini)              4.42 m       no     54 of 54     +0.85 m         0.246 m/s
p^(max1)             3.41 m       yes    45 of 54     +0.38 m         0.292 m/s
p^(max2)             4.77 m       no     54 of 54     -0.11 m         0.305 m/s
===================  ===========  =====  ===========  ==============  ==================

(The whole ramp's plan is 4.73 m.) So the model reproduces the seed's 30 cm/s for its second
optimum, but not its ranking: here the initial set also walks the whole ramp, turning left by
about 30° over its fast end (the marker's x then falls short), while the seed's stopped short;
the first optimum falls at the 220 mm steps. At a constant 240 mm (after the ramp's
acceleration) only p^(max2) keeps walking (0.354 m/s). One ramp experiment takes 1-1.5 s of
wall time (20.6 s of sim time) on one core.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from hr18.controller import Hr18Board, StabilizerGains
from hr18.model import TORSO_BODY, Hr18Physical
from hr18.params import INITIAL_PARAMS, STEP_PERIOD_S, WalkParams
from hr18.sim import Hr18Sim
from hr18.walking import ramp_step_lengths_m
from lab_core.robot import CONTROL_PERIOD_S

FALL_TILT_RAD: float = math.radians(45.0)
"""Pelvis tilt from upright past which the robot counts as fallen [rad]."""

READING_ERROR_M: float = 0.05
"""Half-width of the operator's distance reading error [m] (seed: "about ±5 cm")."""

STAND_BEFORE_S: float = 0.3
"""Standing time before walking starts [s]: the contacts settle from the keyframe."""

SETTLE_AFTER_S: float = 1.0
"""Standing time after the stop before the distance is read [s]: a robot that topples
after stopping has fallen."""

_MAX_EXPERIMENT_S = 120.0


@dataclasses.dataclass(frozen=True)
class RampResult:
    """One ramp experiment.

    Attributes:
        score_m: the objective: distance read with the reading error, 0 if it did not walk [m].
        distance_m: the marker's true travel along +x [m].
        fell: the pelvis tilted past ``FALL_TILT_RAD``.
        steps_walked: steps of the ramp completed (the closing step not counted).
        sim_time_s: sim time at the end of the experiment [s].
        fall_time_s: sim time of the fall [s], None if it did not fall.
        lateral_drift_m: the marker's travel along y [m] (the robot's deviation from its line).
    """

    score_m: float
    distance_m: float
    fell: bool
    steps_walked: int
    sim_time_s: float
    fall_time_s: float | None
    lateral_drift_m: float


@dataclasses.dataclass(frozen=True)
class WalkResult:
    """A walk of given step lengths, measured noise-free.

    Attributes:
        distance_m: the marker's travel along +x from the start of walking [m].
        fell: the pelvis tilted past ``FALL_TILT_RAD``.
        steps_walked: steps completed (the closing step not counted).
        sim_time_s: sim time at the end [s].
        fall_time_s: sim time of the fall [s], None if it did not fall.
        lateral_drift_m: the marker's travel along y [m].
        steady_speed_mps: mean speed along +x from the end of step ``warmup_steps`` to the
            end of the last step [m/s]; nan if the robot fell before.
    """

    distance_m: float
    fell: bool
    steps_walked: int
    sim_time_s: float
    fall_time_s: float | None
    lateral_drift_m: float
    steady_speed_mps: float


def walk(
    params: WalkParams,
    step_lengths_m: Sequence[float],
    *,
    physical: Hr18Physical | None = None,
    gains: StabilizerGains | None = None,
    warmup_steps: int = 4,
    on_tick: Callable[[Hr18Sim], None] | None = None,
) -> WalkResult:
    """Stand, walk ``step_lengths_m`` (one stride per step [m]) with ``params``, stop, stand 1 s.

    Args:
        params: the walking parameters.
        step_lengths_m: the steps to walk (``hr18.walking``'s step length: the stride).
        physical: the model's physical parameters (None: the defaults).
        gains: the board's stabilizer gains (None: the defaults).
        warmup_steps: steps excluded from ``steady_speed_mps`` (the start's acceleration).
        on_tick: called with the simulation after every tick (a recorder: videos, snapshot strips);
            it must not change the simulation.
    """
    if warmup_steps < 0 or warmup_steps >= max(1, len(step_lengths_m)):
        raise ValueError(f"warmup_steps = {warmup_steps} is outside [0, {max(0, len(step_lengths_m) - 1)}]")
    sim = Hr18Sim(physical)
    board = Hr18Board(params, gains)
    stand_ticks = round(STAND_BEFORE_S / CONTROL_PERIOD_S)
    settle_ticks = round(SETTLE_AFTER_S / CONTROL_PERIOD_S)
    max_ticks = round(_MAX_EXPERIMENT_S / CONTROL_PERIOD_S)

    def tick_once() -> None:
        setpoints = board.step(sim.tick, sim.gyro_rad_s(), sim.accel_m_s2())
        sim.step(setpoints)
        if on_tick is not None:
            on_tick(sim)

    for _ in range(stand_ticks):
        tick_once()
    start = sim.marker_position()
    board.start_walking(step_lengths_m)
    fell = False
    fall_time: float | None = None
    mark: tuple[float, float] | None = None  # (x, t) at the end of the warm-up
    end_of_steps: tuple[float, float] | None = None
    still = 0
    while sim.tick < max_ticks:
        tick_once()
        if sim.trunk_tilt_rad() > FALL_TILT_RAD:
            fell, fall_time = True, sim.time_s
            break
        done = board.steps_completed
        if mark is None and done >= warmup_steps:
            mark = (float(sim.marker_position()[0]), sim.time_s)
        if end_of_steps is None and done >= len(step_lengths_m):
            end_of_steps = (float(sim.marker_position()[0]), sim.time_s)
        if not board.walking:
            still += 1
            if still >= settle_ticks:
                break
    end = sim.marker_position()
    speed = math.nan
    if mark is not None and end_of_steps is not None and end_of_steps[1] > mark[1]:
        speed = (end_of_steps[0] - mark[0]) / (end_of_steps[1] - mark[1])
    return WalkResult(
        distance_m=float(end[0] - start[0]),
        fell=fell,
        steps_walked=board.steps_completed,
        sim_time_s=sim.time_s,
        fall_time_s=fall_time,
        lateral_drift_m=float(end[1] - start[1]),
        steady_speed_mps=speed,
    )


def ramp_score_m(distance_m: float, steps_walked: int, seed: int) -> float:
    """The objective of one experiment [m]: the distance as the operator reads it (±5 cm,
    uniform, from ``numpy.random.default_rng(seed)``), 0 for a set that did not walk forward."""
    reading = float(np.random.default_rng(seed).uniform(-READING_ERROR_M, READING_ERROR_M))
    if steps_walked < 1 or distance_m <= 0.0:
        return 0.0
    return max(0.0, distance_m + reading)


def run_ramp(
    params: WalkParams,
    seed: int = 0,
    *,
    physical: Hr18Physical | None = None,
    gains: StabilizerGains | None = None,
    on_tick: Callable[[Hr18Sim], None] | None = None,
) -> RampResult:
    """One experiment of the seed: the speed ramp with ``params``, scored (see the module docstring).

    Args:
        params: the parameter set p under test.
        seed: seeds the reading error (``numpy.random.default_rng(seed)``).
        physical: the model's physical parameters (None: the defaults).
        gains: the board's stabilizer gains (None: the defaults).
        on_tick: as in :func:`walk`.
    """
    result = walk(params, ramp_step_lengths_m(), physical=physical, gains=gains, on_tick=on_tick)
    return RampResult(
        score_m=ramp_score_m(result.distance_m, result.steps_walked, seed),
        distance_m=result.distance_m,
        fell=result.fell,
        steps_walked=result.steps_walked,
        sim_time_s=result.sim_time_s,
        fall_time_s=result.fall_time_s,
        lateral_drift_m=result.lateral_drift_m,
    )


def constant_step_speed_mps(
    params: WalkParams,
    step_length_m: float = 0.21,
    duration_s: float = 10.0,
    *,
    ramp_up: bool = True,
    physical: Hr18Physical | None = None,
    gains: StabilizerGains | None = None,
) -> float:
    """Steady walking speed at a constant step length [m/s] (the seed's adapted gait: 30 cm/s).

    Walks ``duration_s`` worth of steps (at least 8) of ``step_length_m`` and measures from
    the end of the second of them to the end of the last. With ``ramp_up`` the robot first
    speeds up along the seed's ramp (110 mm, +5 mm every 2 steps) to that length, as the
    modified robot of sec. 6.3 "needed some steps for acceleration"; without, it starts at
    the full length from standing. The default 0.21 m stride is the one the seed's 30 cm/s
    implies at 2.857 steps/s (0.105 m per step).

    Raises:
        RuntimeError: the robot fell (no steady speed to report).
    """
    if not (math.isfinite(duration_s) and 0.0 < duration_s <= _MAX_EXPERIMENT_S / 2):
        raise ValueError(f"duration_s = {duration_s!r} is outside (0, {_MAX_EXPERIMENT_S / 2}] s")
    approach = [v for v in ramp_step_lengths_m() if v < step_length_m] if ramp_up else []
    n_steps = max(8, round(duration_s / STEP_PERIOD_S))
    result = walk(
        params, approach + [step_length_m] * n_steps, physical=physical, gains=gains, warmup_steps=len(approach) + 2
    )
    if result.fell:
        raise RuntimeError(
            f"the robot fell at t = {result.fall_time_s} s after {result.steps_walked} steps "
            f"({len(approach)} speeding up, then {n_steps} of {step_length_m} m)"
        )
    return result.steady_speed_mps


@dataclasses.dataclass(frozen=True)
class StandResult:
    """A standing check: the pelvis's tilt over the check and whether the robot fell."""

    max_tilt_rad: float
    final_tilt_rad: float
    fell: bool
    board_fallen: bool


def standing_check(
    duration_s: float = 3.0,
    *,
    push_n: float = 0.0,
    push_start_s: float = 0.5,
    push_duration_s: float = 0.1,
    physical: Hr18Physical | None = None,
    gains: StabilizerGains | None = None,
) -> StandResult:
    """Stand for ``duration_s`` holding the start pose, optionally pushed forward at the upper body.

    Args:
        duration_s: length of the check [s].
        push_n: force along +x on the upper body's centre [N] from ``push_start_s`` for
            ``push_duration_s`` (0: no push).
        push_start_s: when the push begins [s].
        push_duration_s: how long it lasts [s].
        physical: the model's physical parameters (None: the defaults).
        gains: the board's stabilizer gains (None: the defaults).
    """
    sim = Hr18Sim(physical)
    board = Hr18Board(INITIAL_PARAMS, gains)
    torso = sim.model.body(TORSO_BODY).id
    push_ticks = range(round(push_start_s / CONTROL_PERIOD_S), round((push_start_s + push_duration_s) / CONTROL_PERIOD_S))
    max_tilt = 0.0
    for tick in range(round(duration_s / CONTROL_PERIOD_S)):
        sim.data.xfrc_applied[torso, 0] = push_n if tick in push_ticks else 0.0
        sim.step(board.step(sim.tick, sim.gyro_rad_s(), sim.accel_m_s2()))
        max_tilt = max(max_tilt, sim.trunk_tilt_rad())
    tilt = sim.trunk_tilt_rad()
    return StandResult(max_tilt_rad=max_tilt, final_tilt_rad=tilt, fell=max_tilt > FALL_TILT_RAD, board_fallen=board.fallen)
