"""NAO's MuJoCo model, built with ``mujoco.MjSpec`` (seed 001, sec. 4.1, tables 4.1-4.3, appendix A).

What the seed fixes: the SimTwo NAO (after the Webots RoboStadium NAO) is 12 cuboids
(table 4.1: trunk, head, and per side thigh, shank, foot, arm, forearm), joined as table 4.3
says: per leg a universal hip (pitch, roll), a hinge knee (pitch), a universal ankle (pitch,
roll); per arm a hinge shoulder and a hinge elbow (pitch). The 45° hip yaw-pitch joint was
removed by the thesis. Every joint is a DC motor with a gearbox (``nao.motor``) behind a
position controller.

Frames. SimTwo's (appendix A) x points to the robot's right (the left parts sit at x < 0),
y forward (the feet reach 2 cm ahead), z up, the trunk's centre at the origin. Ours is
MuJoCo's usual x forward, y left, z up: (x, y, z)_ours = (y, -x, z)_SimTwo; a cuboid's size
swaps its first two entries likewise. All pitch joints turn about +y (a positive hip pitch
swings the leg backward, a positive knee bends it, a positive ankle pitch points the toe
down: the hip is flexed and the ankle dorsiflexed at negative angles); all roll joints
turn about +x (positive moves the foot to the left), so the two legs' roll joints given equal
angles lean parallel, which is what the thesis' "identical for roll joints" needs.

What the OCR said and what we concluded:

- Table 4.1 and appendix A disagree in two places: the head's mass (0.2 kg in the table,
  0.1 in the XML) and the shank's centre (z = -0.280 in the table, -0.255 in the XML). We
  follow appendix A, the model file SimTwo ran: -0.255 puts the 0.12 m shank between the knee
  (z = -0.190) and the ankle (-0.290) axes of table 4.3, -0.280 would hang it 4 cm below the
  ankle axis into the foot. The head's mass cannot be checked that way; we take appendix A's
  0.1 kg for the same reason (one source for the whole model) and keep both as fields of
  ``NaoPhysical`` (``head_mass_kg``, ``shank_centre_z_m``). The trunk's 1.217 kg is the
  XML's 1.2171 rounded.
- Joint ranges: appendix A's limits, mapped to our axes: hip pitch [-100°, 25°] (flexion
  negative), hip roll [-25°, 45°] left (mirrored right), knee [0°, 130°], ankle pitch
  [-75°, 45°], ankle roll [-45°, 25°] left (mirrored right), arms ±120°.
- Appendix A's neck (a yaw hinge of the head) is not in table 4.3 and does nothing for
  walking: the head is welded to the trunk, its mass on the trunk.
- Joint friction: appendix A's ``friction bv="5e-3" fc="1e-3"`` (legs; ``fc="1e-2"`` arms)
  as MuJoCo joint damping 5e-3 N·m·s/rad and frictionloss 1e-3 (1e-2) N·m at the joint.

What we chose:

- Floor: not in the seed. A sliding friction of 0.8 (rubber soles on a hard floor; ODE's and
  Webots' default is 1), torsional 5 mm, condim 4. The robot's parts collide with the floor
  only (SimTwo's NAO, like most, does not check self-collision; the legs 10 cm apart do not
  cross in a walk).
- Physics step 1 ms (five per 5 ms controller period, ``nao.sim``), implicit-fast integrator
  (it takes the actuators' back-EMF damping implicitly).
- Actuators: MuJoCo general actuators whose force is exactly ``nao.motor``'s:
  ctrl = the voltage (clipped to ±V_max), force = G·Kt/R·V - G²·Kt·Ke/R·omega, clipped to
  ±G·Kt·I_max (the current limit).
- Tracking: the ``marker`` site on top of the trunk; the trunk is the free body.
- Keyframe ``start``: standing with every joint at 0 (legs straight), soles on the floor,
  controller voltages 0; the gait's init state moves the joints from there
  (``nao.gait``).

Units: m, kg, rad, s.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
from numpy.typing import NDArray

from nao.motor import ARM_GEAR, M1, M2, PITCH_GEAR, ROLL_GEAR, DcMotor

Vector = NDArray[np.float64]

SIDES: tuple[str, ...] = ("left", "right")
LEG_JOINTS: tuple[str, ...] = ("hip_pitch", "hip_roll", "knee_pitch", "ankle_pitch", "ankle_roll")
"""The five leg joints of table 4.3 (names ``left_``/``right_`` + these)."""
ARM_JOINTS: tuple[str, ...] = ("shoulder_pitch", "elbow_pitch")
"""The two arm joints of table 4.3."""
PITCH_JOINTS: frozenset[str] = frozenset({"hip_pitch", "knee_pitch", "ankle_pitch"})
ROLL_JOINTS: frozenset[str] = frozenset({"hip_roll", "ankle_roll"})

JOINT_NAMES: tuple[str, ...] = (
    *(f"left_{j}" for j in LEG_JOINTS),
    *(f"right_{j}" for j in LEG_JOINTS),
    *(f"left_{j}" for j in ARM_JOINTS),
    *(f"right_{j}" for j in ARM_JOINTS),
)
"""The 14 actuated joints, in the order of every setpoint and reading vector."""
JOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(JOINT_NAMES)}

ROOT_BODY: str = "trunk"
MARKER_SITE: str = "marker"
START_KEY: str = "start"
FLOOR_GEOM: str = "floor"
CAMERA_NAME: str = "side"


@dataclasses.dataclass(frozen=True)
class Cuboid:
    """One part of table 4.1, in SimTwo's frame (x right, y forward, z up; the trunk's centre at 0)."""

    name: str
    size_m: tuple[float, float, float]
    position_m: tuple[float, float, float]
    mass_kg: float


TABLE_4_1: tuple[Cuboid, ...] = (
    Cuboid("trunk", (0.1, 0.1, 0.18), (0.0, 0.0, 0.0), 1.217),
    Cuboid("left_thigh", (0.08, 0.07, 0.14), (-0.05, 0.0, -0.150), 0.513),
    Cuboid("left_shank", (0.08, 0.07, 0.12), (-0.05, 0.0, -0.280), 0.423),
    Cuboid("left_foot", (0.085, 0.148, 0.04), (-0.053, 0.02, -0.330), 0.128),
    Cuboid("left_arm", (0.05, 0.05, 0.08), (-0.1, 0.0, 0.05), 0.153),
    Cuboid("left_forearm", (0.05, 0.05, 0.08), (-0.1, 0.0, -0.01), 0.077),
    Cuboid("head", (0.065, 0.065, 0.065), (0.0, 0.0, 0.13), 0.2),
)
"""Table 4.1 as printed (the left side; the right side mirrors x). See the module docstring for
the two entries the model takes from appendix A instead."""

JOINT_POSITIONS_M: dict[str, tuple[float, float, float]] = {
    "hip": (-0.05, 0.0, -0.115),
    "knee": (-0.05, 0.0, -0.190),
    "ankle": (-0.05, 0.0, -0.290),
    "shoulder": (-0.1, 0.0, 0.085),
    "elbow": (-0.1, 0.0, 0.025),
}
"""Table 4.3's joint positions (left side, SimTwo frame)."""

