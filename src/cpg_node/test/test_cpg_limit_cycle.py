"""Both integrators converge to the closed-form limit cycle of seed eq. 5.

φ_i(t) = α_i (A_L − A_R) + α_i (A_L + A_R) cos(2πνt − (i−1)Δφ + φ0), Δφ = 2πΦ/N.
Frequency from zero crossings, and amplitude, offset and phase from a least-squares
fit at ν, are each compared with the formula, then the whole trace.
"""

import functools
import math

import numpy as np
import pytest

from cpg_node.fixed_point import FixedPointCpg
from cpg_node.model import FloatCpg
from lab_core.gait import GaitParams
from lab_core.robot import CONTROL_PERIOD_S, N_JOINTS

SETTLE_S = 30.0
"""The slowest phase mode of the ladder decays at ≈ 0.8 /s: e^-24 after 30 s."""
RECORD_S = 8.0

GAITS = [
    pytest.param(GaitParams.straight(1.0, math.radians(40.0), 0.75, 1.0), id="crawl"),
    pytest.param(GaitParams.straight(0.5, math.radians(30.0), -0.5, 0.2), id="reverse-alpha0.2"),
    pytest.param(GaitParams(1.5, 0.45, 0.15, 1.25, 0.6), id="turn-left"),
    pytest.param(GaitParams(0.8, 0.10, 0.50, -2.0, 1.5), id="turn-right-reverse"),
    pytest.param(GaitParams.straight(3.0, math.radians(60.0), 2.0, 0.2), id="fast-swim"),
]
INTEGRATORS = [pytest.param(FloatCpg, id="float64"), pytest.param(FixedPointCpg, id="fixed")]

# Euler's limit cycle is exactly eq. 5, so the float residual is what is left of the
# transient (measured 4e-10 rad); the fixed-point one adds the sine table's
# interpolation error of 2.9e-7 times the amplitude (measured 4e-7 rad).
TRACE_TOLERANCE_RAD = {FloatCpg: 1e-8, FixedPointCpg: 1e-6}


@functools.cache
def converged_trace(integrator: type, gait: GaitParams) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], setpoints [rad] of shape (ticks, N)) recorded after SETTLE_S."""
    cpg = integrator(gait)
    for _ in range(round(SETTLE_S / CONTROL_PERIOD_S)):
        cpg.step()
    rows = []
    for _ in range(round(RECORD_S / CONTROL_PERIOD_S)):
        cpg.step()
        rows.append(cpg.setpoints_rad)
    return np.arange(len(rows)) * CONTROL_PERIOD_S, np.array(rows)


def fit(gait: GaitParams, t: np.ndarray, trace: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per joint (offset c, amplitude m, phase β) of c + m·cos(2πνt − β), least squares."""
    omega = 2.0 * math.pi * gait.frequency_hz
    basis = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    (c, a, b), *_ = np.linalg.lstsq(basis, trace, rcond=None)
    return c, np.hypot(a, b), np.arctan2(b, a)


def expected_offset(gait: GaitParams) -> np.ndarray:
    return gait.alphas() * (gait.amplitude_left_rad - gait.amplitude_right_rad)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("gait", GAITS)
def test_period_from_zero_crossings_is_one_over_nu(integrator: type, gait: GaitParams) -> None:
    t, trace = converged_trace(integrator, gait)
    for joint in range(N_JOINTS):
        centred = trace[:, joint] - expected_offset(gait)[joint]
        up = np.flatnonzero((centred[:-1] < 0.0) & (centred[1:] >= 0.0))
        crossings = t[up] + CONTROL_PERIOD_S * centred[up] / (centred[up] - centred[up + 1])
        assert len(crossings) >= 3
        np.testing.assert_allclose(np.diff(crossings), 1.0 / gait.frequency_hz, rtol=1e-4)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("gait", GAITS)
def test_amplitude_is_alpha_times_sum_of_sides(integrator: type, gait: GaitParams) -> None:
    _, amplitude, _ = fit(gait, *converged_trace(integrator, gait))
    np.testing.assert_allclose(amplitude, gait.alphas() * gait.amplitude_rad, atol=1e-6)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("gait", GAITS)
def test_offset_is_alpha_times_side_difference(integrator: type, gait: GaitParams) -> None:
    offset, _, _ = fit(gait, *converged_trace(integrator, gait))
    np.testing.assert_allclose(offset, expected_offset(gait), atol=1e-6)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("gait", GAITS)
def test_each_joint_lags_the_one_ahead_by_phi_over_n(integrator: type, gait: GaitParams) -> None:
    _, _, phase = fit(gait, *converged_trace(integrator, gait))
    # β_{i+1} − β_i is how far joint i+1 lags joint i; positive Φ: head-to-tail wave.
    lag_cycles = (np.diff(phase) / (2.0 * math.pi) + 0.5) % 1.0 - 0.5
    np.testing.assert_allclose(lag_cycles, gait.phase_lag_cycles / N_JOINTS, atol=1e-6)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("gait", GAITS)
def test_whole_trace_matches_eq5(integrator: type, gait: GaitParams) -> None:
    t, trace = converged_trace(integrator, gait)
    _, _, phase = fit(gait, t, trace)
    dphi = 2.0 * math.pi * gait.phase_lag_cycles / N_JOINTS
    argument = 2.0 * math.pi * gait.frequency_hz * t[:, None] - np.arange(N_JOINTS) * dphi - phase[0]
    expected = expected_offset(gait) + gait.alphas() * gait.amplitude_rad * np.cos(argument)
    assert np.abs(trace - expected).max() < TRACE_TOLERANCE_RAD[integrator]
