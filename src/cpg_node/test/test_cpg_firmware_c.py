"""The C firmware (cpg_node._mcu_c) computes the numpy reference's bits, tick by tick."""

import math
import sys

import numpy as np
import pytest

import cpg_node
from cpg_node.fixed_point import PHASE_MASK, SETPOINT_SCALE, TABLE_SIZE, FixedPointCpg
from cpg_node.mcu import HeadMcu
from lab_core.gait import (
    AMPLITUDE_GAIN_MAX,
    AMPLITUDE_SIDE_MAX_RAD,
    FREQUENCY_MAX_HZ,
    PHASE_LAG_MAX_CYCLES,
    GaitParams,
)

MAX_AMPLITUDE_RAD = math.radians(60.0)


def random_gait(rng: np.random.Generator) -> GaitParams:
    """ν 0.1-3 Hz, A 0-60°, turn −1..1 (each side capped), Φ −2..2, α_1 0-1; one in five draws bounds instead."""
    if rng.random() < 0.2:
        return GaitParams(
            rng.choice([0.1, FREQUENCY_MAX_HZ]),
            rng.choice([0.0, AMPLITUDE_SIDE_MAX_RAD]),
            rng.choice([0.0, AMPLITUDE_SIDE_MAX_RAD]),
            rng.choice([-PHASE_LAG_MAX_CYCLES, 0.0, PHASE_LAG_MAX_CYCLES]),
            rng.choice([0.0, AMPLITUDE_GAIN_MAX]),
        )
    amplitude, turn = rng.uniform(0.0, MAX_AMPLITUDE_RAD), rng.uniform(-1.0, 1.0)
    return GaitParams(
        rng.uniform(0.1, 3.0),
        min(amplitude * (1.0 + turn) / 2.0, AMPLITUDE_SIDE_MAX_RAD),
        min(amplitude * (1.0 - turn) / 2.0, AMPLITUDE_SIDE_MAX_RAD),
        rng.uniform(-2.0, 2.0),
        rng.uniform(0.0, 1.0),
    )


def raw_state(cpg: FixedPointCpg) -> np.ndarray:
    state = cpg.state
    return np.concatenate([state.theta, state.r, state.v])


def test_c_equals_numpy_over_6000_ticks_of_random_gait_changes() -> None:
    rng = np.random.default_rng(20260101)
    gait = random_gait(rng)
    c, reference = FixedPointCpg(gait), FixedPointCpg(gait, backend="numpy")
    wrapped = negative_v = negative_setpoint = False
    for tick in range(6000):
        if rng.random() < 0.02:
            gait = random_gait(rng)
            c.set_params(gait)
            reference.set_params(gait)
        if tick == 3000:
            c.reset()
            reference.reset()
        before = reference.state.theta
        c.step()
        reference.step()
        np.testing.assert_array_equal(raw_state(c), raw_state(reference), err_msg=f"tick {tick}")
        np.testing.assert_array_equal(c.setpoints_raw, reference.setpoints_raw, err_msg=f"tick {tick}")
        np.testing.assert_array_equal(c.setpoints_rad, reference.setpoints_rad, err_msg=f"tick {tick}")
        wrapped |= bool((reference.state.theta < before).any())
        negative_v |= bool((reference.state.v < 0).any())
        negative_setpoint |= bool((reference.setpoints_raw < 0).any())
    assert c.tick == reference.tick == 3000
    assert wrapped and negative_v and negative_setpoint, "the run covers phase wrapping and negative registers"


def test_c_equals_numpy_from_arbitrary_register_states() -> None:
    """Phases all over the turn (every table interval, both ends), negative amplitudes and velocities."""
    rng = np.random.default_rng(7)
    gaits = [random_gait(rng) for _ in range(8)]
    c, reference = FixedPointCpg(gaits[0]), FixedPointCpg(gaits[0], backend="numpy")
    n_osc = c.state.theta.size
    edges = np.array([0, 1, PHASE_MASK, PHASE_MASK - 1, 1 << 31, (1 << 30) - 1, 3 << 30], dtype=np.int64)
    for trial in range(2 * TABLE_SIZE):
        theta = rng.integers(0, 1 << 32, n_osc, dtype=np.int64)
        theta[: edges.size] = np.roll(edges, trial)
        r = rng.integers(-(1 << 26), 1 << 26, n_osc, dtype=np.int64)
        v = rng.integers(-(1 << 24), 1 << 24, n_osc, dtype=np.int64)
        rad = np.empty(n_osc // 2), np.empty(n_osc // 2)
        for cpg, out in zip((c, reference), rad, strict=True):
            cpg.set_params(gaits[trial % len(gaits)])
            cpg._firmware.load(theta, r, v)
            cpg._firmware.step(out)
        np.testing.assert_array_equal(raw_state(c), raw_state(reference), err_msg=f"trial {trial}")
        np.testing.assert_array_equal(rad[0], rad[1], err_msg=f"trial {trial}")
        np.testing.assert_array_equal(rad[0], c.setpoints_raw / SETPOINT_SCALE)


def test_head_mcu_returns_a_fresh_array_each_tick() -> None:
    mcu = HeadMcu(GaitParams.straight(1.0, 0.7, 0.75, 1.0))
    first = mcu.step(0)
    kept = first.copy()
    second = mcu.step(10_000_000)
    np.testing.assert_array_equal(first, kept)
    first[:] = 99.0
    assert not np.shares_memory(first, second) and (mcu.cpg.setpoints_rad != 99.0).all()


@pytest.mark.parametrize(
    ("method", "args", "match"),
    [
        ("load", (np.full(14, 1 << 32), np.zeros(14, np.int64), np.zeros(14, np.int64)), "theta.*register"),
        ("load", (np.zeros(14, np.int64), np.full(14, 1 << 31), np.zeros(14, np.int64)), r"r\[0\].*register"),
        ("load", (np.zeros(13, np.int64), np.zeros(14, np.int64), np.zeros(14, np.int64)), "theta.*14 items"),
        ("load", (np.zeros(14, np.int32), np.zeros(14, np.int64), np.zeros(14, np.int64)), "int64"),
        ("set_gait", (-1, np.zeros((14, 3), np.int64), np.zeros(14, np.int64)), "frequency_increment"),
        ("step", (np.zeros(7, np.float32),), "float64"),
    ],
)
def test_c_firmware_rejects_what_its_registers_cannot_hold(method: str, args: tuple, match: str) -> None:
    firmware = FixedPointCpg(GaitParams.straight(1.0, 0.5, 0.75, 0.5))._firmware
    with pytest.raises(ValueError, match=match):
        getattr(firmware, method)(*args)


def test_missing_extension_fails_loudly(monkeypatch: pytest.MonkeyPatch) -> None:
    # as if never built: no loaded submodule, and an import of it fails
    monkeypatch.delattr(cpg_node, "_mcu_c", raising=False)
    monkeypatch.setitem(sys.modules, "cpg_node._mcu_c", None)
    with pytest.raises(ImportError, match="bootstrap.sh"):
        FixedPointCpg(GaitParams.straight(1.0, 0.5, 0.75, 0.5))
    FixedPointCpg(GaitParams.straight(1.0, 0.5, 0.75, 0.5), backend="numpy")


def test_rejects_an_unknown_backend() -> None:
    with pytest.raises(ValueError, match="backend"):
        FixedPointCpg(GaitParams.straight(1.0, 0.5, 0.75, 0.5), backend="fortran")  # type: ignore[arg-type]
