"""The MJCF text of AmphiBot II in a world, generated from a :class:`sim_bridge.robot.RobotSpec`.

The model and the reasons for each of its parts are in :mod:`sim_bridge.robot`'s docstring;
this module writes them out: the element bodies and their joints, the wheel law's dampers,
the model terms' actuators, the servos, the worlds' visual geoms, the aquarium's walls, the
overhead camera and the start keyframe. Lengths m, masses kg, angles rad, torques Nm.
"""

from __future__ import annotations

import math

from lab_core.robot import CAMERA_NAME, JOINT_NAMES, LED_SITE, N_ELEMENTS, N_JOINTS, START_KEY
from lab_core.worlds import World
from sim_bridge.robot import (
    BODY_NAMES,
    SERVO_NAMES,
    TETHER_ACTUATOR_NAMES,
    RobotSpec,
    centre_site_name,
    viscous_actuator_names,
    wheel_actuator_names,
)

PHYSICS_DT_S = 0.001
"""MuJoCo's time step [s] by default: ten physics steps per 10 ms control tick."""
LED_GEOM = "led"
FLOOR_GEOM = "floor"
CAMERA_ASPECT = 4.0 / 3.0
"""Image aspect the overhead camera is framed for (the tracker's 800 x 600)."""
MIN_WHEEL_REGULARIZATION_M_S = 0.02
"""Smallest speed below which the wheel law turns from eq. 6 into a viscous 'stick', m/s.

eq. 6 is discontinuous at rest; below the regularisation speed v_reg the force
is ``-mu N v / v_reg``. 2 cm/s is small against the element speeds of a gait
(0.1-1 m/s): halving it changed the crawl speed by less than 1 %. See
``wheel_regularization_m_s`` for the step-size bound.
"""

_CASING_GAP_M = 0.006  # visual gap between casings, where the compliant connection piece sits
_WHEEL_RADIUS_M = 0.01
_WHEEL_WIDTH_M = 0.004
_WALL_THICKNESS_M = 0.02
_WALL_HEIGHT_M = 0.3
_WALL_FRICTION = "0.1 0.005 0.0001"  # wet glass: the casings slide along it
WALL_CONTACT_BIT = 2
"""contype/conaffinity bit shared by the casings and the aquarium walls, and nothing else."""
_LED_RADIUS_M = 0.018  # the LED glow as the camera sees it: about 2.6 px across at 1.4 cm/px
_CAMERA_FOVY_DEG = 45.0
_CAMERA_MARGIN = 1.05


def _f(x: float) -> str:
    """A float as MJCF text, round-trip exact."""
    return repr(float(x))


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def element_contents_xml(spec: RobotSpec, element: str, *, wheels: bool, fluid: bool, walls: bool = False) -> str:
    """MJCF children of one element body: inertial, casing, centre site and (optionally) visual wheels.

    The body frame is the element's geometric centre, x along the element.
    Nothing here collides (contype = conaffinity = 0): the wheels act through
    the friction dampers of ``wheel_actuators_xml``.

    Args:
        spec: robot parameters.
        element: body name, used as the name prefix.
        wheels: draw the two passive wheels (removed for swimming, seed sec. III).
        fluid: let MuJoCo's ellipsoid fluid model act on the casing.
        walls: the casing touches the aquarium walls (and nothing else).
    """
    half_len = spec.element_length_m / 2
    ixx, iyy, izz = spec.element_inertia_kg_m2
    lines = [
        f'<inertial pos="{_v(0, 0, -spec.com_drop_m)}" mass="{_f(spec.element_mass_kg)}" diaginertia="{_v(ixx, iyy, izz)}"/>',
        f'<geom name="{element}_casing" type="box" material="casing" contype="{WALL_CONTACT_BIT if walls else 0}" '
        'conaffinity="0" '
        f'size="{_v(half_len - _CASING_GAP_M / 2, spec.element_width_m / 2, spec.element_height_m / 2)}"'
        + (' fluidshape="ellipsoid"' if fluid else "")
        + (f' fluidcoef="{_v(*spec.fluid_coefficients)}"' if fluid and spec.fluid_coefficients is not None else "")
        + "/>",
        f'<site name="{centre_site_name(element)}" pos="0 0 0" size="0.005"/>',
    ]
    if wheels:
        z = -spec.ride_height_m + _WHEEL_RADIUS_M
        y = spec.element_width_m / 2 + _WHEEL_WIDTH_M
        for side in ("left", "right"):
            sy = y if side == "left" else -y
            lines.append(
                f'<geom name="{element}_wheel_{side}" type="cylinder" material="wheel" contype="0" conaffinity="0" '
                f'size="{_v(_WHEEL_RADIUS_M, _WHEEL_WIDTH_M / 2)}" pos="{_v(0, sy, z)}" zaxis="0 1 0"/>'
            )
    return "\n".join(lines)


