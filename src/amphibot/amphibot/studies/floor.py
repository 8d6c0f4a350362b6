"""The physics floor of a study: how fast it could be if the physics were all it computed.

A study's units report the sim time they ran (``sim_s``: a grid cell's whole in-process run, an
optimization run's first send to its last evaluation's end). At MuJoCo's step of
:data:`sim_bridge.mjcf.PHYSICS_DT_S` that is a count of physics steps per world and preset. Their
cost is measured here, on this machine, in the same command, before and after the study (their
mean): plain ``mj_step`` on the same physics-only model (``sim_bridge.speed.bare_mujoco_steps_per_s``,
the best of :data:`FLOOR_ROUNDS` rounds of :data:`FLOOR_SIM_S` s of sim time: the least disturbed
one). The
floor is the steps' bare CPU time divided by the cores the study ran on (its workers, at most the
machine's cores): no study on this machine can be faster without computing fewer steps.
``wall_vs_physics_floor`` is the study's wall time over the floor (1 = at the floor). Only the units
measured by this command count (a resumed study's earlier units are not in its wall time).
"""

from __future__ import annotations

import os
from collections import Counter
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from amphibot.studies.reproduce import Unit

FLOOR_KEYS = ("physics_steps", "physics_cpu_s", "physics_cores", "physics_floor_s", "bare_step_us",
              "wall_vs_physics_floor")
"""What :func:`physics_floor` adds to a study's summary."""
COST_KEYS = (*FLOOR_KEYS, "cache", "replayed_evaluations")
"""What :func:`study_costs` adds (a study from before the floor and the cache has none of them)."""
FLOOR_ROUNDS = 3
FLOOR_SIM_S = 10.0
"""Bare step cost: best of 3 rounds of 10 s of sim time (10,000 steps) per world and preset."""


def bare_step_s(world: str, preset: str) -> float:
    """Wall seconds per plain ``mj_step`` of ``world``'s physics-only model on robot ``preset``, one core."""
    from amphibot.studies.reproduce import preset_spec
    from sim_bridge.speed import bare_mujoco_steps_per_s

    spec = preset_spec(preset)
    return 1.0 / max(bare_mujoco_steps_per_s(world, FLOOR_SIM_S, spec=spec, visuals=False) for _ in range(FLOOR_ROUNDS))


def bare_step_costs(units: list[Unit]) -> dict[tuple[str, str], float]:
    """:func:`bare_step_s` of every (world, preset) of ``units``: measured before a study, to bracket it."""
    return {key: bare_step_s(*key) for key in sorted({(u.world, u.preset) for u in units})}


def study_costs(units: list[Unit], results: list[dict], workers: int, wall_s: float, measured: set[str],
                before: dict[tuple[str, str], float], cache: str | None) -> dict[str, Any]:
    """What a study's summary says of its cost (:data:`COST_KEYS`): :func:`physics_floor`, the evaluation cache it
    used (None: none) and how many of the measured units' evaluations it replayed."""
    return {**physics_floor(units, results, workers, wall_s, measured, before), "cache": cache,
            "replayed_evaluations": sum(r.get("replayed", 0) for r in results if r.get("unit") in measured)}


def floor_words(summary: dict) -> str:
    """`` (1.38 x the physics floor of 94 s on 2 cores)`` for a study's console line; empty without a floor."""
    floor = summary.get("physics_floor_s")
    return (f" ({summary['wall_vs_physics_floor']:.2f} x the physics floor of {floor:.0f} s on "
            f"{summary['physics_cores']} cores)") if floor else ""


def physics_floor(units: list[Unit], results: list[dict], workers: int, wall_s: float,
                  measured: set[str] | None = None,
                  before: dict[tuple[str, str], float] | None = None) -> dict[str, Any]:
    """The floor of the ``results`` of ``units`` (those in ``measured``, unit keys, when given) on ``workers`` workers,
    against ``wall_s``; see the module docstring. ``before``: :func:`bare_step_costs` measured before the study;
    the cost used is then the mean of before and now (a VM's speed drifts by tens of percent within minutes)."""
    from sim_bridge.mjcf import PHYSICS_DT_S

    by_key = {u.key: u for u in units}
    steps: Counter[tuple[str, str]] = Counter()
    for r in results:
        unit = by_key.get(r.get("unit", ""))
        if unit is None or r.get("sim_s") is None or (measured is not None and unit.key not in measured):
            continue
        steps[(unit.world, unit.preset)] += round(r["sim_s"] / PHYSICS_DT_S)
    cost = {key: bare_step_s(*key) for key in sorted(steps)}  # now, after the study
    if before:
        cost = {key: 0.5 * (c + before.get(key, c)) for key, c in cost.items()}
    cores = max(1, min(workers, os.cpu_count() or 1))
    cpu_s = sum(n * cost[key] for key, n in steps.items())
    floor_s = cpu_s / cores
    return {"physics_steps": sum(steps.values()), "physics_cpu_s": cpu_s, "physics_cores": cores,
            "physics_floor_s": floor_s,
            "bare_step_us": {f"{w}/{p}": 1e6 * c for (w, p), c in cost.items()},
            "wall_vs_physics_floor": wall_s / floor_s if floor_s > 0 else None}
