"""The lab worlds of AmphiBot II: flat linoleum, +/-15 degree slopes, the aquarium, ground into water.

Every world is described in its **surface frame**, the frame of the plane the
robot moves on: x along the arena's long axis (the direction the robot starts
facing), y to the robot's left, z up out of the surface. The generated MuJoCo
world frame *is* the surface frame: a slope is made by tilting the gravity
vector by the slope angle about y over a flat floor, which is exact for a
uniform incline and keeps "position in the world plane" equal to MuJoCo's
world x, y in every world.

All lengths m, angles rad unless the name says deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

GRAVITY_M_S2 = 9.81
"""Magnitude of gravity, m/s^2."""


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle of the surface plane, m, borders included: a world's arena.

    Every check of "inside the arena" (the sim's, the tracker's, the optimizer's) is
    :meth:`contains` of the world's :attr:`World.arena`. All bounds finite,
    ``x_min_m < x_max_m`` and ``y_min_m < y_max_m``.
    """

    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float

    def __post_init__(self) -> None:
        for name in ("x_min_m", "x_max_m", "y_min_m", "y_max_m"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"Rect.{name} must be finite, got {value!r}")
        if not self.x_min_m < self.x_max_m:
            raise ValueError(f"Rect.x_min_m ({self.x_min_m}) must be < x_max_m ({self.x_max_m})")
        if not self.y_min_m < self.y_max_m:
            raise ValueError(f"Rect.y_min_m ({self.y_min_m}) must be < y_max_m ({self.y_max_m})")

    def contains(self, x_m: float, y_m: float, margin_m: float = 0.0) -> bool:
        """True if plane point (x, y), m, lies inside, at least ``margin_m`` [m] from every edge (borders included).

        NaN is never inside.
        """
        return (self.x_min_m + margin_m <= x_m <= self.x_max_m - margin_m
                and self.y_min_m + margin_m <= y_m <= self.y_max_m - margin_m)


@dataclass(frozen=True)
class FluidModel:
    """Water as MuJoCo's ellipsoid fluid model sees it (``<option density viscosity>``).

    MuJoCo applies lift, drag and added-mass forces but no buoyancy; the
    planar robot model does not need it (the sim bridge, see its sim module).
    """

    density_kg_m3: float = 1000.0
    viscosity_pa_s: float = 0.0009

    def __post_init__(self) -> None:
        if not (0.0 < self.density_kg_m3 <= 2000.0):
            raise ValueError(f"FluidModel.density_kg_m3 must be in (0, 2000] kg/m^3, got {self.density_kg_m3!r}")
        if not (0.0 <= self.viscosity_pa_s <= 1.0):
            raise ValueError(f"FluidModel.viscosity_pa_s must be in [0, 1] Pa s, got {self.viscosity_pa_s!r}")


@dataclass(frozen=True)
class FrictionChange:
    """The floor's wheel friction changes at sim time ``at_s`` [s] (e.g. linoleum to carpet).

    From then on seed eq. 6's coefficients are mu_par x ``mu_parallel_scale`` and
    mu_perp x ``mu_perpendicular_scale`` everywhere on the floor. It goes by the sim clock,
    not by place, so that a robot repositioned to the start pose stays on the changed floor
    (an online re-optimization after the change evaluates on it); ``Simulation.reset(time=True)``
    brings the old floor back.
    """

    at_s: float
    mu_parallel_scale: float = 1.0
    mu_perpendicular_scale: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.at_s) and self.at_s >= 0.0):
            raise ValueError(f"FrictionChange.at_s must be a finite time >= 0 s, got {self.at_s!r}")
        for name in ("mu_parallel_scale", "mu_perpendicular_scale"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 10.0):
                raise ValueError(f"FrictionChange.{name} must be in [0, 10], got {value!r}")


