"""Fixed-point MCU integrator against the float64 reference, with parameter jumps."""

from __future__ import annotations

import math

import numpy as np

from cpg_node.fixed_point import FixedPointCpg
from cpg_node.model import FloatCpg
from lab_core.gait import GaitParams
from lab_core.robot import CONTROL_PERIOD_S

_BASE = GaitParams.straight(1.0, math.radians(40.0), 0.75, 1.0)

JUMP_SCHEDULE: tuple[GaitParams, ...] = (
    _BASE,
    _BASE.with_changes(frequency_hz=2.0),
    _BASE.with_changes(amplitude_left_rad=0.55, amplitude_right_rad=0.15),
    _BASE.with_changes(phase_lag_cycles=-1.0),
    GaitParams.straight(1.0, math.radians(40.0), -2.0, 0.2),
    GaitParams.straight(0.4, math.radians(60.0), -0.5, 0.5),
    GaitParams.straight(3.0, math.radians(20.0), 1.5, 1.5),
    GaitParams(1.2, 0.70, 0.0, 1.0, 0.0),
)
"""Gaits applied in turn, one every ``JUMP_INTERVAL_S``, cycling: jumps in ν, A_L/A_R, Φ and α_1.

No jump moves the neighbour lag Φ/N by more than 0.3 cycle. A jump of half a
cycle per link (e.g. Φ 1.5 → −2.0) starts every link at the unstable
equilibrium of its sine coupling, where the last bit decides which way the
phases slip: two float64 runs, one with a phase moved by 1e-9 rad, then part by
45° for seconds until the slow chain mode (rate ≈ 0.8 /s) joins them again. That
measures the dynamics' sensitivity, not the number format.
"""

JUMP_INTERVAL_S: float = 5.0


def setpoint_difference_rad(
    duration_s: float = 60.0,
    schedule: tuple[GaitParams, ...] = JUMP_SCHEDULE,
    interval_s: float = JUMP_INTERVAL_S,
) -> np.ndarray:
    """|fixed − float| setpoint difference [rad] per tick and joint, shape (ticks, N).

    Both integrators start from the same state and receive the same gait at the
    same ticks: gait k of ``schedule`` (cycling) from tick k·interval_s/10 ms on.
    """
    ticks_per_gait = round(interval_s / CONTROL_PERIOD_S)
    ticks = round(duration_s / CONTROL_PERIOD_S)
    reference = FloatCpg(schedule[0])
    mcu = FixedPointCpg(schedule[0])
    difference = np.empty((ticks, reference.setpoints_rad.size))
    for tick in range(ticks):
        if tick % ticks_per_gait == 0:
            gait = schedule[(tick // ticks_per_gait) % len(schedule)]
            reference.set_params(gait)
            mcu.set_params(gait)
        reference.step()
        mcu.step()
        difference[tick] = np.abs(mcu.setpoints_rad - reference.setpoints_rad)
    return difference


def fixed_point_max_error_deg(duration_s: float = 60.0) -> float:
    """Max |fixed − float| joint setpoint difference [deg] over ``duration_s`` of :data:`JUMP_SCHEDULE`."""
    return math.degrees(float(setpoint_difference_rad(duration_s).max()))