_DEG = math.pi / 180.0
_RANGES_LEFT: dict[str, tuple[float, float]] = {
    "hip_pitch": (-100 * _DEG, 25 * _DEG),
    "hip_roll": (-25 * _DEG, 45 * _DEG),
    "knee_pitch": (0.0, 130 * _DEG),
    "ankle_pitch": (-75 * _DEG, 45 * _DEG),
    "ankle_roll": (-45 * _DEG, 25 * _DEG),
    "shoulder_pitch": (-120 * _DEG, 120 * _DEG),
    "elbow_pitch": (-120 * _DEG, 120 * _DEG),
}


def to_mujoco(v: tuple[float, float, float], right: bool = False) -> tuple[float, float, float]:
    """A SimTwo position (left side, mirrored in x if ``right``) in our frame: (y, -x, z)."""
    x = -v[0] if right else v[0]
    return (v[1], -x, v[2])


def joint_range_rad(name: str) -> tuple[float, float]:
    """The range [rad] of joint ``name`` (one of ``JOINT_NAMES``); a right roll range mirrors the left's."""
    if name not in JOINT_INDEX:
        raise ValueError(f"joint {name!r} is not one of JOINT_NAMES {JOINT_NAMES}")
    side, _, base = name.partition("_")
    low, high = _RANGES_LEFT[base]
    return (-high, -low) if side == "right" and base in ROLL_JOINTS else (low, high)


