"""A travelling wave moves the robot head-first: crawling, climbing +15 degrees, swimming, ground into water.

The gait is written out here, not taken from the CPG package: seed eq. 5's
limit cycle with nu = 1 Hz, A = 40 deg at the tail, Phi = 0.75, alpha = 1 along
the body, i.e. phi_i(t) = A cos(2 pi nu t - i 2 pi Phi / 7), a wave from head
to tail. Speeds are measured over whole gait cycles, so the lateral sway of
the head cancels; they are printed (``pytest -s``) for the issue note.
"""

from __future__ import annotations

import math

import numpy as np

from lab_core.robot import BODY_LENGTH_M
from sim_bridge.sim import Simulation


def _wave(t_s: float) -> np.ndarray:
    return math.radians(40.0) * np.cos(2 * math.pi * 1.0 * t_s - np.arange(1, 8) * 2 * math.pi * 0.75 / 7)


def _run(world: str, settle_s: float, measure_s: float) -> tuple[Simulation, float, float]:
    """Drive the wave for settle + measure seconds; (sim, head x-speed m/s, head y drift m) over the measure window."""
    sim = Simulation(world)
    while sim.time_s < settle_s - 1e-9:
        sim.step(_wave(sim.time_s))
    x0, y0, _ = sim.head_pose()
    while sim.time_s < settle_s + measure_s - 1e-9:
        sim.step(_wave(sim.time_s))
    x1, y1, _ = sim.head_pose()
    speed = (x1 - x0) / measure_s
    print(f"\n{world}: {speed:.3f} m/s = {speed / BODY_LENGTH_M:.3f} BL/s (y drift {y1 - y0:+.3f} m)")
    return sim, speed, y1 - y0


def test_crawls_head_first_on_flat_ground() -> None:
    sim, speed, drift = _run("flat", settle_s=2.0, measure_s=8.0)
    # The seed's simulation with the same friction law: ~0.4 m/s near the 1 Hz optimum (sec. VII-C).
    assert 0.1 < speed < 0.6, f"crawl speed {speed:.3f} m/s"
    assert abs(drift) < 0.25 * speed * 8.0, "mostly straight ahead"
    assert sim.in_arena()


def test_climbs_the_15_degree_slope() -> None:
    sim, speed, _ = _run("slope_up", settle_s=2.0, measure_s=8.0)
    assert speed > 0.01, f"net uphill speed {speed:.3f} m/s"
    assert sim.head_pose()[0] > sim.world.start_pose[0], "net uphill displacement from the start"


def test_swims_head_first_in_the_aquarium() -> None:
    # The seed's swim protocol skips the first 1.5 s of acceleration.
    sim, speed, _ = _run("water", settle_s=1.5, measure_s=4.0)
    assert 0.1 < speed < 0.4, f"swim speed {speed:.3f} m/s"
    assert sim.in_arena()


def test_crawls_into_the_water_and_swims_on() -> None:
    sim, _, _ = _run("ground_to_water", settle_s=0.0, measure_s=4.0)
    assert sim.submerged_fraction().min() == 1.0, "the whole body is in the pool"
    x0 = sim.head_pose()[0]
    for _ in range(200):
        sim.step(_wave(sim.time_s))
    swim = (sim.head_pose()[0] - x0) / 2.0
    print(f"ground_to_water, afloat: {swim:.3f} m/s")
    assert 0.1 < swim < 0.4
