"""Parameter jumps apply at the next step and never make the setpoints jump.

Bound on the per-tick setpoint change, from the Euler map at a·dt = 1. With
x = r(1 + cos θ): |Δx| ≤ 2|Δr| + r|Δθ|, so for φ_i = x_i − x_{N+i}

    |Δφ_i| ≤ 2(|Δr_i| + |Δr_{N+i}|) + (r_i + r_{N+i}) |Δθ|.

Amplitude: the Euler update is v_{k+1} = (R − r_k)/4 per tick, so from a
converged state a jump ΔR moves r by at most |ΔR|/4 per tick, monotonically
(no overshoot), r ≤ max(R_before, R_after). Phase: |Δθ| ≤ dt(2πν + Σ_j w_ij);
the coupling sum only acts when Φ changes, since a jump in ν, A or α_1 keeps
every link at its bias (the sines stay 0). The bound is not vacuous: an r that
snapped to the new target breaks it (tested below), and so would a phase that
snapped to a new lag, moving the tail by up to (N−1)·2πΔΦ/N rad at once.
"""

import math

import numpy as np
import pytest

from cpg_node.fixed_point import FixedPointCpg
from cpg_node.model import COUPLING_WEIGHT, MAX_INPUTS, CpgState, FloatCpg, setpoints, target_amplitudes
from lab_core.gait import GaitParams
from lab_core.robot import CONTROL_PERIOD_S, N_JOINTS

CRAWL = GaitParams.straight(1.0, math.radians(40.0), 0.75, 1.0)
JUMPS = [
    pytest.param(CRAWL.with_changes(frequency_hz=0.5), CRAWL.with_changes(frequency_hz=2.5), id="frequency-up"),
    pytest.param(CRAWL.with_changes(frequency_hz=2.5), CRAWL.with_changes(frequency_hz=0.5), id="frequency-down"),
    pytest.param(
        GaitParams.straight(1.0, math.radians(10), 0.75, 1.0), GaitParams.straight(1.0, 1.4, 0.75, 1.0), id="A-up"
    ),
    pytest.param(
        GaitParams.straight(1.0, 1.4, 0.75, 1.0), GaitParams.straight(1.0, math.radians(10), 0.75, 1.0), id="A-down"
    ),
    pytest.param(CRAWL, CRAWL.with_changes(amplitude_left_rad=0.6, amplitude_right_rad=0.1), id="turn"),
    pytest.param(CRAWL, CRAWL.with_changes(phase_lag_cycles=-1.0), id="phi-reverse"),
    pytest.param(CRAWL.with_changes(phase_lag_cycles=0.25), CRAWL.with_changes(phase_lag_cycles=1.5), id="phi-up"),
    pytest.param(CRAWL, CRAWL.with_changes(amplitude_gain=0.2), id="alpha-down"),
    pytest.param(CRAWL.with_changes(amplitude_gain=0.2), CRAWL.with_changes(amplitude_gain=1.5), id="alpha-up"),
]
INTEGRATORS = [pytest.param(FloatCpg, id="float64"), pytest.param(FixedPointCpg, id="fixed")]
SETTLE_TICKS = 2000
AFTER_TICKS = 500


def per_tick_bound_rad(before: GaitParams, after: GaitParams) -> np.ndarray:
    """Largest per-tick change of each joint's setpoint the dynamics allow across the jump [rad]."""
    r_max = np.maximum(target_amplitudes(before), target_amplitudes(after))
    dr_max = np.abs(target_amplitudes(after) - target_amplitudes(before)) / 4.0
    coupling = MAX_INPUTS * COUPLING_WEIGHT if after.phase_lag_cycles != before.phase_lag_cycles else 0.0
    dtheta_max = CONTROL_PERIOD_S * (2.0 * math.pi * max(before.frequency_hz, after.frequency_hz) + coupling)
    n = N_JOINTS
    return 2.0 * (dr_max[:n] + dr_max[n:]) + (r_max[:n] + r_max[n:]) * dtheta_max


def converged(integrator: type, gait: GaitParams) -> FloatCpg | FixedPointCpg:
    cpg = integrator(gait)
    for _ in range(SETTLE_TICKS):
        cpg.step()
    return cpg


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize(("before", "after"), JUMPS)
def test_setpoints_change_no_faster_than_the_dynamics_allow(
    integrator: type, before: GaitParams, after: GaitParams
) -> None:
    cpg = converged(integrator, before)
    trace = [cpg.setpoints_rad]
    cpg.set_params(after)
    for _ in range(AFTER_TICKS):
        cpg.step()
        trace.append(cpg.setpoints_rad)
    change = np.abs(np.diff(np.array(trace), axis=0)).max(axis=0)
    # 1 µrad covers the fixed-point rounding on top of the exact bound.
    assert np.all(change <= per_tick_bound_rad(before, after) + 1e-6), change / per_tick_bound_rad(before, after)


@pytest.mark.parametrize(("before", "after"), JUMPS[2:5])
def test_bound_rejects_an_amplitude_that_snaps(before: GaitParams, after: GaitParams) -> None:
    state = converged(FloatCpg, before).state
    snapped = setpoints(CpgState(state.theta.copy(), target_amplitudes(after), state.dr.copy()))
    assert np.any(np.abs(snapped - setpoints(state)) > per_tick_bound_rad(before, after))


@pytest.mark.parametrize(("before", "after"), JUMPS[2:5] + JUMPS[7:])
def test_amplitudes_move_c1_and_monotonically_to_the_new_targets(before: GaitParams, after: GaitParams) -> None:
    jumped, kept = converged(FloatCpg, before), converged(FloatCpg, before)
    jumped.set_params(after)
    jumped.step()
    kept.step()
    # r is C1: the step after the change still moves r with the old velocity.
    np.testing.assert_array_equal(jumped.state.r, kept.state.r)
    low = np.minimum(target_amplitudes(before), target_amplitudes(after))
    high = np.maximum(target_amplitudes(before), target_amplitudes(after))
    previous = jumped.state.r
    for _ in range(AFTER_TICKS):
        jumped.step()
        r = jumped.state.r
        assert np.all((r >= low - 1e-12) & (r <= high + 1e-12)), "no overshoot"
        assert np.all(np.abs(r - previous) <= (high - low) / 4.0 + 1e-12)
        previous = r
    np.testing.assert_allclose(jumped.state.r, target_amplitudes(after), atol=1e-12)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_frequency_change_applies_at_the_next_step(integrator: type) -> None:
    cpg = converged(integrator, CRAWL)
    before = cpg.state.to_float().theta if integrator is FixedPointCpg else cpg.state.theta
    cpg.set_params(CRAWL.with_changes(frequency_hz=2.0))
    cpg.step()
    after = cpg.state.to_float().theta if integrator is FixedPointCpg else cpg.state.theta
    advance = np.mod(after - before, 2.0 * math.pi)
    np.testing.assert_allclose(advance, 2.0 * math.pi * 2.0 * CONTROL_PERIOD_S, atol=1e-6)
