"""CPG setpoints under gait switches: the jump schedule and what the figures measure in it.

Seed 000 (sec. II, fig. 6) argues for a CPG over a time-indexed sine because the CPG's
setpoints stay smooth when the gait changes online. The analysis here runs any CPG with
the MCU's contract (``set_params``, ``step``, ``setpoints_rad``: :class:`cpg_node.model.FloatCpg`,
:class:`cpg_node.oscillators.OscillatorCpg`, ...) under :data:`JUMP_SCHEDULE` and measures

- the rise of the per-tick setpoint change at each switch (:func:`switch_excess`), with a
  time-indexed sine switched at once (:class:`TimeIndexedSine`) as the yardstick;
- whether the wave regains its amplitude before the next switch (:func:`segment_amplitude_ratios`);
- the phase lag Φ of the locked wave (:func:`measured_phase_lag`).

The MCU never runs this: it is the study's (``amphibot oscillators``, the fixed-point
comparison of :mod:`amphibot.studies.fixed_point_error`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from lab_core.gait import OPERATOR_GAIT, GaitParams
from lab_core.robot import CONTROL_PERIOD_S, N_JOINTS

_BASE = OPERATOR_GAIT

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
"""Gaits applied in turn, one every ``JUMP_INTERVAL_S``, cycling: jumps in ν, A_L/A_R, Φ and α_1,
starting at the operator's gait (``lab_core.gait.OPERATOR_GAIT``).

No jump moves the neighbour lag Φ/N by more than 0.3 cycle. A jump of half a cycle per
link (e.g. Φ 1.5 → −2.0) starts every link at the unstable equilibrium of its sine
coupling, where the last bit decides which way the phases slip: two float64 runs that
differ by a rounding then part for seconds until the slow chain mode joins them again.
That would measure the dynamics' sensitivity, not the number format.
"""

JUMP_INTERVAL_S: float = 5.0
"""Sim time each gait of :data:`JUMP_SCHEDULE` runs [s]."""


def measured_phase_lag(setpoints: np.ndarray, frequency_hz: float, dt_s: float = CONTROL_PERIOD_S) -> float:
    """Φ [cycles] of a travelling wave in setpoint rows (T, N): N/(N−1) × the head-to-tail phase
    difference of the joints' Fourier components at ``frequency_hz``, unwrapped joint by joint
    (so |Φ| per link must stay below half a cycle). T·dt_s should span whole cycles."""
    t = dt_s * np.arange(setpoints.shape[0])
    phases = np.unwrap(np.angle((setpoints * np.exp(-2j * math.pi * frequency_hz * t)[:, None]).sum(axis=0)))
    n = setpoints.shape[1]
    return float(-(phases[-1] - phases[0]) / (2.0 * math.pi) * n / (n - 1))


def schedule_setpoints(cpg, schedule: Sequence[GaitParams], interval_s: float, duration_s: float) -> np.ndarray:
    """Setpoints [rad] of any CPG with the contract (``set_params``, ``step``, ``setpoints_rad``)
    under a jump schedule, shape (ticks + 1, N): row 0 the state before the first step, row k
    after tick k. Gait m of ``schedule`` (cycling) applies from tick m·interval_s/10 ms on, at
    the start of that tick, as the MCU's inbox does."""
    per_gait = round(interval_s / CONTROL_PERIOD_S)
    ticks = round(duration_s / CONTROL_PERIOD_S)
    rows = [np.array(cpg.setpoints_rad, dtype=float)]
    for tick in range(ticks):
        if tick % per_gait == 0:
            cpg.set_params(schedule[(tick // per_gait) % len(schedule)])
        cpg.step()
        rows.append(np.array(cpg.setpoints_rad, dtype=float))
    return np.array(rows)


def setpoint_steps(cpg, schedule: Sequence[GaitParams], interval_s: float, duration_s: float) -> np.ndarray:
    """|φ(k) − φ(k−1)| [rad] per tick and joint, shape (ticks, N), under a jump schedule
    (see :func:`schedule_setpoints`)."""
    return np.abs(np.diff(schedule_setpoints(cpg, schedule, interval_s, duration_s), axis=0))


def switch_excess(steps: np.ndarray, ticks_per_gait: int, window_ticks: int = 100) -> np.ndarray:
    """How much a gait switch raises the per-tick setpoint change [rad], one value per switch.

    ``steps`` from :func:`setpoint_steps` (largest over the joints per tick). For the switch
    into segment k: max over its first ``window_ticks`` ticks minus the larger of the steady
    maxima (last ``window_ticks`` ticks) of segments k − 1 and k: ≤ 0 when the switch moves
    the joints no faster than either gait does by itself, the size of the step where a
    generator jumps (a time-indexed sine whose parameters are switched). Segments must be
    longer than 2 × ``window_ticks``.
    """
    per_tick = steps.max(axis=1) if steps.ndim == 2 else steps
    n_segments = per_tick.size // ticks_per_gait
    segments = per_tick[: n_segments * ticks_per_gait].reshape(n_segments, ticks_per_gait)
    steady = segments[:, -window_ticks:].max(axis=1)
    transient = segments[1:, :window_ticks].max(axis=1)
    return transient - np.maximum(steady[:-1], steady[1:])


class TimeIndexedSine:
    """The sine-based generator seed 000 argues against (sec. II), with the CPG contract: seed eq. 5
    evaluated at the tick's time, φ_i = α_i (A_L − A_R) + α_i (A_L + A_R) cos(2πν t − (i−1)Δφ),
    its parameters switched at once. Its setpoints jump at a gait change (a yardstick for
    :func:`switch_excess`)."""

    def __init__(self, params: GaitParams, dt_s: float = CONTROL_PERIOD_S) -> None:
        self._params, self._dt_s, self._tick = params, dt_s, 0

    @property
    def params(self) -> GaitParams:
        return self._params

    def set_params(self, params: GaitParams) -> None:
        self._params = params

    def step(self) -> None:
        self._tick += 1

    @property
    def setpoints_rad(self) -> np.ndarray:
        p = self._params
        alphas = p.alphas(N_JOINTS)
        dphi = 2.0 * math.pi * p.phase_lag_cycles / N_JOINTS
        theta = 2.0 * math.pi * p.frequency_hz * self._tick * self._dt_s - dphi * np.arange(N_JOINTS)
        return alphas * (p.amplitude_left_rad - p.amplitude_right_rad) + alphas * p.amplitude_rad * np.cos(theta)


def segment_amplitude_ratios(rows: np.ndarray, schedule: Sequence[GaitParams], ticks_per_gait: int) -> np.ndarray:
    """The tail joint's half-range at the end of each schedule segment / that gait's A, one value per segment.

    ``rows`` (ticks, N) of setpoints, segment k under gait k of ``schedule`` (cycling); the
    half-range is taken over the segment's last cycle (at least its last second). 1 where the
    wave has reached its amplitude again before the next switch.
    """
    ratios = []
    for k in range(rows.shape[0] // ticks_per_gait):
        gait = schedule[k % len(schedule)]
        span = min(ticks_per_gait, max(100, round(1.0 / (gait.frequency_hz * CONTROL_PERIOD_S))))
        tail = rows[(k + 1) * ticks_per_gait - span: (k + 1) * ticks_per_gait, -1]
        ratios.append((tail.max() - tail.min()) / 2.0 / gait.amplitude_rad if gait.amplitude_rad > 0 else 1.0)
    return np.array(ratios)
