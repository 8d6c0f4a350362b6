"""The fixed-point MCU integrator: integer-only, in 32-bit registers, tracking the float64 integrator.

Its comparison with float64 under the study's jump schedule, and its golden digest, are in
tests/test_fixed_point_error.py (the schedule is the study's, amphibot.studies.switching)."""

import ast
import inspect
import math
import textwrap

import numpy as np
import pytest

from cpg_node.fixed_point import (
    PHASE_MASK,
    SETPOINT_SCALE,
    SINE_ONE,
    SINE_TABLE,
    TABLE_SIZE,
    FixedPointCpg,
    NumpyFirmware,
    sin_q30,
)
from cpg_node.model import FloatCpg, initial_state
from lab_core.gait import OPERATOR_GAIT, GaitParams

EXTREME = GaitParams(3.0, 0.70, 0.70, 2.0, 1.5)
TURNING = OPERATOR_GAIT.with_changes(amplitude_left_rad=0.55, amplitude_right_rad=0.15)


def run(seconds: float, gait: GaitParams = OPERATOR_GAIT) -> FixedPointCpg:
    cpg = FixedPointCpg(gait)
    for _ in range(round(seconds * 100)):
        cpg.step()
    return cpg


def test_state_stays_integer_and_inside_32_bit_registers() -> None:
    cpg = FixedPointCpg(EXTREME)
    for tick in range(1500):
        if tick == 500:
            cpg.set_params(EXTREME.with_changes(amplitude_left_rad=0.0, phase_lag_cycles=-2.0))
        if tick == 1000:
            cpg.set_params(EXTREME)
        cpg.step()
        state = cpg.state
        for array in (state.theta, state.r, state.v, cpg.setpoints_raw):
            assert array.dtype == np.int64
        assert state.theta.min() >= 0 and state.theta.max() <= PHASE_MASK
        for array in (state.r, state.v, cpg.setpoints_raw):
            assert np.abs(array).max() < 2**31


def function_tree(function: object) -> ast.AST:
    return ast.parse(textwrap.dedent(inspect.getsource(function)))


@pytest.mark.parametrize("function", [NumpyFirmware.euler_step, sin_q30, NumpyFirmware.setpoints_raw])
def test_integer_code_has_no_float_operations(function: object) -> None:
    for node in ast.walk(function_tree(function)):
        assert not isinstance(node, ast.Div), "true division makes floats"
        assert not (isinstance(node, ast.Constant) and isinstance(node.value, float)), node.value
        assert not (isinstance(node, ast.Name) and node.id in {"float", "math", "round"}), node.id
        assert not (isinstance(node, ast.Attribute) and node.attr in {"sin", "cos", "rint", "pi"}), node.attr


def test_gait_constants_are_integers() -> None:
    firmware = FixedPointCpg(TURNING, backend="numpy")._firmware
    for name, value in vars(firmware).items():
        assert isinstance(value, int) or value.dtype == np.int64, name


def test_rejects_any_period_but_10_ms() -> None:
    with pytest.raises(ValueError, match="dt_s"):
        FixedPointCpg(OPERATOR_GAIT, dt_s=0.005)


def test_sine_table_matches_the_sine() -> None:
    k = np.arange(TABLE_SIZE + 1)
    table_error = np.abs(SINE_TABLE - np.sin(2.0 * math.pi * k / TABLE_SIZE) * SINE_ONE)
    assert table_error.max() <= 0.5 + 1e-3, "each entry is the sine rounded to Q2.30"
    phase = np.arange(0, 2**32, 4_294_967 * 3 + 1, dtype=np.int64)
    interpolation_error = np.abs(sin_q30(phase) / SINE_ONE - np.sin(2.0 * math.pi * phase / 2**32))
    assert interpolation_error.max() < (2.0 * math.pi / TABLE_SIZE) ** 2 / 8.0 + 2.0 / SINE_ONE


def test_phase_wraps_modulo_one_turn() -> None:
    cpg = FixedPointCpg(EXTREME)
    wrapped = False
    for _ in range(200):
        before = cpg.state.theta[0]
        cpg.step()
        wrapped |= bool(cpg.state.theta[0] < before)
    assert wrapped, "3 Hz for 2 s passes the end of the turn several times"


def test_raw_and_rad_setpoints_agree() -> None:
    cpg = run(3.0)
    np.testing.assert_array_equal(cpg.setpoints_rad, cpg.setpoints_raw / SETPOINT_SCALE)


def test_state_in_float_units_tracks_the_float_integrator() -> None:
    mcu, reference = FixedPointCpg(OPERATOR_GAIT), FloatCpg(OPERATOR_GAIT)
    for _ in range(700):
        mcu.step()
        reference.step()
    state = mcu.state.to_float()
    phase_difference = np.angle(np.exp(1j * (state.theta - reference.state.theta)))
    assert np.abs(phase_difference).max() < 1e-5
    np.testing.assert_allclose(state.r, reference.state.r, atol=1e-6)
    np.testing.assert_allclose(state.dr, reference.state.dr, atol=1e-4)


def test_reset_restores_the_start_state_and_keeps_the_gait() -> None:
    cpg = run(1.0)
    gait = cpg.params
    cpg.reset()
    assert cpg.tick == 0 and cpg.params == gait
    np.testing.assert_allclose(cpg.state.to_float().theta, initial_state(params=gait).theta, atol=0.0)
    np.testing.assert_array_equal(cpg.setpoints_raw, 0)