def wheel_normal_force_n(spec: RobotSpec, world: World) -> float:
    """Normal force on one element's wheels on dry ground, N: its weight's component along the surface normal."""
    return spec.element_mass_kg * -world.gravity_m_s2[2]


def wheel_regularization_m_s(spec: RobotSpec, world: World, physics_dt_s: float) -> float:
    """Regularisation speed v_reg of the wheel law for this robot, world and step, m/s.

    The stick regime is a damper ``c = mu N / v_reg`` integrated explicitly
    (Euler); it is stable while ``c dt / m = mu g_n dt / v_reg < 2``. v_reg =
    max(MIN_WHEEL_REGULARIZATION_M_S, mu_max g_n dt) keeps that ratio <= 1: 0.02 m/s
    at 1 ms with mu_perp = 1, larger only for coarse steps or high friction.
    """
    mu_max = max(spec.mu_parallel, spec.mu_perpendicular)
    return max(MIN_WHEEL_REGULARIZATION_M_S, mu_max * -world.gravity_m_s2[2] * physics_dt_s)


def wheel_actuators_xml(spec: RobotSpec, element: str, normal_force_n: float, regularization_m_s: float) -> str:
    """The two friction dampers of one element's wheels (seed eq. 6, see ``sim_bridge.friction``).

    Each is a MuJoCo ``damper`` on the element's centre site, force
    ``-kv * v_axis * ctrl`` along the element's x (along) or y (across) axis,
    with ``kv = mu N / v_reg`` and ``ctrl`` in [0, 1] set each control tick to
    ``v_reg / max(|v|, v_reg)`` times the element's dry fraction.

    Args:
        spec: robot parameters (friction coefficients).
        element: element body name.
        normal_force_n: dry normal force N on the element, N.
        regularization_m_s: v_reg, m/s (``wheel_regularization_m_s``).
    """
    site = centre_site_name(element)
    along, across = wheel_actuator_names(element)
    k = normal_force_n / regularization_m_s
    return "\n".join(
        f'<damper name="{name}" site="{site}" gear="{gear}" kv="{_f(mu * k)}" ctrlrange="0 1"/>'
        for name, gear, mu in (
            (along, "1 0 0 0 0 0", spec.mu_parallel),
            (across, "0 1 0 0 0 0", spec.mu_perpendicular),
        )
    )


def has_viscous_wheels(spec: RobotSpec) -> bool:
    """Whether the model has the viscous wheel terms (a nonzero coefficient)."""
    return bool(spec.wheel_viscous_parallel_n_s_per_m or spec.wheel_viscous_perpendicular_n_s_per_m)


def _linear_drag_xml(site: str, names: tuple[str, str], coefficients_n_s_per_m: tuple[float, float],
                     scaled: bool) -> str:
    """Two actuators on ``site`` with force ``-c v_axis`` along its x and y axes, N (c in N s/m).

    ``scaled``: the force is multiplied by ``ctrl`` in [0, 1] (``gain = -c v``: the dry share the sim
    sets each tick); else it always acts (``bias = -c v``), whatever ``ctrl``.
    """
    out = []
    for name, gear, c in zip(names, ("1 0 0 0 0 0", "0 1 0 0 0 0"), coefficients_n_s_per_m, strict=True):
        law = (f'gaintype="affine" gainprm="0 0 {_f(-c)}" biastype="none" ctrllimited="true" ctrlrange="0 1"' if scaled
               else f'gaintype="fixed" gainprm="0" biastype="affine" biasprm="0 0 {_f(-c)}" ctrllimited="true" '
                    'ctrlrange="0 1"')
        out.append(f'<general name="{name}" site="{site}" gear="{gear}" {law}/>')
    return "\n".join(out)