@dataclass(frozen=True)
class World:
    """One lab environment, in its surface frame (see the module docstring).

    Attributes:
        name: registry key.
        description: one line for humans.
        slope_deg: inclination met when moving along +x, degrees; +15 climbs, -15 descends.
        arena_x_m, arena_y_m: (min, max) of the arena rectangle, m; the robot
            has left the arena when an element centre is outside it.
        arena: the same rectangle as a :class:`Rect` (derived, not a constructor argument).
        start_pose: (x m, y m, yaw rad) of the head element's centre at reset;
            the body extends straight behind it.
        floor_contact: True if the robot stands on its passive wheels on a floor;
            False in the aquarium, where the wheels are removed (seed sec. III)
            and the robot floats clear of the bottom.
        water_x_m: (min, max) of the water along x, m; the water spans the
            arena's full width. None for a dry world.
        fluid: the water's fluid model; given exactly when ``water_x_m`` is.
        end_line_x_m: the swim protocol's stop line, m: 15 cm before the
            aquarium's far wall (seed sec. VII-B); None where no protocol stops at a line.
        water_depth_m: depth of the water above the floor, m (0 when dry); in
            the aquarium the robot floats just under its surface.
        friction_change: the floor's friction changes at a sim time (a dry world
            only); None: it never does.
    """

    name: str
    description: str
    slope_deg: float
    arena_x_m: tuple[float, float]
    arena_y_m: tuple[float, float]
    start_pose: tuple[float, float, float]
    floor_contact: bool
    water_x_m: tuple[float, float] | None = None
    fluid: FluidModel | None = None
    end_line_x_m: float | None = None
    water_depth_m: float = 0.0
    friction_change: FrictionChange | None = None
    arena: Rect = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("World.name must be a non-empty string")
        if not (-45.0 < self.slope_deg < 45.0):
            raise ValueError(f"World.slope_deg must be in (-45, 45) deg, got {self.slope_deg!r}")
        for name, (lo, hi) in (("arena_x_m", self.arena_x_m), ("arena_y_m", self.arena_y_m)):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"World.{name} must be a finite (min, max) with min < max, got {(lo, hi)!r}")
        object.__setattr__(self, "arena", Rect(*self.arena_x_m, *self.arena_y_m))  # frozen: set once, here
        x, y, yaw = self.start_pose
        if not (self.arena_x_m[0] < x < self.arena_x_m[1] and self.arena_y_m[0] < y < self.arena_y_m[1]):
            raise ValueError(
                f"World.start_pose (x, y) must lie inside the arena x in {self.arena_x_m}, y in {self.arena_y_m}; got {(x, y)!r}"
            )
        if not (-math.pi <= yaw <= math.pi):
            raise ValueError(f"World.start_pose yaw must be in [-pi, pi] rad, got {yaw!r}")
        if (self.water_x_m is None) != (self.fluid is None):
            raise ValueError("World.fluid must be given exactly when World.water_x_m is")
        if self.water_x_m is not None:
            lo, hi = self.water_x_m
            if not (self.arena_x_m[0] <= lo < hi <= self.arena_x_m[1]):
                raise ValueError(
                    f"World.water_x_m must be a (min, max) inside arena_x_m {self.arena_x_m}, got {(lo, hi)!r}"
                )
            if not (0.0 < self.water_depth_m <= 2.0):
                raise ValueError(f"World.water_depth_m must be in (0, 2] m with water, got {self.water_depth_m!r}")
        elif self.water_depth_m != 0.0:
            raise ValueError(f"World.water_depth_m must be 0 in a dry world, got {self.water_depth_m!r}")
        if not self.floor_contact and self.water_x_m != self.arena_x_m:
            raise ValueError("World.floor_contact=False needs water over the whole arena (water_x_m == arena_x_m)")
        if self.friction_change is not None and (not self.floor_contact or self.water_x_m is not None):
            raise ValueError("World.friction_change needs a dry world with floor contact (no water_x_m)")
        if self.end_line_x_m is not None and not (self.arena_x_m[0] < self.end_line_x_m <= self.arena_x_m[1]):
            raise ValueError(f"World.end_line_x_m must be inside arena_x_m {self.arena_x_m}, got {self.end_line_x_m!r}")

    @property
    def gravity_m_s2(self) -> tuple[float, float, float]:
        """Gravity vector in the surface frame, m/s^2: tilted about y by the slope.

        A positive slope pulls towards -x, so a robot moving along +x climbs.
        """
        s = math.radians(self.slope_deg)
        return (-GRAVITY_M_S2 * math.sin(s), 0.0, -GRAVITY_M_S2 * math.cos(s))

    def in_arena(self, x_m: float, y_m: float) -> bool:
        """True if surface point (x, y), m, lies inside the arena rectangle (borders included)."""
        return self.arena.contains(x_m, y_m)


