"""URDF and transforms of any compiled MuJoCo model made of bodies and hinge or slide joints.

ROS tools (RViz's RobotModel, Foxglove's URDF layer, robot_state_publisher, URDF parsers) read
URDF on ``/robot_description``; the sim runs MJCF. This converter writes the URDF of the model
the sim bridge compiled, whatever robot it holds (no names of this robot are used):

* every body is a link of its name (the world body is the root link, named by the caller),
  with its inertial (mass, centre of mass, principal inertia and axes);
* every hinge joint is a ``revolute`` joint (``continuous`` without limits), every slide a
  ``prismatic`` one, a free joint ``floating``; axes and limits as the model has them, damping
  and friction loss as ``<dynamics>``; a body without joints hangs on a ``fixed`` joint;
* MuJoCo lets a body have several joints, each about an anchor (``jnt_pos``) in the body's
  frame, applied in turn; URDF has one joint per link and rotates about the child's origin. So
  a body's joints but the last become a chain through massless links ``<body>__<joint>``, each
  at its joint's anchor, and the body's own link sits on the last joint: its frame is the
  body's frame in MuJoCo (``xpos``, ``xquat``) moved to that joint's anchor, as URDF puts a
  link's frame on its joint (:attr:`Urdf.frame_offsets`); its inertial and geoms are moved back
  by as much, so the geometry and the dynamics are the model's exactly;
* geoms become visuals (all) and collisions (those with contype or conaffinity set) with the
  model's colours: boxes, spheres and cylinders as they are; a capsule as the cylinder that
  holds it and an ellipsoid as the box that holds it (URDF has neither); a finite plane as a
  1 mm box; infinite planes, meshes and height fields are left out (no file to point to).

Ball joints have no URDF joint type: a model with one is refused (ValueError naming it).
The same joint list gives the transforms of ``/tf`` from a ``qpos`` (:meth:`Urdf.transforms`).
Lengths m, angles rad, masses kg, inertia kg m².
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

PRISMATIC_LIMIT_M = 1.0e6
"""URDF needs limits on a prismatic joint: an unlimited slide gets ± this much [m]."""

_IDENTITY = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint. ``origin``: the child's frame in the parent's at zero motion (xyz [m], quat w x y z);
    ``qpos_adr``: where its coordinate sits in ``qpos`` (None for fixed); ``qpos0``: its zero."""

    name: str
    kind: str
    parent: str
    child: str
    origin_xyz: tuple[float, float, float]
    origin_quat: tuple[float, float, float, float]
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    qpos_adr: int | None = None
    qpos0: tuple[float, ...] = ()


@dataclass(frozen=True)
class Urdf:
    """A model's URDF text and its joints (the transforms of ``/tf`` come from them)."""

    name: str
    root: str
    links: tuple[str, ...]
    joints: tuple[UrdfJoint, ...]
    xml: str
    frame_offsets: dict[str, tuple[float, float, float]]
    """Body link -> where its frame sits in the MuJoCo body's frame [m] (its last joint's anchor)."""

    def transforms(self, qpos) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
        """(parent, child, xyz [m], quat w x y z) of every moving joint at ``qpos`` (the model's nq values)."""
        qpos = np.asarray(qpos, dtype=float)
        return [(j.parent, j.child, *_moved(j, qpos)) for j in self.joints if j.kind != "fixed"]

    def static_transforms(self) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
        """(parent, child, xyz, quat) of every fixed joint (``/tf_static``)."""
        return [(j.parent, j.child, np.array(j.origin_xyz), np.array(j.origin_quat))
                for j in self.joints if j.kind == "fixed"]


def _mul(a, b) -> np.ndarray:
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.asarray(a, float), np.asarray(b, float))
    return out


def _rotate(quat, v) -> np.ndarray:
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, float), np.asarray(quat, float))
    return out


def _compose(xyz_a, quat_a, xyz_b, quat_b) -> tuple[np.ndarray, np.ndarray]:
    """Frame b given in frame a, a given in its parent: b in a's parent."""
    return np.asarray(xyz_a, float) + _rotate(quat_a, xyz_b), _mul(quat_a, quat_b)


