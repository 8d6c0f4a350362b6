"""The evaluation driver: optimizer + protocol + store as one pure state machine.

It reads no clock for control (sim times are passed in; a wall clock, injectable,
only stamps the records) and does no I/O but the store. Its caller (the ROS node, or
an in-process loop) feeds it events and carries out the commands it returns, in
order:

- ``start(t_s)`` -> commands; ``on_repositioned(t_s)`` after a :class:`Reposition`
  was carried out (``t_s``: sim time at which the robot was placed);
  ``on_observation(t_s, x_m, y_m, visible, in_arena)`` per tracker observation;
  ``on_time(t_s)`` from a sim-clock timer (voids an evaluation whose tracker fell
  silent, which no observation would report); ``on_cpg_gait(t_s, x, restart)`` per
  report of the CPG that gait ``x`` runs from sim time ``t_s`` (``x`` None: a gait that
  is no search point of this run); ``on_sim_repositioned(t_s)`` per reposition of the
  robot the sim reports, whoever asked for it; ``on_disturbance(t_s, reason)`` when
  the caller saw something else move the robot (the sim restarted: sim time went
  backwards).
- Commands: :class:`Reposition` (place the robot at the world's start pose, then call
  ``on_repositioned``), :class:`SendGait` (send the gait ``x`` to the CPG, applied from
  the next tick or from ``apply_at_s``, with an MCU restart if ``restart``),
  :class:`Report` (an evaluation ended: publish its record and the progress),
  :class:`Finished` (the run is over; the result is final).

Integrity: an evaluation is scored only if it measured its own gait and nothing else
moved the robot. So it is voided (and repeated) when the CPG reports another gait
running, or a restart the driver did not ask for, after the gait went out; when the
CPG never reported the gait running by the window's start; when the sim reports a
reposition the driver did not ask for; and on a disturbance the caller saw. A gap in
the observations already voids it (the protocols' gap timeout).

Deterministic resets (protocols with ``full_reset``, i.e. ``simulation``): the
reposition is done only at a frame tick whose tick number is a multiple of the period
of the frame pattern on the tick grid (15 Hz on 10 ms: 20 ticks = 3 frames), so the
frames fall at the same offsets after every reset, and the gait goes out with
``restart`` at the reposition's own sim time, so the oscillators restart at the tick
where the body does. Such an evaluation is a pure function of the gait.

An evaluation that ends without an observation (a timeout, a disturbance) or that
must wait for an aligned frame leaves the driver pending: the next evaluation starts
at the next (suitable) observation, so a silent tracker costs one voided attempt, not
every attempt left.

Order of effects when an evaluation ends: the record is committed to the store, then
(if valid) told to the optimizer, then the next command goes out, so every evaluation
is on disk before the next parameter set leaves. A voided evaluation is stored but
never told: the same point is repeated after a reposition, as the seed's protocol
does. After ``max_attempts`` voided attempts in a row at one point the run FAILS with
the last reason: telling a made-up bad value instead would feed the optimizer a
measurement that never happened and bend its search, and a point that keeps the
robot off the arena needs an operator (a larger arena, other bounds) anyway.

A run interrupted at any moment resumes with :meth:`EvaluationDriver.resume`: its
valid records are replayed into a fresh optimizer (deterministic, so it asks the
next point the crashed one would have asked) and evaluation goes on at the next
index and attempt; nothing recorded is evaluated again, and an evaluation that was
under way but not recorded is simply made again. An unfinished run (including one
whose action was cancelled) stays resumable.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import Enum
from fractions import Fraction
from math import gcd
from typing import Any

from lab_core.robot import BODY_LENGTH_M, NS_PER_S, TICK_NS, TRACKER_RATE_HZ
from optimizer_node import validate
from optimizer_node.ask_tell import AskTellOptimizer, Result, Status, replay
from optimizer_node.optimizers import make_optimizer
from optimizer_node.protocols import Outcome, Protocol, make_protocol
from optimizer_node.store import EvaluationRecord, RunStore

DEFAULT_MAX_ATTEMPTS = 3
"""Voided attempts in a row at one point before the run fails."""


@dataclass(frozen=True)
class Reposition:
    """Place the robot at the world's start pose, then call ``on_repositioned``."""

    index: int
    attempt: int


