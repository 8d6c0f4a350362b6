"""The tracker's measurement type and the arena it is valid in (the world's :class:`lab_core.worlds.Rect`).

Both tracking sources (rendered camera image, head position from the bridge)
return the same frozen :class:`Observation`, so everything downstream (the
ROS node, the TCP server, the optimizer's evaluation) is source-agnostic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lab_core.worlds import Rect

SOURCES = ("head", "camera")
"""Allowed values of :attr:`Observation.source` and of the tracker node's ``source`` parameter (the default first)."""


@dataclass(frozen=True)
class Observation:
    """One tracker measurement of the LED on the robot's head.

    Attributes:
        stamp_s: sim time of the frame, s (>= 0).
        x_m: LED position along the plane's x axis, m; NaN when not visible.
        y_m: LED position along the plane's y axis, m; NaN when not visible.
        visible: False when the measurement is void (no LED spot in the image,
            or the LED outside the arena); an evaluation must then restart.
        source: "camera" (rendered image pipeline) or "head" (head position
            from the simulator).
    """

    stamp_s: float
    x_m: float
    y_m: float
    visible: bool
    source: str = "camera"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.stamp_s) and self.stamp_s >= 0.0):
            raise ValueError(f"stamp_s must be finite and >= 0 s, got {self.stamp_s!r}")
        if not isinstance(self.visible, bool):
            raise ValueError(f"visible must be a bool, got {self.visible!r}")
        if self.source not in SOURCES:
            raise ValueError(f"source must be one of {SOURCES}, got {self.source!r}")
        if self.visible:
            if not (math.isfinite(self.x_m) and math.isfinite(self.y_m)):
                raise ValueError(f"a visible observation needs finite x_m, y_m, got ({self.x_m!r}, {self.y_m!r})")
        elif not (math.isnan(self.x_m) and math.isnan(self.y_m)):
            # A void measurement carries no position, so no consumer can use
            # a stale or out-of-view coordinate by mistake.
            raise ValueError(f"an invisible observation has x_m = y_m = NaN, got ({self.x_m!r}, {self.y_m!r})")

    @classmethod
    def void(cls, stamp_s: float, source: str = "camera") -> Observation:
        """An invisible observation at sim time ``stamp_s`` (s)."""
        return cls(stamp_s, math.nan, math.nan, False, source)


ArenaBounds = Rect
"""The tracker's arena: the world's rectangle (:attr:`lab_core.worlds.World.arena`), where the LED counts as visible."""