def _moved(joint: UrdfJoint, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The child's frame in the parent's: the origin, then the joint's motion."""
    if joint.kind == "floating":  # a free joint's qpos is the body's pose in its (world) parent
        pos = qpos[joint.qpos_adr:joint.qpos_adr + 3]
        quat = qpos[joint.qpos_adr + 3:joint.qpos_adr + 7]
        return np.array(pos), np.array(quat) / np.linalg.norm(quat)
    q = qpos[joint.qpos_adr] - joint.qpos0[0]
    if joint.kind == "prismatic":
        return _compose(joint.origin_xyz, joint.origin_quat, q * np.asarray(joint.axis), _IDENTITY)
    rotation = np.zeros(4)
    mujoco.mju_axisAngle2Quat(rotation, np.asarray(joint.axis, float), q)
    return _compose(joint.origin_xyz, joint.origin_quat, np.zeros(3), rotation)


def _rpy(quat) -> tuple[float, float, float]:
    """URDF's fixed-axis roll, pitch, yaw of a quaternion (w x y z)."""
    w, x, y, z = (float(v) for v in quat)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def _f(x: float) -> str:
    return repr(float(x)) if x != 0 else "0"


def _v(xs) -> str:
    return " ".join(_f(x) for x in xs)


def _origin(xyz, quat) -> str:
    return f'<origin xyz="{_v(xyz)}" rpy="{_v(_rpy(quat))}"/>'


def _name(model: mujoco.MjModel, kind: mujoco.mjtObj, index: int, fallback: str) -> str:
    return mujoco.mj_id2name(model, kind, index) or f"{fallback}{index}"


def _geometry(model: mujoco.MjModel, g: int) -> str | None:
    """The URDF shape of geom ``g`` (see the module docstring), or None where URDF has none."""
    size = model.geom_size[g]
    kind = mujoco.mjtGeom(model.geom_type[g])
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return f'<box size="{_v(2 * size)}"/>'
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return f'<sphere radius="{_f(size[0])}"/>'
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return f'<cylinder radius="{_f(size[0])}" length="{_f(2 * size[1])}"/>'
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return f'<cylinder radius="{_f(size[0])}" length="{_f(2 * (size[1] + size[0]))}"/>'
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return f'<box size="{_v(2 * size)}"/>'
    if kind == mujoco.mjtGeom.mjGEOM_PLANE and size[0] > 0 and size[1] > 0:
        return f'<box size="{_v((2 * size[0], 2 * size[1], 0.001))}"/>'
    return None


def _rgba(model: mujoco.MjModel, g: int) -> np.ndarray:
    mat = model.geom_matid[g]
    return model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]


def _link_xml(model: mujoco.MjModel, body: int, name: str, shift: np.ndarray) -> str:
    """The link of ``body``, whose frame is the body's moved by ``shift`` (in the body's frame)."""
    lines = [f"  <link name={quoteattr(name)}>"]
    mass = float(model.body_mass[body])
    if mass > 0:
        ixx, iyy, izz = model.body_inertia[body]
        lines += [f"    <inertial>{_origin(model.body_ipos[body] - shift, model.body_iquat[body])}",
                  f'      <mass value="{_f(mass)}"/>',
                  f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>',
                  "    </inertial>"]
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != body or (shape := _geometry(model, g)) is None:
            continue
        geom = _name(model, mujoco.mjtObj.mjOBJ_GEOM, g, f"{name}_geom")
        origin = _origin(model.geom_pos[g] - shift, model.geom_quat[g])
        lines += [f"    <visual name={quoteattr(geom)}>{origin}<geometry>{shape}</geometry>"
                  f'<material name={quoteattr(geom + "_color")}><color rgba="{_v(_rgba(model, g))}"/></material>'
                  "</visual>"]
        if model.geom_contype[g] or model.geom_conaffinity[g]:
            lines += [f"    <collision name={quoteattr(geom)}>{origin}<geometry>{shape}</geometry></collision>"]
    lines.append("  </link>")
    return "\n".join(lines)


def _joint_xml(model: mujoco.MjModel, joint: UrdfJoint, mj_joint: int | None) -> str:
    lines = [f"  <joint name={quoteattr(joint.name)} type={quoteattr(joint.kind)}>",
             f"    <parent link={quoteattr(joint.parent)}/>", f"    <child link={quoteattr(joint.child)}/>",
             f"    {_origin(joint.origin_xyz, joint.origin_quat)}"]
    if mj_joint is not None and joint.kind in ("revolute", "continuous", "prismatic"):
        lines.append(f'    <axis xyz="{_v(joint.axis)}"/>')
        effort = float(np.max(np.abs(model.jnt_actfrcrange[mj_joint]))) if model.jnt_actfrclimited[mj_joint] else 0.0
        if joint.kind == "revolute" or (joint.kind == "prismatic" and model.jnt_limited[mj_joint]):
            lo, hi = model.jnt_range[mj_joint]
        elif joint.kind == "prismatic":
            lo, hi = -PRISMATIC_LIMIT_M, PRISMATIC_LIMIT_M
        else:
            lo = hi = None
        limits = "" if lo is None else f' lower="{_f(lo)}" upper="{_f(hi)}"'
        lines.append(f'    <limit{limits} effort="{_f(effort)}" velocity="0"/>')
        dof = model.jnt_dofadr[mj_joint]
        lines.append(f'    <dynamics damping="{_f(model.dof_damping[dof])}" friction="{_f(model.dof_frictionloss[dof])}"/>')
    lines.append("  </joint>")
    return "\n".join(lines)