@dataclass(frozen=True)
class SendGait:
    """Send gait ``x`` = (A [rad], Phi [cycles], alpha_1 [1]) to the CPG now.

    ``apply_at_s``: the sim time [s] it applies from (None: the next control tick);
    ``restart``: with a restart of the oscillators at that tick (a full reset).
    """

    x: tuple[float, float, float]
    index: int
    attempt: int
    restart: bool = False
    apply_at_s: float | None = None


@dataclass(frozen=True)
class Progress:
    """Where the run stands after an evaluation (feedback for the operator).

    ``index``/``attempt``/``x`` and the speeds [m/s, body lengths/s] of the evaluation
    that just ended (speeds ``None`` when voided), the best valid one so far
    (``None`` before the first), the number of valid evaluations and of voided ones.
    """

    index: int
    attempt: int
    x: tuple[float, float, float]
    speed_mps: float | None
    speed_blps: float | None
    voided: bool
    reason: str
    best_x: tuple[float, ...] | None
    best_speed_mps: float | None
    best_speed_blps: float | None
    evaluations: int
    voided_evaluations: int


@dataclass(frozen=True)
class Report:
    """An evaluation ended and is stored: publish ``record`` and ``progress``."""

    record: EvaluationRecord
    progress: Progress


@dataclass(frozen=True)
class Finished:
    """The run is over (stored as finished); ``result`` is final."""

    result: Result


Command = Reposition | SendGait | Report | Finished
"""What the driver asks its caller to do."""


def frame_pattern_ticks(frame_rate_hz: float = TRACKER_RATE_HZ, tick_ns: int = TICK_NS) -> int:
    """Period [control ticks] after which the frames of a ``frame_rate_hz`` [Hz] tracker fall on the same
    ticks again (frame k is due at the first tick at or after k / rate): 20 for 15 Hz on 10 ms ticks."""
    rate = Fraction(validate.positive("frame_rate_hz", frame_rate_hz))
    den = NS_PER_S * rate.denominator
    return den // gcd(den, int(tick_ns) * rate.numerator)


class _State(Enum):
    NEW = "new"
    PENDING = "pending"
    REPOSITIONING = "repositioning"
    MEASURING = "measuring"
    FINISHED = "finished"