def asset_xml() -> str:
    """Materials shared by the robot and the worlds: matte, so only the LED renders brighter than the tracker's threshold."""
    return "\n".join(
        (
            "<asset>",
            '<material name="casing" rgba="0.18 0.22 0.35 1" specular="0" shininess="0"/>',
            '<material name="wheel" rgba="0.1 0.1 0.1 1" specular="0" shininess="0"/>',
            '<material name="floor" rgba="0.35 0.34 0.32 1" specular="0" shininess="0"/>',
            '<material name="water" rgba="0.2 0.4 0.7 0.1" specular="0" shininess="0"/>',
            '<material name="led" rgba="0.85 1 0.85 1" emission="1" specular="0"/>',
            "</asset>",
        )
    )


def _overhead_camera_xml(world: World) -> str:
    """Fixed camera looking straight down the surface normal, image x = +x, image up = +y, framing the arena at 4:3."""
    (x0, x1), (y0, y1) = world.arena_x_m, world.arena_y_m
    tan_half = math.tan(math.radians(_CAMERA_FOVY_DEG) / 2)
    height = _CAMERA_MARGIN * max((y1 - y0) / 2 / tan_half, (x1 - x0) / 2 / (tan_half * CAMERA_ASPECT))
    return (
        f'<camera name="{CAMERA_NAME}" mode="fixed" pos="{_v((x0 + x1) / 2, (y0 + y1) / 2, height)}" '
        f'xyaxes="1 0 0 0 1 0" fovy="{_f(_CAMERA_FOVY_DEG)}"/>'
    )


def robot_height_m(spec: RobotSpec, world: World) -> float:
    """Height of the elements' centres above the floor, m: on the wheels, or floating just under the water surface."""
    if world.floor_contact:
        return spec.ride_height_m
    return world.water_depth_m - spec.element_height_m


def _tail_origin(spec: RobotSpec, world: World) -> tuple[float, float]:
    """Where the tail element's centre is compiled (x, y), m: behind the start position, body along +x."""
    x, y, _ = world.start_pose
    return (x - (N_ELEMENTS - 1) * spec.element_length_m, y)


def root_joint_values(
    spec: RobotSpec, world: World, head_pose: tuple[float, float, float]
) -> tuple[float, float, float]:
    """(root_x m, root_y m, root_yaw rad) that put a straight robot's head at ``head_pose`` = (x m, y m, yaw rad)."""
    x, y, yaw = head_pose
    back = (N_ELEMENTS - 1) * spec.element_length_m
    x0, y0 = _tail_origin(spec, world)
    return (x - back * math.cos(yaw) - x0, y - back * math.sin(yaw) - y0, yaw)


def _robot_xml(spec: RobotSpec, world: World, visuals: bool = True) -> str:
    """Nested bodies element_7 (the root, carrying the planar joints) -> head, straight along +x."""
    wheels = world.floor_contact and visuals
    fluid = world.water_x_m is not None
    walls = has_walls(world)
    pitch = spec.element_length_m
    lim = spec.joint_limit_rad
    led_z = spec.element_height_m / 2 + _LED_RADIUS_M
    tail = BODY_NAMES[-1]
    out = [
        f'<body name="{tail}" pos="{_v(*_tail_origin(spec, world), robot_height_m(spec, world))}">',
        '<joint name="root_x" type="slide" axis="1 0 0"/>',
        '<joint name="root_y" type="slide" axis="0 1 0"/>',
        '<joint name="root_yaw" type="hinge" axis="0 0 1"/>',
        element_contents_xml(spec, tail, wheels=wheels, fluid=fluid, walls=walls),
    ]
    for i in range(N_ELEMENTS - 2, -1, -1):
        out += [
            f'<body name="{BODY_NAMES[i]}" pos="{_v(pitch, 0, 0)}">',
            f'<joint name="{JOINT_NAMES[i]}" type="hinge" axis="0 0 1" pos="{_v(-pitch / 2, 0, 0)}" '
            f'range="{_v(-lim, lim)}" armature="{_f(spec.armature_kg_m2)}"'
            + (f' damping="{_f(spec.back_emf_damping_nm_s_per_rad)}"' if spec.back_emf_damping_nm_s_per_rad else "")
            + "/>",
            element_contents_xml(spec, BODY_NAMES[i], wheels=wheels, fluid=fluid, walls=walls),
        ]
    out.append(f'<site name="{LED_SITE}" pos="{_v(0, 0, led_z)}" size="{_f(_LED_RADIUS_M / 2)}"/>')
    if visuals:
        out.append(f'<geom name="{LED_GEOM}" type="sphere" size="{_f(_LED_RADIUS_M)}" pos="{_v(0, 0, led_z)}" '
                   'material="led" contype="0" conaffinity="0"/>')
    out += ["</body>"] * N_ELEMENTS
    return "\n".join(out)