def urdf_from_model(model: mujoco.MjModel, robot_name: str, root_link: str = "world") -> Urdf:
    """The URDF of ``model`` (see the module docstring); the world body is the link ``root_link``."""
    links: list[str] = []
    link_xml: list[str] = []
    joints: list[UrdfJoint] = []
    joint_xml: list[str] = []
    body_link = {0: root_link}
    offset = {0: np.zeros(3)}  # body -> its link frame's place in the body's frame

    def add_link(name: str, body: int | None) -> None:
        if name in links:
            raise ValueError(f"link name {name!r} is used twice (a body named like a generated link)")
        links.append(name)
        link_xml.append(_link_xml(model, body, name, offset[body]) if body is not None
                        else f"  <link name={quoteattr(name)}/>")

    def add_joint(joint: UrdfJoint, mj_joint: int | None) -> None:
        if any(j.name == joint.name for j in joints):
            raise ValueError(f"joint name {joint.name!r} is used twice")
        joints.append(joint)
        joint_xml.append(_joint_xml(model, joint, mj_joint))

    add_link(root_link, 0)
    for body in range(1, model.nbody):
        name = _name(model, mujoco.mjtObj.mjOBJ_BODY, body, "body")
        body_link[body] = name
        up = int(model.body_parentid[body])
        parent = body_link[up]
        mj_joints = [j for j in range(model.njnt) if model.jnt_bodyid[j] == body]
        # the body's frame in its parent's link frame
        xyz = np.array(model.body_pos[body], float) - offset[up]
        quat = np.array(model.body_quat[body], float)
        offset[body] = np.array(model.jnt_pos[mj_joints[-1]], float) if mj_joints else np.zeros(3)
        if not mj_joints:
            add_link(name, body)
            add_joint(UrdfJoint(f"{name}__fixed", "fixed", parent, name, tuple(xyz), tuple(quat)), None)
            continue
        anchor = np.zeros(3)
        for i, j in enumerate(mj_joints):
            jname = _name(model, mujoco.mjtObj.mjOBJ_JOINT, j, "joint")
            kind = mujoco.mjtJoint(model.jnt_type[j])
            adr = int(model.jnt_qposadr[j])
            if kind == mujoco.mjtJoint.mjJNT_BALL:
                raise ValueError(f"joint {jname!r} is a ball joint: URDF has no such joint type "
                                 "(use three hinges about the same anchor)")
            if kind == mujoco.mjtJoint.mjJNT_FREE:  # the only joint of a top-level body (MuJoCo's rule)
                offset[body] = np.zeros(3)
                add_link(name, body)
                add_joint(UrdfJoint(jname, "floating", parent, name, (0.0, 0.0, 0.0), _IDENTITY, qpos_adr=adr,
                                    qpos0=tuple(model.qpos0[adr:adr + 7])), j)
                break
            here = np.array(model.jnt_pos[j], float)
            origin = _compose(xyz, quat, here, _IDENTITY) if i == 0 else (here - anchor, np.array(_IDENTITY))
            child = name if i == len(mj_joints) - 1 else f"{name}__{jname}"
            add_link(child, body if child == name else None)
            if kind == mujoco.mjtJoint.mjJNT_HINGE:
                urdf_kind = "revolute" if model.jnt_limited[j] else "continuous"
            else:
                urdf_kind = "prismatic"
            add_joint(UrdfJoint(jname, urdf_kind, parent, child, tuple(origin[0]), tuple(origin[1]),
                                tuple(float(a) for a in model.jnt_axis[j]), adr, (float(model.qpos0[adr]),)), j)
            parent, anchor = child, here
    xml = "\n".join(['<?xml version="1.0"?>',
                     "<!-- generated by sim_bridge.urdf from the compiled MuJoCo model -->",
                     f"<robot name={quoteattr(robot_name)}>", *link_xml, *joint_xml, "</robot>", ""])
    offsets = {body_link[b]: tuple(float(v) for v in offset[b]) for b in range(1, model.nbody)}
    return Urdf(robot_name, root_link, tuple(links), tuple(joints), xml, offsets)