class EvaluationDriver:
    """Runs one optimization run (see the module doc); build with :meth:`create` or :meth:`resume`."""

    def __init__(
        self,
        store: RunStore,
        run_id: str,
        optimizer: AskTellOptimizer,
        protocol: Protocol,
        *,
        next_index: int = 0,
        next_attempt: int = 0,
        voided_evaluations: int = 0,
        max_attempts: int = DEFAULT_MAX_ATTEMPTS,
        wall_clock: Callable[[], float] = time.time,
        would_leave: Callable[[EvaluationRecord], bool] | None = None,
        frame_rate_hz: float = TRACKER_RATE_HZ,
    ) -> None:
        """``frame_rate_hz`` [Hz]: the tracker's frame rate, for the resets of a ``full_reset`` protocol."""
        self._store = store
        self._run_id = run_id
        self._optimizer = optimizer
        self._protocol = protocol
        self._index = next_index
        self._attempt = next_attempt
        self._voided = voided_evaluations
        self._max_attempts = validate.integer("max_attempts", max_attempts, 1)
        self._wall_clock = wall_clock
        # The operator's foresight: reposition before a gait that would carry the robot off the arena.
        self._would_leave = would_leave
        self._state = _State.NEW
        self._x: tuple[float, float, float] | None = None
        self._result: Result | None = None
        self._reset_every_ns = frame_pattern_ticks(frame_rate_hz) * TICK_NS
        self._pending_reposition = False
        self._t_sent = 0.0
        self._placed_at: float | None = None  # sim time [s] of the reposition this driver asked for
        self._gait_since: float | None = None  # sim time [s] from which the CPG reported the evaluated gait
        self._restart_asked = False  # the gait under evaluation went out with a restart not yet reported

    @classmethod
    def create(
        cls,
        store: RunStore,
        *,
        world: str,
        frequency_hz: float,
        optimizer: str = "powell",
        optimizer_settings: dict[str, Any] | None = None,
        protocol: str = "online",
        protocol_settings: dict[str, Any] | None = None,
        run_id: str | None = None,
        max_attempts: int = DEFAULT_MAX_ATTEMPTS,
        wall_clock: Callable[[], float] = time.time,
        would_leave: Callable[[EvaluationRecord], bool] | None = None,
    ) -> EvaluationDriver:
        """A new run in ``store``: validates the settings, records the run, returns its driver.

        The store keeps the *complete* settings of the optimizer and the protocol
        (defaults filled in), so a resume rebuilds them exactly.
        """
        opt = make_optimizer(optimizer, **(optimizer_settings or {}))
        proto = make_protocol(protocol, **(protocol_settings or {}))
        run_id = store.create_run(
            world=world,
            frequency_hz=validate.positive("frequency_hz", frequency_hz),
            optimizer=opt.name,
            optimizer_settings=opt.settings(),
            protocol=proto.name,
            protocol_settings=proto.settings(),
            run_id=run_id,
            created_wall_s=wall_clock(),
        )
        return cls(store, run_id, opt, proto, max_attempts=max_attempts, wall_clock=wall_clock, would_leave=would_leave)

    @classmethod
    def resume(
        cls,
        store: RunStore,
        run_id: str,
        *,
        max_attempts: int = DEFAULT_MAX_ATTEMPTS,
        wall_clock: Callable[[], float] = time.time,
        would_leave: Callable[[EvaluationRecord], bool] | None = None,
    ) -> EvaluationDriver:
        """The driver of unfinished run ``run_id``, its optimizer replayed from the log.

        Raises ``ValueError`` if the run is finished or its log does not replay.
        """
        run = store.run(run_id)
        if run.finished:
            raise ValueError(f"run {run_id!r} is finished ({run.status.value}: {run.message})")
        records = store.evaluations(run_id)
        optimizer = resume_optimizer(store, run_id)
        next_index = optimizer.result().evaluations
        return cls(
            store,
            run_id,
            optimizer,
            make_protocol(run.protocol, **run.protocol_settings),
            next_index=next_index,
            next_attempt=sum(1 for r in records if r.index == next_index),
            voided_evaluations=sum(1 for r in records if r.voided),
            max_attempts=max_attempts,
            wall_clock=wall_clock,
            would_leave=would_leave,
        )

    @property
    def run_id(self) -> str:
        """Id of the run in the store."""
        return self._run_id

    @property
    def optimizer(self) -> AskTellOptimizer:
        """The optimizer (read it; the driver alone tells it)."""
        return self._optimizer

    @property
    def protocol(self) -> Protocol:
        """The evaluation protocol."""
        return self._protocol

    @property
    def evaluating(self) -> bool:
        """True while an evaluation is under way (repositioning or measuring); False between evaluations."""
        return self._state in (_State.REPOSITIONING, _State.MEASURING)

    @property
    def finished(self) -> bool:
        """True once :class:`Finished` was emitted."""
        return self._state is _State.FINISHED

    def quiet_until_s(self) -> float | None:
        """Sim time [s] before which no observation makes this driver act (:meth:`Protocol.quiet_until_s` of the
        evaluation being measured); None: the next one may (between evaluations, repositioning, a voiding
        protocol)."""
        return self._protocol.quiet_until_s() if self._state is _State.MEASURING else None

    def result(self) -> Result:
        """Final result once finished, else the optimizer's current snapshot."""
        return self._result if self._result is not None else self._optimizer.result()

    def start(self, t_s: float) -> list[Command]:
        """Begin (or, after :meth:`resume`, continue) the run at sim time ``t_s`` [s]."""
        if self._state is not _State.NEW:
            raise RuntimeError(f"start: the driver is already {self._state.value}")
        if self._optimizer.done:
            # Resumed after the last evaluation was stored but before the run was closed.
            return [self._finish(self._optimizer.result())]
        if self._attempt >= self._max_attempts:
            return [self._fail_repeated("(found on resume)")]
        return self._next_evaluation(t_s, reposition=self._protocol.needs_reposition or self._attempt > 0)

    def on_repositioned(self, t_s: float) -> list[Command]:
        """The requested reposition is done; the robot was placed at sim time ``t_s`` [s]."""
        if self._state is not _State.REPOSITIONING:
            raise RuntimeError(f"on_repositioned: no reposition pending (driver is {self._state.value})")
        self._placed_at = float(t_s)
        return self._send(t_s, restart=self._protocol.full_reset)

    def on_observation(self, t_s: float, x_m: float, y_m: float, visible: bool, in_arena: bool) -> list[Command]:
        """Feed one tracker observation: sim time [s], position [m], visibility flags."""
        if self._state is _State.PENDING:
            return self._next_evaluation(t_s, self._pending_reposition, at_frame=True)
        if self._state is not _State.MEASURING:
            return []
        return self._conclude(t_s, self._protocol.observe(t_s, x_m, y_m, visible, in_arena), at_frame=True)

    def on_time(self, t_s: float) -> list[Command]:
        """Sim time is ``t_s`` [s] (from a timer): voids the evaluation if the tracker went silent."""
        if self._state is not _State.MEASURING:
            return []
        return self._conclude(t_s, self._protocol.check_timeout(t_s))

    def on_cpg_gait(self, t_s: float, x: tuple[float, float, float] | None, restart: bool) -> list[Command]:
        """The CPG reports that gait ``x`` runs from sim time ``t_s`` [s] (``restart``: after an MCU restart).

        ``x`` is None for a gait that is no search point of this run (another frequency, a turn).
        Voids the evaluation under way if, after its gait went out, another gait runs or the
        MCU restarted without being asked to (a restarted cpg_node comes back with its start-up gait).
        Reports stamped before the gait went out are history and change nothing. The first restart
        report of the evaluated gait after a gait sent with ``restart`` is the requested reset,
        whenever it runs (a radio link's latency delays it past the send time).
        """
        if self._state is not _State.MEASURING or t_s < self._t_sent:
            return []
        if restart and x == self._x and self._restart_asked:
            # the reset this driver sent, however late the radio delivered it (link latency)
            self._restart_asked = False
            if self._gait_since is None:
                self._gait_since = float(t_s)
            return []
        if t_s == self._t_sent:
            # The send tick itself still belongs to what ran before (the gait applies from the next
            # tick; a power-on at tick 0), except for a full reset's gait, applied at the reposition tick.
            if x == self._x and self._gait_since is None:
                self._gait_since = float(t_s)
            return []
        if x != self._x:
            what = "a gait that is no point of this run" if x is None else _describe(x)
            return self._abort(t_s, f"cpg_node reported {what} running from t = {t_s:.3f} s on /cpg/gait, "
                                    f"not the evaluated {_describe(self._x)}")
        if restart:
            return self._abort(t_s, f"cpg_node restarted at t = {t_s:.3f} s (an unrequested restart reported on "
                                    f"/cpg/gait)")
        if self._gait_since is None:
            self._gait_since = float(t_s)
        return []

    def on_sim_repositioned(self, t_s: float) -> list[Command]:
        """The sim reports that the robot was placed at sim time ``t_s`` [s] (any caller).

        A reposition this driver did not ask for, at or after the gait went out, voids the
        evaluation under way (a teleport is not a gait's displacement).
        """
        if self._state is not _State.MEASURING or t_s < self._t_sent or t_s == self._placed_at:
            return []
        return self._abort(t_s, f"robot repositioned at t = {t_s:.3f} s by someone else (/sim/repositioned)")

    def on_disturbance(self, t_s: float, reason: str) -> list[Command]:
        """Something other than the gait moved the robot at sim time ``t_s`` [s]: void the evaluation under way."""
        if self._state is not _State.MEASURING:
            return []
        return self._abort(t_s, reason)

    def _abort(self, t_s: float, reason: str) -> list[Command]:
        return self._conclude(t_s, self._protocol.abort(t_s, reason))

    def _conclude(self, t_s: float, outcome: Outcome | None, at_frame: bool = False) -> list[Command]:
        """Store an ended evaluation, tell it if valid, and say what comes next."""
        if outcome is None:
            return []
        assert self._x is not None
        if not outcome.voided:
            assert outcome.t_start_s is not None
            if self._gait_since is None or self._gait_since > outcome.t_start_s + 1e-9:
                since = "never" if self._gait_since is None else f"only from t = {self._gait_since:.3f} s"
                outcome = self._protocol.voided(
                    outcome, f"cpg_node reported the evaluated gait running {since} on /cpg/gait; the window "
                             f"started at t = {outcome.t_start_s:.3f} s (gait lost on the radio?)")
        record = EvaluationRecord.from_outcome(self._index, self._attempt, self._x, outcome, self._wall_clock())
        self._store.append(self._run_id, record)
        if record.voided:
            self._voided += 1
            self._attempt += 1
        else:
            assert record.speed_mps is not None
            self._optimizer.tell(self._x, record.speed_mps)
            self._index += 1
            self._attempt = 0
        commands: list[Command] = [Report(record, self._progress(record))]
        if record.voided and self._attempt >= self._max_attempts:
            commands.append(self._fail_repeated(f"(last: {record.reason})"))
        elif self._optimizer.done:
            commands.append(self._finish(self._optimizer.result()))
        else:
            ahead = self._would_leave is not None and not record.voided and self._would_leave(record)
            reposition = record.voided or self._protocol.needs_reposition or ahead
            commands += self._next_evaluation(t_s, reposition=reposition, at_frame=at_frame)
        return commands

    def _next_evaluation(self, t_s: float, reposition: bool, at_frame: bool = True) -> list[Command]:
        """Start the next evaluation now if ``t_s`` is a frame that suits it, else at the next one that does."""
        aligned = not (reposition and self._protocol.full_reset) or round(t_s * NS_PER_S) % self._reset_every_ns == 0
        if not (at_frame and aligned):
            self._state, self._pending_reposition = _State.PENDING, reposition
            return []
        if reposition:
            self._state = _State.REPOSITIONING
            return [Reposition(self._index, self._attempt)]
        return self._send(t_s)

    def _send(self, t_s: float, restart: bool = False) -> list[Command]:
        a, phi, gain = (float(c) for c in self._optimizer.ask())
        self._x = (a, phi, gain)
        self._protocol.begin(t_s)
        self._state = _State.MEASURING
        self._t_sent = float(t_s)
        self._gait_since = None
        self._restart_asked = restart
        if not restart:
            return [SendGait(self._x, self._index, self._attempt)]
        # the restart gait, reported running from the reposition tick itself
        return [SendGait(self._x, self._index, self._attempt, restart=True, apply_at_s=float(t_s))]

    def _progress(self, record: EvaluationRecord) -> Progress:
        best = self._optimizer.result()
        return Progress(
            index=record.index,
            attempt=record.attempt,
            x=record.x,
            speed_mps=record.speed_mps,
            speed_blps=record.speed_blps,
            voided=record.voided,
            reason=record.reason,
            best_x=best.best_x,
            best_speed_mps=best.best_value,
            best_speed_blps=None if best.best_value is None else best.best_value / BODY_LENGTH_M,
            evaluations=best.evaluations,
            voided_evaluations=self._voided,
        )

    def _fail_repeated(self, detail: str) -> Finished:
        message = f"failed: evaluation {self._index} was voided {self._attempt} times in a row {detail}"
        return self._finish(replace(self._optimizer.result(), status=Status.FAILED, message=message))

    def _finish(self, result: Result) -> Finished:
        self._store.mark_finished(self._run_id, result.status, result.message)
        self._state = _State.FINISHED
        self._result = result
        return Finished(result)


def _describe(x: tuple[float, float, float] | None) -> str:
    if x is None:
        return "gait None"
    return f"gait (A = {x[0]:.4f} rad, Phi = {x[1]:.4f}, alpha_1 = {x[2]:.4f})"


def resume_optimizer(store: RunStore, run_id: str) -> AskTellOptimizer:
    """A fresh optimizer of run ``run_id`` with the run's valid evaluations replayed.

    Raises ``ValueError`` if the valid indices are not exactly 0..k-1 or the log
    does not replay into the stored optimizer settings.
    """
    run = store.run(run_id)
    valid = store.evaluations(run_id, include_voided=False)
    indices = [r.index for r in valid]
    if indices != list(range(len(valid))):
        raise ValueError(f"run {run_id!r}: valid evaluation indices are {indices}, not 0..{len(valid) - 1}")
    optimizer = make_optimizer(run.optimizer, **run.optimizer_settings)
    history: list[tuple[tuple[float, float, float], float]] = []
    for r in valid:
        assert r.speed_mps is not None
        history.append((r.x, r.speed_mps))
    return replay(optimizer, history)
