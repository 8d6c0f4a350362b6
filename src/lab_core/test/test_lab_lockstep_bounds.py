"""Acknowledgements no participant sends are refused by the gate (lab_core.lockstep.CpgGate.check_ack)."""

from __future__ import annotations

import pytest

from lab_core.lockstep import MAX_FRAME_GAP_TICKS, OPTIMIZER, TRACKER, CpgGate


def test_plausible_acknowledgements_pass():
    gate = CpgGate([TRACKER, OPTIMIZER])
    gate.check_ack(OPTIMIZER, 10**9)  # before the gate knows the bridge: a restarted CPG hears the optimizer first
    gate.on_wait(0)
    gate.check_ack(TRACKER, 0, 7)
    gate.check_ack(TRACKER, 0, MAX_FRAME_GAP_TICKS)
    gate.check_ack(OPTIMIZER, 0)
    gate.check_ack("stranger", 10**12)  # strangers are ignored by on_ack anyway


@pytest.mark.parametrize("participant, tick, next_tick, field", [
    (TRACKER, 7, 7, "next_tick"),
    (TRACKER, 7, 3, "next_tick"),
    (TRACKER, 0, MAX_FRAME_GAP_TICKS + 1, "next_tick"),
    (TRACKER, 0, 2**63, "next_tick"),
    (OPTIMIZER, MAX_FRAME_GAP_TICKS + 1, 0, "tick"),
])
def test_implausible_acknowledgements_are_refused(participant, tick, next_tick, field):
    gate = CpgGate([TRACKER, OPTIMIZER])
    gate.on_wait(0)
    with pytest.raises(ValueError, match=f"^{field} = "):
        gate.check_ack(participant, tick, next_tick)


def test_the_buffer_refuses_a_batch_far_ahead_of_the_sim():
    import numpy as np

    from lab_core.lockstep import Batch, SetpointBuffer
    from lab_core.robot import N_JOINTS

    buffer = SetpointBuffer()
    buffer.receive(Batch(100 + MAX_FRAME_GAP_TICKS, np.zeros((1, N_JOINTS))), 100)
    with pytest.raises(ValueError, match="first_tick"):
        buffer.receive(Batch(101 + MAX_FRAME_GAP_TICKS, np.zeros((1, N_JOINTS))), 100)
