"""The five walking parameters HR18's optimizer varies (seed 002, tables 1-2, sec. 3.3, 4.1-4.2).

The vector p, in table 1's order (the names carry the units of the seed's own tables):

1. ``backward_forward_ratio`` [1]: p1, "backward / forward". Sec. 4.2 explains it: the
   fore-aft offsets of the rear foot (behind the hip) and of the front foot (ahead of it) at
   the instant the swing foot lands are "reduced to only one variable [that] describes the
   proportion between both". So p1 = x_rear / x_front, both in mm relative to the hip, and
   the ratio is dimensionless. Table 1's "each in mm" describes the two offsets, not p1:
   bounds of -2 .. -0.5 mm would be a sub-millimetre shift, and -2 and -0.5 are reciprocals
   around -1 (rear offset twice the front one, or half of it) exactly as the bounds of a
   ratio centred on the symmetric gait p1 = -1 would be.
2. ``step_height_mm`` [mm]: p2, z_height of eq. 2, the swing foot's peak lift.
3. ``lateral_position_mm`` [mm]: p3, the swing foot's lateral position, i.e. the distance
   of each foot's centre from the robot's sagittal plane (the right foot mirrors the left,
   sec. 3.3). It must be per foot, not between the feet: at the lower bound 50 mm two
   125 x 90 mm feet 50 mm apart would overlap, and the bounds "guarantee that no contacts of
   moving parts can occur" (sec. 4.2); at ±50 mm they leave a 10 mm gap.
4. ``swing_roll_deg`` [deg]: p4, the roll angle of the swing foot. Table 1 says degrees,
   table 2's header says mm: we take degrees. Table 1 is the definition, a roll *angle* has
   no length, and -8..0 is a sensible range of sole tilts (0 = flat) while -8..0 mm of an
   angle is meaningless. Sign: negative tilts the swing sole's outer edge down (the right
   foot mirrors the left, sec. 3.3); see ``hr18.walking``.
5. ``body_pitch_deg`` [deg]: p5, the forward pitch of the upper body (the waist pitch joint).

Sec. 3.3 ends with "a six dimensional parameterization": the sixth dimension is the step
length, which sec. 4.2 removes from the optimization ("reduced ... by another dimension to
finally five optimization variables") because the experiment prescribes it (the speed ramp
below). So the generator has six inputs, the optimizer five.

Timing. The board generates setpoints every 10 ms (``lab_core.robot.CONTROL_PERIOD_S``) at
"a constant frequency of about 2.85 steps per second". One step then lasts 1/2.85 s =
35.09 ticks; a step must be a whole number of ticks, so ``TICKS_PER_STEP`` = 35 (rounded to
the nearest integer: 350 ms per step, 2.857 steps/s, 0.25 % above the seed's figure, which
it calls "about"; 36 ticks would be 2.78 steps/s, 2.5 % off).

The speed ramp (sec. 4.1): the step length starts at 110 mm and grows by 5 mm every 2 steps
up to 240 mm. That is (240 - 110) / 5 + 1 = 27 lengths (the seed's own count: "27 different
step lengths are applied"), 2 steps each, 54 steps. The seed's "the final step length of
240 mm would be reached after 52 steps" agrees: after 52 steps the 26 increments are done
and the 53rd and 54th steps are the 240 mm ones. Its "performing all 52 steps" counts the
same 52 steps to the last length. We walk all 54 (``RAMP_N_STEPS``), then stop.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from numbers import Real

import numpy as np

from lab_core.robot import CONTROL_PERIOD_S

PARAM_NAMES: tuple[str, ...] = (
    "backward_forward_ratio",
    "step_height_mm",
    "lateral_position_mm",
    "swing_roll_deg",
    "body_pitch_deg",
)
"""The five optimization variables p1..p5, in table 1's order."""

PARAM_UNITS: tuple[str, ...] = ("1", "mm", "mm", "deg", "deg")
"""Units of p1..p5 ("1": dimensionless)."""

LOWER: tuple[float, ...] = (-2.0, 0.0, 50.0, -8.0, 0.0)
"""p^(l), table 2's lower bounds."""

UPPER: tuple[float, ...] = (-0.5, 50.0, 100.0, 0.0, 20.0)
"""p^(u), table 2's upper bounds."""

INITIAL: tuple[float, ...] = (-1.0, 25.0, 75.0, -4.0, 15.0)
"""p^(ini), the expert's initial set (table 2): it walks, but not the whole ramp (fig. 9)."""

CANDIDATE_1: tuple[float, ...] = (-0.958, 17.344, 81.641, -0.018, 20.0)
"""p^(max1), table 2's first optimum (walks the whole ramp on the real robot)."""

