"""AmphiBot II as a parametric MuJoCo model: its parameters (RobotSpec) and names; the MJCF is ``sim_bridge.mjcf``.

Kinematics. Eight identical elements in a row, head first (seed sec. III: the
head is externally identical to the others), bodies ``head``, ``element_1`` ...
``element_7``. The head sits at the +x end facing +x. Each element's body frame
is at its geometric centre, x forward (towards the head), z up. Yaw hinge
``joint_i`` joins element i-1 (the head is element 0) to element i at the
midpoint between their centres, axis +z, and ``q_i > 0`` bends the body to the
left: element i-1 turns counter-clockwise (seen from above) relative to
element i, ``yaw(element_{i-1}) = yaw(element_i) + q_i``, so the body is concave
on its left side, the side of the CPG's left oscillators (phi_i = x_i - x_{N+i}
> 0). For that the kinematic tree runs from the tail to the head: ``element_7``
is the root and each joint sits in the body on its head side.

Planar motion. The root is the tail's planar joints ``root_x``, ``root_y``
(slides in the surface) and ``root_yaw`` (hinge about the surface normal), not
a free joint. The seed's robot is planar by design (all output axes aligned)
and its friction law takes the normal force from gravity alone, so nothing is
lost by holding the body on the surface kinematically, and it removes the
contact solver from the crawling worlds.

Ground contact: the passive wheels as the seed's own friction law (eq. 6),
applied at each element's centre in the element's frame:
``F_par = -mu_par N v_par/|v|``, ``F_perp = -mu_perp N v_perp/|v|`` with
N = m g cos(slope). It is built from two MuJoCo ``damper`` actuators per
element on a site at its centre (gear along the element's x and y axes), whose
scale ``ctrl`` is refreshed once per control tick (``sim_bridge.friction``).
MuJoCo's own anisotropic contact friction (two short capsule skids per
element, ``<pair>`` condim 3, friction "mu_par mu_perp"; the capsule axis is
the contact's first friction direction) was measured and rejected: along and
across the element it is exact, but for oblique sliding its elliptic cone
gives the maximum-dissipation force, whose lateral part is nearly mu_perp N
even at small slip angles (0.96 mu_perp N at 30 degrees), where eq. 6 gives
mu_perp N sin(angle). With it the test gait (1 Hz, 40 deg, Phi 0.75) crawled
at 0.53-0.66 m/s and climbed 15 degrees at 0.48-0.60 m/s (depending on the
contact softness); with eq. 6 it does 0.41 and 0.08 m/s, in line with the
seed's simulated ~0.4 and ~0.1 m/s near the optima (sec. VII-C, D). The
contact-free model is also ~3-4x faster to step.

Mass and inertia. The seed gives the total length (0.77 m) and the density
(slightly below 1000 kg/m^3, so the robot floats just under the surface); the
cross-section is not in the seed: 45 mm wide x 33 mm high is assumed (a
compact element around a 17 mm motor, a gearbox and a Li-ion cell). Each
element's mass is density x the volume of its casing box (pitch x width x
height): 980 kg/m^3 x 0.09625 x 0.045 x 0.033 m^3 = 0.140 kg, 1.12 kg in total.
Inertia is that of the uniform box about the centre of mass, which is lowered
by ``com_drop_m`` because the battery lies at the bottom (seed sec. III).

Servos. Per-joint position actuators with MuJoCo's built-in PD law
``tau = clip(kp (q* - q) - kd dq/dt, -tau_max, tau_max)`` evaluated at every
physics step in C: a substep is a bare ``mj_step``. tau_max = 4.2 mNm x 125
(seed sec. III-A). Gains kp 6 -> 12 -> 6 Nm/rad and kd 0.1 -> 0.2 -> 0.1
Nm s/rad from the end joints to the middle (seed sec. IV: the middle elements
need more): on the test gait the joints track the 10 ms setpoints within
1.7-3.0 deg RMS on flat ground and in water, peak torque 0.38 Nm; on the +15 deg
slope the middle servo saturates 4 % of the time. ``armature`` is the motor
rotor's inertia reflected through the gearbox: J_rotor x 125^2 with J_rotor =
1.0 g cm^2 (the order of the Faulhaber 1724 SR series; not in the seed) =
1.56e-3 kg m^2, more than a tail element's own inertia about its joint, so it
shapes the servo's bandwidth. No passive joint damping: the motor's back-EMF
damping is lumped into the servo's kd, as the seed's PD acts on the motor
voltage.

Model terms beyond the seed's simulator, each off (zero, MuJoCo's default) in the ``sim``
preset and fitted in ``real`` (``sim_bridge.presets``):

- back-EMF: the seed's PD acts on the motor *voltage*, which saturates; the motor's back-EMF
  then opposes the joint speed outside that limit. Written as a joint damping ``b``
  (``back_emf_damping_nm_s_per_rad``) beside the clipped PD, the torque at full voltage is
  ``tau_max - b dq/dt``: the motor's torque-speed line, stall torque ``tau_max`` (4.2 mNm x 125
  x the gearbox efficiency), no-load joint speed ``tau_max / b``;
- viscous wheel terms ``F_axis = -c_axis v_axis`` per element beside eq. 6's Coulomb terms
  (``wheel_viscous_*_n_s_per_m``): velocity-dependent friction, which eq. 6 lacks (the seed
  calls eq. 6 "a first approximation"), scaled like eq. 6 by an element's dry share;
- the casings' fluid coefficients (``fluid_coefficients``: MuJoCo's ellipsoid model's blunt
  drag, slender drag, angular drag, Kutta lift, Magnus lift; None keeps MuJoCo's 0.5, 0.25,
  1.5, 1.0, 1.0);
- the tether's drag (``tether_drag_n_s_per_m``): the aquarium runs had an air tube on the
  robot (seed sec. VII-B), a linear drag on the head, ``F = -c v``, in the worlds with water only
  (the crawling runs had no tube).

Rolling resistance is eq. 6's ``mu_parallel`` itself (a Coulomb force along the wheels), and
series compliance at the connection pieces is not modelled (it would need a second joint per
module).

Lengths m, masses kg, angles rad, torques Nm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from lab_core.robot import BODY_LENGTH_M, N_ELEMENTS, N_JOINTS

BODY_NAMES: tuple[str, ...] = ("head",) + tuple(f"element_{i}" for i in range(1, N_ELEMENTS))
"""Element body names, head first."""
SERVO_NAMES: tuple[str, ...] = tuple(f"servo_{i}" for i in range(1, N_JOINTS + 1))
"""Servo (position actuator) names, in joint order; they are actuators 0..6."""
ROOT_JOINT_NAMES: tuple[str, ...] = ("root_x", "root_y", "root_yaw")
"""The root's (tail element's) planar joints: two slides in the surface, the yaw hinge."""
def centre_site_name(element: str) -> str:
    """Name of the site at the centre of element body ``element`` (where the wheel law acts)."""
    return f"{element}_centre"


def wheel_actuator_names(element: str) -> tuple[str, str]:
    """Names of the (along-axis, across-axis) wheel friction dampers of element body ``element``."""
    return (f"{element}_wheel_along", f"{element}_wheel_across")


def viscous_actuator_names(element: str) -> tuple[str, str]:
    """Names of the (along-axis, across-axis) viscous wheel terms of element body ``element``."""
    return (f"{element}_viscous_along", f"{element}_viscous_across")


TETHER_ACTUATOR_NAMES = ("tether_along", "tether_across")
"""The tether's drag on the head, along and across it."""


