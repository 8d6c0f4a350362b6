"""Pacing a lockstep sim to the wall clock: when may the bridge announce its next tick?

A lockstep graph runs as fast as its nodes answer (about 12-17x real time here), which a
person steering the robot cannot follow. With a factor F > 0 the bridge announces tick k
no earlier than F⁻¹ · (k - k0) · 10 ms of wall time after it announced tick k0, so sim time
runs at most F times the wall clock, and the lockstep protocol itself is untouched: the same
ticks, the same order, only later. A bridge that falls behind (a slow machine, a reposition,
a paused participant) does not race to catch up: the origin moves to where it is.
"""

from __future__ import annotations

from dataclasses import dataclass

from lab_core.robot import NS_PER_S, TICK_NS

CATCH_UP_LIMIT_S = 0.1
"""Behind the wall clock by more than this [s], the pacer starts again from the present."""


@dataclass
class LockstepPacer:
    """``factor``: sim seconds per wall second at most (> 0). Times in ns of the monotonic wall clock."""

    factor: float
    _origin_tick: int | None = None
    _origin_wall_ns: int = 0

    def __post_init__(self) -> None:
        if not self.factor > 0:
            raise ValueError(f"factor = {self.factor!r}, allowed > 0 (sim seconds per wall second)")

    def due_ns(self, tick: int, now_ns: int) -> int:
        """The wall time at which tick ``tick`` may be announced (``now_ns`` or later)."""
        if self._origin_tick is None or tick < self._origin_tick:
            self._origin_tick, self._origin_wall_ns = tick, now_ns
            return now_ns
        due = self._origin_wall_ns + round((tick - self._origin_tick) * TICK_NS / self.factor)
        if now_ns - due > CATCH_UP_LIMIT_S * NS_PER_S:
            self._origin_tick, self._origin_wall_ns = tick, now_ns
            return now_ns
        return max(due, now_ns)
