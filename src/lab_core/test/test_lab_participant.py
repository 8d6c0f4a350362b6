"""The lockstep participant and the radio inbox, the ROS-free pieces every node and the in-process lab share."""

from __future__ import annotations

from lab_core.gait import GaitParams
from lab_core.link import DelayQueue, RadioInbox, RadioLink, gait_key
from lab_core.lockstep import Ack, Participant


def test_a_participant_acknowledges_a_frame_once_handled_and_a_re_announced_one_at_once():
    side = Participant("optimizer_node")
    assert side.done() is None  # nothing seen
    assert side.seen(7) is None and side.pending == 7
    assert side.done() == Ack("optimizer_node", 7)
    assert side.seen(7) == Ack("optimizer_node", 7)  # the bridge re-announced the frame
    assert side.seen(14) is None and side.seen(14) is None  # being handled: no acknowledgement yet
    assert side.done(21) == Ack("optimizer_node", 14, 21)
    assert side.seen(14) == Ack("optimizer_node", 14, 21)


def test_a_report_reader_names_the_report_with_its_frame_or_alone():
    side = Participant("optimizer_node")
    side.seen(7)
    side.report_handled(8, 1234)
    assert side.done() == Ack("optimizer_node", 7, 0, 1234)  # with the frame
    side.report_handled(9, 99)
    assert side.done() == Ack("optimizer_node", 9, 0, 99)  # alone, at the report's tick
    assert side.done() is None
    side.seen(14)
    side.report_handled(15, 5)
    assert side.report_only() == Ack("optimizer_node", 15, 0, 5) and side.pending == 14  # a holding participant


def test_the_radio_counts_copies_decides_them_by_hash_and_suppresses_a_resent_accepted_gait():
    link = RadioLink(loss=0.5, latency_s=0.02, seed=3)
    key = gait_key(1_230_000_000, GaitParams.straight(1.0, 0.5, 0.75, 0.5), False)
    a, b = RadioInbox(link, lockstep=True), RadioInbox(link, lockstep=True)
    copies = [a.uplink(key, 1_230_000_000) for _ in range(8)]
    assert [c.copy for c in copies] == list(range(8))
    assert [c.lost for c in copies] == [link.decide("uplink", 1_230_000_000, i, key).lost for i in range(8)]
    assert copies == [b.uplink(key, 1_230_000_000) for _ in range(8)], "the same decisions in every process"
    assert a.stats["uplink_lost"] == sum(c.lost for c in copies) and {c.delay_ns for c in copies} == {20_000_000}
    assert not a.duplicate(key)
    a.accepted(key)
    assert a.duplicate(key) and a.stats["duplicates"] == 1
    a.accepted(None)  # the operator changed the gait: the same message again is a new command
    assert not a.duplicate(key)


def test_the_delay_queue_runs_what_is_due_in_due_order():
    queue, ran = DelayQueue(), []
    for due, name in ((30, "c"), (10, "a"), (20, "b"), (10, "a2")):
        queue.push(due, lambda name=name: ran.append(name))
    queue.run_due(15)
    assert ran == ["a", "a2"]
    queue.run_due(100)
    assert ran == ["a", "a2", "b", "c"]
