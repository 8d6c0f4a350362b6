"""The head microcontroller: a CPG integrator behind the radio inbox.

Gaits arrive at any time (radio link, operator); each carries the earliest sim
time at which it may be applied. At every control tick the MCU first applies,
in arrival order, every received gait whose time has come, then integrates one
10 ms step and outputs the setpoints. This is the rule that makes the lockstep
graph deterministic (a gait stamped for tick k is applied exactly at tick k,
whenever it arrived before) and that the in-process runner shares.

``step_ticks`` computes a run of ticks at once, bit for bit as ``step`` tick by
tick: with the fixed-point integrator, one call of the C firmware per stretch
of ticks between two gait changes.

``hold_until_gait`` (the CPG node's default): the real robot waits for its radio. An MCU that
powers on with nothing received holds still: it runs its power-on gait with zero amplitudes
(``held``), whose setpoints are exactly 0 rad, until the first gait arrives, which then grows
from zero as any amplitude change does. An MCU that has a gait in its inbox at its first tick
(every study sends its first gait before the first tick is computed) powers on as without the
hold, so no study result changes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from cpg_node.fixed_point import FixedPointCpg
from cpg_node.model import FloatCpg
from cpg_node.oscillators import OscillatorConfig, OscillatorCpg, validate_oscillator
from lab_core.gait import GaitParams
from lab_core.robot import N_JOINTS, NS_PER_S, TICK_NS

Integrator = Literal["fixed_point", "float64"]
INTEGRATORS: tuple[str, ...] = ("fixed_point", "float64")

_NEVER = float("inf")
"""The due time of an empty inbox: later than every ``now_ns``."""


def check_apply_time(stamp_ns: int, nanosec: int, clock_ns: int, max_lead_ns: int) -> None:
    """A gait's header stamp against the MCU's clock; raises ValueError naming the field and the bound.

    ``stamp_ns``: the stamp [ns of sim time]; ``nanosec``: its nanosec field (< 1e9 in a valid
    stamp); ``clock_ns``: the MCU's sim time now [ns]; ``max_lead_ns``: how far ahead it may be [ns].
    A stamp in the past is valid: the gait applies at the next tick.
    """
    if not 0 <= nanosec < NS_PER_S:
        raise ValueError(f"header.stamp.nanosec = {nanosec}, allowed 0..{NS_PER_S - 1}")
    if stamp_ns < 0:
        raise ValueError(f"header.stamp = {stamp_ns / NS_PER_S:.3f} s, allowed >= 0 (sim time)")
    if stamp_ns > clock_ns + max_lead_ns:
        raise ValueError(f"header.stamp = {stamp_ns / NS_PER_S:.3f} s is {(stamp_ns - clock_ns) / NS_PER_S:.3f} s ahead "
                         f"of the MCU's clock ({clock_ns / NS_PER_S:.3f} s), allowed at most "
                         f"{max_lead_ns / NS_PER_S:g} s ahead (max_gait_lead_s)")


@dataclass(frozen=True)
class Change:
    """A gait change ahead: from control tick ``tick`` the MCU runs ``gait`` (``restart``: oscillators reset
    first); ``next_tick``: the tick of the change after it, or the end of the range asked about."""

    tick: int
    gait: GaitParams
    restart: bool
    next_tick: int


def held(gait: GaitParams) -> GaitParams:
    """``gait`` with zero amplitudes: the oscillators keep their phases, every setpoint is 0 rad."""
    return gait.with_changes(amplitude_left_rad=0.0, amplitude_right_rad=0.0)


class HeadMcu:
    """One CPG integrator plus the inbox of pending gaits (times in integer ns of sim time)."""

    def __init__(self, gait: GaitParams, integrator: Integrator = "fixed_point",
                 oscillator: str | OscillatorConfig = "phase", hold_until_gait: bool = False) -> None:
        """``hold_until_gait``: power on held still unless a gait was received (module docstring).
        ``oscillator``: ``phase`` (seed 000's model, either integrator) or one of seed 001's models
        (:mod:`cpg_node.oscillators`; a name runs its defaults, an ``OscillatorConfig`` fitted values).
        The integer arithmetic exists for ``phase`` only: the seed 001 models run float64 Euler
        whatever ``integrator`` says, and ``integrator_name`` is then ``float64``."""
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator = {integrator!r}, allowed: {', '.join(INTEGRATORS)}")
        if not isinstance(oscillator, OscillatorConfig):
            validate_oscillator(oscillator)
        self.oscillator_name = oscillator.model if isinstance(oscillator, OscillatorConfig) else oscillator
        self._cpg: FixedPointCpg | FloatCpg | OscillatorCpg
        if self.oscillator_name != "phase":
            integrator = "float64"
            self._cpg = OscillatorCpg(gait, oscillator)
        else:
            self._cpg = FixedPointCpg(gait) if integrator == "fixed_point" else FloatCpg(gait)
        self.integrator_name = integrator
        self._inbox: list[tuple[int, GaitParams, bool]] = []
        self._next_due: float = _NEVER  # the earliest not_before_ns in the inbox
        self._booted = False
        self._hold = bool(hold_until_gait)
        self.on_apply: Callable[[int, GaitParams, bool], None] | None = None
        """Called as ``on_apply(tick_ns, gait, restart)`` when a gait starts running: at the first tick
        (the power-on gait, ``restart`` True) and at each tick where a received gait is applied. The
        node reports it on /cpg/gait: what runs, from when (a queued gait is not running yet)."""
        cpg = self._cpg
        fixed_point = isinstance(cpg, FixedPointCpg)
        self._advance: Callable[[], np.ndarray] = cpg.step_setpoints if fixed_point else self._float_step
        self._step_rows: Callable[[np.ndarray], None] | None = cpg.step_rows if fixed_point else None

    @property
    def cpg(self) -> FixedPointCpg | FloatCpg | OscillatorCpg:
        """The integrator (fixed for the MCU's life)."""
        return self._cpg

    @property
    def gait(self) -> GaitParams:
        """The gait used by the last (and next) step."""
        return self._cpg.params

    @property
    def pending(self) -> int:
        return len(self._inbox)

    def receive(self, gait: GaitParams, not_before_ns: int = 0, restart: bool = False) -> None:
        """Queue a validated gait; it is applied at the first tick at or after ``not_before_ns``.

        ``restart``: the oscillators also go back to their power-on state (the travelling
        wave of ``gait``, zero amplitudes) at that tick, as after a reset of the MCU. The
        ``simulation`` protocol's reset uses it, so that an evaluation after a reset does
        not depend on what ran before.
        """
        not_before_ns = int(not_before_ns)
        self._inbox.append((not_before_ns, gait, bool(restart)))
        if not_before_ns < self._next_due:
            self._next_due = not_before_ns

    def next_change(self, first_tick: int, n_ticks: int) -> Change | None:
        """The first gait change :meth:`step_ticks` ``(first_tick, n_ticks)`` would make, without making it.

        A change is what :attr:`on_apply` reports: the power-on at the first tick, or a received gait
        becoming due. Lockstep uses it to report a change before computing past it.
        """
        stop = first_tick + n_ticks
        due = {max(first_tick, -(-t // TICK_NS)) for t, _, _ in self._inbox}  # ceil: the first tick at/after
        ticks = sorted(t for t in due | ({first_tick} if not self._booted else set()) if t < stop)
        if not ticks:
            return None
        tick = ticks[0]
        applied = [(g, r) for t, g, r in self._inbox if t <= tick * TICK_NS]
        gait = applied[-1][0] if applied else self._power_on_gait() if not self._booted else self._cpg.params
        restart = not self._booted or any(r for _, r in applied)
        return Change(tick, gait, restart, ticks[1] if len(ticks) > 1 else stop)

    def crystal(self):
        """The C firmware, whose crystal (``start_clock``: a timer thread without Python's lock) can step this MCU in
        real time; None where the MCU is not the C fixed-point program (float64, seed 001's models, numpy)."""
        cpg = self._cpg
        firmware = cpg.firmware if isinstance(cpg, FixedPointCpg) else None
        return firmware if hasattr(firmware, "start_clock") else None

    def prepare(self, now_ns: int) -> None:
        """What :meth:`step` does before it integrates: power on, then apply the gaits due at sim time ``now_ns``,
        so that the next step (the crystal's) runs them."""
        if not self._booted:
            self._boot(now_ns)
        if now_ns >= self._next_due:
            self._apply_due(now_ns)

    def step(self, now_ns: int) -> np.ndarray:
        """Apply the gaits that are due at sim time ``now_ns``, integrate 10 ms, return setpoints [rad]."""
        self.prepare(now_ns)
        return self._advance()

    def step_ticks(self, first_tick: int, n_ticks: int) -> np.ndarray:
        """Setpoints of control ticks ``first_tick`` .. ``first_tick + n_ticks - 1``, shape (n_ticks, N_JOINTS) [rad].

        Bit for bit the same as ``step(t * TICK_NS)`` for each tick t in turn (lockstep batches).
        The fixed-point integrator computes each stretch of ticks without a gait
        change in one firmware call; the run is split at every tick where a
        pending gait becomes due.
        """
        out = np.empty((n_ticks, N_JOINTS))
        if not self._booted and n_ticks > 0:
            self._boot(first_tick * TICK_NS)
        step_rows = self._step_rows
        if step_rows is not None and n_ticks > 0 and (first_tick + n_ticks - 1) * TICK_NS < self._next_due:
            step_rows(out)  # the common case: no gait becomes due in the run
            return out
        if step_rows is None or not n_ticks:
            for i in range(n_ticks):
                out[i] = self.step((first_tick + i) * TICK_NS)
            return out
        i = 0
        while True:
            now_ns = (first_tick + i) * TICK_NS
            if now_ns >= self._next_due:
                self._apply_due(now_ns)
            # up to the first tick t with t * TICK_NS >= the next due time (ceiling division): > i,
            # as nothing left in the inbox is due at tick i
            stop = min(n_ticks, -(-self._next_due // TICK_NS) - first_tick) if self._inbox else n_ticks
            step_rows(out[i:stop])
            if stop == n_ticks:
                return out
            i = stop

    def _apply_due(self, now_ns: int) -> None:
        """Apply the last-received of the gaits due at ``now_ns`` and drop them all from the inbox."""
        due = [(g, r) for t, g, r in self._inbox if t <= now_ns]
        if due:
            self._inbox = [e for e in self._inbox if e[0] > now_ns]
            self._next_due = min((e[0] for e in self._inbox), default=_NEVER)
            gait, restart = due[-1][0], any(r for _, r in due)
            self._cpg.set_params(gait)
            if restart:
                self._cpg.reset()
            if self.on_apply is not None:
                self.on_apply(now_ns, gait, restart)

    def _power_on_gait(self) -> GaitParams:
        """What the first tick runs: the constructor's gait, or with the hold and an empty inbox, it held."""
        gait = self._cpg.params
        return held(gait) if self._hold and not self._inbox else gait

    def _boot(self, now_ns: int) -> None:
        self._booted = True
        gait = self._power_on_gait()
        if gait != self._cpg.params:
            self._cpg.set_params(gait)  # same phase lag: the power-on state (the wave) is the same
        if self.on_apply is not None:
            self.on_apply(now_ns, gait, True)

    def _float_step(self) -> np.ndarray:
        self._cpg.step()
        return self._cpg.setpoints_rad
