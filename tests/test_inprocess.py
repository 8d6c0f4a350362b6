"""The in-process runner's batched stepping (InProcessLab.advance, Simulation.step_rows) is its tick-by-tick
stepping, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from amphibot.inprocess import InProcessLab
from lab_core.gait import OPERATOR_GAIT


@pytest.mark.parametrize("world", ["flat", "water", "friction_change"])
def test_advance_gives_the_frames_and_the_state_of_step(world):
    def run(how: str) -> tuple[InProcessLab, list]:
        lab = InProcessLab(world)
        frames = []

        def react(obs) -> None:
            frames.append(obs)
            if len(frames) == 40:  # a gait change from a frame, as the optimizer sends one
                lab.send_gait(OPERATOR_GAIT.with_changes(amplitude_left_rad=0.2, amplitude_right_rad=0.2))

        ticks = 1150  # across friction_change's change at 10 s
        while lab.tick < ticks:
            if how == "step":
                lab.step(react)
            else:  # "cut": every batch cut short and resumed from the buffer
                lab.advance(react, min(ticks, lab.tick + 4) if how == "cut" else ticks)
        return lab, frames

    one, one_frames = run("step")
    for how in ("advance", "cut"):
        lab, frames = run(how)
        assert lab.tick == one.tick
        assert frames == one_frames and len(one_frames) > 150
        assert np.array_equal(lab.sim.data.qpos, one.sim.data.qpos), how
        assert np.array_equal(lab.sim.data.qvel, one.sim.data.qvel), how


def test_the_benchs_physics_share_times_the_c_run_of_ticks_and_puts_the_module_back():
    """amphibot bench's optimization_physics_share: a share of the run's CPU, the timed module restored after it."""
    import sim_bridge.sim as sim_module
    from amphibot.graph.bench import optimization_physics_share

    before = sim_module._step_c
    share = optimization_physics_share(budget=3)
    assert sim_module._step_c is before
    assert 0.3 < share < 1.0, share
