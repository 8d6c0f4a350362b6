"""The in-process runner: the graph's core objects in one Python loop, no DDS.

The embedded fast path for sweeps, benchmarks and tests. Per control tick k it
does exactly what the lockstep graph does, in the same order:

1. the state of tick k is "published": the tracker takes a frame if one is due
   at tick k (same FrameClock, same seeded noise);
2. whoever watches the observation may react before the tick ends: queue a gait
   for tick k + 1 (the optimizer's radio message) or reposition the robot;
3. the head MCU applies the gaits due at tick k, integrates 10 ms and outputs
   the setpoints of tick k;
4. the sim advances one 10 ms control tick with those setpoints.

So for the same inputs it gives the same head trajectory as the lockstep graph,
bit for bit (a test checks it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cpg_node.mcu import HeadMcu
from lab_core.gait import OPERATOR_GAIT, GaitParams
from lab_core.robot import NS_PER_S, TICK_NS
from lab_core.worlds import get_world
from optimizer_node.campaign import Request, gait_of, in_arena, open_driver
from optimizer_node.driver import EvaluationDriver, Finished, Progress, Report, Reposition, SendGait
from optimizer_node.store import RunStore
from sim_bridge.robot import RobotSpec
from sim_bridge.sim import Simulation
from tracker_node.head import HeadTracker
from tracker_node.observation import ArenaBounds, Observation


class InProcessLab:
    """Sim + head MCU + tracker (head mode) stepped together; see the module docstring."""

    def __init__(self, world: str = "flat", gait: GaitParams = OPERATOR_GAIT, *, integrator: str = "fixed_point",
                 noise_std_m: float = 0.0, seed: int = 0, physics_dt_s: float = 0.001,
                 spec: RobotSpec | None = None, frame_rate_hz: float = 15.0, follow: bool = False) -> None:
        """``follow``: the tracker follows the robot (no arena edge), as the ``simulation`` protocol needs."""
        w = get_world(world)
        # Nobody renders this sim: the model without visual-only geoms (same dynamics, cheaper steps).
        self.sim = Simulation(w, spec or RobotSpec(), physics_dt_s=physics_dt_s, visuals=False)
        self.mcu = HeadMcu(gait, integrator)  # type: ignore[arg-type]
        bounds = None if follow else ArenaBounds(w.arena_x_m[0], w.arena_x_m[1], w.arena_y_m[0], w.arena_y_m[1])
        self.tracker = HeadTracker(frame_rate_hz, noise_std_m, seed, bounds)
        self._frame_tick = 0  # the tick of the next frame: between frames the LED is not read

    @property
    def tick(self) -> int:
        return self.sim.tick

    @property
    def time_s(self) -> float:
        return self.sim.tick * TICK_NS / NS_PER_S

    def observe(self) -> Observation | None:
        """Step 1: the tracker's frame of the current tick, if one is due."""
        if self.sim.tick < self._frame_tick:
            return None
        x, y, _ = self.sim.led_position()
        obs = self.tracker.sample(self.sim.tick * TICK_NS / NS_PER_S, float(x), float(y))
        clock = self.tracker.clock
        self._frame_tick = clock.first_tick_of_frame(clock.last_index + 1, TICK_NS)
        return obs

    def send_gait(self, gait: GaitParams, not_before_tick: int | None = None) -> None:
        """Step 2: the radio link; by default the gait applies from the next tick."""
        tick = self.sim.tick + 1 if not_before_tick is None else not_before_tick
        self.mcu.receive(gait, tick * TICK_NS)

    def reposition(self) -> float:
        """Step 2: the robot to the world's start pose; returns the sim time [s]."""
        self.sim.reset()
        return self.time_s

    def advance(self) -> np.ndarray:
        """Steps 3-4: MCU step of this tick, then one sim control tick; returns the setpoints [rad]."""
        setpoints = self.mcu.step(self.sim.tick * TICK_NS)
        self.sim.step(setpoints)
        return setpoints

    def run(self, seconds: float, on_observation: Callable[[Observation], None] | None = None) -> None:
        """Run ``seconds`` of sim time, calling ``on_observation`` at every frame."""
        for _ in range(round(seconds * NS_PER_S / TICK_NS)):
            obs = self.observe()
            if obs is not None and on_observation is not None:
                on_observation(obs)
            self.advance()


@dataclass(frozen=True)
class InProcessOutcome:
    """How an in-process optimization ended."""

    driver: EvaluationDriver
    finished: Finished
    sim_s: float


def optimize_inprocess(store: RunStore, request: Request, *, noise_std_m: float = 0.0, seed: int = 0,
                       on_progress: Callable[[Progress], None] | None = None,
                       max_sim_s: float = 3600.0) -> InProcessOutcome:
    """One whole optimization run in process: the optimizer node's logic on the lab loop.

    Starts at tick 0 like a lockstep graph whose optimizer holds the sim while idle.
    """
    driver = open_driver(store, request)
    lab = InProcessLab(request.world, noise_std_m=noise_std_m, seed=seed, follow=not driver.protocol.voids)

    def carry_out(commands: list) -> Finished | None:
        queue = list(commands)
        while queue:
            command = queue.pop(0)
            if isinstance(command, Reposition):
                queue = driver.on_repositioned(lab.reposition()) + queue
            elif isinstance(command, SendGait):
                lab.send_gait(gait_of(command.x, request.frequency_hz))
            elif isinstance(command, Report):
                if on_progress is not None:
                    on_progress(command.progress)
            elif isinstance(command, Finished):
                return command
        return None

    obs = lab.observe()
    finished = carry_out(driver.start(obs.stamp_s if obs is not None else 0.0))
    lab.advance()
    max_ticks = round(max_sim_s * NS_PER_S / TICK_NS)
    while finished is None:
        if lab.tick > max_ticks:
            raise RuntimeError(f"optimization did not finish within {max_sim_s} s of sim time")
        obs = lab.observe()
        if obs is not None:
            visible = obs.visible
            finished = carry_out(driver.on_observation(obs.stamp_s, obs.x_m, obs.y_m, visible,
                                                       in_arena(request.world, visible, obs.x_m, obs.y_m)))
        lab.advance()
    return InProcessOutcome(driver, finished, lab.time_s)
