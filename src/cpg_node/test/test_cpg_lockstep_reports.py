"""The lockstep MCU reports a gait change before it computes it (issue 22: evaluation integrity by construction).

Oracles: the MCU's own ``on_apply`` events (what really ran, tick by tick) against what the report
reader (the optimizer) had been told when each batch went out; a CPG without report readers as the
reference for the rows.
"""

from __future__ import annotations

import random

import numpy as np
import pytest

from cpg_node.lockstep_mcu import GaitReport, LockstepMcu
from cpg_node.mcu import HeadMcu
from lab_core.gait import OPERATOR_GAIT, GaitParams
from lab_core.lockstep import OPTIMIZER, TRACKER, Batch, CpgGate, report_key
from lab_core.robot import TICK_NS

FRAME = 7  # ticks between two tracker frames (15 Hz on 10 ms ticks is 6 or 7)
G1 = GaitParams.straight(1.0, 0.6, 0.9, 0.5)
G2 = GaitParams.straight(1.0, 0.3, 0.5, 1.0)


def _lab(participants=(TRACKER, OPTIMIZER), gait: GaitParams = OPERATOR_GAIT):
    mcu = HeadMcu(gait)
    truth: list[tuple[int, GaitParams, bool]] = []
    stepper = LockstepMcu(mcu, CpgGate(participants))
    report = mcu.on_apply

    def spy(tick_ns: int, g: GaitParams, restart: bool) -> None:  # what really runs, as the MCU applies it
        truth.append((tick_ns // TICK_NS, g, restart))
        report(tick_ns, g, restart)

    mcu.on_apply = spy
    return stepper, truth


def _frame(stepper: LockstepMcu, tick: int, gait_report: int = -1) -> None:
    stepper.gate.on_ack(TRACKER, tick, tick + FRAME)
    stepper.gate.on_ack(OPTIMIZER, tick, 0, gait_report)


def _combined_key(events: list[tuple[int, GaitParams, bool]]) -> int:
    """The report of what runs after the events of one tick (a power-on and a due gait at one tick are one change)."""
    tick, gait, _ = events[-1]
    return report_key(tick * TICK_NS, gait, any(r for _, _, r in events))


@pytest.mark.parametrize("restart", [False, True])
def test_next_change_is_the_change_step_ticks_makes(restart):
    for first, due in [(0, None), (0, 0), (5, 9), (5, 3), (14, 20)]:
        probe, made = HeadMcu(OPERATOR_GAIT), HeadMcu(OPERATOR_GAIT)
        events: list = []
        made.on_apply = lambda t, g, r, events=events: events.append((t // TICK_NS, g, r))
        for mcu in (probe, made):
            if first:
                mcu.step_ticks(0, first)
            if due is not None:
                mcu.receive(G1, due * TICK_NS + 1, restart)  # a stamp between ticks applies at the next one
        change = probe.next_change(first, FRAME)
        events.clear()
        made.step_ticks(first, FRAME)
        if not events:
            assert change is None
            continue
        at_first = [e for e in events if e[0] == events[0][0]]
        assert (change.tick, change.gait) == (at_first[-1][0], at_first[-1][1])
        assert change.restart == any(r for _, _, r in at_first)
        later = [e[0] for e in events if e[0] > change.tick]
        assert change.next_tick == (later[0] if later else first + FRAME)


def test_a_power_on_is_reported_and_nothing_computed_before_the_optimizer_names_it():
    stepper, truth = _lab()
    _frame(stepper, 0)
    actions = stepper.release()
    assert [type(a) for a in actions] == [GaitReport] and not truth
    assert actions[0].tick == 0 and actions[0].restart
    assert stepper.gate.waiting_for() == [OPTIMIZER]
    assert stepper.release() == []  # reported once: the latched topic repairs a lost copy
    stepper.gate.on_ack(OPTIMIZER, 0, 0, actions[0].key)
    (batch,) = stepper.release()  # the change was reported ahead: not reported again
    assert isinstance(batch, Batch) and batch.ticks == range(0, FRAME) and truth[0][0] == 0


def test_a_reset_that_arrives_while_the_restart_report_waits_applies_where_it_was_asked():
    """The restarted CPG's power-on is reported; the optimizer voids, repositions and sends its reset gait
    for that same tick before it acknowledges: the MCU computes the reset gait from that tick, not the power-on."""
    stepper, truth = _lab()
    stepper.gate.on_wait(70)  # a CPG restarted while the bridge waits at tick 70
    _frame(stepper, 70)
    (power_on,) = stepper.release()
    assert power_on.gait == OPERATOR_GAIT and power_on.tick == 70
    stepper.mcu.receive(G1, 70 * TICK_NS, restart=True)
    stepper.gate.on_ack(OPTIMIZER, 70, 0, power_on.key)
    (reset,) = stepper.release()
    assert (reset.tick, reset.gait, reset.restart) == (70, G1, True)
    stepper.gate.on_ack(OPTIMIZER, 70, 0, reset.key)
    (batch,) = stepper.release()
    reference, _ = _lab(participants=(TRACKER,), gait=G1)  # an MCU that powered on with the reset gait
    reference.gate.on_wait(70)
    reference.gate.on_ack(TRACKER, 70, 70 + FRAME)
    (*_, expected) = reference.release()
    np.testing.assert_array_equal(batch.rows, expected.rows)
    assert _combined_key(truth) == reset.key


def test_two_changes_between_frames_are_reported_in_turn_and_go_out_in_one_batch():
    stepper, _ = _lab()
    _frame(stepper, 0)
    stepper.gate.on_ack(OPTIMIZER, 0, 0, stepper.release()[0].key)
    stepper.release()
    stepper.mcu.receive(G1, 8 * TICK_NS)
    stepper.mcu.receive(G2, 11 * TICK_NS)
    _frame(stepper, FRAME, -1)
    (first,) = stepper.release()
    assert first.tick == 8 and stepper.clock_tick == FRAME
    stepper.gate.on_ack(OPTIMIZER, FRAME, 0, first.key)
    (second,) = stepper.release()
    assert second.tick == 11 and stepper.clock_tick == 11  # ticks 7..10 computed, not yet sent
    stepper.gate.on_ack(OPTIMIZER, FRAME, 0, second.key)
    (batch,) = stepper.release()
    assert batch.ticks == range(FRAME, 2 * FRAME)


def test_without_report_readers_the_reports_come_as_they_are_computed_and_the_rows_are_the_same():
    readers, _ = _lab()
    plain, _ = _lab(participants=(TRACKER,))
    rows = {id(readers): [], id(plain): []}
    for stepper in (readers, plain):
        for frame in range(0, 6 * FRAME, FRAME):
            if frame == 2 * FRAME:
                stepper.mcu.receive(G1, (frame + 1) * TICK_NS)
            if frame == 4 * FRAME:
                stepper.mcu.receive(G2, (frame + 1) * TICK_NS, restart=True)
            _frame(stepper, frame, -1)
            while True:
                actions = stepper.release()
                rows[id(stepper)] += [a.rows for a in actions if isinstance(a, Batch)]
                reports = [a for a in actions if isinstance(a, GaitReport)]
                if stepper is plain or not reports or any(isinstance(a, Batch) for a in actions):
                    break
                stepper.gate.on_ack(OPTIMIZER, frame, 0, reports[-1].key)
    np.testing.assert_array_equal(np.concatenate(rows[id(readers)]), np.concatenate(rows[id(plain)]))


@pytest.mark.parametrize("seed", range(20))
def test_no_tick_reaches_the_sim_under_a_gait_the_optimizer_was_not_told_of(seed):
    """The race of issue 22, twenty times over: CPGs killed and restarted at random frames, gaits and resets
    arriving at random ticks, every /cpg/gait report reaching the optimizer after a random delay (up to 40
    rounds of the loop: seconds of wall time in the graph). Whenever a batch goes out, the optimizer has
    handled the report of every change in it (the MCU's own on_apply events are the truth)."""
    rng = random.Random(seed)
    stepper, truth = _lab()
    bridge, handled, round_ = 0, -1, 0
    told: set[int] = set()  # the reports the optimizer has handled
    in_flight: list[tuple[int, GaitReport]] = []
    batches = changes = restarts = 0
    while bridge < 3000:
        round_ += 1
        assert round_ < 20_000, "the lockstep loop stalled"
        if rng.random() < 0.02:  # kill -9 and restart of cpg_node: a fresh MCU and gate where the bridge waits
            stepper, truth = _lab()
            stepper.gate.on_wait(bridge)
            restarts += 1
        stepper.gate.on_ack(TRACKER, bridge, bridge + FRAME)  # the tracker re-acknowledges where the bridge waits
        if rng.random() < 0.7:
            stepper.gate.on_ack(OPTIMIZER, bridge, 0, handled)
        for due, report in [f for f in in_flight if f[0] <= round_]:
            in_flight.remove((due, report))
            handled = report.key
            told.add(handled)
            stepper.gate.on_ack(OPTIMIZER, report.tick, 0, handled)
        if rng.random() < 0.15:  # a gait over the radio, applied from the MCU's clock or later, some with a reset
            gait = GaitParams.straight(1.0, rng.uniform(0.1, 1.2), rng.uniform(0.2, 1.5), rng.uniform(0.2, 1.0))
            stepper.mcu.receive(gait, (stepper.clock_tick + rng.randrange(0, 12)) * TICK_NS, rng.random() < 0.3)
        for action in stepper.release():
            if isinstance(action, GaitReport):
                in_flight.append((round_ + rng.randrange(0, 40), action))
                continue
            assert action.first_tick == bridge and action.ticks.stop % FRAME == 0
            for tick in sorted({e[0] for e in truth if e[0] in action.ticks}):
                ran = [e for e in truth if e[0] == tick]
                assert _combined_key(ran) in told, f"batch {action.ticks} ran {ran} untold"
                changes += 1
            batches += 1
            bridge = action.ticks.stop
    assert batches > 300 and changes > 20 and restarts > 2
