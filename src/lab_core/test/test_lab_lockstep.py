"""The lockstep protocol's state machines, without DDS (lab_core.lockstep)."""

from __future__ import annotations

import numpy as np
import pytest

from lab_core.lockstep import LOOKAHEAD_TICKS, OPTIMIZER, TRACKER, Batch, CpgGate, SetpointBuffer
from lab_core.robot import N_JOINTS


def rows(n: int, first: int = 0) -> np.ndarray:
    return np.arange(first * N_JOINTS, (first + n) * N_JOINTS, dtype=float).reshape(n, N_JOINTS)


def release(gate: CpgGate) -> Batch | None:
    ticks = gate.releasable()
    if not ticks:
        return None
    batch = Batch(ticks.start, rows(len(ticks), ticks.start))
    gate.sent(batch)
    return batch


def test_gate_releases_from_a_frame_tick_to_the_next_once_every_participant_acknowledged():
    gate = CpgGate([TRACKER, OPTIMIZER])
    assert gate.on_wait(0) == ()
    assert release(gate) is None, "nothing before the frame at tick 0 is acknowledged"
    gate.on_ack(TRACKER, 0, next_tick=7)
    assert release(gate) is None, "the optimizer has not handled frame 0 yet"
    assert gate.waiting_for() == [OPTIMIZER]
    gate.on_ack(OPTIMIZER, 0)
    batch = release(gate)
    assert batch is not None and batch.ticks == range(0, 7)
    assert release(gate) is None, "tick 7 is the next frame: it waits for its acknowledgements"
    assert gate.on_wait(7) == ()
    gate.on_ack(OPTIMIZER, 7)
    gate.on_ack(TRACKER, 7, next_tick=14)
    assert release(gate).ticks == range(7, 14)


def test_gate_ignores_strangers_and_stale_acknowledgements():
    gate = CpgGate([TRACKER])
    gate.on_ack("someone_else", 0, next_tick=99)
    assert not gate.releasable()
    gate.on_ack(TRACKER, 0, next_tick=7)
    assert release(gate).ticks == range(0, 7)
    gate.on_ack(TRACKER, 0, next_tick=7)  # a repeat of frame 0 (re-announcement) changes nothing
    assert not gate.releasable()
    assert gate.frame_tick == 7


def test_gate_sends_the_same_rows_again_when_the_bridge_lost_them():
    gate = CpgGate([TRACKER])
    gate.on_wait(0)
    gate.on_ack(TRACKER, 0, next_tick=7)
    first = release(gate)
    repairs = gate.on_wait(3)  # the bridge stepped 0..2, then lost the rest
    assert not gate.restarted
    assert len(repairs) == 1 and repairs[0].ticks == range(3, 7)
    np.testing.assert_array_equal(repairs[0].rows, first.rows[3:])
    assert gate.on_wait(7) == ()


def test_gate_resumes_where_a_restarted_bridge_waits():
    gate = CpgGate([TRACKER])
    gate.on_wait(0)
    gate.on_ack(TRACKER, 0, next_tick=7)
    release(gate)
    assert gate.on_wait(0) != ()  # tick 0 is still covered by what was sent: a repair, not a restart
    gate.on_wait(7)
    gate.on_ack(TRACKER, 7, next_tick=14)
    release(gate)
    assert gate.on_wait(2) == ()  # back to tick 2, long passed: the sim restarted
    assert gate.restarted and gate.computed_through == 1 and gate.frame_tick == 2
    gate.on_ack(TRACKER, 2, next_tick=7)
    assert release(gate).ticks == range(2, 7)


def test_gate_without_participants_runs_ahead_of_the_bridge_by_the_lookahead():
    gate = CpgGate([])
    assert not gate.releasable(), "nothing before the bridge waits"
    gate.on_wait(0)
    assert release(gate).ticks == range(0, LOOKAHEAD_TICKS)
    gate.on_wait(LOOKAHEAD_TICKS)
    assert release(gate).ticks == range(LOOKAHEAD_TICKS, 2 * LOOKAHEAD_TICKS)


def test_gate_rejects_a_batch_that_does_not_follow_on():
    gate = CpgGate([])
    gate.on_wait(0)
    with pytest.raises(ValueError, match="expected 0"):
        gate.sent(Batch(1, rows(1)))
    with pytest.raises(ValueError, match="lookahead_ticks"):
        CpgGate([], lookahead_ticks=0)


def test_buffer_keeps_rows_by_tick_and_drops_what_the_sim_passed():
    buffer = SetpointBuffer()
    buffer.receive(Batch(5, rows(4, 5)), current_tick=6)
    assert not buffer.has(5) and buffer.has(6)
    assert buffer.pop(5) is None
    np.testing.assert_array_equal(buffer.pop(6), rows(1, 6)[0])
    buffer.receive(Batch(9, rows(1, 9)), current_tick=8)
    assert not buffer.has(7), "receiving at tick 8 drops tick 7"
    assert buffer.pop(8) is not None and buffer.has(9)
    with pytest.raises(ValueError, match="shape"):
        buffer.receive(Batch(0, np.zeros((2, 3))), 0)


def test_gate_and_buffer_drive_a_lab_through_the_five_steps_in_order():
    """A whole lockstep exchange with frames every 7 ticks, the order of events logged."""
    gate, buffer = CpgGate([TRACKER, OPTIMIZER]), SetpointBuffer()
    log: list[tuple[str, int]] = []
    tick = 0
    while tick < 30:
        row = buffer.pop(tick)
        if row is None:
            log.append(("wait", tick))
            for repair in gate.on_wait(tick):
                buffer.receive(repair, tick)
            gate.on_ack(TRACKER, tick, next_tick=tick + 7)
            log.append(("frame", tick))
            gate.on_ack(OPTIMIZER, tick)
            batch = release(gate)
            log.append(("compute", batch.first_tick))
            buffer.receive(batch, tick)
            row = buffer.pop(tick)
        assert row[0] == tick * N_JOINTS
        tick += 1
    assert [t for event, t in log if event == "wait"] == [0, 7, 14, 21, 28]
    assert log[:3] == [("wait", 0), ("frame", 0), ("compute", 0)]
