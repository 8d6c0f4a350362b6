"""The head microcontroller: a CPG integrator behind the radio inbox.

Gaits arrive at any time (radio link, operator); each carries the earliest sim
time at which it may be applied. At every control tick the MCU first applies,
in arrival order, every received gait whose time has come, then integrates one
10 ms step and outputs the setpoints. This is the rule that makes the lockstep
graph deterministic (a gait stamped for tick k is applied exactly at tick k,
whenever it arrived before) and that the in-process runner shares.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from cpg_node.fixed_point import FixedPointCpg
from cpg_node.model import FloatCpg
from lab_core.gait import GaitParams
from lab_core.robot import N_JOINTS, TICK_NS

Integrator = Literal["fixed_point", "float64"]
INTEGRATORS: tuple[str, ...] = ("fixed_point", "float64")


class HeadMcu:
    """One CPG integrator plus the inbox of pending gaits (times in integer ns of sim time)."""

    def __init__(self, gait: GaitParams, integrator: Integrator = "fixed_point") -> None:
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator = {integrator!r}, allowed: {', '.join(INTEGRATORS)}")
        self.integrator_name = integrator
        self.cpg = FixedPointCpg(gait) if integrator == "fixed_point" else FloatCpg(gait)
        self._inbox: list[tuple[int, GaitParams]] = []

    @property
    def gait(self) -> GaitParams:
        """The gait used by the last (and next) step."""
        return self.cpg.params

    @property
    def pending(self) -> int:
        return len(self._inbox)

    def receive(self, gait: GaitParams, not_before_ns: int = 0) -> None:
        """Queue a validated gait; it is applied at the first tick at or after ``not_before_ns``."""
        self._inbox.append((int(not_before_ns), gait))

    def step(self, now_ns: int) -> np.ndarray:
        """Apply the gaits that are due at sim time ``now_ns``, integrate 10 ms, return setpoints [rad]."""
        if self._inbox:
            due = [g for t, g in self._inbox if t <= now_ns]
            if due:
                self._inbox = [(t, g) for t, g in self._inbox if t > now_ns]
                self.cpg.set_params(due[-1])
        self.cpg.step()
        return self.cpg.setpoints_rad

    def step_ticks(self, first_tick: int, n_ticks: int) -> np.ndarray:
        """Setpoints of control ticks ``first_tick`` .. ``first_tick + n_ticks - 1``, shape (n_ticks, N_JOINTS) [rad].

        Bit for bit the same as ``step(t * TICK_NS)`` for each tick t in turn (lockstep batches).
        """
        out = np.empty((n_ticks, N_JOINTS))
        for i in range(n_ticks):
            out[i] = self.step((first_tick + i) * TICK_NS)
        return out