def has_walls(world: World) -> bool:
    """Whether the world has aquarium walls (every world with water)."""
    return world.water_x_m is not None


def _walls_xml(world: World) -> str:
    """The aquarium's glass walls: both long sides along the water and the far end; the near end too
    where the aquarium is all there is (``water``), none where the ground leads into the pool.

    A real aquarium keeps a swimming robot in: without walls a large-amplitude gait would carry
    the head past the 0.8 m width and every such evaluation would be voided. They touch only the
    casings (``WALL_CONTACT_BIT``); a gait that stays clear of them never meets a contact.
    """
    (w0, w1), (y0, y1) = world.water_x_m, world.arena_y_m
    t, h = _WALL_THICKNESS_M / 2, _WALL_HEIGHT_M / 2
    length = (w1 - w0) / 2 + 2 * t
    boxes = [("wall_left", ((w0 + w1) / 2, y1 + t, h), (length, t, h)),
             ("wall_right", ((w0 + w1) / 2, y0 - t, h), (length, t, h)),
             ("wall_far", (w1 + t, (y0 + y1) / 2, h), (t, (y1 - y0) / 2 + 2 * t, h))]
    if not world.floor_contact:
        boxes.append(("wall_near", (w0 - t, (y0 + y1) / 2, h), (t, (y1 - y0) / 2 + 2 * t, h)))
    return "\n".join(
        f'<geom name="{name}" type="box" material="water" contype="0" conaffinity="{WALL_CONTACT_BIT}" '
        f'friction="{_WALL_FRICTION}" pos="{_v(*pos)}" size="{_v(*size)}"/>'
        for name, pos, size in boxes
    )


def _world_geoms_xml(world: World, visuals: bool = True) -> str:
    """Light, overhead camera and (with ``visuals``) the floor and the water volume; all visual."""
    (x0, x1), (y0, y1) = world.arena_x_m, world.arena_y_m
    margin = 0.5
    out = [
        '<light name="sun" directional="true" pos="0 0 10" dir="0 0 -1" castshadow="false" diffuse="0.5 0.5 0.5"/>',
        _overhead_camera_xml(world),
    ]
    if visuals:
        out.insert(0, f'<geom name="{FLOOR_GEOM}" type="plane" material="floor" contype="0" conaffinity="0" '
                   f'pos="{_v((x0 + x1) / 2, (y0 + y1) / 2, 0)}" '
                   f'size="{_v((x1 - x0) / 2 + margin, (y1 - y0) / 2 + margin, 0.1)}"/>')
    if has_walls(world):
        out.append(_walls_xml(world))
    if visuals and world.water_x_m is not None:
        w0, w1 = world.water_x_m
        d = world.water_depth_m
        out.append(
            f'<geom name="water" type="box" material="water" contype="0" conaffinity="0" '
            f'pos="{_v((w0 + w1) / 2, (y0 + y1) / 2, d / 2)}" size="{_v((w1 - w0) / 2, (y1 - y0) / 2, d / 2)}"/>'
        )
    return "\n".join(out)


