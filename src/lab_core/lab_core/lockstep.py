"""The lockstep protocol and the tick's step order, as state machines (ROS-free).

One definition, used twice: the lockstep graph's nodes feed these objects from
DDS messages, the in-process runner calls them directly. Either way a control
tick k goes through the same five steps, in this order:

1. **wait** — the sim (the bridge) has the state of tick k and no setpoints for
   it: it waits and announces the state the lab needs (``/sim/tick``: the tick,
   the LED, every dof). With participants it only ever waits at frame ticks;
2. **frame** — the tracker takes the frame due at k (if one is) and
   acknowledges ``(k, next frame tick)`` on ``/lockstep/ack``; this also tells
   the gate where the bridge waits (:meth:`CpgGate.on_wait`), so the CPG needs
   ``/sim/tick`` only when the tracker is not a participant;
3. **react** — every other participant handles the observation (the optimizer
   stores the record, sends the next gait stamped k + 1 and sees the CPG accept
   it, or repositions the robot) and acknowledges k;
4. **compute** — once every participant acknowledged frame k, the CPG's
   :class:`CpgGate` releases ticks k .. (next frame tick - 1): no gait can
   arrive for them (a gait from frame k applies from k + 1 and is in the MCU's
   inbox before the optimizer acknowledges). The MCU computes them in one batch
   and sends them (``/lockstep/setpoints``). If the MCU would start running
   another gait in them (a switch, a restart: a ``/cpg/gait`` report), it first
   reports the change and computes nothing until every participant that reads
   the reports (:data:`REPORT_READERS`, the optimizer) has acknowledged that
   report (:func:`report_key`, :meth:`CpgGate.may_run_change`): so what the
   robot runs is known to the optimizer before any frame after the change is
   measured, by construction and whatever the DDS delays (a restarted CPG's
   report can reach the optimizer seconds late, while discovery matches the new
   publisher), and a gait that arrives meanwhile (the optimizer's reset after it
   voided) still applies where it was asked to;
5. **step** — the bridge's :class:`SetpointBuffer` holds them; the sim steps
   through every tick it has setpoints for and waits again (step 1) at the next
   frame tick.

So the only round trips are the ones the science needs: one per tracker frame,
the frame's own chain sim -> tracker -> optimizer -> CPG -> sim. A message that
is lost is repaired by the bridge's re-announcement of the tick it waits at:
the tracker and the optimizer acknowledge a frame they already handled again,
the gate re-sends what it already computed (:meth:`CpgGate.on_wait`).
"""

from __future__ import annotations

import hashlib
from bisect import bisect_left, bisect_right
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from lab_core.gait import GaitParams
from lab_core.robot import N_JOINTS

TRACKER = "tracker_node"
"""The participant that takes frames and announces the next frame tick."""
OPTIMIZER = "optimizer_node"
"""The participant that reacts to each observation."""
OPERATOR = "operator"
"""The operator node (optimizer_node's ``operator``), a participant where it drives a lockstep graph."""

REPORT_READERS = frozenset({OPTIMIZER})
"""Participants that must have handled the CPG's report of a gait change before the sim steps past it."""

LOOKAHEAD_TICKS = 10
"""Without participants nobody sends gaits: how many ticks the CPG computes per announcement."""

FRAMES_AHEAD = 8
"""How many frames the CPG may release past the last one the tracker acknowledged, where only the tracker
must acknowledge them (its observation is a pure function of the frame: nothing it does changes a tick).
The CPG's ``lockstep_frames_ahead`` parameter; 1 is one round of messages per frame."""

MAX_FRAMES_AHEAD = 16
"""The most ``frames_ahead`` may be: the tracker names its next frame tick and the ``MAX_FRAMES_AHEAD - 1`` after it
in each acknowledgement."""

MAX_FRAME_GAP_TICKS = 6000
"""Largest step from a frame tick to the next one an acknowledgement may name (60 s of sim time:
a tracker at 1/60 Hz); more would have the CPG compute (and the bridge buffer) a run of ticks
nobody asked for."""


