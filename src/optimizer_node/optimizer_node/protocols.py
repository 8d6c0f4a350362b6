"""The seed's evaluation protocols (sec. VII) as state machines fed with observations.

An evaluation measures the speed of one gait from tracker observations of the head
LED, never from simulator ground truth. A protocol reads no clock: the caller passes
the sim time of each observation [s].

Use::

    if protocol.needs_reposition: ...reposition the robot, get the sim time t0...
    protocol.begin(t0)                        # the gait parameters go out at t0
    outcome = protocol.observe(t, x, y, visible, in_arena)   # per observation
    outcome = protocol.check_timeout(t)       # from a sim-clock timer
    # ... until outcome is not None

Protocols:

- ``online`` (:func:`online`): no reset; skip a settle window after the parameters
  are sent, then measure over a fixed window (the seed's real crawling: 10 s). The
  default settle of 3 s covers the CPG's transition to the new limit cycle (the
  amplitudes converge in ~0.1 s with a = 100, the phase lags in well under a second
  with w = 4) plus one full gait cycle at the slowest frequency of the seed
  (0.4 Hz: 2.5 s), so the body's change of momentum from the previous gait is out of
  the window; the 10 s window spans a whole number of cycles at both of the seed's
  frequencies (4 and 10), so the head's lateral oscillation barely biases the net
  displacement.
- ``reset`` (:func:`reset`): reposition, settle 10 s, measure 20 s, voiding like
  ``online``: the seed's simulated timing run as a real-robot protocol would be.
- ``simulation`` (:func:`simulation`): the seed's simulated crawling as the seed ran
  it (sec. VII-C, D): every evaluation from the initial pose, settle 10 s, measure
  20 s, score = signed displacement of the head along the world's forward axis (+x:
  uphill on ``slope_up``, downhill on ``slope_down``) over the measuring time. It
  never voids: the simulated plane has no edge (the tracker follows the robot), and a
  slide backwards is a valid negative speed.
- ``swim`` (:func:`swim`): reposition at the aquarium entrance, skip a 1.5 s
  acceleration, then measure until the tracked point is 15 cm before the aquarium's
  end or the run has lasted 10 s since the parameters went out, whichever comes
  first (the seed's swimming). A gait that reaches the stop line before the
  acceleration phase is over leaves no window to measure: that evaluation is voided.

Distance: ``online`` and ``reset`` use the Euclidean net displacement of the tracked
point between the first observation of the window and the first one at which the
window has elapsed ("measuring its distance from the initial position"); ``swim`` uses
the displacement along the aquarium's long axis (signed: swimming backwards gives a
negative speed). Duration is the sim time between those two observations, and speed
= distance / duration. The tracked point is the head LED; its lateral oscillation
over a non-integer number of cycles is part of the measurement noise, as in the seed.

Voiding (``online``, ``reset``, ``swim``: the real-robot protocols): an observation with ``visible`` false, or ``in_arena`` false, at any time
from ``begin`` to the end of the window voids the evaluation (seed: "whenever the
robot left the experimental surface or when it was not anymore visible ... the
measure was automatically stopped and then restarted ... after ... repositioning");
so does a gap between observations longer than ``gap_timeout_s`` (the tracker stalled:
the window's end point would be late and unknown). Observations stamped before
``begin`` belong to the previous gait and are ignored, as are out-of-order ones.
The ``simulation`` protocol (``voids`` false) ignores ``in_arena`` and skips a frame
without the robot instead of voiding; only a tracker that stays blind longer than
``gap_timeout_s`` voids it (a fault of the lab, not a measurement).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass, replace
from enum import Enum
from typing import Any

from lab_core.robot import BODY_LENGTH_M
from optimizer_node import validate

_TIME_EPS_S = 1e-9
"""Slack on window boundaries: sim times like k * (1/15) s carry rounding errors."""

QUIET_MARGIN_S = 0.005
"""What :meth:`Protocol.quiet_until_s` keeps short of the earliest end: half a control tick, far more than the
window boundaries' rounding slack."""


