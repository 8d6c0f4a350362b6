"""HeadMcu: the inbox rule, and step_ticks (runs of ticks, one C call per stretch) bit for bit as step."""

import numpy as np
import pytest

from cpg_node.fixed_point import FixedPointCpg
from cpg_node.mcu import HeadMcu
from lab_core.gait import GaitParams
from lab_core.robot import N_JOINTS, TICK_NS

START = GaitParams.straight(1.0, 0.6, 0.75, 0.8)
GAITS = (
    GaitParams(1.3, 0.2, 0.4, -0.5, 0.3),
    GaitParams(0.5, 0.1, 0.1, 1.5, 1.2),
    GaitParams(2.5, 0.6, 0.6, 0.1, 0.0),
    GaitParams.straight(0.7, 1.0, 1.0, 0.5),
)
# (not_before_ns, gait index): due mid-run, off the tick grid, two due at the same tick
# (the later received wins), one already due, one due at the first tick of a batch
SCHEDULE = (
    (37 * TICK_NS, 0),
    (41 * TICK_NS + 1, 1),
    (41 * TICK_NS + 5, 2),
    (-5, 3),
    (60 * TICK_NS, 0),
    (75 * TICK_NS - 1, 3),
)


def _tick_by_tick(mcu: HeadMcu, first_tick: int, n_ticks: int) -> np.ndarray:
    return np.array([mcu.step((first_tick + i) * TICK_NS) for i in range(n_ticks)]).reshape(n_ticks, N_JOINTS)


@pytest.mark.parametrize("integrator", ["fixed_point", "float64"])
def test_step_ticks_equals_tick_by_tick_with_gaits_due_inside_the_runs(integrator: str) -> None:
    batched, single = HeadMcu(START, integrator), HeadMcu(START, integrator)  # type: ignore[arg-type]
    for mcu in (batched, single):
        for not_before_ns, g in SCHEDULE:
            mcu.receive(GAITS[g], not_before_ns)
    first = 0
    for n_ticks in (0, 1, 30, 9, 1, 0, 19, 15, 7, 40):  # runs that start, end and split around the due ticks
        rows = batched.step_ticks(first, n_ticks)
        assert rows.shape == (n_ticks, N_JOINTS) and rows.dtype == np.float64
        np.testing.assert_array_equal(rows, _tick_by_tick(single, first, n_ticks), err_msg=f"from tick {first}")
        assert batched.gait == single.gait and batched.pending == single.pending
        np.testing.assert_array_equal(batched.cpg.setpoints_rad, single.cpg.setpoints_rad)
        assert batched.cpg.tick == single.cpg.tick
        first += n_ticks
    assert batched.pending == 0 and batched.gait == GAITS[3]
    if integrator == "fixed_point":
        for name in ("theta", "r", "v"):
            np.testing.assert_array_equal(getattr(batched.cpg.state, name), getattr(single.cpg.state, name))


def test_step_ticks_and_step_mix_and_gaits_received_between_runs() -> None:
    batched, single = HeadMcu(START), HeadMcu(START)
    rng = np.random.default_rng(7)
    first = 0
    for _ in range(40):
        if rng.random() < 0.5:
            gait, due = GAITS[rng.integers(len(GAITS))], int((first + rng.integers(-2, 12)) * TICK_NS + rng.integers(0, 3))
            batched.receive(gait, due)
            single.receive(gait, due)
        n_ticks = int(rng.integers(0, 9))
        if rng.random() < 0.3:  # the lockstep node mixes batches and single steps
            rows = np.array([batched.step((first + i) * TICK_NS) for i in range(n_ticks)]).reshape(n_ticks, N_JOINTS)
        else:
            rows = batched.step_ticks(first, n_ticks)
        np.testing.assert_array_equal(rows, _tick_by_tick(single, first, n_ticks), err_msg=f"from tick {first}")
        first += n_ticks
    assert first > 100


def test_step_ticks_rows_are_fresh_and_independent_of_the_cpg() -> None:
    mcu = HeadMcu(START)
    rows = mcu.step_ticks(0, 5)
    kept = mcu.cpg.setpoints_rad
    np.testing.assert_array_equal(kept, rows[-1])
    rows[:] = 99.0
    np.testing.assert_array_equal(mcu.cpg.setpoints_rad, kept)
    assert not np.shares_memory(rows, mcu.step_ticks(5, 5))


def test_inbox_applies_the_last_due_gait_and_keeps_later_ones() -> None:
    mcu = HeadMcu(START)
    mcu.receive(GAITS[0], 2 * TICK_NS)
    mcu.receive(GAITS[1], 1 * TICK_NS)
    mcu.receive(GAITS[2], 5 * TICK_NS)
    mcu.step(0)
    assert mcu.gait == START and mcu.pending == 3
    mcu.step(2 * TICK_NS)  # both due: the later received wins
    assert mcu.gait == GAITS[1] and mcu.pending == 1
    mcu.step(4 * TICK_NS)
    assert mcu.gait == GAITS[1]
    mcu.step(5 * TICK_NS)
    assert mcu.gait == GAITS[2] and mcu.pending == 0


def test_fixed_point_step_rows_equals_steps_for_both_backends() -> None:
    for backend in ("c", "numpy"):
        batched, single = FixedPointCpg(START, backend=backend), FixedPointCpg(START, backend=backend)
        rows = np.empty((12, N_JOINTS))
        batched.step_rows(rows[:0])
        batched.step_rows(rows[:5])
        batched.set_params(GAITS[0])
        batched.step_rows(rows[5:])
        expected = []
        for k in range(12):
            if k == 5:
                single.set_params(GAITS[0])
            single.step()
            expected.append(single.setpoints_rad)
        np.testing.assert_array_equal(rows, np.array(expected), err_msg=backend)
        assert batched.tick == single.tick == 12
        np.testing.assert_array_equal(batched.setpoints_raw, single.setpoints_raw)


@pytest.mark.parametrize("rows", [np.empty((3, N_JOINTS + 1)), np.empty(N_JOINTS), np.empty((3, N_JOINTS), np.float32),
                                  np.empty((3, 2 * N_JOINTS))[:, ::2]])
def test_step_rows_rejects_arrays_of_another_shape_type_or_layout(rows: np.ndarray) -> None:
    cpg = FixedPointCpg(START)
    with pytest.raises(ValueError, match="rows"):
        cpg.step_rows(rows)
    assert cpg.tick == 0


@pytest.mark.parametrize("integrator", ["fixed_point", "float64"])
def test_restart_makes_the_output_independent_of_the_past(integrator: str) -> None:
    """A gait received with restart=True runs from the power-on state: the rows after it equal a fresh MCU's."""
    old = GaitParams(1.0, 0.3, 0.2, 0.6, 0.8)
    new = GaitParams(0.8, 0.25, 0.25, 1.0, 0.5)
    mcu = HeadMcu(old, integrator)
    mcu.step_ticks(0, 137)
    mcu.receive(new, 137 * TICK_NS, restart=True)
    after = mcu.step_ticks(137, 300)
    fresh = HeadMcu(new, integrator).step_ticks(0, 300)
    assert np.array_equal(after, fresh)
    # without restart the state is kept: the outputs differ
    kept = HeadMcu(old, integrator)
    kept.step_ticks(0, 137)
    kept.receive(new, 137 * TICK_NS)
    assert not np.array_equal(kept.step_ticks(137, 300), fresh)