def joint_motor(name: str) -> DcMotor:
    """The motor and gear of joint ``name``: M1 at 130.85 (leg pitch), 201.3 (leg roll); M2 at 150.85 (arms)."""
    if name not in JOINT_INDEX:
        raise ValueError(f"joint {name!r} is not one of JOINT_NAMES {JOINT_NAMES}")
    base = name.partition("_")[2]
    if base in ROLL_JOINTS:
        return M1.with_gear(ROLL_GEAR)
    if base in PITCH_JOINTS:
        return M1.with_gear(PITCH_GEAR)
    return M2.with_gear(ARM_GEAR)


@dataclasses.dataclass(frozen=True)
class NaoPhysical:
    """The model's parameters that the sources leave open or contradict; SI units, named with them.

    Every field is a finite number; all but ``shank_centre_z_m`` (negative) positive.
    """

    head_mass_kg: float = 0.1
    shank_centre_z_m: float = -0.255
    trunk_mass_kg: float = 1.2171
    floor_friction: float = 0.8
    floor_torsional_friction_m: float = 0.005
    leg_joint_damping_nm_s_per_rad: float = 5e-3
    leg_joint_friction_nm: float = 1e-3
    arm_joint_friction_nm: float = 1e-2
    controller_kp_v_per_rad: float = 150.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, float | int) or not math.isfinite(value):
                raise ValueError(f"{field.name} = {value!r} must be a finite number")
            if field.name == "shank_centre_z_m":
                if not -0.35 < value < -0.115:
                    raise ValueError(f"shank_centre_z_m = {value!r} must lie in (-0.35, -0.115) m (between hip and sole)")
            elif value <= 0:
                raise ValueError(f"{field.name} = {value!r} must be positive (0, inf)")

    def cuboids(self) -> tuple[Cuboid, ...]:
        """The 7 distinct parts as this model builds them (table 4.1 with the appendix A entries)."""
        out = []
        for c in TABLE_4_1:
            if c.name == "head":
                c = dataclasses.replace(c, mass_kg=self.head_mass_kg)
            elif c.name == "trunk":
                c = dataclasses.replace(c, mass_kg=self.trunk_mass_kg)
            elif c.name == "left_shank":
                c = dataclasses.replace(c, position_m=(c.position_m[0], c.position_m[1], self.shank_centre_z_m))
            out.append(c)
        return tuple(out)

    @property
    def total_mass_kg(self) -> float:
        """The whole robot [kg] (3.905 with the defaults)."""
        return sum(c.mass_kg * (1 if c.name in ("trunk", "head") else 2) for c in self.cuboids())


DEFAULT_PHYSICAL: NaoPhysical = NaoPhysical()

SOLE_Z_M: float = -0.350
"""The soles' height below the trunk's centre with straight legs [m] (foot centre -0.33, 4 cm thick)."""