@dataclass(frozen=True)
class Outcome:
    """The end of one evaluation.

    Valid (``voided`` false): ``distance_m`` [m], ``duration_s`` [s],
    ``speed_mps`` [m/s] and ``speed_blps`` [body lengths/s] are set and ``reason`` is
    empty. Voided: those are ``None`` and ``reason`` says why. Times are sim times [s]:
    ``t_sent_s`` when the parameters went out, ``t_start_s``/``t_end_s`` the first and
    last observation of the measuring window (``t_start_s`` is ``None`` when voided
    before the window opened; ``t_end_s`` is then the time of voiding). Positions are
    the tracked point in the arena plane [m] (``end_xy_m`` is ``None`` when voided for
    want of observations).
    """

    voided: bool
    reason: str
    t_sent_s: float
    t_start_s: float | None
    t_end_s: float
    start_xy_m: tuple[float, float] | None
    end_xy_m: tuple[float, float] | None
    distance_m: float | None
    duration_s: float | None
    speed_mps: float | None
    speed_blps: float | None


class _Phase(Enum):
    IDLE = "idle"
    SETTLING = "settling"
    MEASURING = "measuring"


@dataclass(frozen=True)
class WindowSettings:
    """Settings of the ``online`` and ``reset`` protocols.

    ``settle_s`` [s] skipped after the parameters are sent, ``measure_s`` [s] measuring
    window, ``gap_timeout_s`` [s] longest tolerated gap between observations,
    ``reposition``: reposition the robot before every evaluation.
    """

    settle_s: float
    measure_s: float
    reposition: bool
    gap_timeout_s: float = 1.0
    axis_rad: float | None = None
    """None: Euclidean net displacement; else the signed displacement along this heading
    [rad, 0 = +x] (on a slope: uphill or downhill, so sliding back counts as negative)."""
    voids: bool = True
    """Void on lost visibility or leaving the arena (real-robot protocols); False: never."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "settle_s", validate.number("settle_s", self.settle_s, 0.0))
        object.__setattr__(self, "measure_s", validate.positive("measure_s", self.measure_s))
        gap = validate.positive("gap_timeout_s", self.gap_timeout_s)
        object.__setattr__(self, "gap_timeout_s", gap)
        for flag in ("reposition", "voids"):
            if not isinstance(getattr(self, flag), bool):
                raise ValueError(f"{flag} must be true or false, got {getattr(self, flag)!r}")
        if self.axis_rad is not None:
            object.__setattr__(self, "axis_rad", validate.number("axis_rad", self.axis_rad, -math.pi, math.pi))


@dataclass(frozen=True)
class SwimSettings:
    """Settings of the ``swim`` protocol.

    ``acceleration_s`` [s] skipped after the parameters are sent; ``max_run_s`` [s]
    longest run, counted from the parameters going out; the stop line is
    ``stop_margin_m`` [m] before ``aquarium_end_m`` [m], the far end of the aquarium
    measured along its long axis, whose heading in the arena frame is ``axis_rad``
    [rad] (0 = +x); ``gap_timeout_s`` [s] as for the window protocols. The default
    end (2.5 m) is the seed's aquarium length for an entrance at the origin.
    """

    acceleration_s: float = 1.5
    max_run_s: float = 10.0
    stop_margin_m: float = 0.15
    aquarium_end_m: float = 2.5
    axis_rad: float = 0.0
    gap_timeout_s: float = 1.0

    def __post_init__(self) -> None:
        accel = validate.number("acceleration_s", self.acceleration_s, 0.0)
        object.__setattr__(self, "acceleration_s", accel)
        max_run = validate.positive("max_run_s", self.max_run_s)
        if max_run <= accel:
            raise ValueError(f"max_run_s must be > acceleration_s = {accel}, got {max_run}")
        object.__setattr__(self, "max_run_s", max_run)
        margin = validate.number("stop_margin_m", self.stop_margin_m, 0.0)
        object.__setattr__(self, "stop_margin_m", margin)
        object.__setattr__(self, "aquarium_end_m", validate.number("aquarium_end_m", self.aquarium_end_m))
        object.__setattr__(self, "axis_rad", validate.number("axis_rad", self.axis_rad, -math.pi, math.pi))
        gap = validate.positive("gap_timeout_s", self.gap_timeout_s)
        object.__setattr__(self, "gap_timeout_s", gap)


class Protocol(ABC):
    """Common machinery: arming, ignoring stale observations, voiding, outcomes.

    Subclasses define when the measuring window opens and closes and how far the
    robot went. ``name`` is the registry name, ``needs_reposition`` whether the robot
    is repositioned before every evaluation, ``voids`` whether losing the robot (out of
    view, off the arena) voids the evaluation.
    """

    name: str
    needs_reposition: bool
    voids: bool = True
    full_reset: bool = False
    """Every evaluation starts from a full reset of the lab (pose and oscillators), so that it is a
    pure function of the gait (the ``simulation`` protocol)."""

    def __init__(self, gap_timeout_s: float) -> None:
        self._gap_timeout_s = gap_timeout_s
        self._phase = _Phase.IDLE
        self._t_sent = 0.0
        self._t_last = 0.0
        self._start: tuple[float, float, float] | None = None

    @abstractmethod
    def settings(self) -> dict[str, Any]:
        """JSON-able settings (``make_protocol(name, **settings)`` rebuilds it)."""

    @property
    def active(self) -> bool:
        """True between :meth:`begin` and the outcome."""
        return self._phase is not _Phase.IDLE

    def begin(self, t_s: float) -> None:
        """Arm the protocol: the gait parameters go out at sim time ``t_s`` [s].

        With ``needs_reposition`` the caller has repositioned the robot first and
        ``t_s`` is no earlier than the sim time at which the robot was placed.
        """
        self._phase = _Phase.SETTLING
        self._t_sent = float(t_s)
        self._t_last = float(t_s)
        self._start = None

    def observe(self, t_s: float, x_m: float, y_m: float, visible: bool, in_arena: bool) -> Outcome | None:
        """Feed one tracker observation (sim time [s], position [m], flags).

        Returns the :class:`Outcome` when the evaluation ends (the protocol is then
        idle until the next :meth:`begin`), else ``None``.
        """
        if self._phase is _Phase.IDLE or t_s < self._t_last:
            return None
        stalled = self.check_timeout(t_s)
        if stalled is not None:
            return stalled
        if not self.voids and not visible:
            return None
        self._t_last = t_s
        if self.voids and not visible:
            return self._void(t_s, (x_m, y_m), f"visibility lost at t = {t_s:.3f} s")
        if self.voids and not in_arena:
            return self._void(t_s, (x_m, y_m), f"left the arena at t = {t_s:.3f} s")
        if self._phase is _Phase.SETTLING:
            return self._settling(t_s, x_m, y_m)
        return self._measuring(t_s, x_m, y_m)

    def check_timeout(self, t_s: float) -> Outcome | None:
        """Void the evaluation if no observation arrived for ``gap_timeout_s`` by sim time ``t_s`` [s].

        Call it from a timer on the sim clock too: when the tracker stops altogether
        no observation comes to notice the gap.
        """
        if self._phase is _Phase.IDLE or t_s - self._t_last <= self._gap_timeout_s + _TIME_EPS_S:
            return None
        return self._void(
            t_s, None, f"no observation for {t_s - self._t_last:.3f} s of sim time (gap timeout "
            f"{self._gap_timeout_s} s): tracker_node silent on /tracker/observation"
        )

    def abort(self, t_s: float, reason: str) -> Outcome | None:
        """Void the evaluation under way at sim time ``t_s`` [s] for ``reason`` (something other than
        the gait moved the robot); ``None`` when idle."""
        if self._phase is _Phase.IDLE:
            return None
        return self._void(t_s, None, reason)

    def quiet_until_s(self) -> float | None:
        """Sim time [s] before which no observation can end the evaluation under way, whatever it shows; None: any
        observation may (a protocol that voids on what it sees, or none under way). Lockstep: the optimizer's
        horizon (``horizon_tick`` on /lockstep/ack), which lets the sim run past the frames before it."""
        return None

    def voided(self, outcome: Outcome, reason: str) -> Outcome:
        """``outcome`` (which ended this protocol's evaluation) voided for ``reason``: the same times
        and positions, no distance, duration or speed."""
        return replace(outcome, voided=True, reason=reason, distance_m=None, duration_s=None, speed_mps=None,
                       speed_blps=None)

    @abstractmethod
    def _settling(self, t_s: float, x_m: float, y_m: float) -> Outcome | None:
        """Handle a valid observation before the window; open it when due."""

    @abstractmethod
    def _measuring(self, t_s: float, x_m: float, y_m: float) -> Outcome | None:
        """Handle a valid observation in the window; complete it when due."""

    def _open_window(self, t_s: float, x_m: float, y_m: float) -> None:
        self._phase = _Phase.MEASURING
        self._start = (t_s, x_m, y_m)

    def _void(self, t_s: float, xy_m: tuple[float, float] | None, reason: str) -> Outcome:
        start = self._start
        self._phase = _Phase.IDLE
        return Outcome(
            voided=True,
            reason=reason,
            t_sent_s=self._t_sent,
            t_start_s=None if start is None else start[0],
            t_end_s=t_s,
            start_xy_m=None if start is None else (start[1], start[2]),
            end_xy_m=xy_m,
            distance_m=None,
            duration_s=None,
            speed_mps=None,
            speed_blps=None,
        )

    def _complete(self, t_s: float, x_m: float, y_m: float, distance_m: float) -> Outcome:
        assert self._start is not None
        t_start, x0, y0 = self._start
        if self.full_reset:
            # From the integer ns of the frame stamps: the same window gives the same duration to the
            # bit wherever on the sim clock it lies (a float difference depends on the absolute times).
            duration = (round(t_s * 1e9) - round(t_start * 1e9)) / 1e9
        else:
            duration = t_s - t_start
        speed = distance_m / duration
        self._phase = _Phase.IDLE
        return Outcome(
            voided=False,
            reason="",
            t_sent_s=self._t_sent,
            t_start_s=t_start,
            t_end_s=t_s,
            start_xy_m=(x0, y0),
            end_xy_m=(x_m, y_m),
            distance_m=distance_m,
            duration_s=duration,
            speed_mps=speed,
            speed_blps=speed / BODY_LENGTH_M,
        )


class WindowProtocol(Protocol):
    """Settle, then measure the net displacement over a fixed window (Euclidean, or along ``axis_rad``)."""

    def __init__(self, name: str, settings: WindowSettings) -> None:
        super().__init__(settings.gap_timeout_s)
        self.name = name
        self.needs_reposition = settings.reposition
        self.voids = settings.voids
        self.full_reset = name == "simulation"
        self._settings = settings

    def settings(self) -> dict[str, Any]:
        """JSON-able settings (``make_protocol(name, **settings)`` rebuilds it)."""
        return asdict(self._settings)

    def quiet_until_s(self) -> float | None:
        """A protocol that never voids on what it sees (``simulation``) ends an evaluation only where its window
        has lasted ``measure_s``, or at a gap of more than ``gap_timeout_s`` after the last frame with the robot:
        the earlier of the two, less :data:`QUIET_MARGIN_S`."""
        if self.voids or self._phase is _Phase.IDLE:
            return None
        s = self._settings
        end = (self._t_sent + s.settle_s if self._start is None else self._start[0]) + s.measure_s
        return min(end, self._t_last + self._gap_timeout_s) - QUIET_MARGIN_S

    def _settling(self, t_s: float, x_m: float, y_m: float) -> Outcome | None:
        if t_s - self._t_sent >= self._settings.settle_s - _TIME_EPS_S:
            self._open_window(t_s, x_m, y_m)
        return None

    def _measuring(self, t_s: float, x_m: float, y_m: float) -> Outcome | None:
        assert self._start is not None
        t_start, x0, y0 = self._start
        if t_s - t_start < self._settings.measure_s - _TIME_EPS_S:
            return None
        axis = self._settings.axis_rad
        if axis is None:
            return self._complete(t_s, x_m, y_m, math.hypot(x_m - x0, y_m - y0))
        return self._complete(t_s, x_m, y_m, (x_m - x0) * math.cos(axis) + (y_m - y0) * math.sin(axis))


class SwimProtocol(Protocol):
    """Aquarium run: skip the acceleration, stop at the stop line or the time limit."""

    name = "swim"
    needs_reposition = True

    def __init__(self, settings: SwimSettings) -> None:
        super().__init__(settings.gap_timeout_s)
        self._settings = settings
        self._axis = (math.cos(settings.axis_rad), math.sin(settings.axis_rad))
        self._stop_line_m = settings.aquarium_end_m - settings.stop_margin_m

    def settings(self) -> dict[str, Any]:
        """JSON-able settings (``make_protocol("swim", **settings)`` rebuilds it)."""
        return asdict(self._settings)

    def _along(self, x_m: float, y_m: float) -> float:
        return x_m * self._axis[0] + y_m * self._axis[1]

    def _settling(self, t_s: float, x_m: float, y_m: float) -> Outcome | None:
        if t_s - self._t_sent < self._settings.acceleration_s - _TIME_EPS_S:
            return None
        if self._along(x_m, y_m) >= self._stop_line_m:
            return self._void(
                t_s,
                (x_m, y_m),
                f"reached the stop line {self._stop_line_m:.3f} m during the {self._settings.acceleration_s} s acceleration",
            )
        self._open_window(t_s, x_m, y_m)
        return None

    def _measuring(self, t_s: float, x_m: float, y_m: float) -> Outcome | None:
        assert self._start is not None
        along = self._along(x_m, y_m)
        at_line = along >= self._stop_line_m
        timed_out = t_s - self._t_sent >= self._settings.max_run_s - _TIME_EPS_S
        if not (at_line or timed_out):
            return None
        _, x0, y0 = self._start
        return self._complete(t_s, x_m, y_m, along - self._along(x0, y0))


PROTOCOL_NAMES: tuple[str, ...] = ("online", "reset", "swim", "simulation")
"""Names accepted by :func:`make_protocol`."""


def online(settle_s: float = 3.0, measure_s: float = 10.0, gap_timeout_s: float = 1.0,
           axis_rad: float | None = None) -> WindowProtocol:
    """The ``online`` protocol: no reset, settle ``settle_s`` [s], measure ``measure_s`` [s]."""
    return WindowProtocol("online", WindowSettings(settle_s, measure_s, False, gap_timeout_s, axis_rad))


def reset(settle_s: float = 10.0, measure_s: float = 20.0, gap_timeout_s: float = 1.0,
          axis_rad: float | None = None) -> WindowProtocol:
    """The ``reset`` protocol: reposition, settle ``settle_s`` [s], measure ``measure_s`` [s]."""
    return WindowProtocol("reset", WindowSettings(settle_s, measure_s, True, gap_timeout_s, axis_rad))


def simulation(settle_s: float = 10.0, measure_s: float = 20.0, gap_timeout_s: float = 1.0,
               axis_rad: float = 0.0) -> WindowProtocol:
    """The ``simulation`` protocol: from the start pose, settle ``settle_s`` [s], measure ``measure_s`` [s]
    along heading ``axis_rad`` [rad, 0 = the world's forward axis +x], never voided."""
    return WindowProtocol("simulation", WindowSettings(settle_s, measure_s, True, gap_timeout_s, axis_rad, voids=False))


def swim(**settings: Any) -> SwimProtocol:
    """The ``swim`` protocol with :class:`SwimSettings` fields as keywords."""
    return SwimProtocol(SwimSettings(**settings))


def make_protocol(name: str, **settings: Any) -> Protocol:
    """A fresh protocol ``name`` with keyword ``settings``.

    ``settings`` are those returned by ``protocol.settings()`` or a subset of the
    keywords of :func:`online`, :func:`reset`, :func:`swim`. Raises ``ValueError``
    for an unknown name or setting, or a value out of range.
    """
    window = {"settle_s", "measure_s", "gap_timeout_s", "reposition", "axis_rad", "voids"}
    allowed = {"online": window, "reset": window, "simulation": window, "swim": set(SwimSettings.__dataclass_fields__)}
    if name not in allowed:
        raise ValueError(f"protocol must be one of {list(PROTOCOL_NAMES)}, got {name!r}")
    unknown = sorted(set(settings) - allowed[name])
    if unknown:
        raise ValueError(f"unknown {name} setting(s) {unknown}; known: {sorted(allowed[name])}")
    if name == "swim":
        return swim(**settings)
    fixed = {"reposition": name != "online", "voids": name != "simulation"}
    for flag, expected in fixed.items():
        if settings.pop(flag, expected) != expected:
            raise ValueError(f"{flag} is fixed to {expected} for the {name} protocol")
    if name == "simulation" and settings.get("axis_rad", 0.0) is None:
        raise ValueError("axis_rad must be a heading [rad] for the simulation protocol (signed displacement), got None")
    return {"online": online, "reset": reset, "simulation": simulation}[name](**settings)
