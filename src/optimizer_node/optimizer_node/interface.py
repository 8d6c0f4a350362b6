"""Interface functions (seed 000 sec. VIII): speed through the frequency, direction through A_L/A_R.

Seed 000 proposes to drive the robot with "interface functions" over the gait library:
the operator chooses a speed and a direction, and never touches the other parameters. As
its ref. [3] does, the optimal A, Φ and α_1 of an environment are interpolated over the
frequency ν between the library's frequencies; here with scipy's PCHIP (piecewise cubic
Hermite, shape preserving): monotone between two library points and never beyond them,
so every interpolated gait lies inside the library's own values and therefore inside the
CPG's bounds. Outside the library's frequencies the gait parameters stay at the nearest
end's.

Speed. The library's measured speeds v_k at ν_k, with v = 0 at ν = 0 (a CPG at rest does
not move), give the predicted speed v(ν) (PCHIP again, so it has no overshoot); the
frequency for a wanted speed v* is the lowest ν in (0, ν_max] with v(ν) >= v*, and the
fastest library frequency when v* is beyond every v_k. v* <= ``STOP_SPEED_MPS`` stops the
robot (A = 0 at the slowest library gait: the CPG's amplitude equation brings it to rest
smoothly).

Turning. A turning input u in [-1, 1] sets the CPG's ``turn`` = (A_L - A_R)/(A_L + A_R) = u
(cpg_node's convention, > 0 bends the body left, i.e. towards +yaw) around the same total
amplitude A: A_L = A (1 + u)/2, A_R = A (1 - u)/2. Where A is large, |u| is clipped so that
the larger side stays within ``AMPLITUDE_SIDE_MAX_RAD`` (0.70 rad).

The Twist mapping of the operator node (``geometry_msgs/Twist`` on /operator/command) is
:func:`command_from_twist`: linear.x [m/s] is the wanted forward speed v*, angular.z
[rad/s] the turning input scaled by a full-scale yaw rate, u = angular.z / full scale.
It is a steering input, not a closed-loop yaw rate: the robot's yaw rate at u depends on
the environment (measured by the operator tests).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import PchipInterpolator

from lab_core.gait import AMPLITUDE_SIDE_MAX_RAD, FREQUENCY_MAX_HZ, GaitParams
from optimizer_node.library import FREQUENCY_DIGITS, LibraryGait

STOP_SPEED_MPS = 1e-3
"""A wanted speed at or below this [m/s] stops the robot (A = 0)."""
_DENSE = 2000  # frequencies sampled to invert v(nu)


def _interpolator(x: np.ndarray, y: np.ndarray):
    """PCHIP through (x, y); a constant for one point, a line for two (PCHIP needs >= 2 points)."""
    if len(x) == 1:
        return lambda q: np.full_like(np.asarray(q, dtype=float), y[0])
    return PchipInterpolator(x, y, extrapolate=False)


class InterfaceFunctions:
    """The interface functions of one environment, from its library gaits (one per frequency).

    Raises:
        ValueError: no gaits, or gaits of several environments.
    """

    def __init__(self, gaits: list[LibraryGait]) -> None:
        if not gaits:
            raise ValueError("gaits is empty: an environment needs at least one library gait")
        envs = {g.environment for g in gaits}
        if len(envs) != 1:
            raise ValueError(f"gaits of one environment expected, got {sorted(envs)}")
        self.environment = envs.pop()
        rows = sorted(gaits, key=lambda g: g.frequency_hz)
        freqs = [g.frequency_hz for g in rows]
        if len(set(freqs)) != len(freqs):
            raise ValueError(f"one gait per frequency expected, got frequencies {freqs}")
        self.gaits = tuple(rows)
        self.frequencies_hz = np.array(freqs)
        self._a = _interpolator(self.frequencies_hz, np.array([g.amplitude_rad for g in rows]))
        self._phi = _interpolator(self.frequencies_hz, np.array([g.phase_lag_cycles for g in rows]))
        self._gain = _interpolator(self.frequencies_hz, np.array([g.amplitude_gain for g in rows]))
        self._speed = PchipInterpolator(np.concatenate([[0.0], self.frequencies_hz]),
                                        np.concatenate([[0.0], [g.speed_mps for g in rows]]), extrapolate=False)
        self._dense_hz = np.linspace(self.frequencies_hz[-1] / _DENSE, self.frequencies_hz[-1], _DENSE)
        self._dense_speed = self._speed(self._dense_hz)

    @property
    def max_speed_mps(self) -> float:
        """The fastest speed the library predicts in this environment [m/s]."""
        return float(np.max(self._dense_speed))

    def _clamped(self, frequency_hz: float) -> float:
        if not (math.isfinite(frequency_hz) and 0.0 < frequency_hz <= FREQUENCY_MAX_HZ):
            raise ValueError(f"frequency_hz = {frequency_hz!r}, allowed 0 < frequency_hz <= {FREQUENCY_MAX_HZ} Hz")
        return float(np.clip(frequency_hz, self.frequencies_hz[0], self.frequencies_hz[-1]))

    def shape(self, frequency_hz: float) -> tuple[float, float, float]:
        """The optimal (A rad, Φ cycles, α_1) at ``frequency_hz`` (interpolated, ends held)."""
        f = self._clamped(frequency_hz)
        return float(self._a(f)), float(self._phi(f)), float(self._gain(f))

    def predicted_speed(self, frequency_hz: float) -> float:
        """v(ν) [m/s]: the speed the library predicts for its gait at ``frequency_hz`` (straight)."""
        if not (math.isfinite(frequency_hz) and 0.0 < frequency_hz <= FREQUENCY_MAX_HZ):
            raise ValueError(f"frequency_hz = {frequency_hz!r}, allowed 0 < frequency_hz <= {FREQUENCY_MAX_HZ} Hz")
        return float(self._speed(min(frequency_hz, self.frequencies_hz[-1])))

    def frequency_for_speed(self, speed_mps: float) -> float | None:
        """The lowest ν [Hz] whose predicted speed reaches ``speed_mps``; None to stop (v* <= STOP_SPEED_MPS)."""
        if not math.isfinite(speed_mps):
            raise ValueError(f"speed_mps = {speed_mps!r} must be finite")
        if speed_mps <= STOP_SPEED_MPS:
            return None
        reached = np.nonzero(self._dense_speed >= speed_mps)[0]
        index = int(reached[0]) if reached.size else int(np.argmax(self._dense_speed))
        return float(self._dense_hz[index])

    def max_turn(self, amplitude_rad: float) -> float:
        """The largest |turn| that keeps max(A_L, A_R) = A (1 + |turn|)/2 within 0.70 rad."""
        if amplitude_rad <= 0.0:
            return 1.0
        return float(min(1.0, 2.0 * AMPLITUDE_SIDE_MAX_RAD / amplitude_rad - 1.0))

    def gait(self, speed_mps: float, turn: float) -> GaitParams:
        """The gait for wanted speed ``speed_mps`` [m/s] and turning input ``turn`` in [-1, 1] (> 0: left)."""
        if not (math.isfinite(turn) and -1.0 <= turn <= 1.0):
            raise ValueError(f"turn = {turn!r} is out of range, allowed -1 <= turn <= 1")
        frequency = self.frequency_for_speed(speed_mps)
        if frequency is None:
            slowest = self.gaits[0]
            return GaitParams.straight(slowest.frequency_hz, 0.0, slowest.phase_lag_cycles, slowest.amplitude_gain)
        a, phi, gain = self.shape(frequency)
        u = float(np.clip(turn, -self.max_turn(a), self.max_turn(a)))
        return GaitParams(frequency, a * (1.0 + u) / 2.0, a * (1.0 - u) / 2.0, phi, gain)


@dataclass(frozen=True)
class WarmStart:
    """Where a search starts from the gait library: ``point`` (A rad, Φ cycles, α_1) inside the search box, from
    ``gaits`` (the library gaits it was interpolated over); ``clipped`` when the interpolated shape lay outside the box."""

    point: tuple[float, float, float]
    gaits: tuple[LibraryGait, ...]
    clipped: bool

    def describe(self) -> str:
        """One line: the point and the gaits it comes from."""
        a, phi, gain = self.point
        sources = ", ".join(f"{g.frequency_hz:g} Hz ({g.preset or g.run_id or g.optimizer}: {g.speed_mps:.3f} m/s)"
                            for g in self.gaits)
        return (f"A = {math.degrees(a):.1f} deg, Phi = {phi:.2f}, alpha_1 = {gain:.2f}"
                f"{' (clipped into the search box)' if self.clipped else ''}, from the library's gaits at {sources}")


def warm_start(gaits: list[LibraryGait], world: str, protocol: str, frequency_hz: float,
               lower: tuple[float, ...], upper: tuple[float, ...]) -> WarmStart:
    """The start of a search at ``frequency_hz`` in ``world`` under ``protocol``: the interface functions' shape
    (:meth:`InterfaceFunctions.shape`) over the library's gaits of that world and protocol at the *other*
    frequencies (the fastest per frequency), clipped into ``[lower, upper]``. A gait at ``frequency_hz`` itself is
    the condition under test and is never used.

    Raises:
        ValueError: no such gait (names the world, protocol and frequency, and what the gaits hold).
    """
    key = round(float(frequency_hz), FREQUENCY_DIGITS)
    fastest: dict[float, LibraryGait] = {}
    for g in gaits:
        if g.world == world and g.protocol == protocol and g.frequency_hz != key:
            if g.frequency_hz not in fastest or g.speed_mps > fastest[g.frequency_hz].speed_mps:
                fastest[g.frequency_hz] = g
    if not fastest:
        held = sorted({f"{g.world}/{g.protocol} {g.frequency_hz:g} Hz" for g in gaits}) or ["nothing"]
        raise ValueError(f"no library gait of world {world!r} under protocol {protocol!r} at a frequency other than "
                         f"{frequency_hz:g} Hz (the condition under test) to start from; the library holds "
                         f"{', '.join(held)}")
    rows = [fastest[f] for f in sorted(fastest)]
    shape = np.array(InterfaceFunctions([replace(g, environment="warm start") for g in rows]).shape(frequency_hz))
    inside = np.clip(shape, np.asarray(lower, dtype=float), np.asarray(upper, dtype=float))
    return WarmStart(tuple(float(v) for v in inside), tuple(rows), bool(np.any(inside != shape)))


@dataclass(frozen=True)
class Command:
    """What the operator asks for: wanted speed [m/s] (>= 0) and turning input [-1, 1] (> 0: left)."""

    speed_mps: float = 0.0
    turn: float = 0.0


def command_from_twist(linear_x_mps: float, angular_z_rad_s: float, max_speed_mps: float,
                       turn_full_scale_rad_s: float) -> tuple[Command, list[str]]:
    """The documented Twist mapping (module docstring); returns the command and what was clipped.

    linear.x is clipped to [0, max_speed_mps], u = angular.z / turn_full_scale_rad_s to [-1, 1];
    each clip is reported by a message naming the field and its allowed range.

    Raises:
        ValueError: a non-finite field (named), or a full scale <= 0.
    """
    for name, value in (("linear.x", linear_x_mps), ("angular.z", angular_z_rad_s)):
        if not math.isfinite(value):
            raise ValueError(f"{name} = {value!r} must be finite")
    if not (math.isfinite(turn_full_scale_rad_s) and turn_full_scale_rad_s > 0.0):
        raise ValueError(f"turn_full_scale_rad_s = {turn_full_scale_rad_s!r} must be > 0 rad/s")
    notes = []
    speed = float(linear_x_mps)
    if not 0.0 <= speed <= max_speed_mps:
        notes.append(f"linear.x = {speed:g} m/s clipped to the allowed 0..{max_speed_mps:.3f} m/s "
                     "(the library's fastest gait here; backwards is not offered)")
        speed = min(max(speed, 0.0), max_speed_mps)
    u = angular_z_rad_s / turn_full_scale_rad_s
    if not -1.0 <= u <= 1.0:
        notes.append(f"angular.z = {angular_z_rad_s:g} rad/s clipped to the allowed "
                     f"-{turn_full_scale_rad_s:g}..{turn_full_scale_rad_s:g} rad/s (turning input -1..1)")
        u = min(max(u, -1.0), 1.0)
    return Command(speed, u), notes


class Ramp:
    """Rate limits on a command, so that what goes to the CPG changes gradually (seed fig. 6 stays smooth).

    ``accel_mps2``: largest change of the wanted speed per second [m/s^2]; ``turn_rate_per_s``:
    of the turning input [1/s]. Time is passed in [s].
    """

    def __init__(self, accel_mps2: float = 0.2, turn_rate_per_s: float = 1.0) -> None:
        for name, value in (("accel_mps2", accel_mps2), ("turn_rate_per_s", turn_rate_per_s)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} = {value!r} must be > 0")
        self.accel_mps2, self.turn_rate_per_s = accel_mps2, turn_rate_per_s
        self.current: Command | None = None
        self._t: float | None = None

    def step(self, target: Command, t_s: float) -> Command:
        """The command at ``t_s``: the last one moved toward ``target`` by at most the rate limits."""
        if self.current is None or self._t is None:
            self.current, self._t = target, t_s
            return target
        dt = max(0.0, t_s - self._t)
        c = self.current

        def toward(now: float, goal: float, rate: float) -> float:
            return goal if abs(goal - now) <= rate * dt else now + math.copysign(rate * dt, goal - now)

        self.current = Command(toward(c.speed_mps, target.speed_mps, self.accel_mps2),
                               toward(c.turn, target.turn, self.turn_rate_per_s))
        self._t = t_s
        return self.current


@dataclass(frozen=True)
class Motion:
    """Measured motion over the estimator's window: speed [m/s], heading of the displacement [rad], yaw rate [rad/s]."""

    speed_mps: float
    heading_rad: float
    yaw_rate_rad_s: float
    span_s: float


