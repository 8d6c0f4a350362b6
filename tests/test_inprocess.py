"""The in-process runner's batched stepping (InProcessLab.advance, Simulation.step_rows) is its tick-by-tick
stepping, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from amphibot.inprocess import InProcessLab
from lab_core.gait import OPERATOR_GAIT


@pytest.mark.parametrize("world", ["flat", "water", "friction_change"])
def test_advance_gives_the_frames_and_the_state_of_step(world):
    def run(batched: bool) -> tuple[InProcessLab, list]:
        lab = InProcessLab(world)
        frames = []

        def react(obs) -> None:
            frames.append(obs)
            if len(frames) == 40:  # a gait change from a frame, as the optimizer sends one
                lab.send_gait(OPERATOR_GAIT.with_changes(amplitude_left_rad=0.2, amplitude_right_rad=0.2))

        ticks = 1150  # across friction_change's change at 10 s
        while lab.tick < ticks:
            lab.advance(react, ticks) if batched else lab.step(react)
        return lab, frames

    (one, one_frames), (run_, run_frames) = run(False), run(True)
    assert run_.tick == one.tick
    assert run_frames == one_frames and len(one_frames) > 150
    assert np.array_equal(run_.sim.data.qpos, one.sim.data.qpos)
    assert np.array_equal(run_.sim.data.qvel, one.sim.data.qvel)
