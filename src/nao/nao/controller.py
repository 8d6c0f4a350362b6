"""NAO's onboard controller: the gait program that sets the 14 joint setpoints every 5 ms.

The seed's NAO runs its gait on the robot: every controller period (appendix A: 5 ms) the
program gives each joint's position controller its setpoint. Two programs exist, behind one
contract (:class:`GaitProgram`):

- the trajectory gait (``nao.gait.TrajectoryGait``, sec. 4.2): ten points per left-leg joint
  per cycle, interpolated, the right leg mapped, after the init state machine;
- the Matsuoka CPG (``nao.cpg.CpgGait``, sec. 4.3.2): a chain of Matsuoka oscillators
  entrained to a trajectory gait, integrated one period at a time on the board, after the
  same init state machine.

:class:`NaoBoard` runs one of them tick by tick: ``step()`` returns the setpoints of the
period that starts at ``tick`` and advances ``tick``. The in-process experiment
(``nao.experiment.walk``) and the ROS node (``cpg_node`` with ``robot:=nao``) both run the
board, so they compute the same setpoints bit for bit. Deterministic: no clock is read.

Units: rad, s.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from nao.model import JOINT_NAMES
from nao.sim import CONTROL_PERIOD_S

Vector = NDArray[np.float64]


class GaitProgram(Protocol):
    """What the board runs: a gait that makes a fresh tick-by-tick setpoint source."""

    @property
    def init_duration_s(self) -> float:
        """The init state's duration [s] (the walk's speed is measured after it)."""

    def program(self) -> Callable[[int], Vector]:
        """A fresh source of setpoints: called with tick = 0, 1, 2, ... in order, it returns the 14
        setpoints [rad] (``nao.model.JOINT_NAMES`` order) of the period starting at tick · 5 ms."""


class NaoBoard:
    """The board running ``gait`` from power-on (tick 0)."""

    def __init__(self, gait: GaitProgram) -> None:
        self.gait = gait
        self.tick = 0
        self._source = gait.program()

    @property
    def time_s(self) -> float:
        """The board's time [s]: tick · 5 ms since power-on."""
        return self.tick * CONTROL_PERIOD_S

    def reset(self) -> None:
        """Power-on again: tick 0, the gait's program from its start."""
        self.tick = 0
        self._source = self.gait.program()

    def step(self) -> Vector:
        """The 14 setpoints [rad] for the period starting now; advances one tick."""
        out = np.asarray(self._source(self.tick), dtype=np.float64)
        if out.shape != (len(JOINT_NAMES),) or not np.all(np.isfinite(out)):
            raise ValueError(f"the gait program gave {out.shape} setpoints at tick {self.tick}; "
                             f"needs {len(JOINT_NAMES)} finite angles")
        self.tick += 1
        return out
