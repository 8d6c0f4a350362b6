"""The head MCU in the lockstep graph: step 4 of :mod:`lab_core.lockstep` as one object (ROS-free).

The gate (:class:`lab_core.lockstep.CpgGate`) says which ticks may be computed; the MCU
(:class:`cpg_node.mcu.HeadMcu`) computes them. Between the two sits the rule that makes
evaluation integrity hold by construction: a gait change (the power-on of a started or
restarted MCU, a received gait becoming due) is **reported before it is computed**, and the
ticks from the change on are computed only once every report reader (the optimizer) has
acknowledged that report. Until then nothing is computed, so a gait that arrives meanwhile
(the optimizer's reset after a void) still applies at the tick it asks for, and the report
that finally runs names it. Two changes between two frames are reported one after the other;
the ticks before the second are computed once the first is acknowledged and go out with the
rest, in one batch up to the next frame tick, so the bridge only ever waits at frame ticks.

Without report readers (no optimizer in the barrier, or the in-process runner, where the
reaction comes before the computation anyway) the changes are reported as they are
computed, in step order, as :attr:`HeadMcu.on_apply` sees them.

The node turns the :meth:`LockstepMcu.release` actions into messages, in order:
:class:`GaitReport` on ``/cpg/gait``, :class:`lab_core.lockstep.Batch` on
``/lockstep/setpoints``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cpg_node.mcu import HeadMcu
from lab_core.gait import GaitParams
from lab_core.lockstep import Batch, CpgGate, report_key
from lab_core.robot import TICK_NS


@dataclass(frozen=True)
class GaitReport:
    """``gait`` runs from control tick ``tick`` (``restart``: after an oscillator reset); ``key``: its
    :func:`lab_core.lockstep.report_key`."""

    tick: int
    gait: GaitParams
    restart: bool
    key: int


Action = GaitReport | Batch
"""What :meth:`LockstepMcu.release` asks the node to send."""


class LockstepMcu:
    """One MCU behind one gate; owns the MCU's :attr:`~cpg_node.mcu.HeadMcu.on_apply` hook."""

    def __init__(self, mcu: HeadMcu, gate: CpgGate) -> None:
        self.mcu = mcu
        self.gate = gate
        self._ahead = False  # the change being computed was reported before
        self._announced: int | None = None  # key of the change reported last, ahead of computing it
        self._made: list[Action] = []
        self._rows: list[np.ndarray] = []  # computed ticks of the current release, not yet sent
        self._rows_first = 0  # their first tick
        self._rows_stop = 0  # the tick after their last
        mcu.on_apply = self._on_apply

    @property
    def clock_tick(self) -> int:
        """The next control tick the MCU computes (the MCU's clock, for the apply time of a gait)."""
        return max(self.gate.computed_through + 1, self._rows_stop if self._rows else 0)

    def _on_apply(self, tick_ns: int, gait: GaitParams, restart: bool) -> None:
        if not self._ahead:
            self._made.append(GaitReport(tick_ns // TICK_NS, gait, restart, report_key(tick_ns, gait, restart)))

    def release(self) -> list[Action]:
        """Compute every tick the gate releases now; the reports and batches to send, in order.

        A change in the released ticks whose report the readers have not acknowledged yet stops
        the computation there (its report is returned once; the latched topic repairs a lost copy).
        """
        out: list[Action] = []
        while True:
            ticks = self.gate.releasable()
            if not ticks:
                return out
            if self._rows and self._rows_first != ticks.start:  # the gate restarted meanwhile
                self._rows = []
            start = self._rows_stop if self._rows else ticks.start
            change = self.mcu.next_change(start, ticks.stop - start) if self.gate.report_readers else None
            stop = ticks.stop
            if change is not None:
                key = report_key(change.tick * TICK_NS, change.gait, change.restart)
                if not self.gate.may_run_change(change.tick, key):
                    if key != self._announced:
                        self._announced = key
                        out.append(GaitReport(change.tick, change.gait, change.restart, key))
                    return out
                stop = change.next_tick
            self._ahead = change is not None
            try:
                rows = self.mcu.step_ticks(start, stop - start)
            finally:
                self._ahead = False
            if not self._rows:
                self._rows_first = start
            self._rows.append(rows)
            self._rows_stop = stop
            if stop < ticks.stop:
                continue  # the next change in these ticks is reported first
            batch = Batch(self._rows_first, np.concatenate(self._rows) if len(self._rows) > 1 else rows)
            self._rows = []
            self.gate.sent(batch)
            out += self._made
            self._made = []
            out.append(batch)
