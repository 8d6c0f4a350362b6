"""HR18's 6-DoF leg: link lengths, forward and analytic inverse kinematics (seed 002, fig. 2).

Chain, from the pelvis to the foot (seed fig. 2): hip yaw (z), hip roll (x), hip pitch (y),
knee (y), ankle pitch (y), ankle roll (x). The three hip axes intersect in one point, the
hip centre; the two ankle axes intersect in the ankle centre. That structure is what makes
the inverse kinematics analytic (sec. 3.3): the ankle roll and pitch follow from where the
hip centre lies in the foot's frame, the knee from the hip-ankle distance, and the three hip
angles from the remaining rotation.

Frames and signs. Pelvis frame: x forward, y left, z up. At zero angles the leg hangs
straight down. Every axis of both legs points along +x, +y or +z of the pelvis (no mirrored
axes), so a positive angle is a right-handed rotation about that axis: positive hip pitch
swings the foot backward, positive knee bends the knee (the foot goes back), positive
ankle roll lifts the sole's left edge. The knee is bent for knee > 0; the solver returns
that branch.

Link lengths (the seed gives 55 cm of height and fig. 3's drawing, whose numbers the OCR
lost). We take thigh = shank = 120 mm and 35 mm from the ankle axes to the sole: with a
straight leg the hip centres are 275 mm above the floor, half the 550 mm height, as in a
human-proportioned kid-size robot (Robotis OP3, 51 cm tall, has 110 + 110 mm); the
35 mm ankle height is the DX-117's body (about 32 x 38 x 50 mm) plus the sole plate. The
hip centres are 50 mm either side of the pelvis origin: with 90 mm wide feet this leaves a
10 mm gap at the narrowest stance table 2 allows (p3 = 50 mm, feet straight below the hips).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vector = NDArray[np.float64]

LEG_JOINTS: tuple[str, ...] = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
"""The six leg joints from pelvis to foot (each leg's joint names are ``left_``/``right_`` + these)."""


@dataclasses.dataclass(frozen=True)
class LegGeometry:
    """Lengths of HR18's leg [m].

    Attributes:
        hip_offset_y_m: lateral distance of each hip centre from the pelvis origin [m], > 0.
        thigh_length_m: hip centre to knee axis [m], > 0.
        shank_length_m: knee axis to ankle centre [m], > 0.
        ankle_height_m: ankle centre above the sole [m], > 0.
    """

    hip_offset_y_m: float = 0.050
    thigh_length_m: float = 0.120
    shank_length_m: float = 0.120
    ankle_height_m: float = 0.035

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (isinstance(value, float | int) and math.isfinite(value) and 0.0 < value <= 1.0):
                raise ValueError(f"{field.name} = {value!r} is outside (0, 1] m")

    @property
    def max_reach_m(self) -> float:
        """Hip centre to ankle centre with the knee straight [m]."""
        return self.thigh_length_m + self.shank_length_m


DEFAULT_GEOMETRY: LegGeometry = LegGeometry()


def rot_x(angle_rad: float) -> Vector:
    """Rotation matrix about x by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> Vector:
    """Rotation matrix about y by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> Vector:
    """Rotation matrix about z by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def leg_fk(joints_rad: ArrayLike, geometry: LegGeometry = DEFAULT_GEOMETRY) -> tuple[Vector, Vector]:
    """Ankle centre and foot orientation of one leg, relative to its hip centre.

    Args:
        joints_rad: the six angles of ``LEG_JOINTS`` [rad].
        geometry: the leg's lengths.

    Returns:
        (position (3,) [m], rotation (3, 3)) of the foot frame in the pelvis frame, the origin
        at the hip centre.
    """
    yaw, roll, pitch, knee, ankle_pitch, ankle_roll = _six(joints_rad)
    hip = rot_z(yaw) @ rot_x(roll) @ rot_y(pitch)
    shank = rot_y(knee)
    down_thigh = np.array([0.0, 0.0, -geometry.thigh_length_m])
    down_shank = np.array([0.0, 0.0, -geometry.shank_length_m])
    position = hip @ (down_thigh + shank @ down_shank)
    rotation = hip @ rot_y(knee + ankle_pitch) @ rot_x(ankle_roll)
    return position, rotation


def leg_ik(
    ankle_position_m: ArrayLike,
    foot_rotation: ArrayLike,
    geometry: LegGeometry = DEFAULT_GEOMETRY,
    *,
    clamp: bool = False,
) -> Vector:
    """The six angles of ``LEG_JOINTS`` that put the ankle centre and foot where asked.

    Args:
        ankle_position_m: ankle centre relative to the hip centre, pelvis frame [m], (3,).
        foot_rotation: the foot frame's orientation in the pelvis frame, (3, 3).
        geometry: the leg's lengths.
        clamp: if the ankle is beyond the leg's reach (or closer than the folded leg allows),
            move it along the hip-ankle line onto the reachable shell instead of raising.
            The walking generator asks for it: a board that must emit a setpoint every 10 ms
            straightens the knee (as the real robot's leg would) rather than stop.

    Returns:
        Angles [rad], (6,); the knee in [0, pi] (bent forward), the ankle roll and the hip
        roll in (-pi/2, pi/2). Of the mirror solutions the one returned has the hip centre on
        the sole's upper side (z > 0 in the foot's frame), which every standing or walking
        pose has; a pose with the foot turned over (hip below the sole's plane) comes back as
        that other solution, which reaches the same pose with different angles.

    Raises:
        ValueError: a target outside the reachable shell when ``clamp`` is False.
    """
    p = np.asarray(ankle_position_m, dtype=np.float64).reshape(3)
    rotation = np.asarray(foot_rotation, dtype=np.float64).reshape(3, 3)
    thigh, shank = geometry.thigh_length_m, geometry.shank_length_m
    # The hip centre seen from the ankle, in the foot's frame: only the knee and the two
    # ankle angles lie between them, so this vector alone fixes those three.
    r = rotation.T @ (-p)
    distance = float(np.linalg.norm(r))
    shortest, longest = abs(thigh - shank), thigh + shank
    if not shortest <= distance <= longest:
        if not clamp:
            raise ValueError(
                f"ankle target {p.tolist()} m is {distance:.6f} m from the hip centre, outside the leg's "
                f"reach [{shortest:.6f}, {longest:.6f}] m"
            )
        if distance == 0.0:
            r = np.array([0.0, 0.0, 1.0])
            distance = 1.0
        target = min(max(distance, shortest), longest)
        r = r * (target / distance)
        distance = target
    cos_knee = (distance * distance - thigh * thigh - shank * shank) / (2.0 * thigh * shank)
    knee = math.acos(min(1.0, max(-1.0, cos_knee)))
    ankle_roll = math.atan2(r[1], r[2])
    # In the shank's frame after undoing the roll, the hip lies at angle atan2(x, z) from the
    # vertical; the bent knee alone puts it at atan2(-thigh·sin knee, shank + thigh·cos knee).
    beyond_roll = math.hypot(r[1], r[2])
    ankle_pitch = math.atan2(-thigh * math.sin(knee), shank + thigh * math.cos(knee)) - math.atan2(
        r[0], beyond_roll
    )
    hip = rotation @ rot_x(-ankle_roll) @ rot_y(-(knee + ankle_pitch))
    # hip = Rz(yaw) Rx(roll) Ry(pitch): its middle column is (-sin yaw cos roll, cos yaw cos roll, sin roll)
    # and its last row (-cos roll sin pitch, sin roll, cos roll cos pitch).
    yaw = math.atan2(-hip[0, 1], hip[1, 1])
    roll = math.atan2(hip[2, 1], math.hypot(hip[2, 0], hip[2, 2]))
    pitch = math.atan2(-hip[2, 0], hip[2, 2])
    return np.array([yaw, roll, pitch, knee, ankle_pitch, ankle_roll])


def _six(joints_rad: ArrayLike) -> tuple[float, ...]:
    values = np.asarray(joints_rad, dtype=np.float64).reshape(-1)
    if values.shape != (len(LEG_JOINTS),):
        raise ValueError(f"a leg has {len(LEG_JOINTS)} joints {LEG_JOINTS}; got {values.size} angles")
    return tuple(float(v) for v in values)