def build_spec(physical: NaoPhysical | None = None, physics_dt_s: float = 0.001) -> mujoco.MjSpec:
    """NAO standing on the floor, as an uncompiled ``MjSpec`` (see the module docstring).

    Args:
        physical: the open parameters (None: ``DEFAULT_PHYSICAL``).
        physics_dt_s: MuJoCo's time step [s].
    """
    ph = physical or DEFAULT_PHYSICAL
    if not (math.isfinite(physics_dt_s) and 0 < physics_dt_s <= 0.005):
        raise ValueError(f"physics_dt_s = {physics_dt_s!r} must lie in (0, 0.005] s")
    parts = {c.name: c for c in ph.cuboids()}
    spec = mujoco.MjSpec()
    spec.modelname = "nao"
    spec.compiler.degree = False
    spec.option.timestep = physics_dt_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    friction = [ph.floor_friction, ph.floor_torsional_friction_m, 0.0001]
    world = spec.worldbody
    world.add_geom(name=FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[50.0, 50.0, 0.1],
                   rgba=[0.3, 0.5, 0.3, 1.0], friction=friction, condim=4, contype=1, conaffinity=2)
    world.add_light(name="sun", pos=[0.0, 0.0, 5.0], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world.add_camera(name=CAMERA_NAME, pos=[1.0, -2.0, 0.5], xyaxes=[1.0, 0.0, 0.0, 0.0, 0.2, 1.0], fovy=50.0)

    def box(body: mujoco.MjsBody, part: Cuboid, joint_at: tuple[float, float, float], right: bool = False) -> None:
        centre = np.subtract(to_mujoco(part.position_m, right), joint_at)
        sx, sy, sz = part.size_m
        body.add_geom(name=part.name.replace("left", "right") if right else part.name, type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[sy / 2, sx / 2, sz / 2], pos=centre.tolist(), mass=part.mass_kg,
                      contype=2, conaffinity=1, condim=4, friction=friction, rgba=[0.8, 0.8, 0.85, 1.0])

    def hinge(body: mujoco.MjsBody, name: str) -> None:
        base = name.partition("_")[2]
        axis = [1.0, 0.0, 0.0] if base in ROLL_JOINTS else [0.0, 1.0, 0.0]
        is_arm = base in ARM_JOINTS
        body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis, range=list(joint_range_rad(name)),
                       limited=mujoco.mjtLimited.mjLIMITED_TRUE, armature=joint_motor(name).armature_kg_m2,
                       damping=ph.leg_joint_damping_nm_s_per_rad,
                       frictionloss=ph.arm_joint_friction_nm if is_arm else ph.leg_joint_friction_nm)

    trunk = world.add_body(name=ROOT_BODY, pos=[0.0, 0.0, -SOLE_Z_M])
    trunk.add_freejoint(name="root")
    box(trunk, parts["trunk"], (0.0, 0.0, 0.0))
    box(trunk, parts["head"], (0.0, 0.0, 0.0))
    trunk.add_site(name=MARKER_SITE, pos=[0.0, 0.0, 0.09], size=[0.015, 0.0, 0.0], rgba=[1.0, 0.1, 0.1, 1.0])

    # Bodies in JOINT_NAMES order: MuJoCo numbers joints depth-first in the order bodies are
    # added, so qpos[7:] is in JOINT_NAMES order.
    for side in SIDES:
        right = side == "right"
        hip = to_mujoco(JOINT_POSITIONS_M["hip"], right)
        knee = to_mujoco(JOINT_POSITIONS_M["knee"], right)
        ankle = to_mujoco(JOINT_POSITIONS_M["ankle"], right)
        thigh = trunk.add_body(name=f"{side}_thigh", pos=list(hip))
        hinge(thigh, f"{side}_hip_pitch")
        hinge(thigh, f"{side}_hip_roll")
        box(thigh, parts["left_thigh"], hip, right)
        shank = thigh.add_body(name=f"{side}_shank", pos=np.subtract(knee, hip).tolist())
        hinge(shank, f"{side}_knee_pitch")
        box(shank, parts["left_shank"], knee, right)
        foot = shank.add_body(name=f"{side}_foot", pos=np.subtract(ankle, knee).tolist())
        hinge(foot, f"{side}_ankle_pitch")
        hinge(foot, f"{side}_ankle_roll")
        box(foot, parts["left_foot"], ankle, right)
    for side in SIDES:
        right = side == "right"
        shoulder = to_mujoco(JOINT_POSITIONS_M["shoulder"], right)
        elbow = to_mujoco(JOINT_POSITIONS_M["elbow"], right)
        arm = trunk.add_body(name=f"{side}_arm", pos=list(shoulder))
        hinge(arm, f"{side}_shoulder_pitch")
        box(arm, parts["left_arm"], shoulder, right)
        forearm = arm.add_body(name=f"{side}_forearm", pos=np.subtract(elbow, shoulder).tolist())
        hinge(forearm, f"{side}_elbow_pitch")
        box(forearm, parts["left_forearm"], elbow, right)

    for name in JOINT_NAMES:
        motor = joint_motor(name)
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        gain = np.zeros(10)
        gain[0] = motor.voltage_gain_nm_per_v
        bias = np.zeros(10)
        bias[2] = -motor.back_emf_damping_nm_s_per_rad
        act.gainprm = gain.tolist()
        act.biasprm = bias.tolist()
        act.ctrlrange = [-motor.max_voltage_v, motor.max_voltage_v]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-motor.max_torque_nm, motor.max_torque_nm]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE

    qpos = [0.0, 0.0, -SOLE_Z_M + 0.0005, 1.0, 0.0, 0.0, 0.0] + [0.0] * len(JOINT_NAMES)
    spec.add_key(name=START_KEY, qpos=qpos, ctrl=[0.0] * len(JOINT_NAMES))
    return spec
