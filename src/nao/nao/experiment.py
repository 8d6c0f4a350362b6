"""NAO's walking experiment and the seed's fitness (seed 001, sec. 4.2, eq. 4.1).

One experiment (``walk``): the robot stands straight at the origin facing +x, the gait's
state machine runs (init, then walk; ``nao.gait.setpoints_rad``), one 5 ms controller period
per ``NaoSim.step``, for ``seconds`` of sim time or until the robot falls. Time is the period
count; no clock is read; the simulation is deterministic (``seed`` is accepted for the study's
signature and changes nothing: the model has no noise).

Fallen: the trunk tilted more than ``FALL_TILT_RAD`` = 45° from upright, or its centre below
``FALL_HEIGHT_M`` = 0.20 m (0.35 m standing straight): a kneeling or sitting robot has fallen.

Measurements, of the ``marker`` site on the trunk: ``distance_m`` its travel along +x from the
start to the end (the fall's tick if it fell); ``lateral_drift_m`` its final y (+ left);
``standing_time_s`` the time until the fall (``seconds`` if it did not fall);
``speed_mps`` = distance / (standing time - the init state's duration), the walk's mean speed.

Eq. 4.1, Fitness = -4·t - d_f + Σ|d_s|, minimized ("all the genetic algorithms used in this
work minimize the value of the fitness function"; the text: it "tries to maximize the robot
standing time and forward walking distance, as well as minimize the lateral deviations"):
t the standing time [s], d_f the forward distance [m], d_s "the total lateral distance". The
sum over d_s is not explained; we read it as the marker's lateral deviation from the start
line sampled once a second (``LATERAL_SAMPLE_S``) while standing, |y(1 s)| + |y(2 s)| + ...:
a robot that drifts is penalized for every second it spends off the line. The units mix
(s, m) as in the seed: the standing time dominates (a 20 s walk earns -80), so falling
costs more than any distance.

Measured (20 s, the default model; the package's tests hold the first row's gist at 10 s):

========================================  ===========  =====  ==========  =============  =======
gait                                      speed        fell   distance    lateral drift  eq. 4.1
========================================  ===========  =====  ==========  =============  =======
``sinusoid_gait()`` (hand-designed)       0.234 m/s    no     4.44 m      -0.37 m        -81.57
the same, right pitch shifted 90°         0.053 m/s    yes    0.12 m      +0.29 m        (3.3 s)
GA best (24 x 10, ``nao_walk`` defaults)  0.236 m/s    no     4.49 m      -0.25 m        -83.21
========================================  ===========  =====  ==========  =============  =======

Against the thesis: 0.14 m/s (table 4.6, Webots), 0.13 (table 4.5, Webots), 0.04 (SimTwo).
Ours is faster than both: the hand gait's short 0.41 s cycle takes many small steps, and
MuJoCo's soft contacts with 0.8 friction hold the feet better than the SimTwo (ODE) ones the
thesis found "very limited". One 20 s walk takes about 1.3 s of wall time on one core.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from nao.controller import GaitProgram, NaoBoard
from nao.model import NaoPhysical
from nao.sim import CONTROL_PERIOD_S, NaoSim

FALL_TILT_RAD: float = math.radians(45.0)
FALL_HEIGHT_M: float = 0.20
LATERAL_SAMPLE_S: float = 1.0
"""Sampling interval of the lateral deviations d_s of eq. 4.1 [s]."""


@dataclasses.dataclass(frozen=True)
class WalkResult:
    """One walking experiment (see the module docstring).

    Attributes:
        speed_mps: mean forward speed of the walk state [m/s].
        distance_m: forward (+x) travel of the marker [m].
        lateral_drift_m: the marker's final y [m] (+ left).
        fell: whether the robot fell.
        standing_time_s: time until the fall, or ``seconds`` [s].
        seconds: the experiment's planned length [s].
        lateral_samples_m: the marker's y every ``LATERAL_SAMPLE_S`` while standing [m].
    """

    speed_mps: float
    distance_m: float
    lateral_drift_m: float
    fell: bool
    standing_time_s: float
    seconds: float
    lateral_samples_m: tuple[float, ...] = ()


def walk(gait: GaitProgram, seconds: float = 20.0, seed: int = 0, physical: NaoPhysical | None = None,
         on_tick: Callable[[NaoSim], None] | None = None) -> WalkResult:
    """Run ``gait`` (a ``TrajectoryGait``, a ``nao.cpg.CpgGait``: any ``nao.controller.GaitProgram``) on the
    board (``nao.controller.NaoBoard``) from standing for ``seconds`` of sim time (or until the fall); see the module docstring.
    ``on_tick``: called with the simulation after every control period (a recorder); it must not change it."""
    if not (math.isfinite(seconds) and 0 < seconds <= 600):
        raise ValueError(f"seconds = {seconds!r} must lie in (0, 600]")
    del seed  # deterministic: no noise in the model
    sim = NaoSim(physical)
    board = NaoBoard(gait)
    n_ticks = round(seconds / CONTROL_PERIOD_S)
    track = [sim.marker_position()[:2]]
    fell = False
    for _ in range(n_ticks):
        sim.step(board.step())
        if on_tick is not None:
            on_tick(sim)
        track.append(sim.marker_position()[:2])
        if sim.trunk_tilt_rad() > FALL_TILT_RAD or sim.trunk_position()[2] < FALL_HEIGHT_M:
            fell = True
            break
    return summarize(np.array(track), fell, gait.init_duration_s, seconds)


def summarize(track_m: ArrayLike, fell: bool, init_duration_s: float, seconds: float) -> WalkResult:
    """The measurements of a marker track: (n + 1, 2) x, y [m] at the start and after each of n periods.

    ``fell``: whether the track ends with the fall (else it lasts ``seconds``).
    """
    track = np.asarray(track_m, dtype=np.float64)
    if track.ndim != 2 or track.shape[0] < 1 or track.shape[1] != 2:
        raise ValueError(f"track_m must be (n + 1, 2) positions, got shape {track.shape}")
    rel = track - track[0]
    standing = (track.shape[0] - 1) * CONTROL_PERIOD_S
    per_sample = round(LATERAL_SAMPLE_S / CONTROL_PERIOD_S)
    samples = tuple(float(y) for y in rel[per_sample::per_sample, 1])
    distance = float(rel[-1, 0])
    walking = standing - init_duration_s
    speed = distance / walking if walking > 0 else 0.0
    return WalkResult(speed, distance, float(rel[-1, 1]), bool(fell), standing, float(seconds), samples)


def fitness(result: WalkResult) -> float:
    """Eq. 4.1: -4·t - d_f + Σ|d_s| (to be minimized; see the module docstring)."""
    return eq_4_1(result.standing_time_s, result.distance_m, result.lateral_samples_m)


def eq_4_1(standing_time_s: float, forward_distance_m: float, lateral_distances_m: ArrayLike) -> float:
    """Fitness = -4·t - d_f + Σ|d_s| (seed eq. 4.1), lower is better."""
    return float(-4.0 * standing_time_s - forward_distance_m + np.sum(np.abs(np.asarray(lateral_distances_m, dtype=float))))
