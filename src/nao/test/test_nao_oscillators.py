"""Table 4.4's hip networks and the chain CPG: counts, eq. 4.2, the start delay, the step-wise stages, the board."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nao.controller import NaoBoard
from nao.cpg import CHAIN_SIGNALS, CpgGait, extend, network, oscillator_indices
from nao.gait import load_gait, sinusoid_gait
from nao.model import JOINT_INDEX
from nao.oscillators import (
    COMPARE_CYCLES,
    MODELS,
    SETTLE_CYCLES,
    aligned_eq_4_2,
    eq_4_2,
    references,
    simulate,
    walk_start_tick,
)
from nao.sim import CONTROL_PERIOD_S


def test_the_networks_have_table_4_4s_parameter_counts():
    counts = {name: m.n_parameters for name, m in MODELS.items()}
    assert counts == {"van_der_pol": 28, "rayleigh": 28, "duffing": 44, "matsuoka": 76}
    for m in MODELS.values():
        low, high = m.bounds()
        assert low.shape == high.shape == (m.n_parameters,) and np.all(low < high)


def test_the_references_are_the_gaits_setpoints_normalized_to_plus_minus_one():
    gait = sinusoid_gait()
    refs = references(gait)
    n = round(COMPARE_CYCLES * gait.period_s / CONTROL_PERIOD_S)
    assert refs.values_rad.shape == (4, n)
    assert refs.settle_ticks == round(SETTLE_CYCLES * gait.period_s / CONTROL_PERIOD_S)
    norm = refs.normalized
    np.testing.assert_allclose(norm.max(axis=1), 1.0)
    np.testing.assert_allclose(norm.min(axis=1), -1.0)
    from nao.gait import setpoints_rad

    first = walk_start_tick(gait.init_duration_s)
    assert first * CONTROL_PERIOD_S >= gait.init_duration_s > (first - 1) * CONTROL_PERIOD_S
    k = 7
    expected = setpoints_rad(gait, (first + k) * CONTROL_PERIOD_S)[JOINT_INDEX["right_hip_pitch"]]
    assert refs.values_rad[2, k] == expected


def test_eq_4_2_is_the_root_of_the_summed_squares_and_infinite_for_a_diverged_run():
    target = np.array([[0.0, 1.0, -1.0], [0.5, 0.5, 0.5]])  # 2 signals x 3 points
    out = np.zeros((2, 3, 2))
    out[1] = target.T + np.array([[0.1, 0.0], [0.0, 0.2], [0.0, 0.0]])
    out[1, 2, 1] = np.nan
    value = eq_4_2(out, target)
    assert value[0] == pytest.approx(np.sqrt(0 + 1 + 1 + 3 * 0.25))
    assert value[1] == np.inf
    out[1, 2, 1] = 0.5
    assert eq_4_2(out, target)[1] == pytest.approx(np.sqrt(0.01 + 0.04))


def test_the_aligned_fit_finds_the_start_delay_of_a_delayed_copy():
    rng = np.random.default_rng(1)
    target = rng.normal(size=(4, 30))
    out = rng.normal(size=(1, 40, 4))
    out[0, 6:36] = target.T
    value, delay = aligned_eq_4_2(out, target, 10)
    assert delay[0] == 6 and value[0] == pytest.approx(0.0, abs=1e-12)


def test_an_oscillator_added_to_the_chain_leaves_the_earlier_ones_outputs_to_rounding():
    # (numpy's matrix products sum a longer row of zeros in another order: equal to 1e-12, not to the bit)
    refs = references(sinusoid_gait(), CHAIN_SIGNALS)
    rng = np.random.default_rng(3)
    fitted = np.zeros(0)
    previous_out = None
    for osc in range(len(CHAIN_SIGNALS)):
        idx = oscillator_indices(osc)
        low, high = network(osc + 1).bounds()
        genes = low[idx] + rng.random(idx.size) * (high[idx] - low[idx])
        full = extend(fitted, osc, genes)
        np.testing.assert_array_equal(full[0, idx], genes)
        out, _ = simulate(network(osc + 1), full, 60, refs.tick_tau)
        if previous_out is not None:
            n_prev = previous_out.shape[2]
            np.testing.assert_allclose(out[:, :, :n_prev], previous_out, rtol=0, atol=1e-12)
        previous_out, fitted = out, full[0]
    assert fitted.size == network().n_parameters


def _random_cpg(seed: int = 5, delay: int = 9) -> tuple[CpgGait, object]:
    gait = sinusoid_gait()
    refs = references(gait, CHAIN_SIGNALS)
    low, high = network().bounds()
    params = low + np.random.default_rng(seed).random(low.size) * (high - low)
    cpg = CpgGait(tuple(params), tuple(refs.mid_rad), tuple(refs.half_rad), gait.period_s, gait.init_duration_s,
                  gait.start_pose_rad, refs.settle_ticks, delay)
    return cpg, refs


def test_the_board_sends_the_fitted_outputs_at_the_fitted_delay_and_the_init_pose_before():
    cpg, refs = _random_cpg()
    board = NaoBoard(cpg)
    first = walk_start_tick(cpg.init_duration_s)
    sent = np.array([board.step() for _ in range(first + 40)])
    out, _ = simulate(network(), np.asarray(cpg.params)[None], cpg.settle_ticks + cpg.delay_ticks + 40, refs.tick_tau)
    idx = [JOINT_INDEX[n] for n in CHAIN_SIGNALS]
    expected = refs.mid_rad + refs.half_rad * out[0, cpg.settle_ticks + cpg.delay_ticks:]
    np.testing.assert_allclose(sent[first:, idx], expected, rtol=0, atol=1e-12)
    # init: from standing straight towards the start pose, both legs alike
    half = first // 2
    assert sent[half, JOINT_INDEX["left_knee_pitch"]] == pytest.approx(
        half * CONTROL_PERIOD_S / cpg.init_duration_s * cpg.start_pose_rad[2])
    assert sent[half, JOINT_INDEX["left_knee_pitch"]] == sent[half, JOINT_INDEX["right_knee_pitch"]]


def test_a_cpg_gait_file_round_trips_and_a_broken_one_is_refused(tmp_path):
    cpg, _ = _random_cpg()
    path = tmp_path / "cpg_gait.json"
    path.write_text(json.dumps(cpg.to_json()))
    assert load_gait(str(path)) == cpg
    bad = cpg.to_json()
    del bad["params"]
    path.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match="matsuoka_cpg.*params"):
        load_gait(str(path))


def _steady_amplitude(model, params, cycles: int = 80, tick_tau: float = 0.01) -> np.ndarray:
    out, _ = simulate(model, np.asarray(params)[None], round(cycles / tick_tau), tick_tau)
    last = out[0, -round(5 / tick_tau):]
    return (last.max(axis=0) - last.min(axis=0)) / 2.0


def _vector(model, **blocks) -> np.ndarray:
    return np.concatenate([np.broadcast_to(np.asarray(blocks[p.name], float), (p.size,)) for p in model.layout])


def test_appendix_b_van_der_pol_and_rayleigh_with_k_identity_have_their_closed_form_amplitudes():
    eye = np.eye(4).ravel()
    # weakly nonlinear: Van der Pol's x swings 2p, Rayleigh's v swings 2p/sqrt(3), so x = that / w
    vdp = _vector(MODELS["van_der_pol"], a=1.0, p=0.4, w=2 * np.pi, k=eye)
    np.testing.assert_allclose(_steady_amplitude(MODELS["van_der_pol"], vdp), 0.8, rtol=0.02)
    ray = _vector(MODELS["rayleigh"], a=0.05, p=3.0, w=2 * np.pi, k=eye)
    np.testing.assert_allclose(_steady_amplitude(MODELS["rayleigh"], ray), 2 * 3.0 / np.sqrt(3) / (2 * np.pi), rtol=0.02)


def test_a_linear_duffing_network_has_the_forced_oscillators_closed_form_amplitude():
    p, q, s, w = 2.0, 30.0, 10.0, 2 * np.pi
    vec = _vector(MODELS["duffing"], p=p, q=q, b=0.0, r=0.0, s=s, w=w, psi=0.0, k=0.0)
    expected = s / np.hypot(q - w ** 2, p * w)
    np.testing.assert_allclose(_steady_amplitude(MODELS["duffing"], vec), expected, rtol=0.01)


def test_the_matsuoka_example_time_scaled_to_a_cycle_has_a_period_of_one_cycle():
    from nao.oscillators import MatsuokaNetwork, matsuoka_example

    net = MatsuokaNetwork(1)
    out, _ = simulate(net, matsuoka_example(net)[None], 4000, 0.005)
    y = out[0, 2000:, 0]
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    assert np.mean(np.diff(up)) * 0.005 == pytest.approx(1.0, rel=0.01)
    assert (y.max() - y.min()) / 2 == pytest.approx(1.0, rel=0.02)  # its gain scales the swing to +-1
