"""Seed 001's oscillator models in the head MCU: limit-cycle oracles, Euler vs the float64 reference,
the gait mapping (amplitude, turning), HeadMcu and the ``oscillator`` setting.

The locked phase lag and the smoothness of gait switches are measured by the study's analysis
(``amphibot.studies.switching``), so their tests are in tests/test_switching.py.

Oracles (in fit time τ, 1 Hz gait, so τ = s):

- Van der Pol, ẍ + a(x² − p²)ẋ + w²x = 0: for small ε = a p²/w the limit cycle is
  x ≈ 2p cos(wτ) (averaging: ṙ = (a/2) r (p² − r²/4)), amplitude 2 at p = 1.
- Rayleigh, ẍ + a(ẋ² − p²)ẋ + w²x = 0: differentiating, u = √3 ẋ obeys Van der Pol
  ü + a(u² − p²)u̇ + w²u = 0, so the velocity amplitude is 2p/√3 and x's is 2p/(√3 w).
- Duffing, ẍ + pẋ + qx + rx³ = s cos ωτ: for r = 0 the steady response is exactly
  X = s/√((q − ω²)² + (pω)²); for r > 0 harmonic balance (first harmonic) gives
  [(q − ω² + ¾ r X²)² + (pω)²] X² = s².
- Matsuoka, the thesis' fig. 2.4 example (Tr = 1, Ta = 12, b = 2.5, a12 = a21 = 1.5,
  s = 5): it oscillates (a = 1.5 lies in Matsuoka's range 1 + Tr/Ta < a < 1 + b), with
  y1 − y2 peaking at ±2.567 every 17.58 s (``MATSUOKA_EXAMPLE_PERIOD_S``).

The chain's rotated coupling vanishes on a sinusoidal travelling wave, so the coupled
chain keeps these single-oscillator cycles (the coupling is on in every test).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cpg_node.fixed_point import FixedPointCpg
from cpg_node.mcu import HeadMcu
from cpg_node.oscillators import (
    MATSUOKA_EXAMPLE_PERIOD_S,
    MODELS,
    OMEGA0,
    OSCILLATOR_NAMES,
    OscillatorConfig,
    OscillatorCpg,
    euler_setpoints,
    initial_batch,
    reference_setpoints,
    reference_trajectory,
    validate_oscillator,
)
from lab_core.gait import GaitParams
from lab_core.robot import N_JOINTS

GAIT = GaitParams.straight(1.0, math.radians(33.4), 0.75, 0.88)
NAMES = list(MODELS)


def _with(model: str, **changes: float) -> OscillatorConfig:
    values = OscillatorConfig.default(model).as_dict()
    values.update(changes)
    return OscillatorConfig.from_dict(model, values)


def _start(config: OscillatorConfig, gait: GaitParams = GAIT, **override: np.ndarray):
    model = config.spec
    state = initial_batch(model, model.prepare(np.array([config.values])), gait, converged=True)
    for name, value in override.items():
        setattr(state, name, np.asarray(value, dtype=float)[None].copy())
    return state


def _crossings(signal: np.ndarray, dt: float) -> np.ndarray:
    """Upward zero crossings [s], linearly interpolated."""
    k = np.where((signal[:-1] < 0) & (signal[1:] >= 0))[0]
    return dt * (k - signal[k] / (signal[k + 1] - signal[k]))


# --- the oscillator setting -----------------------------------------------------------------


def test_validate_oscillator_accepts_the_models_and_rejects_others_naming_the_allowed_values() -> None:
    for name in OSCILLATOR_NAMES:
        assert validate_oscillator(name) == name
    for bad in ("hopf", "Phase", "", None, 3):
        with pytest.raises(ValueError, match="allowed: phase, van_der_pol, rayleigh, duffing, matsuoka"):
            validate_oscillator(bad)
    with pytest.raises(ValueError, match="oscillator = 'hopf'"):
        HeadMcu(GAIT, oscillator="hopf")


def test_config_validates_its_values() -> None:
    with pytest.raises(ValueError, match="values for the parameters"):
        OscillatorConfig("van_der_pol", (1.0, 2.0))
    with pytest.raises(ValueError, match="p = -1.0 must be finite and > 0"):
        _with("van_der_pol", p=-1.0)
    with pytest.raises(ValueError, match="missing"):
        OscillatorConfig.from_dict("duffing", {"p": 1.0})
    for name in NAMES:
        config = OscillatorConfig.default(name)
        assert OscillatorConfig.from_dict(name, config.as_dict()) == config


# --- limit cycles -------------------------------------------------------------------------------


def test_van_der_pol_amplitude_is_2p_for_small_damping() -> None:
    # ε = a p²/w = 0.08; from half the amplitude, 30 s = 7.5 e-foldings of the growth rate a p²/2
    config = _with("van_der_pol", a=0.5)
    phase0 = np.concatenate([-2 * np.pi * 0.75 / 7 * np.arange(7)] * 2) + np.repeat([0.0, np.pi], 7)
    state = _start(config, x=np.cos(phase0), v=-OMEGA0 * np.sin(phase0))
    run = reference_trajectory(config, GAIT, state, 3000, rtol=1e-8, atol=1e-10)
    late = run.x[-200:]
    np.testing.assert_allclose(late.max(axis=0), 2.0, rtol=5e-3)
    np.testing.assert_allclose(-late.min(axis=0), 2.0, rtol=5e-3)


def test_rayleigh_velocity_amplitude_is_2p_over_root3() -> None:
    config = _with("rayleigh", a=0.5, p=0.8)
    run = reference_trajectory(config, GAIT, _start(config), 2000, rtol=1e-8, atol=1e-10)
    late_v, late_x = run.v[-200:], run.x[-200:]
    np.testing.assert_allclose(np.abs(late_v).max(axis=0), 2 * 0.8 / math.sqrt(3), rtol=5e-3)
    np.testing.assert_allclose(np.abs(late_x).max(axis=0), 2 * 0.8 / (math.sqrt(3) * OMEGA0), rtol=5e-3)


@pytest.mark.parametrize("r", [0.0, 10.0])
def test_duffing_response_amplitude_matches_harmonic_balance(r: float) -> None:
    p, q, s = 4.0, 80.0, 48.0
    config = _with("duffing", p=p, q=q, r=r, s=s, beta=0.0)
    run = reference_trajectory(config, GAIT, _start(config), 400, rtol=1e-10, atol=1e-12)
    window = run.x[-200:]  # two forcing periods after 2 s (decay rate p/2 = 2 /s)
    t = 0.01 * np.arange(1, 201)
    first_harmonic = 2 * np.abs((window * np.exp(-1j * OMEGA0 * t)[:, None]).mean(axis=0))
    detune, damping = q - OMEGA0**2, p * OMEGA0
    amplitude = s / math.hypot(detune, damping)
    for _ in range(100):  # fixed point of X = s / √((q − ω² + ¾ r X²)² + (pω)²)
        amplitude = s / math.hypot(detune + 0.75 * r * amplitude**2, damping)
    np.testing.assert_allclose(first_harmonic, amplitude, rtol=1e-5 if r == 0 else 1e-2)


def test_matsuoka_thesis_example_oscillates_with_its_period() -> None:
    # the example in seconds: c = 1 at 1 Hz, so τ = s; κ ≈ 0 leaves seven independent pairs
    config = OscillatorConfig("matsuoka", (1.0, 12.0, 2.5, 1.5, 5.0, 1e-9, 1.0))
    run = reference_trajectory(config, GAIT, _start(config), 12_000, rtol=1e-9, atol=1e-11)
    y = np.maximum(run.x, 0.0)
    output = y[-4000:, 0] - y[-4000:, N_JOINTS]
    np.testing.assert_allclose([output.max(), -output.min()], 2.567, rtol=1e-3)
    periods = np.diff(_crossings(output, 0.01))
    np.testing.assert_allclose(periods, MATSUOKA_EXAMPLE_PERIOD_S, rtol=1e-4)


def test_matsuoka_default_is_the_example_at_one_hertz() -> None:
    config = OscillatorConfig.default("matsuoka")
    values = config.as_dict()
    assert values["Ta"] / values["Tr"] == pytest.approx(12.0)
    assert (values["b"], values["a"], values["s"]) == (2.5, 1.5, 5.0)
    run = reference_trajectory(config, GAIT, _start(config), 600, rtol=1e-9, atol=1e-11)
    periods = np.diff(_crossings(run.setpoints[200:, 3], 0.01))
    np.testing.assert_allclose(periods, 1.0, rtol=2e-2)  # the chain's rotated coupling shifts it a little


# --- the MCU's Euler against the float64 reference --------------------------------------------


EULER_BOUND = {1.0: 0.03, 3.0: 0.08}
"""Max |Euler − RK45| setpoint error over two cycles from the same state on the cycle, as a
fraction of the largest setpoint, with each model's substeps, at the defaults (``amphibot
oscillators`` reports the values as ``euler_error``). It is a phase error (Euler shifts the
cycle's frequency by O(h)), which the chain's coupling does not correct, so it grows with
the horizon."""


@pytest.mark.parametrize("frequency_hz", [1.0, 3.0])
@pytest.mark.parametrize("name", NAMES)
def test_euler_with_the_models_substeps_stays_near_the_reference(name: str, frequency_hz: float) -> None:
    config = OscillatorConfig.default(name)
    model, gait = config.spec, GAIT.with_changes(frequency_hz=frequency_hz)
    par = model.prepare(np.array([config.values]))
    state = initial_batch(model, par, gait, converged=True)
    euler_setpoints(model, state, par, gait, 300)  # onto the cycle
    ticks = round(200 / frequency_hz)
    reference = reference_setpoints(config, gait, state, ticks)
    scale = np.abs(reference).max()
    error = np.abs(euler_setpoints(model, state.copy(), par, gait, ticks)[0] - reference).max() / scale
    assert error <= EULER_BOUND[frequency_hz]
    one_step = np.abs(euler_setpoints(model, state.copy(), par, gait, ticks, substeps=1)[0] - reference).max() / scale
    assert one_step > 3 * error, "one Euler step per tick should be clearly worse (why the MCU substeps)"


# --- the gait mapping ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_amplitude_and_turning_follow_the_gait(name: str) -> None:
    for gait in (GAIT, GaitParams(1.0, 0.45, 0.15, 0.75, 0.5)):
        cpg = OscillatorCpg(gait, name)
        rows = []
        for _ in range(600):
            cpg.step()
            rows.append(cpg.setpoints_rad)
        late = np.array(rows[-200:])
        alphas = gait.alphas()
        offset = late.mean(axis=0)
        half_range = (late.max(axis=0) - late.min(axis=0)) / 2
        np.testing.assert_allclose(half_range, alphas * gait.amplitude_rad, rtol=0.12)
        expected_offset = alphas * (gait.amplitude_left_rad - gait.amplitude_right_rad)
        if name == "matsuoka":  # y ≥ 0 has a mean of its own: the offset keeps the sign and the order
            assert np.all(np.sign(offset) == np.sign(expected_offset)) or not expected_offset.any()
        else:
            np.testing.assert_allclose(offset, expected_offset, atol=0.02 * gait.amplitude_rad)


# --- in the head MCU ------------------------------------------------------------------------------


def test_phase_stays_the_default_and_bit_identical() -> None:
    default, named = HeadMcu(GAIT), HeadMcu(GAIT, "fixed_point", "phase")
    assert isinstance(default.cpg, FixedPointCpg) and default.oscillator_name == "phase"
    np.testing.assert_array_equal(default.step_ticks(0, 300), named.step_ticks(0, 300))
