"""HR18's MuJoCo model, built with ``mujoco.MjSpec`` (seed 002, sec. 3.1, figs. 1-3).

What the seed fixes: 55 cm tall, under 4 kg, 24 DX-117 servos (6 per leg, waist pitch and
yaw, 4 per arm, 2 in the head), flat 125 x 90 mm feet without contact sensors, three 1-axis
gyros and a 3-axis accelerometer "attached in the hip", walking on a RoboCup field's carpet.

What we chose, and why:

- Joints. The 22 joints that matter for walking and its stabilization are modelled
  (``JOINT_NAMES``); the head's pan and tilt are welded (they carry a camera, and the board's
  stabilizer never moves them), their mass is in the head.
- Masses (total 3.69 kg, under the seed's 4 kg and above the 3.3 kg of the lightened
  "Bruno"). A DX-117 weighs 66 g, so the 24 servos are 1.6 kg; the rest is aluminium
  brackets, the SH7145 board, a 4-cell LiPo (about 0.25 kg) and the pocket PC (about 0.2 kg)
  the seed has the robot carry in the experiments. Per leg 0.59 kg: hip yaw link 0.07 (one
  servo), hip roll/pitch block 0.10 (two servos, shared bracket), thigh 0.13, shank 0.12
  (knee and ankle pitch servos), ankle link 0.07 (ankle roll servo), foot 0.10 (sole plate).
  Pelvis 0.40 (two waist servos and the hip yaw servos' frame); upper body 0.95 (steel frame,
  board, shoulder servos) plus a 0.45 kg pack of battery and pocket PC on its back, 65 mm
  behind the waist axis; head 0.15 (two servos, two webcams); each arm 0.28 (four servos and
  links). The pack on the back is our assumption, made because of table 2: the expert's
  initial set leans the upper body 15° forward, which only makes sense if the upper body's
  centre of mass lies behind the waist axis (with the pack centred, the initial set falls
  at step 39 of the ramp). With the pack it lies 19 mm behind (head included), and the 15°
  lean brings the whole robot's centre of mass 11 mm ahead of the ankles. Link inertias
  follow from the masses on the links' boxes and capsules.
- Lengths: the leg's from ``hr18.kinematics`` (120 + 120 mm, 35 mm ankle height, hips 50 mm
  either side); the pelvis origin (the hip centres' midpoint) 40 mm below the waist axes,
  a 170 mm upper body and a 65 mm head: 275 + 40 + 170 + 65 = 550 mm standing straight.
- Servos: MuJoCo position actuators (PD on the joint angle, as the seed's servos are
  "PD-controlled on joint angle level") with kp = 40 Nm/rad: a DX-117's "adjustable control
  parameters" include its compliance slope, and at a slope of 16 units (4.7° from target to
  full torque) its 3.28 Nm come 0.082 rad off target, 3.28 / 0.082 = 40. (At the default
  slope 32, 20 Nm/rad, close to Robotis OP3's 21.1 in mujoco_menagerie, the knees sag 5° under
  the robot's weight and the pelvis rides 8° pitched back, landing every foot on its heel.)
  kv = 0.43 Nm·s/rad is the back-EMF damping of a motor whose torque falls from 3.28 Nm at
  stall to zero at the no-load speed, 3.28 / 7.59. The seed's "434.78 sr/s" is °/s: it is
  exactly 60° / 0.138 s, Robotis's no-load speed rating of the DX-117 (and the RX-64's
  "303.03" is 60° / 0.198 s); 434.78 °/s = 7.59 rad/s. Peak torque 3.28 Nm; ``hr18.sim``
  narrows the force range per physics step to the torque-speed line of a DC motor at full
  voltage, tau_max(omega) = 3.28·(1 - omega/7.59) in the direction of motion, which is how
  that speed limits the joint (at the ramp's end the hip pitch servos swing the leg at
  6 rad/s and lag their goal by 8°). Rotor inertia through the 1:192.6 gear as armature
  0.004 kg·m², gear friction 0.02 Nm.
- Floor: a RoboCup humanoid field is needle-felt carpet; rubber soles on it grip well. We take
  a sliding friction of 0.9 (rubber on felt carpet is about 0.8-1.0; the seed's soles could be
  given "rubber or paper" for the desired friction) and a torsional friction of 5 mm
  (condim 4): a foot rocked onto one corner still resists some twist, as a sole pressed into
  carpet pile does. Even so the stance foot yields to the swing leg's turning moment at the
  ramp's fast end, and the robot turns (``hr18.experiment``). Contact time constant 10 ms
  (five physics steps), stiffer than MuJoCo's 20 ms default, so the feet settle within a tick.
- Sensors: MuJoCo ``gyro`` and ``accelerometer`` at the ``imu`` site in the pelvis (the hip).
- Tracking: the ``marker`` site on top of the pelvis, followed by the ``overhead`` camera; the
  pelvis is what the generator moves along its straight line, so the marker's x is the
  distance walked, unaffected by the upper body's lean p5.
- Keyframe ``start``: the standing pose with table 2's initial set (feet at ±75 mm, hips at
  ``hr18.walking.HIP_HEIGHT_M``, upper body pitched 15°, arms hanging slightly out and bent).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
from numpy.typing import NDArray

from hr18.kinematics import LEG_JOINTS, LegGeometry
from hr18.params import INITIAL_PARAMS
from hr18.walking import HIP_HEIGHT_M, SIDES, standing_legs_rad

Vector = NDArray[np.float64]

ARM_JOINTS: tuple[str, ...] = ("shoulder_pitch", "shoulder_roll", "arm_yaw", "elbow")
"""The four arm joints from the shoulder out (names ``left_``/``right_`` + these)."""

JOINT_NAMES: tuple[str, ...] = (
    *(f"left_{j}" for j in LEG_JOINTS),
    *(f"right_{j}" for j in LEG_JOINTS),
    "waist_yaw",
    "waist_pitch",
    *(f"left_{j}" for j in ARM_JOINTS),
    *(f"right_{j}" for j in ARM_JOINTS),
)
"""The 22 actuated joints, in the order of every setpoint and reading vector."""

JOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(JOINT_NAMES)}
"""Name -> position in ``JOINT_NAMES``."""

ROOT_BODY: str = "pelvis"
"""The free-floating body: the hip, with the IMU and the marker."""
TORSO_BODY: str = "torso"
"""The upper body above the waist joints."""
IMU_SITE: str = "imu"
MARKER_SITE: str = "marker"
CAMERA_NAME: str = "overhead"
START_KEY: str = "start"
GYRO_SENSOR: str = "gyro"
ACCEL_SENSOR: str = "accel"
FLOOR_GEOM: str = "floor"

# Joint axes in the parent frame at zero angle (pelvis frame: x forward, y left, z up).
_AXIS = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
_LEG_AXES = dict(zip(LEG_JOINTS, ("z", "x", "y", "y", "y", "x"), strict=True))
_ARM_AXES = dict(zip(ARM_JOINTS, ("y", "x", "z", "y"), strict=True))

_DEG = math.pi / 180.0
# Joint ranges [rad], left side; a right-side roll or yaw range is the mirror image.
_RANGES: dict[str, tuple[float, float]] = {
    "hip_yaw": (-45 * _DEG, 45 * _DEG),
    "hip_roll": (-30 * _DEG, 60 * _DEG),
    "hip_pitch": (-110 * _DEG, 45 * _DEG),
    "knee": (0.0, 150 * _DEG),
    "ankle_pitch": (-75 * _DEG, 75 * _DEG),
    "ankle_roll": (-45 * _DEG, 45 * _DEG),
    "waist_yaw": (-90 * _DEG, 90 * _DEG),
    "waist_pitch": (-30 * _DEG, 60 * _DEG),
    "shoulder_pitch": (-180 * _DEG, 180 * _DEG),
    "shoulder_roll": (-20 * _DEG, 160 * _DEG),
    "arm_yaw": (-90 * _DEG, 90 * _DEG),
    "elbow": (-150 * _DEG, 10 * _DEG),
}
_MIRRORED = {"hip_yaw", "hip_roll", "ankle_roll", "shoulder_roll", "arm_yaw"}

ARM_START_RAD: dict[str, float] = {"shoulder_pitch": 0.0, "shoulder_roll": 10 * _DEG, "arm_yaw": 0.0, "elbow": -30 * _DEG}
"""The left arm's start pose [rad] (the right arm mirrors roll and yaw): hanging 10° out from
the body so the forearms clear the hips, elbows bent 30° forward."""


@dataclasses.dataclass(frozen=True)
class Hr18Physical:
    """HR18's physical parameters (the model's preset); SI units, named with them.

    Every field is a positive finite number (see the module docstring for the values' origin).
    """

    pelvis_mass_kg: float = 0.40
    torso_mass_kg: float = 0.95
    backpack_mass_kg: float = 0.45
    backpack_offset_x_m: float = 0.065
    head_mass_kg: float = 0.15
    hip_yaw_link_mass_kg: float = 0.07
    hip_roll_link_mass_kg: float = 0.10
    thigh_mass_kg: float = 0.13
    shank_mass_kg: float = 0.12
    ankle_link_mass_kg: float = 0.07
    foot_mass_kg: float = 0.10
    shoulder_link_mass_kg: float = 0.07
    upper_arm_mass_kg: float = 0.09
    arm_yaw_link_mass_kg: float = 0.06
    forearm_mass_kg: float = 0.06

    hip_offset_y_m: float = 0.050
    thigh_length_m: float = 0.120
    shank_length_m: float = 0.120
    ankle_height_m: float = 0.035
    foot_length_m: float = 0.125
    foot_width_m: float = 0.090
    sole_thickness_m: float = 0.010
    waist_height_m: float = 0.040
    torso_height_m: float = 0.170
    head_height_m: float = 0.065
    shoulder_offset_y_m: float = 0.090
    shoulder_height_m: float = 0.150
    upper_arm_length_m: float = 0.100
    forearm_length_m: float = 0.090

    servo_kp_nm_per_rad: float = 40.0
    servo_kv_nm_s_per_rad: float = 0.43
    servo_peak_torque_nm: float = 3.28
    servo_max_speed_rad_s: float = 434.78 * _DEG
    servo_armature_kg_m2: float = 0.004
    servo_friction_nm: float = 0.02

    floor_friction: float = 0.9
    floor_torsional_friction_m: float = 0.005
    contact_timeconst_s: float = 0.010

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, float | int) or not (math.isfinite(value) and value > 0):
                raise ValueError(f"{field.name} = {value!r} must be a positive finite number (0, inf)")

    @property
    def leg_geometry(self) -> LegGeometry:
        """The leg's lengths as the kinematics take them."""
        return LegGeometry(self.hip_offset_y_m, self.thigh_length_m, self.shank_length_m, self.ankle_height_m)

    @property
    def total_mass_kg(self) -> float:
        """The whole robot's mass [kg]."""
        per_leg = (
            self.hip_yaw_link_mass_kg + self.hip_roll_link_mass_kg + self.thigh_mass_kg + self.shank_mass_kg
            + self.ankle_link_mass_kg + self.foot_mass_kg
        )
        per_arm = self.shoulder_link_mass_kg + self.upper_arm_mass_kg + self.arm_yaw_link_mass_kg + self.forearm_mass_kg
        upper = self.torso_mass_kg + self.backpack_mass_kg + self.head_mass_kg
        return self.pelvis_mass_kg + upper + 2 * per_leg + 2 * per_arm


DEFAULT_PHYSICAL: Hr18Physical = Hr18Physical()


def joint_range_rad(name: str) -> tuple[float, float]:
    """The range [rad] of joint ``name`` (one of ``JOINT_NAMES``)."""
    if name not in JOINT_INDEX:
        raise ValueError(f"joint {name!r} is not one of JOINT_NAMES {JOINT_NAMES}")
    side, _, base = name.partition("_")
    if side not in SIDES:
        return _RANGES[name]
    low, high = _RANGES[base]
    return (-high, -low) if side == "right" and base in _MIRRORED else (low, high)


def start_pose_rad(geometry: LegGeometry | None = None) -> Vector:
    """The ``start`` keyframe's joint angles [rad] in ``JOINT_NAMES`` order.

    Legs: table 2's initial stance (``hr18.walking.standing_legs_rad``); waist pitched by the
    initial p5; arms at ``ARM_START_RAD``.
    """
    legs = standing_legs_rad(INITIAL_PARAMS, geometry or DEFAULT_PHYSICAL.leg_geometry)
    pose = np.zeros(len(JOINT_NAMES))
    for side in SIDES:
        for j, joint in enumerate(LEG_JOINTS):
            pose[JOINT_INDEX[f"{side}_{joint}"]] = legs[side][j]
        for joint, angle in ARM_START_RAD.items():
            mirrored = side == "right" and joint in _MIRRORED
            pose[JOINT_INDEX[f"{side}_{joint}"]] = -angle if mirrored else angle
    pose[JOINT_INDEX["waist_pitch"]] = INITIAL_PARAMS.body_pitch_rad
    return pose


def build_spec(
    physical: Hr18Physical | None = None, physics_dt_s: float = 0.002, **overrides: float
) -> mujoco.MjSpec:
    """HR18 standing on a carpet floor, as an uncompiled ``MjSpec`` (see the module docstring).

    Args:
        physical: masses, lengths, servo and floor parameters (None: ``DEFAULT_PHYSICAL``).
        physics_dt_s: MuJoCo's time step [s].
        overrides: single fields of ``Hr18Physical`` to change, e.g. ``floor_friction=0.6``.

    Raises:
        ValueError: an override that is no field of ``Hr18Physical``, or an invalid value.
    """
    ph = physical or DEFAULT_PHYSICAL
    if overrides:
        unknown = sorted(set(overrides) - {field.name for field in dataclasses.fields(Hr18Physical)})
        if unknown:
            raise ValueError(f"{unknown} are not fields of Hr18Physical (its masses, lengths, servo and floor parameters)")
        ph = dataclasses.replace(ph, **overrides)
    spec = mujoco.MjSpec()
    spec.modelname = "hr18"
    spec.compiler.degree = False
    spec.option.timestep = physics_dt_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # The robot's geoms touch the floor only (contype 2 meets conaffinity 2): parts of one
    # robot never collide, which the bounds of table 2 guarantee for the real one (sec. 4.2).
    friction = [ph.floor_friction, ph.floor_torsional_friction_m, 0.0001]
    solref = [ph.contact_timeconst_s, 1.0]
    world = spec.worldbody
    world.add_geom(
        name=FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20.0, 20.0, 0.1], rgba=[0.2, 0.5, 0.2, 1.0],
        friction=friction, condim=4, solref=solref, contype=1, conaffinity=2,
    )
    world.add_light(name="sun", pos=[0.0, 0.0, 6.0], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world.add_camera(name=CAMERA_NAME, pos=[2.5, 0.0, 6.0], fovy=60.0)

    def geom(body: mujoco.MjsBody, **kwargs: object) -> None:
        body.add_geom(contype=2, conaffinity=1, condim=4, friction=friction, solref=solref, **kwargs)

    def box(body: mujoco.MjsBody, half: tuple[float, float, float], centre: tuple[float, float, float], mass: float,
            rgba: tuple[float, ...] = (0.7, 0.7, 0.75, 1.0)) -> None:
        geom(body, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), pos=list(centre), mass=mass, rgba=list(rgba))

    def rod(body: mujoco.MjsBody, length: float, radius: float, mass: float) -> None:
        geom(body, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0.0, 0.0, -radius, 0.0, 0.0, -length + radius],
             size=[radius, 0.0, 0.0], mass=mass, rgba=[0.3, 0.3, 0.35, 1.0])

    def hinge(body: mujoco.MjsBody, name: str, axis: str) -> None:
        body.add_joint(
            name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(_AXIS[axis]), range=list(joint_range_rad(name)),
            limited=mujoco.mjtLimited.mjLIMITED_TRUE, armature=ph.servo_armature_kg_m2,
            frictionloss=ph.servo_friction_nm,
        )

    pelvis = world.add_body(name=ROOT_BODY, pos=[0.0, 0.0, HIP_HEIGHT_M])
    pelvis.add_freejoint(name="root")
    box(pelvis, (0.040, 0.075, 0.025), (0.0, 0.0, 0.015), ph.pelvis_mass_kg)
    pelvis.add_site(name=IMU_SITE, pos=[0.0, 0.0, 0.0])
    pelvis.add_site(name=MARKER_SITE, pos=[0.0, 0.0, 0.040], size=[0.015, 0.0, 0.0], rgba=[1.0, 0.1, 0.1, 1.0])

    # Bodies in the order of JOINT_NAMES (legs, waist, arms): MuJoCo numbers joints depth-first
    # in the order bodies are added, so the keyframe's qpos below is in JOINT_NAMES order.
    for side in SIDES:
        sign = 1.0 if side == "left" else -1.0
        link = pelvis.add_body(name=f"{side}_hip_yaw_link", pos=[0.0, sign * ph.hip_offset_y_m, 0.0])
        hinge(link, f"{side}_hip_yaw", _LEG_AXES["hip_yaw"])
        box(link, (0.02, 0.02, 0.015), (0.0, 0.0, 0.02), ph.hip_yaw_link_mass_kg)
        link = link.add_body(name=f"{side}_hip_roll_link")
        hinge(link, f"{side}_hip_roll", _LEG_AXES["hip_roll"])
        box(link, (0.025, 0.02, 0.02), (0.0, 0.0, 0.0), ph.hip_roll_link_mass_kg)
        link = link.add_body(name=f"{side}_thigh")
        hinge(link, f"{side}_hip_pitch", _LEG_AXES["hip_pitch"])
        rod(link, ph.thigh_length_m, 0.022, ph.thigh_mass_kg)
        link = link.add_body(name=f"{side}_shank", pos=[0.0, 0.0, -ph.thigh_length_m])
        hinge(link, f"{side}_knee", _LEG_AXES["knee"])
        rod(link, ph.shank_length_m, 0.02, ph.shank_mass_kg)
        link = link.add_body(name=f"{side}_ankle_link", pos=[0.0, 0.0, -ph.shank_length_m])
        hinge(link, f"{side}_ankle_pitch", _LEG_AXES["ankle_pitch"])
        box(link, (0.02, 0.02, 0.015), (0.0, 0.0, 0.0), ph.ankle_link_mass_kg)
        foot = link.add_body(name=f"{side}_foot")
        hinge(foot, f"{side}_ankle_roll", _LEG_AXES["ankle_roll"])
        half_t = ph.sole_thickness_m / 2.0
        box(foot, (ph.foot_length_m / 2.0, ph.foot_width_m / 2.0, half_t), (0.0, 0.0, -ph.ankle_height_m + half_t),
            ph.foot_mass_kg, rgba=(0.15, 0.15, 0.15, 1.0))

    torso = pelvis.add_body(name=TORSO_BODY, pos=[0.0, 0.0, ph.waist_height_m])
    hinge(torso, "waist_yaw", "z")
    hinge(torso, "waist_pitch", "y")
    box(torso, (0.045, 0.075, ph.torso_height_m / 2.0), (0.0, 0.0, ph.torso_height_m / 2.0), ph.torso_mass_kg)
    box(torso, (0.020, 0.060, 0.050), (-ph.backpack_offset_x_m, 0.0, 0.090), ph.backpack_mass_kg,
        rgba=(0.1, 0.1, 0.4, 1.0))
    box(torso, (0.040, 0.040, ph.head_height_m / 2.0), (0.0, 0.0, ph.torso_height_m + ph.head_height_m / 2.0),
        ph.head_mass_kg, rgba=(0.2, 0.2, 0.25, 1.0))

    for side in SIDES:
        sign = 1.0 if side == "left" else -1.0
        shoulder = torso.add_body(name=f"{side}_shoulder", pos=[0.0, sign * ph.shoulder_offset_y_m, ph.shoulder_height_m])
        hinge(shoulder, f"{side}_shoulder_pitch", _ARM_AXES["shoulder_pitch"])
        box(shoulder, (0.02, 0.015, 0.02), (0.0, 0.0, 0.0), ph.shoulder_link_mass_kg)
        upper = shoulder.add_body(name=f"{side}_upper_arm", pos=[0.0, sign * 0.02, 0.0])
        hinge(upper, f"{side}_shoulder_roll", _ARM_AXES["shoulder_roll"])
        rod(upper, ph.upper_arm_length_m / 2.0, 0.018, ph.upper_arm_mass_kg)
        yaw_link = upper.add_body(name=f"{side}_arm_yaw_link", pos=[0.0, 0.0, -ph.upper_arm_length_m / 2.0])
        hinge(yaw_link, f"{side}_arm_yaw", _ARM_AXES["arm_yaw"])
        rod(yaw_link, ph.upper_arm_length_m / 2.0, 0.016, ph.arm_yaw_link_mass_kg)
        forearm = yaw_link.add_body(name=f"{side}_forearm", pos=[0.0, 0.0, -ph.upper_arm_length_m / 2.0])
        hinge(forearm, f"{side}_elbow", _ARM_AXES["elbow"])
        rod(forearm, ph.forearm_length_m, 0.015, ph.forearm_mass_kg)

    for name in JOINT_NAMES:
        actuator = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=ph.servo_kp_nm_per_rad, kv=ph.servo_kv_nm_s_per_rad)
        actuator.ctrlrange = list(joint_range_rad(name))
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-ph.servo_peak_torque_nm, ph.servo_peak_torque_nm]
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE

    spec.add_sensor(name=GYRO_SENSOR, type=mujoco.mjtSensor.mjSENS_GYRO, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=IMU_SITE)
    spec.add_sensor(
        name=ACCEL_SENSOR, type=mujoco.mjtSensor.mjSENS_ACCELEROMETER, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=IMU_SITE
    )

    pose = start_pose_rad(ph.leg_geometry)
    qpos = np.concatenate([[0.0, 0.0, HIP_HEIGHT_M, 1.0, 0.0, 0.0, 0.0], pose])
    spec.add_key(name=START_KEY, qpos=qpos.tolist(), ctrl=pose.tolist())
    return spec
