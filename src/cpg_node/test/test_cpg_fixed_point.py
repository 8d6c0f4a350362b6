"""The fixed-point MCU integrator: integer-only, bit-identical, close to float64."""

import ast
import hashlib
import inspect
import math
import textwrap

import numpy as np
import pytest

from cpg_node.compare import JUMP_INTERVAL_S, JUMP_SCHEDULE, fixed_point_max_error_deg, setpoint_difference_rad
from cpg_node.fixed_point import (
    BACKENDS,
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
from lab_core.gait import GaitParams
from lab_core.robot import CONTROL_PERIOD_S

EXTREME = GaitParams(3.0, 0.70, 0.70, 2.0, 1.5)

GOLDEN_SHA256 = "deea653e943f019661494516fd82dac78cdf00c5c371204b26c00987086486a1"
"""sha256 of the raw state after 20 s of JUMP_SCHEDULE, computed once: any machine,
numpy version or refactoring that changes a single bit of the MCU's arithmetic fails here."""


def run_schedule(seconds: float, backend: str = "c") -> FixedPointCpg:
    cpg = FixedPointCpg(JUMP_SCHEDULE[0], backend=backend)
    ticks_per_gait = round(JUMP_INTERVAL_S / CONTROL_PERIOD_S)
    for tick in range(round(seconds / CONTROL_PERIOD_S)):
        if tick % ticks_per_gait == 0:
            cpg.set_params(JUMP_SCHEDULE[(tick // ticks_per_gait) % len(JUMP_SCHEDULE)])
        cpg.step()
    return cpg


def state_digest(cpg: FixedPointCpg) -> str:
    state = cpg.state
    raw = b"".join(array.astype("<i8").tobytes() for array in (state.theta, state.r, state.v))
    return hashlib.sha256(raw).hexdigest()


def test_max_difference_to_float64_over_60_s_of_jumps() -> None:
    error_deg = fixed_point_max_error_deg(60.0)
    assert error_deg < 0.5, "issue goal"
    # Measured 4.3e-5°: the Q formats leave four orders of magnitude, so a rounding slip shows here first.
    assert error_deg < 1e-3


def test_difference_does_not_grow_over_time() -> None:
    difference = setpoint_difference_rad(40.0).max(axis=1)
    first, second = difference[:2000].max(), difference[2000:].max()
    assert second < 5.0 * first


def test_two_runs_are_bit_identical() -> None:
    first, second = run_schedule(12.0), run_schedule(12.0)
    for a, b in zip(
        (first.state.theta, first.state.r, first.state.v),
        (second.state.theta, second.state.r, second.state.v),
        strict=True,
    ):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(first.setpoints_raw, second.setpoints_raw)


@pytest.mark.parametrize("backend", BACKENDS)
def test_golden_state_digest(backend: str) -> None:
    assert state_digest(run_schedule(20.0, backend)) == GOLDEN_SHA256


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
    firmware = FixedPointCpg(JUMP_SCHEDULE[2], backend="numpy")._firmware
    for name, value in vars(firmware).items():
        assert isinstance(value, int) or value.dtype == np.int64, name


def test_rejects_any_period_but_10_ms() -> None:
    with pytest.raises(ValueError, match="dt_s"):
        FixedPointCpg(JUMP_SCHEDULE[0], dt_s=0.005)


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
    cpg = run_schedule(3.0)
    np.testing.assert_array_equal(cpg.setpoints_rad, cpg.setpoints_raw / SETPOINT_SCALE)


def test_state_in_float_units_tracks_the_float_integrator() -> None:
    mcu, reference = FixedPointCpg(JUMP_SCHEDULE[0]), FloatCpg(JUMP_SCHEDULE[0])
    for _ in range(700):
        mcu.step()
        reference.step()
    state = mcu.state.to_float()
    phase_difference = np.angle(np.exp(1j * (state.theta - reference.state.theta)))
    assert np.abs(phase_difference).max() < 1e-5
    np.testing.assert_allclose(state.r, reference.state.r, atol=1e-6)
    np.testing.assert_allclose(state.dr, reference.state.dr, atol=1e-4)


def test_reset_restores_the_start_state_and_keeps_the_gait() -> None:
    cpg = run_schedule(1.0)
    gait = cpg.params
    cpg.reset()
    assert cpg.tick == 0 and cpg.params == gait
    np.testing.assert_allclose(cpg.state.to_float().theta, initial_state(params=gait).theta, atol=0.0)
    np.testing.assert_array_equal(cpg.setpoints_raw, 0)