# The seed gives the aquarium (2.5 x 0.8 m) but not the linoleum surface; 10 x 7.5 m
# (4:3 like the 800 x 600 camera, 1.4 cm per pixel) holds one online evaluation
# (3 s settle + 10 s window) at the simulated robot's ~0.4 m/s from the start, with
# room to curve; the optimizer repositions before a gait that would leave it.
# The start puts the whole 0.77 m body inside.
_DRY_ARENA_X = (0.0, 10.0)
_DRY_ARENA_Y = (-3.75, 3.75)
_DRY_START = (1.0, 0.0, 0.0)
# The slopes are larger (16 x 12 m, 2.2 cm per pixel): uphill the robot climbs slowly
# (~0.1 m/s) but a gait that does not grip slides back fast (the wheels roll freely
# along the body), and downhill it runs fast; an online evaluation (13 s) must fit.
_SLOPE_ARENA_X = (0.0, 16.0)
_SLOPE_ARENA_Y = (-6.0, 6.0)
_SLOPE_UP_START = (8.0, 0.0, 0.0)
_SLOPE_DOWN_START = (2.0, 0.0, 0.0)
_AQUARIUM_LENGTH_M = 2.5
_AQUARIUM_WIDTH_M = 0.8
_SWIM_STOP_MARGIN_M = 0.15
# The aquarium's depth is not in the seed; 0.3 m is a typical tank and only
# matters for the picture: the robot floats just under the surface.
_AQUARIUM_DEPTH_M = 0.3
# Ground before the pool, long enough for the whole body plus a start margin.
_SHORE_X_M = 1.5
# Shallow water over the same floor, deeper than the robot is tall.
_SHALLOW_DEPTH_M = 0.08
# friction_change: the floor turns into carpet after 10 s: the wheels roll four times harder
# (mu_par 0.05 -> 0.2, mu_perp unchanged), which halves the crawl of the library's flat gaits; 10 s:
# the gait reaches its speed first, and at the top speed (~0.45 m/s) the robot has crossed about half of
# the 10 m arena. (A floor slippery across the wheels, mu_perp x 0.3, was tried first: there the robot
# starting straight from rest often spins on the spot, a gait's speed then depends on its start.)
FRICTION_CHANGE = FrictionChange(at_s=10.0, mu_parallel_scale=4.0, mu_perpendicular_scale=1.0)

_FLAT = World(
    name="flat",
    description="horizontal linoleum surface",
    slope_deg=0.0,
    arena_x_m=_DRY_ARENA_X,
    arena_y_m=_DRY_ARENA_Y,
    start_pose=_DRY_START,
    floor_contact=True,
)

WORLDS: dict[str, World] = {
    w.name: w
    for w in (
        _FLAT,
        World(
            name="slope_up",
            description="+15 deg incline; starts 8 m up the slope facing uphill",
            slope_deg=15.0,
            arena_x_m=_SLOPE_ARENA_X,
            arena_y_m=_SLOPE_ARENA_Y,
            start_pose=_SLOPE_UP_START,
            floor_contact=True,
        ),
        World(
            name="slope_down",
            description="-15 deg incline; starts at the top facing downhill",
            slope_deg=-15.0,
            arena_x_m=_SLOPE_ARENA_X,
            arena_y_m=_SLOPE_ARENA_Y,
            start_pose=_SLOPE_DOWN_START,
            floor_contact=True,
        ),
        World(
            name="water",
            description="aquarium 2.5 x 0.8 m; starts at the entrance facing the far end",
            slope_deg=0.0,
            arena_x_m=(0.0, _AQUARIUM_LENGTH_M),
            arena_y_m=(-_AQUARIUM_WIDTH_M / 2, _AQUARIUM_WIDTH_M / 2),
            start_pose=(0.85, 0.0, 0.0),
            floor_contact=False,
            water_x_m=(0.0, _AQUARIUM_LENGTH_M),
            fluid=FluidModel(),
            end_line_x_m=_AQUARIUM_LENGTH_M - _SWIM_STOP_MARGIN_M,
            water_depth_m=_AQUARIUM_DEPTH_M,
        ),
        World(
            name="ground_to_water",
            description="1.5 m of ground, then a 2.5 x 0.8 m pool; starts on the ground facing the water",
            slope_deg=0.0,
            arena_x_m=(0.0, _SHORE_X_M + _AQUARIUM_LENGTH_M),
            arena_y_m=(-_AQUARIUM_WIDTH_M / 2, _AQUARIUM_WIDTH_M / 2),
            start_pose=(0.9, 0.0, 0.0),
            floor_contact=True,
            water_x_m=(_SHORE_X_M, _SHORE_X_M + _AQUARIUM_LENGTH_M),
            fluid=FluidModel(),
            end_line_x_m=_SHORE_X_M + _AQUARIUM_LENGTH_M - _SWIM_STOP_MARGIN_M,
            water_depth_m=_SHALLOW_DEPTH_M,
        ),
        replace(_FLAT, name="friction_change", friction_change=FRICTION_CHANGE,
                description="the flat linoleum, carpet from 10 s of sim time on (wheels roll 4x harder: mu_par x 4)"),
    )
}
"""All worlds by name."""

WORLD_NAMES: tuple[str, ...] = tuple(WORLDS)
"""The worlds' names in their registry order (flat first): every ``--world`` / ``world`` choice."""


def get_world(world: str | World) -> World:
    """The world named ``world`` (or ``world`` itself if already a World).

    Raises:
        ValueError: unknown name; the message lists the allowed names.
    """
    if isinstance(world, World):
        return world
    try:
        return WORLDS[world]
    except (KeyError, TypeError):
        raise ValueError(f"unknown world {world!r}; allowed: {', '.join(sorted(WORLDS))}") from None