class SpeedEstimator:
    """Speed and heading of the tracked head over the last ``window_s`` of sim time.

    The speed is |displacement| / time over the window (the head swings sideways within a
    gait cycle, so the window should hold at least one cycle); the heading is the direction
    of that displacement, the yaw rate its change between the two halves of the window.
    A frame that is not visible empties the history (seed: the measurement is void).
    """

    def __init__(self, window_s: float = 4.0) -> None:
        if not (math.isfinite(window_s) and window_s > 0.0):
            raise ValueError(f"window_s = {window_s!r} must be > 0 s")
        self.window_s = window_s
        self._track: deque[tuple[float, float, float]] = deque()

    def reset(self) -> None:
        self._track.clear()

    def add(self, t_s: float, x_m: float, y_m: float, visible: bool) -> Motion | None:
        """Add one frame; returns the motion once the history spans the window, else None."""
        if not visible:
            self.reset()
            return None
        if self._track and t_s <= self._track[-1][0]:
            if t_s < self._track[-1][0]:  # the clock went back: a new run
                self.reset()
            else:
                return self.motion()
        self._track.append((t_s, x_m, y_m))
        while len(self._track) > 2 and self._track[-1][0] - self._track[1][0] >= self.window_s:
            self._track.popleft()
        return self.motion()

    def motion(self) -> Motion | None:
        if len(self._track) < 3:
            return None
        t0, x0, y0 = self._track[0]
        t1, x1, y1 = self._track[-1]
        span = t1 - t0
        if span < self.window_s * 0.999:
            return None
        tm, xm, ym = self._track[len(self._track) // 2]
        first = math.atan2(ym - y0, xm - x0)
        second = math.atan2(y1 - ym, x1 - xm)
        turn = math.remainder(second - first, 2 * math.pi)
        return Motion(math.hypot(x1 - x0, y1 - y0) / span, math.atan2(y1 - y0, x1 - x0),
                      turn / (span / 2.0), span)


@dataclass(frozen=True)
class DropReport:
    """The measured speed stayed below ``ratio`` x the prediction from ``since_s`` to ``t_s`` [s]."""

    since_s: float
    t_s: float
    measured_mps: float
    predicted_mps: float
    ratio: float


class DropMonitor:
    """Detects a speed drop: measured < ``ratio`` x predicted for ``window_s`` of sim time in a row.

    Only straight, moving commands are judged (|turn| <= ``straight_turn``, predicted > 0):
    the library predicts straight-line speeds. ``hold(t)`` starts a settle time after each
    gait change (the CPG and the body need a few cycles to reach the new gait), during
    which nothing is judged. One report per drop; ``reset`` re-arms it.
    """

    def __init__(self, ratio: float = 0.7, window_s: float = 10.0, settle_s: float = 4.0,
                 straight_turn: float = 0.05) -> None:
        if not (math.isfinite(ratio) and 0.0 < ratio < 1.0):
            raise ValueError(f"ratio = {ratio!r}, allowed 0 < ratio < 1")
        for name, value in (("window_s", window_s), ("settle_s", settle_s)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} = {value!r} must be >= 0 s")
        self.ratio, self.window_s, self.settle_s, self.straight_turn = ratio, window_s, settle_s, straight_turn
        self._since: float | None = None
        self._quiet_until = -math.inf
        self.reported = False

    def reset(self) -> None:
        self._since, self.reported = None, False

    def hold(self, t_s: float) -> None:
        """A gait change at ``t_s``: judge nothing until ``t_s + settle_s``, restart the window."""
        self._quiet_until = t_s + self.settle_s
        self._since = None

    def update(self, t_s: float, measured_mps: float, predicted_mps: float, turn: float) -> DropReport | None:
        if t_s < self._quiet_until or predicted_mps <= STOP_SPEED_MPS or abs(turn) > self.straight_turn:
            self._since = None
            return None
        if measured_mps >= self.ratio * predicted_mps:
            self._since = None
            return None
        if self._since is None:
            self._since = t_s
        if not self.reported and t_s - self._since >= self.window_s:
            self.reported = True
            return DropReport(self._since, t_s, measured_mps, predicted_mps, measured_mps / predicted_mps)
        return None
