"""NAO's trajectory gait and its initialization state machine (seed 001, sec. 4.2, fig. 4.6).

The seed: "creating a control signal by interpolating between ten predefined points over a
full walking cycle. These points are determined for the left leg using a genetic algorithm";
"the right and left leg signals are identical for roll joints and 90° out of phase for pitch
joints"; a state machine initializes the movement: "during the initialization state all the
robot joints are moved to the start position. The initialization time and position are also
search parameters".

What we made of it:

- The points: ten setpoints per left-leg joint (hip pitch, hip roll, knee pitch, ankle pitch,
  ankle roll; ``nao.model.LEG_JOINTS``) at the phases 0, 0.1, ..., 0.9 of the cycle, the cycle
  period a parameter too (the seed does not say whether it was searched; we search it).
- Interpolation: the seed does not name it (figs. 4.16-4.18 show smooth signals). We take
  the periodic Catmull-Rom cubic: it passes through every point, is C1, periodic, and each
  piece depends on four neighbouring points only, so a point moved by the GA changes the
  signal near it and nowhere else (a trigonometric interpolant would ring over the cycle).
- The right leg: roll joints identical to the left's (both legs lean the same way, the
  lateral sway); pitch joints the left's shifted by half a cycle (180°), not the seed's 90°.
  Reasoning and measurement: in a walk each leg swings while the other stands, so their
  pitch signals are half a cycle apart, the left leg's swing falling in the sway onto the
  right foot; with a 90° shift both legs are off the ground together for a quarter cycle
  or both stand. Measured: the hand-designed gait below walks 20 s at 0.23 m/s with 0.5 and
  falls after 3.3 s (2.3 s of walking) with 0.25 (five good sinusoid gaits of a random search all fell within
  1.6-4.4 s at 0.25; ``RIGHT_PITCH_SHIFT_CYCLES``). Why the seed writes 90° we cannot tell
  from the text (its source [45] is cited, in sec. 3, for gaits adapted from human-measured data).
- The arms are not part of the seed's search: they hold ``ARM_POSE_RAD`` (hanging).
- The state machine (fig. 4.6 is an image the OCR lost; its states from the text): ``init``
  from t = 0 for ``init_duration_s``: every joint's setpoint moves linearly from the standing
  pose (all 0) to the start pose (five left-leg angles; the right leg the same, a symmetric
  stance); then ``walk``: the cycle from phase 0, forever.

Units: rad, s.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nao.model import ARM_JOINTS, JOINT_INDEX, JOINT_NAMES, LEG_JOINTS, PITCH_JOINTS

Vector = NDArray[np.float64]

N_POINTS: int = 10
"""Points per joint per walking cycle (seed sec. 4.2)."""
RIGHT_PITCH_SHIFT_CYCLES: float = 0.5
"""The right leg's pitch joints run this fraction of a cycle behind the left's (see above)."""
ARM_POSE_RAD: dict[str, float] = {"shoulder_pitch": 0.0, "elbow_pitch": 0.0}

_DEG = math.pi / 180.0
POINT_BOUNDS_RAD: dict[str, tuple[float, float]] = {
    "hip_pitch": (-60 * _DEG, 25 * _DEG),
    "hip_roll": (-20 * _DEG, 20 * _DEG),
    "knee_pitch": (0.0, 100 * _DEG),
    "ankle_pitch": (-60 * _DEG, 40 * _DEG),
    "ankle_roll": (-20 * _DEG, 20 * _DEG),
}
"""The GA's box for each joint's points and start angle [rad] (inside the joints' ranges)."""
PERIOD_BOUNDS_S: tuple[float, float] = (0.3, 1.5)
INIT_BOUNDS_S: tuple[float, float] = (0.2, 2.0)


@dataclasses.dataclass(frozen=True)
class TrajectoryGait:
    """One gait: the search parameters of the seed's trajectory-based gait.

    Attributes:
        points_rad: (5, 10): per left-leg joint (``LEG_JOINTS`` order) its setpoints at the
            phases 0, 0.1, ..., 0.9, each inside ``POINT_BOUNDS_RAD``.
        period_s: the walking cycle, in ``PERIOD_BOUNDS_S``.
        init_duration_s: the init state's duration, in ``INIT_BOUNDS_S``.
        start_pose_rad: (5,): the left leg's start angles (right leg the same), in ``POINT_BOUNDS_RAD``.
        right_pitch_shift_cycles: the right pitch joints' delay [cycles], in [0, 1); not searched.
    """

    points_rad: tuple[tuple[float, ...], ...]
    period_s: float
    init_duration_s: float
    start_pose_rad: tuple[float, ...]
    right_pitch_shift_cycles: float = RIGHT_PITCH_SHIFT_CYCLES

    def __post_init__(self) -> None:
        points = np.asarray(self.points_rad, dtype=np.float64)
        if points.shape != (len(LEG_JOINTS), N_POINTS) or not np.all(np.isfinite(points)):
            raise ValueError(f"points_rad must be ({len(LEG_JOINTS)}, {N_POINTS}) finite angles, got shape {points.shape}")
        start = np.asarray(self.start_pose_rad, dtype=np.float64)
        if start.shape != (len(LEG_JOINTS),) or not np.all(np.isfinite(start)):
            raise ValueError(f"start_pose_rad must be {len(LEG_JOINTS)} finite angles, got shape {start.shape}")
        for j, joint in enumerate(LEG_JOINTS):
            low, high = POINT_BOUNDS_RAD[joint]
            if np.any(points[j] < low - 1e-12) or np.any(points[j] > high + 1e-12):
                raise ValueError(f"points_rad[{j}] ({joint}) = {points[j].tolist()} must lie in [{low}, {high}] rad")
            if not low - 1e-12 <= start[j] <= high + 1e-12:
                raise ValueError(f"start_pose_rad[{j}] ({joint}) = {start[j]} must lie in [{low}, {high}] rad")
        for name, value, (low, high) in (("period_s", self.period_s, PERIOD_BOUNDS_S),
                                         ("init_duration_s", self.init_duration_s, INIT_BOUNDS_S)):
            if not (math.isfinite(value) and low <= value <= high):
                raise ValueError(f"{name} = {value!r} must lie in [{low}, {high}] s")
        if not (math.isfinite(self.right_pitch_shift_cycles) and 0.0 <= self.right_pitch_shift_cycles < 1.0):
            raise ValueError(f"right_pitch_shift_cycles = {self.right_pitch_shift_cycles!r} must lie in [0, 1)")

    def program(self):
        """The board's setpoint source (``nao.controller.GaitProgram``): tick -> ``setpoints_rad(self, tick · 5 ms)``."""
        from nao.sim import CONTROL_PERIOD_S

        return lambda tick: setpoints_rad(self, tick * CONTROL_PERIOD_S)

    # --- the GA's genes ---------------------------------------------------------------------

    def to_vector(self) -> Vector:
        """The 57 search parameters: 50 points (joint by joint), period, init duration, 5 start angles."""
        return np.concatenate([np.ravel(self.points_rad), [self.period_s, self.init_duration_s], self.start_pose_rad])

    @classmethod
    def from_vector(cls, x: ArrayLike, right_pitch_shift_cycles: float = RIGHT_PITCH_SHIFT_CYCLES) -> TrajectoryGait:
        """The inverse of :meth:`to_vector`."""
        x = np.asarray(x, dtype=np.float64)
        n = len(LEG_JOINTS) * N_POINTS
        if x.shape != (n + 2 + len(LEG_JOINTS),):
            raise ValueError(f"a gait vector has {n + 2 + len(LEG_JOINTS)} entries, got shape {x.shape}")
        points = tuple(tuple(float(v) for v in row) for row in x[:n].reshape(len(LEG_JOINTS), N_POINTS))
        return cls(points, float(x[n]), float(x[n + 1]), tuple(float(v) for v in x[n + 2:]), right_pitch_shift_cycles)


def bounds() -> tuple[Vector, Vector]:
    """The GA's box (lower, upper) in :meth:`TrajectoryGait.to_vector` order."""
    low = [POINT_BOUNDS_RAD[j][0] for j in LEG_JOINTS for _ in range(N_POINTS)]
    high = [POINT_BOUNDS_RAD[j][1] for j in LEG_JOINTS for _ in range(N_POINTS)]
    low += [PERIOD_BOUNDS_S[0], INIT_BOUNDS_S[0]] + [POINT_BOUNDS_RAD[j][0] for j in LEG_JOINTS]
    high += [PERIOD_BOUNDS_S[1], INIT_BOUNDS_S[1]] + [POINT_BOUNDS_RAD[j][1] for j in LEG_JOINTS]
    return np.array(low), np.array(high)


def interpolate(points: ArrayLike, phase: ArrayLike) -> Vector:
    """The periodic Catmull-Rom curve through ``points`` (..., N) at ``phase`` [cycles].

    Point k sits at phase k/N; the curve repeats every cycle. Returns shape
    ``points.shape[:-1] + phase.shape``.
    """
    p = np.asarray(points, dtype=np.float64)
    n = p.shape[-1]
    s = np.mod(np.asarray(phase, dtype=np.float64), 1.0) * n
    k = np.floor(s).astype(int) % n
    u = s - np.floor(s)
    p0, p1, p2, p3 = (np.take(p, (k + d) % n, axis=-1) for d in (-1, 0, 1, 2))
    m1, m2 = (p2 - p0) / 2.0, (p3 - p1) / 2.0
    u2, u3 = u * u, u * u * u
    return ((2 * u3 - 3 * u2 + 1) * p1 + (u3 - 2 * u2 + u) * m1 + (-2 * u3 + 3 * u2) * p2 + (u3 - u2) * m2)


def left_leg_rad(gait: TrajectoryGait, phase: float) -> Vector:
    """The left leg's five setpoints [rad] at ``phase`` [cycles]."""
    return interpolate(gait.points_rad, phase)


def setpoints_rad(gait: TrajectoryGait, t_s: float) -> Vector:
    """All 14 setpoints [rad] (``JOINT_NAMES`` order) at time ``t_s`` [s] since the start (the state machine)."""
    out = np.zeros(len(JOINT_NAMES))
    for side in ("left", "right"):
        for joint, angle in ARM_POSE_RAD.items():
            out[JOINT_INDEX[f"{side}_{joint}"]] = angle
    if t_s < gait.init_duration_s:  # init: from standing straight (all 0) to the start pose
        blend = t_s / gait.init_duration_s
        left = right = blend * np.asarray(gait.start_pose_rad)
    else:  # walk
        phase = (t_s - gait.init_duration_s) / gait.period_s
        left = left_leg_rad(gait, phase)
        delayed = left_leg_rad(gait, phase - gait.right_pitch_shift_cycles)
        right = np.array([delayed[j] if joint in PITCH_JOINTS else left[j] for j, joint in enumerate(LEG_JOINTS)])
    for j, joint in enumerate(LEG_JOINTS):
        out[JOINT_INDEX[f"left_{joint}"]] = left[j]
        out[JOINT_INDEX[f"right_{joint}"]] = right[j]
    assert set(ARM_POSE_RAD) == set(ARM_JOINTS)
    return out


def sinusoid_gait(
    hip_swing_rad: float = 0.12,
    hip_offset_rad: float = -0.30,
    knee_offset_rad: float = 0.46,
    knee_lift_rad: float = 0.42,
    roll_rad: float = 0.085,
    roll_lead_cycles: float = 0.44,
    period_s: float = 0.41,
    init_duration_s: float = 1.0,
    right_pitch_shift_cycles: float = RIGHT_PITCH_SHIFT_CYCLES,
) -> TrajectoryGait:
    """A hand-designed gait sampled at the ten points: the GA's start point.

    Crouched stance (hip flexed ``hip_offset_rad``, knee bent ``knee_offset_rad``, the ankle
    keeping the sole parallel to the trunk); the hip pitch swings by ``hip_swing_rad`` as
    -sin(2πφ) (the leg swings forward from phase -0.25 to 0.25); the knee bends by up to
    ``knee_lift_rad`` more in that half, as cos(2πφ) (the swing, the foot lifted while it moves
    forward), the ankle pitch follows so the sole stays level; hip and ankle roll sway the trunk sideways as ±``roll_rad``·sin(2π(φ + lead))
    (the ankle opposite, the sole level).
    """
    phases = np.arange(N_POINTS) / N_POINTS
    hip = hip_offset_rad - hip_swing_rad * np.sin(2 * np.pi * phases)
    knee = knee_offset_rad + knee_lift_rad * np.clip(np.cos(2 * np.pi * phases), 0.0, None)
    ankle = -(hip + knee)
    roll = roll_rad * np.sin(2 * np.pi * (phases + roll_lead_cycles))
    rows = [hip, roll, knee, ankle, -roll]
    pts = []
    for joint, row in zip(LEG_JOINTS, rows, strict=True):
        low, high = POINT_BOUNDS_RAD[joint]
        pts.append(tuple(float(v) for v in np.clip(row, low, high)))
    start = tuple(float(np.clip(v, *POINT_BOUNDS_RAD[j])) for j, v in
                  zip(LEG_JOINTS, (hip_offset_rad, 0.0, knee_offset_rad, -(hip_offset_rad + knee_offset_rad), 0.0),
                      strict=True))
    return TrajectoryGait(tuple(pts), period_s, init_duration_s, start, right_pitch_shift_cycles)


def load_gait(path: str):
    """A gait from a JSON file: a list of the 57 numbers of :meth:`TrajectoryGait.to_vector` (what
    ``amphibot reproduce --robot nao`` writes as ``best_gait.json``), or an object with ``"kind"``:
    ``"trajectory"`` (its ``"parameters"``, the 57 numbers) or ``"matsuoka_cpg"`` (``nao.cpg.CpgGait``'s
    ``to_json``; ``cpg_gait.json``). Returns a ``nao.controller.GaitProgram``.

    Raises:
        ValueError: the file is not one of these (the message names the file and what is wrong).
    """
    import json

    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: cannot read a gait ({exc})") from exc
    if isinstance(data, list):
        data = {"kind": "trajectory", "parameters": data}
    kind = data.get("kind") if isinstance(data, dict) else None
    try:
        if kind == "trajectory":
            return TrajectoryGait.from_vector(data["parameters"])
        if kind == "matsuoka_cpg":
            from nao.cpg import CpgGait

            return CpgGait.from_json(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: not a valid {kind} gait ({exc})") from exc
    raise ValueError(f"{path}: a gait file is a list of 57 numbers or an object with kind 'trajectory' or "
                     f"'matsuoka_cpg', got {type(data).__name__} {kind!r}")