CANDIDATE_2: tuple[float, ...] = (-2.0, 27.761, 50.0, -0.155, 17.331)
"""p^(max2), table 2's second optimum (walks the whole ramp on the real robot)."""

STEP_FREQUENCY_HZ: float = 2.85
"""The seed's step frequency [steps/s] (sec. 4.1), before rounding to whole ticks."""

TICKS_PER_STEP: int = round(1.0 / (STEP_FREQUENCY_HZ * CONTROL_PERIOD_S))
"""Control ticks per step: 1/2.85 s = 35.09 ticks of 10 ms, rounded to the nearest, 35."""

STEP_PERIOD_S: float = TICKS_PER_STEP * CONTROL_PERIOD_S
"""Duration of one step as walked [s]: 35 ticks = 0.35 s (2.857 steps/s)."""

RAMP_START_STEP_LENGTH_MM: float = 110.0
"""First step length of the speed ramp [mm] (sec. 4.1)."""
RAMP_INCREMENT_MM: float = 5.0
"""Growth of the step length per stage of the ramp [mm]."""
RAMP_STEPS_PER_LENGTH: int = 2
"""Steps walked at each length of the ramp."""
RAMP_FINAL_STEP_LENGTH_MM: float = 240.0
"""Last step length of the ramp [mm]."""
RAMP_N_LENGTHS: int = round((RAMP_FINAL_STEP_LENGTH_MM - RAMP_START_STEP_LENGTH_MM) / RAMP_INCREMENT_MM) + 1
"""Distinct step lengths of the ramp: 27."""
RAMP_N_STEPS: int = RAMP_N_LENGTHS * RAMP_STEPS_PER_LENGTH
"""Steps of the whole ramp: 54 (the last length is reached after 52)."""


def _check_in_box(name: str, value: object, low: float, high: float) -> None:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} is not a finite number; allowed [{low}, {high}] (table 2)")
    if not low <= value <= high:
        raise ValueError(f"{name} = {value!r} is outside [{low}, {high}] (table 2)")


@dataclasses.dataclass(frozen=True)
class WalkParams:
    """One parameter set p of the walking generator, inside table 2's box.

    Attributes:
        backward_forward_ratio: p1 = x_rear / x_front of the feet at touch-down [1], -2..-0.5.
        step_height_mm: p2, peak lift of the swing foot [mm], 0..50.
        lateral_position_mm: p3, each foot centre's distance from the sagittal plane [mm], 50..100.
        swing_roll_deg: p4, roll of the swing sole at peak lift [deg], -8..0 (< 0: outer edge down).
        body_pitch_deg: p5, forward pitch of the upper body at the waist [deg], 0..20.
    """

    backward_forward_ratio: float
    step_height_mm: float
    lateral_position_mm: float
    swing_roll_deg: float
    body_pitch_deg: float

    def __post_init__(self) -> None:
        for name, low, high in zip(PARAM_NAMES, LOWER, UPPER, strict=True):
            _check_in_box(name, getattr(self, name), low, high)

    @classmethod
    def from_vector(cls, vector: Sequence[float] | np.ndarray) -> WalkParams:
        """p from a length-5 vector in ``PARAM_NAMES`` order (the optimizer's view)."""
        values = np.asarray(vector, dtype=np.float64).reshape(-1)
        if values.shape != (len(PARAM_NAMES),):
            raise ValueError(f"vector has {values.size} entries; WalkParams needs {len(PARAM_NAMES)} ({PARAM_NAMES})")
        return cls(*(float(v) for v in values))

    def as_vector(self) -> np.ndarray:
        """p as a float64 vector of shape (5,), in ``PARAM_NAMES`` order."""
        return np.array([getattr(self, name) for name in PARAM_NAMES], dtype=np.float64)

    def with_changes(self, **changes: float) -> WalkParams:
        """A validated copy with the named fields replaced."""
        return dataclasses.replace(self, **changes)

    @property
    def step_height_m(self) -> float:
        """p2 in metres."""
        return self.step_height_mm / 1000.0

    @property
    def lateral_position_m(self) -> float:
        """p3 in metres."""
        return self.lateral_position_mm / 1000.0

    @property
    def swing_roll_rad(self) -> float:
        """p4 in radians."""
        return math.radians(self.swing_roll_deg)

    @property
    def body_pitch_rad(self) -> float:
        """p5 in radians."""
        return math.radians(self.body_pitch_deg)


INITIAL_PARAMS: WalkParams = WalkParams(*INITIAL)
"""p^(ini) as a ``WalkParams``."""
