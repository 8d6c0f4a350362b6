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


# --- frames ahead (CpgGate frames_ahead: the tracker the only participant that must act) ---------------------
FRAME_TICKS = [0, 7, 14, 20, 27, 34, 40, 47, 54, 60, 67, 74, 80]  # a 15 Hz tracker's first frame ticks


def tracker_ack(gate: CpgGate, i: int) -> None:
    """The tracker acknowledges frame ``i`` of FRAME_TICKS, naming the frames after it as the tracker node does."""
    gate.on_ack(TRACKER, FRAME_TICKS[i], next_tick=FRAME_TICKS[i + 1], ahead_ticks=FRAME_TICKS[i + 2:])


def release_all(gate: CpgGate) -> list[range]:
    out = []
    while (batch := release(gate)) is not None:
        out.append(batch.ticks)
    return out


def test_frames_ahead_releases_one_batch_per_frame_up_to_that_many_frames_past_the_tracker():
    gate = CpgGate([TRACKER], frames_ahead=3)
    gate.on_wait(0)
    assert release_all(gate) == [], "frame 0 is not acknowledged: nothing"
    tracker_ack(gate, 0)
    # three frames past frame 0, a batch each: the bridge announces each frame tick as it passes it
    assert release_all(gate) == [range(0, 7), range(7, 14), range(14, 20)]
    assert gate.waiting_for() == [TRACKER]
    gate.on_wait(7)  # the tracker's acknowledgement of frame 7: the bridge passed it
    tracker_ack(gate, 1)
    assert release_all(gate) == [range(20, 27)]
    # the tracker catches up by two frames at once: two more frames
    tracker_ack(gate, 3)
    assert release_all(gate) == [range(27, 34), range(34, 40)]


def test_one_frame_ahead_is_a_round_per_frame_as_without_the_option():
    one, default = CpgGate([TRACKER], frames_ahead=1), CpgGate([TRACKER])
    for gate in (one, default):
        gate.on_wait(0)
        tracker_ack(gate, 0)
    assert release_all(one) == release_all(default) == [range(0, 7)]


def test_frames_ahead_waits_for_an_acting_participant_at_every_frame():
    gate = CpgGate([TRACKER, OPTIMIZER], frames_ahead=8)
    gate.on_wait(0)
    tracker_ack(gate, 0)
    assert release_all(gate) == [], "the optimizer may act on frame 0"
    gate.on_ack(OPTIMIZER, 0)
    assert release_all(gate) == [range(0, 7)], "and on frame 7: the gate stops there"
    gate.on_ack(OPTIMIZER, 7)  # before the tracker's acknowledgement of 7 arrives: the tracker named 7's successor
    assert release_all(gate) == [range(7, 14)]


def test_a_passed_frame_tick_is_not_a_repair_but_a_second_announcement_there_is():
    gate = CpgGate([TRACKER], frames_ahead=4)
    gate.on_wait(0)
    tracker_ack(gate, 0)
    release_all(gate)
    assert gate.on_wait(7) == () and not gate.restarted, "the bridge passed 7 with the next batch in hand"
    again = gate.on_wait(7)  # re-announced (its resend timer): the batches from 7 were lost
    assert [b.ticks for b in again] == [range(7, 14), range(14, 20), range(20, 27)]


def test_the_tracker_may_not_name_frames_out_of_order_or_too_many():
    gate = CpgGate([TRACKER], frames_ahead=8)
    with pytest.raises(ValueError, match=r"ahead_ticks\[1\] = 9 .* allowed 15\.\."):
        gate.check_ack(TRACKER, 0, 7, [14, 9])
    with pytest.raises(ValueError, match="ahead_ticks has 16 ticks .* at most 15"):
        gate.check_ack(TRACKER, 0, 7, range(8, 24))
    with pytest.raises(ValueError, match=r"frames_ahead = 0, allowed 1\.\.16"):
        CpgGate([TRACKER], frames_ahead=0)


def test_an_acting_participant_s_horizon_lets_the_gate_pass_the_frames_before_it():
    gate = CpgGate([TRACKER, OPTIMIZER], frames_ahead=8)
    gate.on_wait(0)
    tracker_ack(gate, 0)
    gate.on_ack(OPTIMIZER, 0, horizon_tick=27)  # it acts on no frame before tick 27
    assert release_all(gate) == [range(0, 7), range(7, 14), range(14, 20), range(20, 27)]
    assert gate.waiting_for() == [OPTIMIZER], "frame 27 may make it act: it must acknowledge it"
    gate.on_ack(OPTIMIZER, 7, horizon_tick=27)  # the frames in between, acknowledged late, change nothing
    assert release_all(gate) == []
    gate.on_ack(OPTIMIZER, 27)  # it acted at 27 (horizon 0): every frame again
    assert release_all(gate) == [range(27, 34)]


def test_a_horizon_behind_the_acknowledged_frame_or_too_far_is_refused():
    gate = CpgGate([TRACKER, OPTIMIZER])
    gate.check_ack(OPTIMIZER, 7, horizon_tick=0)
    with pytest.raises(ValueError, match=r"horizon_tick = 7 from 'optimizer_node' at tick 7, allowed 0 or 8\.\.6007"):
        gate.check_ack(OPTIMIZER, 7, horizon_tick=7)


def test_the_gate_s_quick_test_agrees_with_its_list_of_who_holds_it():
    gate = CpgGate([TRACKER, OPTIMIZER], frames_ahead=3)
    gate.on_wait(0)
    for i, horizon in [(0, 0), (1, 27), (2, 0), (3, 60)]:
        tracker_ack(gate, i)
        gate.on_ack(OPTIMIZER, FRAME_TICKS[i], horizon_tick=horizon)
        release_all(gate)
        for frame in FRAME_TICKS:
            assert gate._passable(frame) == (not gate._blocking(frame)), (i, frame)
