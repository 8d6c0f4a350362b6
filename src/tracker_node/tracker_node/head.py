"""The head source: the cheap tracker that samples the simulator's LED position.

Instead of rendering and detecting the spot, it takes the LED (head) position
the simulator reports, at the camera's frame rate of sim time, and adds
optional Gaussian measurement noise, so evaluations see the same sampling as
with the camera source at a fraction of the cost.
"""

from __future__ import annotations

import math

import numpy as np

from lab_core.robot import TRACKER_RATE_HZ
from lab_core.worlds import Rect
from tracker_node.frame_clock import FrameClock
from tracker_node.observation import Observation


class HeadTracker:
    """LED position from the simulator at ``rate_hz``, with seeded noise.

    The noise is drawn independently per axis, N(0, noise_std_m^2), from a
    numpy PCG64 generator seeded with ``seed``; one pair is drawn per
    observation whether or not it is visible, so the noise sequence does not
    depend on where the robot goes.
    """

    def __init__(
        self,
        rate_hz: float = TRACKER_RATE_HZ,
        noise_std_m: float = 0.0,
        seed: int = 0,
        arena_bounds: Rect | None = None,
    ) -> None:
        """Create the tracker.

        Args:
            rate_hz: frame rate, Hz of sim time (seed camera: 15).
            noise_std_m: standard deviation of the noise per axis, m (>= 0).
            seed: seed of the noise generator.
            arena_bounds: when given, the LED outside them is not visible
                (visibility is decided on the true position, before noise).
        """
        if not (math.isfinite(noise_std_m) and noise_std_m >= 0.0):
            raise ValueError(f"noise_std_m must be finite and >= 0 m, got {noise_std_m!r}")
        self._clock = FrameClock(rate_hz)
        self._noise_std_m = float(noise_std_m)
        self._rng = np.random.Generator(np.random.PCG64(seed))
        self._arena_bounds = arena_bounds

    @property
    def clock(self) -> FrameClock:
        """The frame clock (rate_hz of sim time)."""
        return self._clock

    @property
    def noise_std_m(self) -> float:
        """Noise standard deviation per axis, m."""
        return self._noise_std_m

    def due(self, t_s: float) -> bool:
        """True once per frame period at sim time ``t_s`` (s); see :class:`FrameClock`."""
        return self._clock.due(t_s)

    def observe(self, t_s: float, x_m: float, y_m: float) -> Observation:
        """Measure the LED at plane position (x_m, y_m), m, at sim time ``t_s``, s, now."""
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            raise ValueError(f"LED position must be finite, got ({x_m!r}, {y_m!r})")
        if self._noise_std_m > 0.0:
            dx, dy = self._rng.normal(0.0, self._noise_std_m, size=2)
        else:
            dx = dy = 0.0
        if self._arena_bounds is not None and not self._arena_bounds.contains(x_m, y_m):
            return Observation.void(float(t_s), "head")
        return Observation(float(t_s), float(x_m + dx), float(y_m + dy), True, "head")

    def sample(self, t_s: float, x_m: float, y_m: float) -> Observation | None:
        """An observation if a frame is due at sim time ``t_s`` (s), else None."""
        if not self._clock.due(t_s):
            return None
        return self.observe(t_s, x_m, y_m)
