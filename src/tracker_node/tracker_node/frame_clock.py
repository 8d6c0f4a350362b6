"""Frame timing in sim time, shared by the camera and head tracking sources."""

from __future__ import annotations

import math
from fractions import Fraction

from lab_core.robot import TRACKER_RATE_HZ

_NS_PER_S = 10**9


class FrameClock:
    """Decides when a tracker frame is due, at a fixed rate of sim time.

    Frame ``k`` is nominally taken at ``k / rate_hz`` s. The clock works on
    integer frame indices and integer nanoseconds: sim time is rounded to the
    nanosecond and the frame index is ``floor(t_ns * rate_hz / 1e9)`` in exact
    rational arithmetic, so float accumulation in the caller's time (e.g.
    adding 0.01 s a thousand times) can neither drift the frame rate nor move a
    frame to a neighbouring control tick. Sampled at a step no longer than
    the frame period, every frame period yields exactly one frame, at the
    first sample at or after its nominal time: 150 frames over [0, 10) s of
    10 ms control ticks at 15 Hz.

    If sim time jumps forward by several frame periods, one frame is due and
    the skipped ones are dropped, as a camera that missed frames would. Sim
    time going backwards (a reset) yields no frame until it passes the last
    frame again; call :meth:`reset` after a sim reset.
    """

    def __init__(self, rate_hz: float = TRACKER_RATE_HZ) -> None:
        """Create a clock at ``rate_hz`` frames per second of sim time (Hz, > 0)."""
        if not (math.isfinite(rate_hz) and rate_hz > 0.0):
            raise ValueError(f"rate_hz must be finite and > 0 Hz, got {rate_hz!r}")
        self._rate_hz = float(rate_hz)
        # Fraction(float) is exact, so 15.0 stays 15/1 and the index is exact.
        self._rate = Fraction(self._rate_hz)
        # its numerator and denominator as plain ints: Fraction's properties cost a Python call each
        self._num, self._den = self._rate.numerator, self._rate.denominator
        self._last_index = -1

    @property
    def rate_hz(self) -> float:
        """Frame rate, Hz of sim time."""
        return self._rate_hz

    @property
    def last_index(self) -> int:
        """Index of the last frame that was due; -1 before the first one."""
        return self._last_index

    def frame_index(self, t_s: float) -> int:
        """Index of the latest nominal frame time at or before sim time ``t_s`` (s)."""
        if not (math.isfinite(t_s) and t_s >= 0.0):
            raise ValueError(f"t_s must be finite and >= 0 s, got {t_s!r}")
        t_ns = round(t_s * _NS_PER_S)
        return (t_ns * self._num) // (_NS_PER_S * self._den)

    def frame_time_s(self, index: int) -> float:
        """Nominal sim time of frame ``index``, s."""
        return float(index / self._rate)

    def due(self, t_s: float) -> bool:
        """True once per frame: at the first call with sim time ``t_s`` (s) in a new frame."""
        index = self.frame_index(t_s)
        if index > self._last_index:
            self._last_index = index
            return True
        return False

    def first_tick_of_frame(self, index: int, tick_ns: int) -> int:
        """The first control tick (period ``tick_ns``, integer ns) at which frame ``index`` is due.

        Tick k is at sim time k * tick_ns; frame ``index`` is due at the first tick
        whose frame index reaches it: the smallest k with
        k * tick_ns * rate >= index * 1e9, in exact integers.
        """
        return -(-(index * _NS_PER_S * self._den) // (tick_ns * self._num))

    def first_ticks_of_frames(self, index: int, count: int, tick_ns: int) -> list[int]:
        """:meth:`first_tick_of_frame` of frames ``index`` .. ``index + count - 1``, in one pass."""
        step, den = _NS_PER_S * self._den, tick_ns * self._num
        return [-(-(i * step) // den) for i in range(index, index + count)]

    def reset(self) -> None:
        """Forget past frames, so the next call to :meth:`due` yields a frame."""
        self._last_index = -1
