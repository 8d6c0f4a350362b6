"""The in-process runner: the graph's core objects in one Python loop, no DDS.

The embedded fast path for sweeps, benchmarks and tests. It runs the lockstep
protocol's own state machines (:mod:`lab_core.lockstep`: the CPG's gate, the
bridge's setpoint buffer) with function calls where the graph has messages, so
each control tick goes through the same five steps in the same order:

1. wait: no setpoints for tick k, the lab waits (only ever at frame ticks);
2. frame: the tracker takes the frame due at k and acknowledges it to the gate;
3. react: whoever watches the observation queues a gait for tick k + 1 (the
   optimizer's radio message) or repositions the robot;
4. compute: the gate releases ticks k .. next frame tick - 1, the head MCU
   computes them in one batch (applying each gait at its tick);
5. step: the sim steps through them, one 10 ms control tick per row.

So for the same inputs it gives the same head trajectory as the lockstep graph,
bit for bit (a test checks it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from amphibot.evaluation_cache import EvaluationCache, Segment, evaluation_key
from cpg_node.mcu import HeadMcu
from cpg_node.oscillators import OscillatorConfig
from lab_core.gait import OPERATOR_GAIT, GaitParams
from lab_core.link import RadioInbox, RadioLink, apply_time_ns, gait_key
from lab_core.lockstep import MAX_FRAME_GAP_TICKS, TRACKER, Batch, CpgGate, SetpointBuffer
from lab_core.robot import NS_PER_S, TICK_NS, TRACKER_RATE_HZ
from lab_core.worlds import get_world
from optimizer_node.campaign import Request, gait_of, in_arena, open_driver, point_of
from optimizer_node.driver import (
    EvaluationDriver,
    Finished,
    Progress,
    Report,
    Reposition,
    SendGait,
    frame_pattern_ticks,
)
from optimizer_node.store import RunStore
from sim_bridge.robot import RobotSpec
from sim_bridge.sim import Simulation
from tracker_node.head import HeadTracker
from tracker_node.observation import Observation


class InProcessLab:
    """Sim + head MCU + tracker (head mode) stepped together; see the module docstring."""

    def __init__(self, world: str = "flat", gait: GaitParams = OPERATOR_GAIT, *, integrator: str = "fixed_point",
                 noise_std_m: float = 0.0, seed: int = 0, physics_dt_s: float = 0.001,
                 spec: RobotSpec | None = None, frame_rate_hz: float = TRACKER_RATE_HZ, follow: bool = False,
                 oscillator: str | OscillatorConfig = "phase", link: RadioLink | None = None) -> None:
        """``follow``: the tracker follows the robot (no arena edge), as the ``simulation`` protocol needs.
        ``oscillator``: the MCU's CPG model (``HeadMcu``'s argument; ``phase`` is seed 000's).
        ``link``: the PC-robot radio (lab_core.link), deciding each copy as the lockstep graph's CPG does."""
        w = get_world(world)
        # Nobody renders this sim: the model without visual-only geoms (same dynamics, cheaper steps).
        self.world_name, self.spec, self.physics_dt_s = world, spec or RobotSpec(), physics_dt_s
        self.sim = Simulation(w, self.spec, physics_dt_s=physics_dt_s, visuals=False)
        self.mcu = HeadMcu(gait, integrator, oscillator)  # type: ignore[arg-type]
        self.integrator, self.oscillator = integrator, oscillator
        self._record: Segment | None = None  # the evaluation whose frames go to the cache
        self._replay: Segment | None = None  # the evaluation replayed from it (no physics)
        self._replayed = 0
        self.last_frame_tick = -1  # the tick of the last tracker frame (-1 before the first)
        bounds = None if follow else w.arena
        self.tracker = HeadTracker(frame_rate_hz, noise_std_m, seed, bounds)
        # In one process the reaction (step 3) is done before step 4 starts: the tracker is the
        # only participant that must acknowledge, as the optimizer's acknowledgement is implied.
        self.gate = CpgGate([TRACKER])
        self._clock = self.tracker.clock
        self.buffer = SetpointBuffer()
        self.radio = RadioInbox(link or RadioLink(), lockstep=True)

    @property
    def tick(self) -> int:
        return self.sim.tick

    @property
    def time_s(self) -> float:
        return self.sim.tick * TICK_NS / NS_PER_S

    def send_gait(self, gait: GaitParams, not_before_tick: int | None = None, restart: bool = False) -> None:
        """Step 3: the radio link; by default the gait applies from the next tick. ``restart``: the
        oscillators restart from their power-on state at that tick (``not_before_tick`` = the current
        tick: the tick of a reposition in this step, which step 4 has not computed yet)."""
        self.mcu.receive(gait, self._stamp_ns(not_before_tick), restart)

    def _stamp_ns(self, not_before_tick: int | None) -> int:
        return (self.sim.tick + 1 if not_before_tick is None else not_before_tick) * TICK_NS

    def send_gait_by_radio(self, gait: GaitParams, not_before_tick: int | None = None, restart: bool = False) -> None:
        """:meth:`send_gait` through :attr:`radio`, as the PC's optimizer sends it: each copy lost or delayed as
        the lockstep graph's CPG decides (its hash of stamp, copy and payload), resent until a copy and its
        acknowledgement get through (sim time stands still meanwhile, as the lockstep graph holds it). The
        gait applies from its stamp, or, with a latency, that much after the MCU's clock or its stamp."""
        stamp_ns = self._stamp_ns(not_before_tick)
        key = gait_key(stamp_ns, gait, restart)
        while True:
            arrived = self.radio.uplink(key, stamp_ns)
            if arrived.lost:
                continue  # the sender's next resend is the next copy
            if not self.radio.duplicate(key):
                # the MCU's clock: the next tick it computes
                self.mcu.receive(gait, apply_time_ns(stamp_ns, self.sim.tick * TICK_NS, arrived.delay_ns), restart)
                self.radio.accepted(key)
            if not self.radio.downlink(key, stamp_ns, arrived.copy).lost:
                return

    def reposition(self) -> float:
        """Step 3: the robot to the world's start pose; returns the sim time [s]."""
        self.sim.reset()
        return self.time_s

    def step(self, react: Callable[[Observation], None] | None = None) -> Observation | None:
        """One control tick; where the lab waits (a frame tick), steps 1-4 first. Returns the frame, if any."""
        k = self.sim.tick
        row, obs, _ = self._setpoints(k, react)
        if self._replay is None:
            self.sim.step(row)  # step 5
        else:
            self._skip_batch(k)
        return obs

    def advance(self, react: Callable[[Observation], None] | None = None, stop_tick: int | None = None) -> Observation | None:
        """:meth:`step`, and with it the ticks after it whose setpoints are here already (up to the next frame tick,
        and short of ``stop_tick``), all in one :meth:`Simulation.step_rows` call: the same ticks, bit for bit, for
        loops that watch the frames only. Returns the frame, if any."""
        k = self.sim.tick
        row, obs, batch = self._setpoints(k, react, whole=True)
        if self._replay is not None:
            self._skip_batch(k)
            return obs
        stop = k + MAX_FRAME_GAP_TICKS if stop_tick is None else stop_tick
        if batch is not None:  # the batch just computed, not buffered: its rows as they are
            n = min(len(batch.rows), stop - k)
            if n < len(batch.rows):
                self.buffer.receive(Batch(k + n, batch.rows[n:]), k + n)
            self.sim.step_rows(batch.rows[:n])
            return obs
        rows = [row]
        while k + len(rows) < stop and (later := self.buffer.pop(k + len(rows))) is not None:
            rows.append(later)
        self.sim.step_rows(np.stack(rows))
        return obs

    def _setpoints(self, k: int, react: Callable[[Observation], None] | None,
                   whole: bool = False) -> tuple[np.ndarray, Observation | None, Batch | None]:
        """Tick ``k``'s setpoints; where the lab waits (a frame tick), steps 1-4 first: (row, frame or None, None).
        ``whole``: a batch computed now that starts at ``k`` is returned as the third item instead of going into the
        setpoint buffer (unless an evaluation is replayed, which steps through the buffer)."""
        row = self.buffer.pop(k)
        if row is not None:
            return row, None, None
        for repair in self.gate.on_wait(k):  # step 1 (nothing is ever lost in one process)
            self.buffer.receive(repair, k)
        obs = self._frame(k)  # step 2
        if obs is not None and react is not None:
            react(obs)  # step 3
        ticks = self.gate.releasable()  # step 4
        if not ticks:
            raise RuntimeError(f"lockstep gate released nothing at tick {k}: no frame was due there")
        batch = Batch(ticks.start, self.mcu.step_ticks(ticks.start, len(ticks)))
        self.gate.sent(batch)
        if whole and self._replay is None and batch.first_tick == k and not self.buffer.has(k + 1):
            return batch.rows[0], obs, batch
        self.buffer.receive(batch, k)
        return self.buffer.pop(k), obs, None

    def _skip_batch(self, k: int) -> None:
        """Step 5 of a replayed evaluation: the cache holds what the physics would give. Nothing but physics
        happens until the next frame tick, so the clock runs through the whole batch at once."""
        n = 1
        while self.buffer.pop(k + n) is not None:
            n += 1
        self.sim.skip_ticks(n)

    def begin_evaluation(self, key: str, cache: EvaluationCache) -> None:
        """A full-reset evaluation starts at this tick: replay it from ``cache`` if it holds ``key``, else record it."""
        frames = cache.get(key)
        if frames is None:
            self._record, self._replay = Segment(key, self.sim.tick), None
        else:
            self._record, self._replay, self._replayed = None, Segment(key, self.sim.tick, frames.tolist()), 0

    def end_evaluation(self, cache: EvaluationCache) -> None:
        """The evaluation begun last is over: the next one is placed at this tick; a recorded one goes to ``cache``."""
        if self._record is not None:
            cache.put(self._record.key, self._record.frames)
        self._record = self._replay = None

    def finish_evaluation(self, cache: EvaluationCache, pattern_ticks: int) -> None:
        """The run ended at the outcome of the evaluation begun last. A recorded one runs on, nobody watching, to the
        frame where the driver would have placed the next (the first tick at or after the outcome's frame that
        is a multiple of ``pattern_ticks``), so that its entry holds what any later place of it replays."""
        if self._record is not None:
            target = -(-self.last_frame_tick // pattern_ticks) * pattern_ticks
            while self.last_frame_tick < target:
                self.step(None)
        self.end_evaluation(cache)

    def _frame(self, k: int) -> Observation | None:
        """Step 2: the tracker's frame of tick ``k`` if one is due, acknowledged with the next frame tick."""
        t_s = k * TICK_NS / NS_PER_S
        clock = self._clock
        if not clock.due(t_s):
            return None
        self.last_frame_tick = k
        if self._replay is not None:
            x, y = self._replay.position(self._replayed, k)
            self._replayed += 1
        else:
            x, y, _ = self.sim.led_position()
            if self._record is not None:
                self._record.frames.append((float(k - self._record.start_tick), float(x), float(y)))
        obs = self.tracker.observe(t_s, float(x), float(y))
        # the tracker's acknowledgement as its lockstep Participant gives it (a frame handled at once; the tracker
        # reads no gait reports), with the next frame tick
        self.gate.on_ack(TRACKER, k, clock.first_tick_of_frame(clock.last_index + 1, TICK_NS))
        return obs

    def run(self, seconds: float, on_observation: Callable[[Observation], None] | None = None) -> None:
        """Run ``seconds`` of sim time, calling ``on_observation`` at every frame."""
        stop = self.sim.tick + round(seconds * NS_PER_S / TICK_NS)
        while self.sim.tick < stop:
            self.advance(on_observation, stop)


@dataclass(frozen=True)
class InProcessOutcome:
    """How an in-process optimization ended."""

    driver: EvaluationDriver
    finished: Finished
    sim_s: float


def optimize_inprocess(store: RunStore, request: Request, *, noise_std_m: float = 0.0, seed: int = 0,
                       on_progress: Callable[[Progress], None] | None = None,
                       max_sim_s: float = 3600.0, link: RadioLink | None = None,
                       spec: RobotSpec | None = None, cache: EvaluationCache | None = None) -> InProcessOutcome:
    """One whole optimization run in process: the optimizer node's logic on the lab loop.

    Starts at tick 0 like a lockstep graph whose optimizer holds the sim while idle. The
    MCU's reports of the gait that runs (``HeadMcu.on_apply``, the graph's /cpg/gait) reach
    the driver at the next frame, before its observation, as they do in the graph. ``link``: the radio
    between the optimizer and the MCU (none: a perfect one), decided as in the lockstep graph.
    ``spec``: the robot's physical parameters (a preset's; None: the ``sim`` preset's, the defaults).
    ``cache``: replay full-reset evaluations computed before (:mod:`amphibot.evaluation_cache`; the same numbers).
    """
    driver = open_driver(store, request)
    lab = InProcessLab(request.world, noise_std_m=noise_std_m, seed=seed, follow=not driver.protocol.voids, spec=spec,
                       link=link)
    if cache is not None and not (driver.protocol.full_reset and link is None
                                  and get_world(request.world).friction_change is None):
        cache = None  # the evaluation depends on more than its gait (see amphibot.evaluation_cache)
    reports: list[tuple[int, object, bool]] = []
    lab.mcu.on_apply = lambda tick_ns, gait, restart: reports.append((tick_ns, gait, restart))

    def carry_out(commands: list) -> Finished | None:
        queue = list(commands)
        while queue:
            command = queue.pop(0)
            if isinstance(command, Reposition):
                if cache is not None:
                    lab.end_evaluation(cache)
                queue = driver.on_repositioned(lab.reposition()) + queue
            elif isinstance(command, SendGait):
                tick = None if command.apply_at_s is None else round(command.apply_at_s * NS_PER_S) // TICK_NS
                gait = gait_of(command.x, request.frequency_hz)
                if cache is not None and command.restart and tick == lab.tick:
                    lab.begin_evaluation(_key(lab, driver, gait), cache)
                lab.send_gait_by_radio(gait, tick, command.restart)
            elif isinstance(command, Report):
                if on_progress is not None:
                    on_progress(command.progress)
            elif isinstance(command, Finished):
                return command
        return None

    started = False
    finished: Finished | None = None

    def react(obs: Observation) -> None:
        nonlocal started, finished
        if not started:
            started = True
            finished = carry_out(driver.start(obs.stamp_s))
        elif finished is None:
            while reports and finished is None:
                tick_ns, gait, restart = reports.pop(0)
                finished = carry_out(driver.on_cpg_gait(tick_ns / NS_PER_S, point_of(gait, request.frequency_hz),
                                                        restart))
            if finished is not None:
                return
            visible = obs.visible
            finished = carry_out(driver.on_observation(obs.stamp_s, obs.x_m, obs.y_m, visible,
                                                       in_arena(request.world, visible, obs.x_m, obs.y_m)))

    max_ticks = round(max_sim_s * NS_PER_S / TICK_NS)
    while finished is None:
        if lab.tick > max_ticks:
            raise RuntimeError(f"optimization did not finish within {max_sim_s} s of sim time")
        lab.advance(react)
    # the run ends with the tick whose frame finished it (a replayed evaluation's step runs on to the next frame)
    sim_s = (lab.last_frame_tick + 1) * TICK_NS / NS_PER_S
    if cache is not None:
        lab.finish_evaluation(cache, frame_pattern_ticks(lab.tracker.clock.rate_hz))
    return InProcessOutcome(driver, finished, sim_s)


def _key(lab: InProcessLab, driver: EvaluationDriver, gait: GaitParams) -> str:
    """The evaluation cache's key of the full-reset evaluation of ``gait`` starting at the lab's tick."""
    return evaluation_key(world=lab.world_name, spec=lab.spec, physics_dt_s=lab.physics_dt_s,
                          protocol=driver.protocol.name, protocol_settings=driver.protocol.settings(), gait=gait,
                          integrator=lab.integrator, oscillator=repr(lab.oscillator),
                          frame_rate_hz=lab.tracker.clock.rate_hz, start_tick=lab.tick)