def report_key(tick_ns: int, gait: GaitParams, restart: bool) -> int:
    """The identity of one ``/cpg/gait`` report [0 .. 2**63): a hash of its sim time [ns], gait and restart flag.

    ``gait``: a :class:`GaitParams` or anything with its five fields (a GaitParameters message).
    The CPG and the optimizer compute it from the same fields (the message carries them exactly),
    so an acknowledgement names one report; a restarted CPG's report at the same tick with its
    power-on gait has another key.
    """
    fields = (int(tick_ns), *(float(v) for v in (gait.frequency_hz, gait.amplitude_left_rad, gait.amplitude_right_rad,
                                                 gait.phase_lag_cycles, gait.amplitude_gain)), bool(restart))
    digest = hashlib.blake2b(repr(fields).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little") >> 1


@dataclass(frozen=True)
class Batch:
    """Setpoints for ticks ``first_tick`` .. ``first_tick + len(rows) - 1``, rows (n, N_JOINTS) [rad]."""

    first_tick: int
    rows: np.ndarray

    @property
    def ticks(self) -> range:
        return range(self.first_tick, self.first_tick + len(self.rows))

    @property
    def stop(self) -> int:
        """The tick after the last row (``ticks.stop``, without building the range)."""
        return self.first_tick + len(self.rows)


class CpgGate:
    """The CPG's side of the barrier: which ticks the MCU may compute now (step 4).

    ``participants`` must each acknowledge every frame tick; the tracker's
    acknowledgement also names the next frame tick. The first frame is at tick 0
    (a tracker's frame index 0 is due at sim time 0). Without participants the
    gate releases :data:`LOOKAHEAD_TICKS` ticks whenever the bridge waits.

    Reports: the MCU computes ticks in which it starts running another gait only once every
    participant of :data:`REPORT_READERS` has named that change's report (its :func:`report_key`)
    in an acknowledgement (:meth:`may_run_change`).
    """

    def __init__(self, participants: Iterable[str], lookahead_ticks: int = LOOKAHEAD_TICKS,
                 frames_ahead: int = 1) -> None:
        """``frames_ahead``: with the tracker the only participant that must act on its frames (every other
        participant acknowledges each frame before the gate passes it), the gate releases ticks up to that many
        frames past the tracker's last acknowledged frame, one batch per frame (the bridge announces each frame
        tick as it passes it): fewer rounds of messages, the same ticks, frames and messages. 1: a round per frame."""
        self.participants = frozenset(p for p in participants if p)
        self.report_readers = self.participants & REPORT_READERS
        """Participants that must acknowledge a gait change's report before the MCU computes past it."""
        if lookahead_ticks < 1:
            raise ValueError(f"lookahead_ticks = {lookahead_ticks!r}, allowed >= 1")
        if not 1 <= frames_ahead <= MAX_FRAMES_AHEAD:
            raise ValueError(f"frames_ahead = {frames_ahead!r}, allowed 1..{MAX_FRAMES_AHEAD}")
        self.lookahead_ticks = lookahead_ticks
        self.frames_ahead = frames_ahead
        self._acting = self.participants - {TRACKER}  # participants that must acknowledge every frame first
        self._horizon: dict[str, int] = {}  # an acting participant's latest horizon_tick (0: none)
        self.computed_through = -1
        """The last tick released (its setpoints computed and sent)."""
        self.frame_tick = 0
        """The frame tick the gate has released up to (participants only): it waits for the acknowledgements
        that let it pass this frame."""
        self._known: list[int] = []  # frame ticks the tracker acknowledged or named, ascending
        self._acked: dict[str, int] = {}
        self._last_wait: int | None = None  # the tick of the last on_wait (a second one there repairs)
        self._sent: list[Batch] = []  # what the bridge may still ask again: ticks >= its waiting tick
        self._bridge_tick: int | None = None
        self.pending_report: tuple[int, int] | None = None
        """(tick, :func:`report_key`) of the reported gait change the gate waits to hear acknowledged."""
        self._reports_handled: dict[str, int] = {}  # reader -> the report key it named last
        self.restarted = False
        """The last :meth:`on_wait` found the sim somewhere the gate did not expect it (restart, jump)."""

    # --- inputs ----------------------------------------------------------------------
    def check_ack(self, participant: str, tick: int, next_tick: int = 0, ahead_ticks: Iterable[int] = (),
                  horizon_tick: int = 0) -> None:
        """Raise ValueError (naming the field and its bound) for an acknowledgement no participant sends.

        ``next_tick`` is 0 or within ``tick + 1 .. tick + MAX_FRAME_GAP_TICKS``; ``ahead_ticks`` at most
        ``MAX_FRAMES_AHEAD - 1`` ticks, each 1 .. MAX_FRAME_GAP_TICKS after the one before; ``horizon_tick`` 0 or
        within ``tick + 1 .. tick + MAX_FRAME_GAP_TICKS``; a participant other
        than the tracker acknowledges frames the bridge reached, at most ``MAX_FRAME_GAP_TICKS``
        past the frame the gate waits at (once the gate knows where the bridge is: a restarted
        CPG may hear the optimizer before the tracker).
        """
        if next_tick and not tick < next_tick <= tick + MAX_FRAME_GAP_TICKS:
            raise ValueError(f"next_tick = {next_tick} from {participant!r} at tick {tick}, allowed 0 or "
                             f"{tick + 1}..{tick + MAX_FRAME_GAP_TICKS}")
        if horizon_tick and not tick < horizon_tick <= tick + MAX_FRAME_GAP_TICKS:
            raise ValueError(f"horizon_tick = {horizon_tick} from {participant!r} at tick {tick}, allowed 0 or "
                             f"{tick + 1}..{tick + MAX_FRAME_GAP_TICKS}")
        ahead = [int(t) for t in ahead_ticks]
        if len(ahead) >= MAX_FRAMES_AHEAD:
            raise ValueError(f"ahead_ticks has {len(ahead)} ticks from {participant!r}, allowed at most "
                             f"{MAX_FRAMES_AHEAD - 1}")
        before = next_tick
        for i, t in enumerate(ahead):
            if not before < t <= before + MAX_FRAME_GAP_TICKS:
                raise ValueError(f"ahead_ticks[{i}] = {t} from {participant!r}, allowed {before + 1}.."
                                 f"{before + MAX_FRAME_GAP_TICKS} (after {'next_tick' if i == 0 else f'ahead_ticks[{i - 1}]'})")
            before = t
        if (participant in self.participants and participant != TRACKER and self._bridge_tick is not None
                and tick > self.frame_tick + MAX_FRAME_GAP_TICKS):
            raise ValueError(f"tick = {tick} from {participant!r}, allowed at most {self.frame_tick + MAX_FRAME_GAP_TICKS} "
                             f"(the gate waits at frame tick {self.frame_tick})")

    def on_ack(self, participant: str, tick: int, next_tick: int = 0, gait_report: int = -1,
               ahead_ticks: Iterable[int] = (), horizon_tick: int = 0) -> None:
        """A participant finished frame ``tick``; the tracker says its next frame is at ``next_tick`` and the
        ones after it at ``ahead_ticks`` (ascending; as many as it knows the gate may use).

        ``gait_report``: a report reader's latest handled gait report (its :func:`report_key`; -1 none).
        ``horizon_tick``: the participant acts on no frame before that tick (0: it may act on the next one), so
        the gate passes those frames without its acknowledgement; its latest acknowledgement's word counts.
        """
        if participant not in self.participants:
            return
        self._horizon[participant] = int(horizon_tick)
        if participant in self.report_readers and gait_report >= 0:
            self._reports_handled[participant] = gait_report
        if participant == TRACKER and next_tick > tick >= self._acked.get(TRACKER, -1):
            # the frames from its latest word on (a restarted tracker may frame at other ticks)
            later = [tick, next_tick]
            for t in ahead_ticks:
                if int(t) <= later[-1]:
                    break
                later.append(int(t))
            self._known = self._known[:bisect_left(self._known, tick)] + later  # ascending: the frames before tick
        self._acked[participant] = max(self._acked.get(participant, -1), tick)

    def on_wait(self, tick: int) -> tuple[Batch, ...]:
        """The bridge waits at ``tick``: what was already sent for ``tick`` onwards, to send again.

        Empty in the normal case (``tick`` is the first tick not yet released).
        Non-empty when a batch was lost (the bridge re-announces). A ``tick`` that
        is neither (the sim restarted or jumped) resets the gate to resume there,
        and sets :attr:`restarted`.
        """
        repeat, self._last_wait = tick == self._last_wait, tick
        self._bridge_tick = tick
        self._sent = [b for b in self._sent if b.stop > tick]
        covered = bool(self._sent) and self._sent[0].first_tick <= tick
        self.restarted = tick != self.computed_through + 1 and not covered
        if self.restarted:
            self.computed_through, self._sent = tick - 1, []
            self.frame_tick, self._known, self._acked, self._horizon = tick, [], {}, {}
            self.pending_report = None
        # Covered, at the first tick of a batch, the first time: the bridge passes a frame tick it has the next
        # batch for (frames ahead), or that batch is on its way. Announced there again (its resend timer), or
        # inside a batch: it was lost.
        if not covered or (not repeat and self._sent[0].first_tick == tick):
            return ()
        return tuple(Batch(max(b.first_tick, tick), b.rows[max(0, tick - b.first_tick):]) for b in self._sent)

    # --- decisions -------------------------------------------------------------------
    def releasable(self) -> range:
        """Ticks the MCU may compute now; empty while waiting for acknowledgements (or the bridge).

        Where the MCU would start another gait in them, ask :meth:`may_run_change` first."""
        first = self.computed_through + 1
        if not self.participants:
            if self._bridge_tick is None or self._bridge_tick < first:
                return range(first, first)
            return range(first, self._bridge_tick + self.lookahead_ticks)
        known = self._known  # ascending, so the first frame after a tick is one bisection away
        while self._passable(self.frame_tick):
            i = bisect_right(known, self.frame_tick)
            if i == len(known):
                break
            self.frame_tick = known[i]
        if len(known) > 2 * MAX_FRAMES_AHEAD:  # the frames behind the tracker and the MCU are history
            floor = min(first, self._acked.get(TRACKER, first))
            known = self._known = known[bisect_left(known, floor):]
        # one batch per frame: the bridge announces the end of each batch (a frame tick) as it passes it
        i = bisect_right(known, first)
        stop = known[i] if i < len(known) else self.frame_tick
        return range(first, max(first, min(stop, self.frame_tick)))

    def may_run_change(self, tick: int, key: int) -> bool:
        """The MCU would start running another gait at ``tick`` (its report's :func:`report_key`: ``key``).

        True when every report reader has named that report (compute on); False: wait, the
        report is :attr:`pending_report` until its acknowledgement comes (:meth:`on_ack`).
        """
        if all(self._reports_handled.get(p) == key for p in self.report_readers):
            self.pending_report = None
            return True
        self.pending_report = (tick, key)
        return False

    def sent(self, batch: Batch) -> None:
        """The MCU computed ``batch`` (the range :meth:`releasable` gave, or its start) and it went out."""
        if batch.first_tick != self.computed_through + 1:
            raise ValueError(f"batch starts at tick {batch.first_tick}, expected {self.computed_through + 1}")
        self.computed_through = batch.stop - 1
        self._sent.append(batch)

    def waiting_for(self) -> list[str]:
        """Participants that have not acknowledged the frame the gate waits at, or its pending report (for logs)."""
        if self.pending_report is not None:
            return sorted(p for p in self.report_readers if self._reports_handled.get(p) != self.pending_report[1])
        return self._blocking(self.frame_tick)

    def _passable(self, frame: int) -> bool:
        """No participant holds the gate at ``frame`` (:meth:`_blocking` is empty), without building the list."""
        return not self._tracker_holds(frame) and not (self._acting and any(self._holds(p, frame) for p in self._acting))

    def _blocking(self, frame: int) -> list[str]:
        """The participants whose acknowledgement the gate needs before it releases ticks past ``frame``."""
        return sorted([p for p in self._acting if self._holds(p, frame)]
                      + ([TRACKER] if self._tracker_holds(frame) else []))

    def _holds(self, participant: str, frame: int) -> bool:
        """An acting participant holds ``frame`` until it acknowledged it, unless it said it acts on no frame before
        a later tick (its horizon)."""
        return self._acked.get(participant, -1) < frame and frame >= self._horizon.get(participant, 0)

    def _tracker_holds(self, frame: int) -> bool:
        """The tracker holds ``frame`` until it acknowledged it, or with ``frames_ahead`` > 1 one at most
        ``frames_ahead`` - 1 frames before it."""
        if TRACKER not in self.participants:
            return False
        tracked = self._acked.get(TRACKER, -1)
        if tracked >= frame:
            return False
        if tracked < 0 or self.frames_ahead == 1:
            return True
        return bisect_right(self._known, frame) - bisect_right(self._known, tracked) >= self.frames_ahead  # ascending


@dataclass(frozen=True)
class Ack:
    """One acknowledgement on ``/lockstep/ack`` (LockstepAck's fields)."""

    participant: str
    tick: int
    next_tick: int = 0
    gait_report: int = -1


class Participant:
    """A participant's side of the barrier (steps 2-3), ROS-free: which frame to acknowledge, and when.

    The node calls :meth:`seen` for every frame it receives (the tick where the bridge waits). A new
    frame is handled, then :meth:`done` gives its :class:`Ack` (the node may wait until its own work on
    the frame is carried out). A frame seen again after it was acknowledged (the bridge re-announced it:
    an acknowledgement was lost, or the CPG restarted and needs it again) is answered at once with the
    same acknowledgement (:meth:`seen` returns it). A report reader (the optimizer) also calls
    :meth:`report_handled` for each ``/cpg/gait`` report; :meth:`done` then names it, with the report's
    own tick when no frame is pending (the gate has released that tick already: no frame is acknowledged).
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self._pending: int | None = None  # the frame seen and being handled
        self._acked: tuple[int, int] | None = None  # (tick, next_tick) of the frame acknowledged last
        self._report = -1  # report_key of the last /cpg/gait report handled
        self._report_tick: int | None = None  # its tick, while no acknowledgement has named it yet

    @property
    def pending(self) -> int | None:
        """The frame being handled (seen, not yet acknowledged)."""
        return self._pending

    def seen(self, tick: int) -> Ack | None:
        """Frame ``tick`` arrived: an :class:`Ack` to send again now if it was acknowledged already,
        else None (a new frame: handle it, then call :meth:`done`)."""
        if self._acked is not None and self._acked[0] == tick and self._pending is None:
            return Ack(self.name, tick, self._acked[1], self._report)
        self._pending = tick
        return None

    def begin(self, tick: int) -> None:
        """Frame ``tick`` is new (not a repeat: the caller knows, e.g. sim time went back): handle it, then :meth:`done`."""
        self._pending = tick

    def report_handled(self, tick: int, key: int) -> None:
        """The ``/cpg/gait`` report of tick ``tick`` (its :func:`report_key`) is handled."""
        self._report, self._report_tick = key, tick

    def done(self, next_tick: int = 0) -> Ack | None:
        """The node has carried out its work: the acknowledgement due now (the pending frame's, or one
        naming a report handled since the last), or None. ``next_tick``: the tracker's next frame tick."""
        if self._pending is not None:
            tick, self._pending = self._pending, None
            self._acked = (tick, next_tick)
        elif self._report_tick is not None:
            tick = self._report_tick
        else:
            return None
        self._report_tick = None
        return Ack(self.name, tick, next_tick, self._report)

    def handled(self, tick: int, next_tick: int = 0) -> Ack:
        """Frame ``tick`` was new and is handled at once (a participant that answers in the same
        callback, the tracker): its acknowledgement."""
        self.begin(tick)
        ack = self.done(next_tick)
        assert ack is not None
        return ack

    def report_only(self) -> Ack | None:
        """An acknowledgement naming the last report handled and no frame (the pending frame stays
        pending: a participant that holds the sim), or None if no report waits to be named."""
        if self._report_tick is None:
            return None
        tick, self._report_tick = self._report_tick, None
        return Ack(self.name, tick, 0, self._report)


class SetpointBuffer:
    """The bridge's side (step 5): setpoints received, by tick, until the sim steps through them."""

    def __init__(self) -> None:
        self._rows: dict[int, np.ndarray] = {}
        self._ends: set[int] = set()  # the tick after each batch's last row: frame ticks, with participants

    def receive(self, batch: Batch, current_tick: int) -> None:
        """Keep the rows of ``batch`` for ticks the sim has not passed (repeats overwrite with equal rows).

        Rows of ticks before ``current_tick`` are dropped, received now or before. A batch that
        starts more than MAX_FRAME_GAP_TICKS past ``current_tick`` is refused (ValueError): the
        CPG computes from where the sim waits, and such rows would pile up unused.
        """
        if batch.rows.ndim != 2 or batch.rows.shape[1] != N_JOINTS:
            raise ValueError(f"setpoint rows have shape {batch.rows.shape}, expected (n, {N_JOINTS})")
        if batch.first_tick > current_tick + MAX_FRAME_GAP_TICKS:
            raise ValueError(f"first_tick = {batch.first_tick}, allowed at most {current_tick + MAX_FRAME_GAP_TICKS} "
                             f"(the sim is at tick {current_tick})")
        for stale in [t for t in self._rows if t < current_tick]:
            del self._rows[stale]
        self._ends = {t for t in self._ends if t >= current_tick}
        self._ends.add(batch.stop)
        first = max(batch.first_tick, current_tick)
        self._rows.update(zip(range(first, batch.stop), batch.rows[first - batch.first_tick:], strict=True))

    def pop(self, tick: int) -> np.ndarray | None:
        """The setpoints of ``tick``, if here (the hot path: one dict lookup)."""
        return self._rows.pop(tick, None)

    def pop_run(self, tick: int) -> np.ndarray | None:
        """The setpoints of ``tick`` and the ticks after it up to the next batch end (exclusive) or the first tick
        without, popped, as one (n, N_JOINTS) array; None if ``tick`` has none."""
        rows = []
        while (row := self._rows.pop(tick, None)) is not None:
            rows.append(row)
            tick += 1
            if tick in self._ends:
                break
        return np.stack(rows) if rows else None

    def has(self, tick: int) -> bool:
        return tick in self._rows

    def passes_end(self, tick: int) -> bool:
        """``tick`` ends a batch and the next batch is here: the bridge passes a frame tick it announces."""
        return tick in self._ends and tick in self._rows
