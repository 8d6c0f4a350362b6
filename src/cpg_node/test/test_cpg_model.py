"""The CPG equations: topology of seed fig. 5, the eq. 5 limit cycle as a fixed point."""

import math

import numpy as np
import pytest

from cpg_node.model import (
    COUPLING_WEIGHT,
    TOPOLOGY,
    CpgState,
    FloatCpg,
    derivatives,
    initial_state,
    setpoints,
    target_amplitudes,
)
from lab_core.gait import GaitParams
from lab_core.robot import N_JOINTS

GAITS = [
    GaitParams.straight(1.0, math.radians(40.0), 0.75, 1.0),
    GaitParams(0.5, 0.6, 0.1, -1.5, 0.2),
    GaitParams(3.0, 0.0, 0.7, 2.0, 1.5),
]


def inputs_of(oscillator: int) -> dict[int, tuple[int, int]]:
    """sender → (lag sign, cross) of the weighted inputs of ``oscillator`` (0-based)."""
    row = TOPOLOGY.weights[oscillator] > 0
    return {
        int(j): (int(s), int(c))
        for j, s, c in zip(
            TOPOLOGY.senders[oscillator][row],
            TOPOLOGY.lag_sign[oscillator][row],
            TOPOLOGY.cross[oscillator][row],
            strict=True,
        )
    }


def test_topology_is_the_double_chain_of_fig_5() -> None:
    # Seed: "oscillator number 2 receives couplings from oscillators number 1, 3, and 9" (1-based).
    assert inputs_of(1) == {0: (1, 0), 2: (-1, 0), 8: (0, 1)}
    assert inputs_of(0) == {1: (-1, 0), 7: (0, 1)}
    assert inputs_of(2 * N_JOINTS - 1) == {2 * N_JOINTS - 2: (1, 0), N_JOINTS - 1: (0, 1)}
    for i in range(2 * N_JOINTS):
        for j, (sign, cross) in inputs_of(i).items():
            assert inputs_of(j)[i] == (-sign, cross), "every connection is bidirectional with opposite lag bias"
    assert set(TOPOLOGY.weights[TOPOLOGY.weights > 0]) == {COUPLING_WEIGHT}


def locked_state(gait: GaitParams, phase0_rad: float) -> CpgState:
    """The eq. 5 state: θ_i = φ0 − (i−1)Δφ, θ_{N+i} = θ_i + π, r = R, dr/dt = 0."""
    dphi = 2.0 * math.pi * gait.phase_lag_cycles / N_JOINTS
    left = phase0_rad - dphi * np.arange(N_JOINTS)
    theta = np.mod(np.concatenate([left, left + math.pi]), 2.0 * math.pi)
    return CpgState(theta, target_amplitudes(gait), np.zeros(2 * N_JOINTS))


@pytest.mark.parametrize("gait", GAITS)
@pytest.mark.parametrize("phase0_rad", [0.0, 1.0, 4.0])
def test_eq5_state_is_a_fixed_point_of_the_dynamics(gait: GaitParams, phase0_rad: float) -> None:
    dtheta, dr, ddr = derivatives(locked_state(gait, phase0_rad), gait)
    np.testing.assert_allclose(dtheta, 2.0 * math.pi * gait.frequency_hz, atol=1e-12)
    np.testing.assert_array_equal(dr, 0.0)
    np.testing.assert_allclose(ddr, 0.0, atol=1e-10)


@pytest.mark.parametrize("gait", GAITS)
def test_setpoints_of_the_locked_state_follow_eq5(gait: GaitParams) -> None:
    phase0 = 0.7
    i = np.arange(N_JOINTS)
    alphas = gait.alphas()
    dphi = 2.0 * math.pi * gait.phase_lag_cycles / N_JOINTS
    expected = alphas * (gait.amplitude_left_rad - gait.amplitude_right_rad) + alphas * gait.amplitude_rad * np.cos(
        phase0 - i * dphi
    )
    np.testing.assert_allclose(setpoints(locked_state(gait, phase0)), expected, atol=1e-14)


def test_phase_error_grows_back_to_the_bias() -> None:
    # A perturbed link relaxes toward its bias: the locked state attracts.
    gait = GAITS[0]
    state = locked_state(gait, 0.0)
    theta = state.theta.copy()
    theta[3] += 0.3
    dtheta, _, _ = derivatives(CpgState(theta, state.r, state.dr), gait)
    assert dtheta[3] < 2.0 * math.pi * gait.frequency_hz
    assert dtheta[2] > 2.0 * math.pi * gait.frequency_hz


def test_float_cpg_starts_at_rest_and_counts_ticks() -> None:
    cpg = FloatCpg(GAITS[0])
    np.testing.assert_array_equal(cpg.setpoints_rad, 0.0)
    np.testing.assert_array_equal(cpg.state.theta, initial_state(params=GAITS[0]).theta)
    for _ in range(5):
        cpg.step()
    assert cpg.tick == 5
    cpg.reset()
    assert cpg.tick == 0 and cpg.params == GAITS[0]
    np.testing.assert_array_equal(cpg.state.r, 0.0)


@pytest.mark.parametrize("dt_s", [0.0, -0.01, 0.02, math.nan])
def test_float_cpg_rejects_periods_where_euler_overshoots(dt_s: float) -> None:
    with pytest.raises(ValueError, match="dt_s"):
        FloatCpg(GAITS[0], dt_s=dt_s)


def test_state_arrays_are_read_only() -> None:
    cpg = FloatCpg(GAITS[0])
    cpg.step()
    with pytest.raises(ValueError):
        cpg.state.r[0] = 1.0
