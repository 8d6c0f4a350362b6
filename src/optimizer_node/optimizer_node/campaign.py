"""What an optimization request means for the driver: settings from (world, frequency, ...).

One place shared by the ROS node and the in-process runner, so both run the same
optimization for the same request.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from lab_core.gait import GaitParams
from lab_core.worlds import get_world
from optimizer_node.driver import EvaluationDriver
from optimizer_node.optimizers import OPTIMIZER_NAMES, STARTED_OPTIMIZERS
from optimizer_node.protocols import PROTOCOL_NAMES, make_protocol
from optimizer_node.space import SEED_START
from optimizer_node.store import EvaluationRecord, RunStore

MAX_BUDGET = 10_000
"""Most valid evaluations one request may ask for."""


@dataclass(frozen=True)
class Request:
    """One optimization request (the Optimize action's goal, in core types).

    ``budget``: max valid evaluations, 0 = the optimizer's default; ``start``:
    (A rad, Phi cycles, alpha_1), None = the seed's centre point; ``protocol``:
    None = ``swim`` in the worlds with an aquarium (water, ground_to_water), ``online`` elsewhere.
    """

    world: str = "flat"
    frequency_hz: float = 1.0
    optimizer: str = "powell"
    protocol: str | None = None
    budget: int = 0
    start: tuple[float, float, float] | None = None
    run_id: str | None = None
    extra_settings: tuple[tuple[str, Any], ...] = ()
    """More optimizer settings as (name, value) pairs, e.g. a one-cell grid for sweeps."""
    protocol_overrides: tuple[tuple[str, Any], ...] = ()
    """Protocol settings as (name, value) pairs over the world's defaults, e.g. a short
    ``settle_s``/``measure_s`` [s] for tests; validated here, stored with a new run (a resumed
    run keeps its stored settings)."""

    def __post_init__(self) -> None:
        get_world(self.world)
        if not (math.isfinite(self.frequency_hz) and 0.0 < self.frequency_hz <= 3.0):
            raise ValueError(f"frequency_hz = {self.frequency_hz!r}, allowed 0 < frequency_hz <= 3 Hz")
        if self.optimizer not in OPTIMIZER_NAMES:
            raise ValueError(f"optimizer = {self.optimizer!r}, allowed: {', '.join(OPTIMIZER_NAMES)}")
        if self.protocol is not None and self.protocol not in PROTOCOL_NAMES:
            raise ValueError(f"protocol = {self.protocol!r}, allowed: {', '.join(PROTOCOL_NAMES)}")
        if not (isinstance(self.budget, int) and 0 <= self.budget <= MAX_BUDGET):
            raise ValueError(f"budget = {self.budget!r}, allowed 0..{MAX_BUDGET} evaluations")
        if self.protocol_overrides:
            make_protocol(self.protocol_name, **self.protocol_settings())

    @property
    def protocol_name(self) -> str:
        """The protocol asked for; by default ``swim`` where the world has an aquarium end line, else ``online``."""
        if self.protocol is not None:
            return self.protocol
        return "swim" if get_world(self.world).end_line_x_m is not None else "online"

    @property
    def tracker_follows(self) -> bool:
        """Whether the tracker must follow the robot beyond the arena (a protocol that never voids)."""
        return not make_protocol(self.protocol_name, **self.protocol_settings()).voids

    def optimizer_settings(self) -> dict[str, Any]:
        settings: dict[str, Any] = {}
        if self.budget:
            settings["max_evaluations"] = self.budget
        if self.optimizer in STARTED_OPTIMIZERS:
            settings["x0"] = tuple(self.start) if self.start is not None else SEED_START
        settings.update(self.extra_settings)
        return settings

    def protocol_settings(self) -> dict[str, Any]:
        return {**self._world_protocol_settings(), **dict(self.protocol_overrides)}

    def _world_protocol_settings(self) -> dict[str, Any]:
        world = get_world(self.world)
        if self.protocol_name == "swim":
            if world.water_x_m is None:
                raise ValueError(f"protocol swim needs water; world {self.world!r} is dry")
            return {"aquarium_end_m": world.water_x_m[1]}
        if world.slope_deg != 0.0:
            return {"axis_rad": 0.0}  # on a slope, speed up (or down) the slope: sliding back is negative
        return {}


EXIT_MARGIN_M = 0.4
"""Half a body length: the tracked head must stay this far inside the arena."""


def exit_predictor(world_name: str, horizon_s: float) -> Callable[[EvaluationRecord], bool]:
    """Would the robot, going on as in the evaluation just ended, leave the arena within ``horizon_s``?

    Extrapolates the tracked displacement of that evaluation (tracker data only), with
    a 30 % margin on the horizon, as an operator who puts the robot back in time would.
    """
    arena = get_world(world_name).arena

    def would_leave(record: EvaluationRecord) -> bool:
        if record.start_xy_m is None or record.end_xy_m is None or not record.duration_s:
            return False
        (xs, ys), (xe, ye) = record.start_xy_m, record.end_xy_m
        k = 1.3 * horizon_s / record.duration_s
        return not arena.contains(xe + k * (xe - xs), ye + k * (ye - ys), EXIT_MARGIN_M)

    return would_leave


def open_driver(store: RunStore, request: Request) -> EvaluationDriver:
    """Resume ``request.run_id`` if it is an unfinished run in ``store``, else create a new run."""
    run_protocol = request.protocol_name
    if request.run_id:
        known = {r.run_id: r for r in store.runs()}
        if request.run_id in known:
            run_protocol = known[request.run_id].protocol
    would_leave = None
    if run_protocol == "online":
        settings = make_protocol("online").settings()
        would_leave = exit_predictor(request.world, settings["settle_s"] + settings["measure_s"])
    if request.run_id:
        if request.run_id in known and not known[request.run_id].finished:
            return EvaluationDriver.resume(store, request.run_id, would_leave=would_leave)
        if request.run_id in known:
            raise ValueError(f"run {request.run_id!r} is already finished")
    return EvaluationDriver.create(
        store,
        world=request.world,
        frequency_hz=request.frequency_hz,
        optimizer=request.optimizer,
        optimizer_settings=request.optimizer_settings(),
        protocol=request.protocol_name,
        protocol_settings=request.protocol_settings(),
        run_id=request.run_id or None,
        would_leave=would_leave,
    )


def gait_of(x: tuple[float, float, float], frequency_hz: float) -> GaitParams:
    """The straight gait of search point x = (A rad, Phi cycles, alpha_1) at ``frequency_hz``."""
    return GaitParams.straight(frequency_hz, x[0], x[1], x[2])


def point_of(gait: GaitParams, frequency_hz: float) -> tuple[float, float, float] | None:
    """The search point (A rad, Phi cycles, alpha_1) of a straight gait at ``frequency_hz`` [Hz], the
    inverse of :func:`gait_of` (exact); None for any other gait (another frequency, a turn)."""
    if gait.frequency_hz != frequency_hz or gait.amplitude_left_rad != gait.amplitude_right_rad:
        return None
    return (gait.amplitude_rad, gait.phase_lag_cycles, gait.amplitude_gain)


def parse_protocol_overrides(text: str) -> tuple[tuple[str, float], ...]:
    """``"settle_s=2,measure_s=4"`` -> (("settle_s", 2.0), ("measure_s", 4.0)); "" -> ().

    Values are numbers; the names and ranges are checked by the protocol (``Request``).
    """
    out: list[tuple[str, float]] = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out.append((name.strip(), float(value)))
        except ValueError:
            raise ValueError(f"protocol setting {item!r}: expected NAME=NUMBER, e.g. settle_s=2") from None
    return tuple(out)


def in_arena(world_name: str, visible: bool, x_m: float, y_m: float) -> bool:
    """Whether a tracker position lies in the world's arena (tracker data only, never sim truth)."""
    return visible and get_world(world_name).in_arena(x_m, y_m)