def build_mjcf(spec: RobotSpec, world: World, physics_dt_s: float = PHYSICS_DT_S, visuals: bool = True) -> str:
    """MJCF text of AmphiBot II in ``world``.

    Contents: the robot (module docstring), straight, its head at the world's
    start position; actuators 0..6 = servos ``servo_i`` on ``joint_i``, then, where
    the world has a floor, two wheel dampers per element, head first; the
    floor; the water volume where the world has water (MuJoCo's fluid model
    acting on the casings); the fixed ``overhead`` camera framing the arena;
    a keyframe ``start`` = the world's start pose with the body straight.

    Contact detection is switched off where nothing can collide (the surface is the
    planar joints, the wheels are the dampers): MuJoCo's collision pass would only cost
    time. Worlds with water have the aquarium's walls, which only the casings touch.

    Args:
        spec: robot parameters.
        world: the environment; its slope tilts gravity (see ``lab_core.worlds``).
        physics_dt_s: MuJoCo time step, s.
        visuals: include the geoms that only a renderer sees (wheels, LED sphere, floor,
            water volume). Without them the dynamics are the same to the bit (the bodies'
            inertias are explicit and nothing collides) and a physics step is cheaper:
            the model for runs nobody watches.
    """
    if not (0.0 < physics_dt_s <= 0.01):
        raise ValueError(f"physics_dt_s must be in (0, 0.01] s, got {physics_dt_s!r}")
    fluid = world.fluid
    fluid_opt = f' density="{_f(fluid.density_kg_m3)}" viscosity="{_f(fluid.viscosity_pa_s)}"' if fluid else ""
    option = (
        f'<option timestep="{_f(physics_dt_s)}" integrator="Euler" gravity="{_v(*world.gravity_m_s2)}"{fluid_opt}'
        + ("/>" if has_walls(world) else '><flag contact="disable"/></option>')
    )
    servos = [
        f'<position name="{a}" joint="{j}" kp="{_f(kp)}" kv="{_f(kd)}" forcelimited="true" '
        f'forcerange="{_v(-spec.torque_limit_nm, spec.torque_limit_nm)}" ctrllimited="true" '
        f'ctrlrange="{_v(-spec.joint_limit_rad, spec.joint_limit_rad)}"/>'
        for a, j, kp, kd in zip(SERVO_NAMES, JOINT_NAMES, spec.kp_nm_per_rad, spec.kd_nm_s_per_rad, strict=True)
    ]
    if world.floor_contact:
        normal = wheel_normal_force_n(spec, world)
        v_reg = wheel_regularization_m_s(spec, world, physics_dt_s)
        servos += [wheel_actuators_xml(spec, b, normal, v_reg) for b in BODY_NAMES]
        if has_viscous_wheels(spec):
            servos += [_linear_drag_xml(centre_site_name(b), viscous_actuator_names(b),
                                        (spec.wheel_viscous_parallel_n_s_per_m,
                                         spec.wheel_viscous_perpendicular_n_s_per_m), scaled=True)
                       for b in BODY_NAMES]
    if spec.tether_drag_n_s_per_m and has_walls(world):  # the air tube of the aquarium runs only
        c = spec.tether_drag_n_s_per_m
        servos.append(_linear_drag_xml(centre_site_name(BODY_NAMES[0]), TETHER_ACTUATOR_NAMES, (c, c), scaled=False))
    actuators = "\n".join(servos)
    key_qpos = _v(*root_joint_values(spec, world, world.start_pose), *([0.0] * N_JOINTS))
    return "\n".join(
        (
            f'<mujoco model="amphibot2_{world.name}">',
            '<compiler angle="radian" autolimits="true"/>',
            option,
            '<visual><global offwidth="800" offheight="600"/></visual>',
            asset_xml(),
            "<worldbody>",
            _world_geoms_xml(world, visuals),
            _robot_xml(spec, world, visuals),
            "</worldbody>",
            f"<actuator>\n{actuators}\n</actuator>",
            f'<keyframe><key name="{START_KEY}" qpos="{key_qpos}"/></keyframe>',
            "</mujoco>",
        )
    )