def _default_gains(middle: float, end: float) -> tuple[float, ...]:
    """Seven gains rising linearly from the end joints to the middle one (seed sec. IV: middle elements need more)."""
    centre = (N_JOINTS - 1) / 2
    return tuple(end + (middle - end) * (1.0 - abs(i - centre) / centre) for i in range(N_JOINTS))


@dataclass(frozen=True)
class RobotSpec:
    """Physical parameters of the emulated AmphiBot II (see the module docstring for the reasoning).

    Attributes:
        total_length_m: head tip to tail tip, m (seed: 0.77).
        element_width_m, element_height_m: casing cross-section, m (assumed).
        density_kg_m3: mean density, kg/m^3 (seed: slightly below water).
        com_drop_m: centre of mass below the element's geometric centre, m.
        wheel_clearance_m: casing bottom above the floor on the wheels, m.
        mu_parallel, mu_perpendicular: wheel friction along and across each element (seed eq. 6).
        kp_nm_per_rad: proportional servo gain per joint, head to tail, Nm/rad.
        kd_nm_s_per_rad: derivative servo gain per joint, head to tail, Nm s/rad.
        torque_limit_nm: servo torque limit, Nm (seed: 4.2 mNm x gear 125).
        armature_kg_m2: reflected rotor inertia per joint, kg m^2.
        joint_limit_rad: mechanical stop and setpoint clamp, +/- rad.
        blocked_joints: joint numbers (1 = head joint .. 7) of damaged modules whose
            servo holds zero whatever the CPG sends (the PD servo still acts: it holds
            the joint straight against the body's forces).
        back_emf_damping_nm_s_per_rad: the motor's back-EMF as a joint damping beside the clipped
            PD, Nm s/rad (0: none; the torque-speed line's no-load speed is torque_limit_nm / it).
        wheel_viscous_parallel_n_s_per_m, wheel_viscous_perpendicular_n_s_per_m: viscous wheel
            terms per element along and across it, N s/m (0: none).
        fluid_coefficients: the casings' (blunt drag, slender drag, angular drag, Kutta lift,
            Magnus lift) in MuJoCo's ellipsoid fluid model [1]; None: MuJoCo's defaults.
        tether_drag_n_s_per_m: linear drag of the air tube on the head in the worlds with water, N s/m (0: none).
    """

    total_length_m: float = BODY_LENGTH_M
    element_width_m: float = 0.045
    element_height_m: float = 0.033
    density_kg_m3: float = 980.0
    com_drop_m: float = 0.005
    wheel_clearance_m: float = 0.01
    mu_parallel: float = 0.05
    mu_perpendicular: float = 1.0
    kp_nm_per_rad: tuple[float, ...] = _default_gains(middle=12.0, end=6.0)
    kd_nm_s_per_rad: tuple[float, ...] = _default_gains(middle=0.2, end=0.1)
    torque_limit_nm: float = 4.2e-3 * 125
    armature_kg_m2: float = 1.0e-7 * 125**2
    joint_limit_rad: float = math.pi / 2
    blocked_joints: tuple[int, ...] = ()
    back_emf_damping_nm_s_per_rad: float = 0.0
    wheel_viscous_parallel_n_s_per_m: float = 0.0
    wheel_viscous_perpendicular_n_s_per_m: float = 0.0
    fluid_coefficients: tuple[float, float, float, float, float] | None = None
    tether_drag_n_s_per_m: float = 0.0

    def __post_init__(self) -> None:
        bounds: dict[str, tuple[float, float]] = {
            "total_length_m": (0.1, 5.0),
            "element_width_m": (0.005, 0.5),
            "element_height_m": (0.005, 0.5),
            "density_kg_m3": (100.0, 5000.0),
            "wheel_clearance_m": (0.0, 0.1),
            "mu_parallel": (0.0, 5.0),
            "mu_perpendicular": (0.0, 5.0),
            "torque_limit_nm": (1e-4, 100.0),
            "armature_kg_m2": (0.0, 1.0),
            "joint_limit_rad": (0.1, math.pi),
            "back_emf_damping_nm_s_per_rad": (0.0, 10.0),
            "wheel_viscous_parallel_n_s_per_m": (0.0, 100.0),
            "wheel_viscous_perpendicular_n_s_per_m": (0.0, 100.0),
            "tether_drag_n_s_per_m": (0.0, 100.0),
        }
        for name, (lo, hi) in bounds.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"RobotSpec.{name} must be in [{lo}, {hi}], got {value!r}")
        if not (0.0 <= self.com_drop_m < self.element_height_m / 2):
            raise ValueError(
                f"RobotSpec.com_drop_m must be in [0, element_height_m/2 = {self.element_height_m / 2}), got {self.com_drop_m!r}"
            )
        blocked = self.blocked_joints
        if not isinstance(blocked, tuple) or not all(
                isinstance(j, int) and not isinstance(j, bool) and 1 <= j <= N_JOINTS for j in blocked):
            raise ValueError(f"RobotSpec.blocked_joints must be a tuple of joint numbers in [1, {N_JOINTS}], got {blocked!r}")
        coefs = self.fluid_coefficients
        if coefs is not None and not (isinstance(coefs, tuple) and len(coefs) == 5 and all(
                isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) and 0.0 <= c <= 100.0
                for c in coefs)):
            raise ValueError(f"RobotSpec.fluid_coefficients must be None or 5 numbers in [0, 100] (blunt, slender, "
                             f"angular drag, Kutta, Magnus lift), got {coefs!r}")
        for name in ("kp_nm_per_rad", "kd_nm_s_per_rad"):
            gains = getattr(self, name)
            if (
                not isinstance(gains, tuple)
                or len(gains) != N_JOINTS
                or not all(isinstance(g, (int, float)) and math.isfinite(g) and 0.0 <= g <= 1000.0 for g in gains)
            ):
                raise ValueError(f"RobotSpec.{name} must be a tuple of {N_JOINTS} gains in [0, 1000], got {gains!r}")

    @property
    def element_length_m(self) -> float:
        """Element pitch (centre to centre), m."""
        return self.total_length_m / N_ELEMENTS

    @property
    def element_mass_kg(self) -> float:
        """Mass of one element, kg: density x casing-box volume."""
        return self.density_kg_m3 * self.element_length_m * self.element_width_m * self.element_height_m

    @property
    def robot_mass_kg(self) -> float:
        """Mass of the whole robot, kg."""
        return N_ELEMENTS * self.element_mass_kg

    @property
    def element_inertia_kg_m2(self) -> tuple[float, float, float]:
        """Principal moments (Ixx, Iyy, Izz) of one element about its centre of mass, kg m^2 (uniform box)."""
        m, a, b, c = self.element_mass_kg, self.element_length_m, self.element_width_m, self.element_height_m
        return (m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)

    @property
    def ride_height_m(self) -> float:
        """Height of an element's geometric centre above the floor when on its wheels, m."""
        return self.element_height_m / 2 + self.wheel_clearance_m

    def to_dict(self) -> dict[str, object]:
        """Plain field dictionary (e.g. for logs or YAML)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
