"""Evaluation integrity in process (issue 10): an evaluation of the `simulation` protocol is a pure
function of its gait, and the MCU's reports of the gait that runs decide what is scored."""

from __future__ import annotations

import math

from amphibot.inprocess import optimize_inprocess
from optimizer_node.campaign import Request
from optimizer_node.store import RunStore

# The window ends off the 20-tick frame pattern (at 1.0333 s after the reset), so each reset waits for it.
SHORT = (("settle_s", 0.5), ("measure_s", 0.5))


def grid_request(amplitudes_deg, run_id="r", protocol="simulation", **extra):
    return Request(world="flat", protocol=protocol, optimizer="grid", run_id=run_id, protocol_overrides=SHORT,
                   extra_settings=(("amplitudes_rad", tuple(math.radians(a) for a in amplitudes_deg)),
                                   ("phase_lags", (0.75,)), *extra.items()))


def evaluations(tmp_path, name, request):
    with RunStore(tmp_path / f"{name}.sqlite") as store:
        optimize_inprocess(store, request)
        return store.evaluations(request.run_id)


def test_a_simulation_evaluation_is_the_same_to_the_bit_whatever_ran_before(tmp_path):
    a = evaluations(tmp_path, "a", grid_request([30, 45]))
    b = evaluations(tmp_path, "b", grid_request([50, 20, 10, 45]))
    assert not any(r.voided for r in a + b)
    assert a[-1].x == b[-1].x
    assert a[-1].sim_time_sent_s != b[-1].sim_time_sent_s, "evaluated at different sim times"
    assert (a[-1].speed_mps, a[-1].distance_m, a[-1].duration_s) == (b[-1].speed_mps, b[-1].distance_m,
                                                                      b[-1].duration_s)
    # every reset happened on the frame pattern (a multiple of 20 ticks = 0.2 s)
    for r in a + b:
        assert round(r.sim_time_sent_s * 100) % 20 == 0, r.sim_time_sent_s


def test_the_reset_protocol_without_the_full_reset_does_depend_on_history(tmp_path):
    """The oracle's other side: repositioning alone (the `reset` protocol) leaves the oscillators as they were,
    so the same gait measures differently after different histories (what the full reset removes)."""
    a = evaluations(tmp_path, "a", grid_request([30, 45], protocol="reset"))
    b = evaluations(tmp_path, "b", grid_request([50, 20, 10, 45], protocol="reset"))
    assert a[-1].x == b[-1].x and a[-1].speed_mps != b[-1].speed_mps


def test_a_gait_the_mcu_never_ran_is_not_scored(tmp_path, monkeypatch):
    """The in-process runner feeds the MCU's reports to the driver: drop the radio's gaits and every
    evaluation is voided for it (and the run fails after max_attempts), none is stored valid."""
    from cpg_node.mcu import HeadMcu

    monkeypatch.setattr(HeadMcu, "receive", lambda self, gait, not_before_ns=0, restart=False: None)
    with RunStore(tmp_path / "s.sqlite") as store:
        out = optimize_inprocess(store, grid_request([30], protocol="online"))
        records = store.evaluations("r")
    assert out.finished.result.status.name == "FAILED"
    assert records and all(r.voided and "never" in r.reason for r in records)
