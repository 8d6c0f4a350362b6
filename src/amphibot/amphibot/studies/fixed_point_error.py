"""The MCU's fixed-point integrator against the float64 reference, under the jump schedule.

Both integrate seed 000's equations (:mod:`cpg_node.model`, :mod:`cpg_node.fixed_point`);
the difference of their setpoints over :data:`~amphibot.studies.switching.JUMP_SCHEDULE`
is what the number format costs (``amphibot bench``'s ``fixed_point_max_error_deg``).
"""

from __future__ import annotations

import math

import numpy as np

from amphibot.studies.switching import JUMP_INTERVAL_S, JUMP_SCHEDULE, schedule_setpoints
from cpg_node.fixed_point import FixedPointCpg
from cpg_node.model import FloatCpg
from lab_core.gait import GaitParams


def setpoint_difference_rad(
    duration_s: float = 60.0,
    schedule: tuple[GaitParams, ...] = JUMP_SCHEDULE,
    interval_s: float = JUMP_INTERVAL_S,
) -> np.ndarray:
    """|fixed − float| setpoint difference [rad] per tick and joint, shape (ticks, N).

    Both integrators start from the same state and receive the same gait at the
    same ticks: gait k of ``schedule`` (cycling) from tick k·interval_s/10 ms on
    (:func:`~amphibot.studies.switching.schedule_setpoints`); row k is after tick k + 1.
    """
    fixed = schedule_setpoints(FixedPointCpg(schedule[0]), schedule, interval_s, duration_s)
    reference = schedule_setpoints(FloatCpg(schedule[0]), schedule, interval_s, duration_s)
    return np.abs(fixed[1:] - reference[1:])


def fixed_point_max_error_deg(duration_s: float = 60.0) -> float:
    """Max |fixed − float| joint setpoint difference [deg] over ``duration_s`` of :data:`JUMP_SCHEDULE`."""
    return math.degrees(float(setpoint_difference_rad(duration_s).max()))
