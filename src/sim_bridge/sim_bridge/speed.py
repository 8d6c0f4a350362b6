"""How fast the physics runs: plain ``mj_step`` and ``Simulation.step`` on the same model, for ``amphibot bench`` and
a study's physics floor (``amphibot.studies.floor``)."""

from __future__ import annotations

import math
import time as _time

import mujoco
import numpy as np
from numpy.typing import NDArray

from lab_core.robot import N_JOINTS, START_KEY
from lab_core.worlds import World, get_world
from sim_bridge.mjcf import PHYSICS_DT_S, build_mjcf
from sim_bridge.robot import RobotSpec
from sim_bridge.sim import Simulation, compute_n_substeps


def _reference_gait(n_ticks: int, control_period_s: float) -> NDArray[np.float64]:
    """Setpoints (n_ticks, 7), rad, of the issue's reference gait: 1 Hz, 40 deg, Phi = 0.75, head-to-tail wave."""
    t = np.arange(n_ticks)[:, None] * control_period_s
    i = np.arange(1, N_JOINTS + 1)[None, :]
    return math.radians(40.0) * np.cos(2 * math.pi * 1.0 * t - i * 2 * math.pi * 0.75 / N_JOINTS)


def bare_mujoco_steps_per_s(
    world: str | World,
    sim_seconds: float = 2.0,
    spec: RobotSpec | None = None,
    physics_dt_s: float = PHYSICS_DT_S,
    control_period_s: float = 0.01,
    visuals: bool = True,
) -> float:
    """Physics steps per wall-clock second of plain ``mj_step`` on the same model, one core.

    The loop a user would write without this package: the reference gait's
    setpoints written to ``ctrl`` once per tick, ``mj_step(nstep)`` per tick,
    wheel dampers left at a fixed scale (same cost per step, not the eq. 6 law).
    """
    w = get_world(world)
    n = compute_n_substeps(control_period_s, physics_dt_s)
    model = mujoco.MjModel.from_xml_string(build_mjcf(spec if spec is not None else RobotSpec(), w, physics_dt_s, visuals))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(START_KEY).id)
    data.ctrl[N_JOINTS:] = 1.0
    gait = _reference_gait(round(sim_seconds / control_period_s), control_period_s)
    start = _time.perf_counter()
    for sp in gait:
        data.ctrl[:N_JOINTS] = sp
        mujoco.mj_step(model, data, nstep=n)
    return len(gait) * n / (_time.perf_counter() - start)


def simulation_steps_per_s(
    world: str | World,
    sim_seconds: float = 2.0,
    spec: RobotSpec | None = None,
    physics_dt_s: float = PHYSICS_DT_S,
    control_period_s: float = 0.01,
    visuals: bool = True,
) -> float:
    """Physics steps per wall-clock second of ``Simulation.step`` on the reference gait, one core."""
    sim = Simulation(world, spec, physics_dt_s, control_period_s, visuals)
    gait = _reference_gait(round(sim_seconds / control_period_s), control_period_s)
    start = _time.perf_counter()
    for sp in gait:
        sim.step(sp)
    return len(gait) * sim.n_substeps / (_time.perf_counter() - start)
