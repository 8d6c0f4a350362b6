"""The operator's logic, ROS-free: commands and tracker frames in, gaits and a speed-drop verdict out.

The operator node (``operator_node``) is a thin wrapper of :class:`OperatorCore`; the
core is also what an in-process loop or a test drives. Per tracker frame (sim time t):

1. the wanted (speed, turn) moves toward the last command within the ramp's rate limits
   (``interface.Ramp``), and the environment's interface functions turn it into a gait;
   a gait that differs from the last one sent is returned to be sent;
2. the speed estimator updates the measured speed and heading from the frame;
3. the drop monitor compares the measured speed with the library's prediction for the gait
   (judging only straight, settled gaits) and reports once when it stayed below the ratio
   for its window (seed 000 sec. VIII's "re-run the optimization only when the speed falls
   short of what the library predicts").

While ``paused`` (a re-optimization owns the CPG) nothing is sent and nothing judged.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from lab_core.gait import GaitParams
from optimizer_node.interface import (
    Command,
    DropMonitor,
    DropReport,
    InterfaceFunctions,
    Motion,
    Ramp,
    SpeedEstimator,
    command_from_twist,
)
from optimizer_node.library import GaitLibrary


def environment_functions(library_path: str | os.PathLike[str], environment: str) -> InterfaceFunctions:
    """What the operator drives by: ``environment``'s interface functions from the library at ``library_path``,
    opened read-only and checked first (``GaitLibrary`` mode "r": nothing is created or written). Raises
    ValueError naming the file (a missing, foreign, damaged or newer library) or the environment."""
    with GaitLibrary(library_path) as lib:
        return InterfaceFunctions(lib.require(environment))


SETTING_RANGES: dict[str, tuple[float, float]] = {
    "turn_full_scale_rad_s": (0.01, 100.0), "accel_mps2": (1e-3, 100.0), "turn_rate_per_s": (1e-3, 100.0),
    "speed_window_s": (0.5, 60.0), "drop_ratio": (0.01, 0.99), "drop_window_s": (0.0, 600.0), "settle_s": (0.0, 600.0),
}
"""Allowed (low, high) of each :class:`OperatorSettings` field, inclusive, in its unit: the node's parameter ranges too."""
REOPTIMIZE_BUDGET_RANGE: tuple[int, int] = (1, 200)
"""Allowed evaluations of a re-optimization (the operator node's ``reoptimize_budget``), inclusive."""


@dataclass(frozen=True)
class OperatorSettings:
    """Settings of the operator (the node's parameters of the same names).

    turn_full_scale_rad_s: angular.z [rad/s] that means a full turning input (u = 1).
    accel_mps2, turn_rate_per_s: the ramp's rate limits [m/s^2], [1/s].
    speed_window_s: the estimator's window [s]; drop_ratio, drop_window_s, settle_s: the monitor's.
    """

    turn_full_scale_rad_s: float = 1.0
    accel_mps2: float = 0.2
    turn_rate_per_s: float = 1.0
    speed_window_s: float = 4.0
    drop_ratio: float = 0.7
    drop_window_s: float = 10.0
    settle_s: float = 4.0

    def __post_init__(self) -> None:
        for name, (low, high) in SETTING_RANGES.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and low <= value <= high):
                raise ValueError(f"{name} = {value!r} is out of range, allowed {low} <= {name} <= {high}")


@dataclass(frozen=True)
class FrameResult:
    """What one tracker frame gave: the gait to send (None: unchanged), the motion, the prediction, a drop."""

    gait: GaitParams | None
    motion: Motion | None
    predicted_mps: float
    drop: DropReport | None


class OperatorCore:
    """See the module docstring. ``functions``: the environment's interface functions."""

    def __init__(self, functions: InterfaceFunctions, settings: OperatorSettings | None = None) -> None:
        self.settings = settings or OperatorSettings()
        s = self.settings
        self.functions = functions
        self.ramp = Ramp(s.accel_mps2, s.turn_rate_per_s)
        self.estimator = SpeedEstimator(s.speed_window_s)
        self.monitor = DropMonitor(s.drop_ratio, s.drop_window_s, s.settle_s)
        self.target = Command()
        self.command = Command()
        self.sent: GaitParams | None = None
        self.motion: Motion | None = None
        self.paused = False
        self.last_drop: DropReport | None = None

    def on_twist(self, linear_x_mps: float, angular_z_rad_s: float) -> list[str]:
        """A Twist command (``interface.command_from_twist``); returns notes on what was clipped.

        Raises ValueError on a non-finite field (the command is then ignored)."""
        self.target, notes = command_from_twist(linear_x_mps, angular_z_rad_s, self.functions.max_speed_mps,
                                                self.settings.turn_full_scale_rad_s)
        return notes

    def set_functions(self, functions: InterfaceFunctions) -> None:
        """Switch environment: new interface functions; the wanted speed is kept (clipped to the new top speed)."""
        self.functions = functions
        self.target = Command(min(self.target.speed_mps, functions.max_speed_mps), self.target.turn)
        self.monitor.reset()
        self.sent = None  # the next frame sends this environment's gait

    def pause(self) -> None:
        self.paused = True

    def resume(self) -> None:
        """After a re-optimization: judge afresh, and send the operator's gait again at the next frame."""
        self.paused = False
        self.monitor.reset()
        self.estimator.reset()
        self.sent = None

    def predicted_speed(self, gait: GaitParams) -> float:
        """The library's speed for ``gait`` [m/s]: 0 when at rest."""
        if gait.amplitude_rad <= 0.0:
            return 0.0
        return self.functions.predicted_speed(gait.frequency_hz)

    def on_frame(self, t_s: float, x_m: float, y_m: float, visible: bool) -> FrameResult:
        """One tracker frame at sim time ``t_s`` [s] (see the module docstring)."""
        self.motion = self.estimator.add(t_s, x_m, y_m, visible)
        if self.paused:
            return FrameResult(None, self.motion, 0.0, None)
        self.command = self.ramp.step(self.target, t_s)
        gait = self.functions.gait(self.command.speed_mps, self.command.turn)
        send = None
        if gait != self.sent:
            send = self.sent = gait
            self.monitor.hold(t_s)
        predicted = self.predicted_speed(gait)
        drop = None
        if self.motion is not None:
            drop = self.monitor.update(t_s, self.motion.speed_mps, predicted, self.command.turn)
            if drop is not None:
                self.last_drop = drop
        return FrameResult(send, self.motion, predicted, drop)
