"""The viewer's scene: the bridge's own model, posed from its state, as frames, boxes and lines.

The sim bridge publishes the model it runs (``/sim/description``, MJCF) and its
state (``/sim/state``: every dof by joint name; lockstep ``/sim/tick``: qpos in the
model's order). :class:`Scene` builds a private MjData of exactly that model,
poses it (forward kinematics only, no physics) and describes what a viewer draws,
in the arena (surface) frame of ``lab_core.worlds``:

- one frame per body of the robot (every body but MuJoCo's world body), its pose
  in the arena: what ``/tf`` and Foxglove's FrameTransforms carry;
- one box per box geom of the robot: the element casings, at their poses;
- the LED trace: where the head LED has been (a polyline, thinned to points at
  least ``trace_spacing_m`` apart, restarted when the robot jumps, e.g. when the
  operator repositions it);
- the arena outline, and the water volume where the world has water, from the
  world the model was built for (``lab_core.worlds``, named in the MJCF's model
  name ``amphibot2_<world>``); for a model of an unknown world, the outline of its
  floor plane and no water.

Everything here is plain data (frozen dataclasses, tuples of floats): the node
turns it into ROS messages, :mod:`viewer_node.foxglove_link` into Foxglove ones.
Lengths m; quaternions (w, x, y, z) as MuJoCo writes them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from lab_core.robot import LED_SITE, START_KEY
from lab_core.worlds import WORLDS, World

ARENA_FRAME = "arena"
"""The fixed frame everything is drawn in: the world's surface frame (MuJoCo's world frame)."""

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Rgba = tuple[float, float, float, float]

_OUTLINE_RGBA: Rgba = (0.9, 0.9, 0.9, 1.0)
_TRACE_RGBA: Rgba = (0.2, 0.9, 0.3, 1.0)
_WATER_RGBA: Rgba = (0.2, 0.45, 0.8, 0.25)
_OUTLINE_Z_M = 0.001  # just above the floor, so the outline is not hidden in it
_TRACE_JUMP_M = 0.3  # the LED moves at most ~1 m/s: a longer step between two states is a reposition


@dataclass(frozen=True)
class Frame:
    """A body's frame in the arena: ``translation`` [m], ``rotation`` (w, x, y, z)."""

    name: str
    translation: Vec3
    rotation: Quat


@dataclass(frozen=True)
class Box:
    """A box centred at ``center`` [m], orientation ``rotation`` (w, x, y, z), full edge lengths ``size`` [m]."""

    name: str
    center: Vec3
    rotation: Quat
    size: Vec3
    rgba: Rgba


@dataclass(frozen=True)
class Polyline:
    """Points [m] joined in order (``closed``: the last back to the first), ``width_m`` wide."""

    name: str
    points: tuple[Vec3, ...]
    rgba: Rgba
    width_m: float
    closed: bool = False


@dataclass(frozen=True)
class SceneSnapshot:
    """What a viewer draws at sim time ``stamp_ns`` (integer ns), all in :data:`ARENA_FRAME`."""

    stamp_ns: int
    frames: tuple[Frame, ...]
    elements: tuple[Box, ...]
    led_trace: Polyline
    arena: Polyline
    water: Box | None


def world_of_model(model: mujoco.MjModel) -> World | None:
    """The ``lab_core`` world a bridge model was built for (model name ``amphibot2_<world>``), or None."""
    name = model.names[: model.names.index(b"\0")].decode()
    _, _, world = name.partition("_")
    return WORLDS.get(world)


def _vec(a) -> Vec3:
    return (float(a[0]), float(a[1]), float(a[2]))


def _rectangle(x: tuple[float, float], y: tuple[float, float], z: float) -> tuple[Vec3, ...]:
    return ((x[0], y[0], z), (x[1], y[0], z), (x[1], y[1], z), (x[0], y[1], z))


class Scene:
    """The model of ``mjcf`` (the bridge's ``/sim/description``), posed by ``pose_qpos`` or ``pose_joints``.

    Starts in the model's start pose (keyframe ``START_KEY``). ``trace_points`` bounds the
    LED trace (the oldest points are dropped), ``trace_spacing_m`` [m] thins it.
    """

    def __init__(self, mjcf: str, trace_points: int = 2000, trace_spacing_m: float = 0.005) -> None:
        if trace_points < 2:
            raise ValueError(f"trace_points = {trace_points}, must be >= 2")
        if not trace_spacing_m >= 0.0:
            raise ValueError(f"trace_spacing_m = {trace_spacing_m!r}, must be >= 0 m")
        self.model = mujoco.MjModel.from_xml_string(mjcf)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.world = world_of_model(m)
        self._trace_points = trace_points
        self._trace_spacing_m = trace_spacing_m
        self._trace: list[Vec3] = []
        self._stamp_ns = 0
        # name -> qpos address of every 1-dof joint (all of the bridge's are slides and hinges)
        self._qpos_adr = {m.joint(j).name: int(m.jnt_qposadr[j]) for j in range(m.njnt)}
        self._bodies = [(b, m.body(b).name) for b in range(1, m.nbody)]
        self._boxes = [(g, m.geom(g).name or f"{m.body(m.geom_bodyid[g]).name}_box{g}")
                       for g in range(m.ngeom)
                       if m.geom_bodyid[g] != 0 and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
        self._box_size = {g: _vec(2.0 * m.geom_size[g]) for g, _ in self._boxes}
        self._box_rgba = {g: self._rgba(g) for g, _ in self._boxes}
        self._led = m.site(LED_SITE).id
        self.arena = self._arena()
        self.water = self._water()
        key = m.key(START_KEY).id if any(m.key(k).name == START_KEY for k in range(m.nkey)) else None
        if key is not None:
            mujoco.mj_resetDataKeyframe(m, self.data, key)
        self._update(0)

    @property
    def element_names(self) -> tuple[str, ...]:
        """The robot's bodies (the frames of :meth:`snapshot`), in the model's order."""
        return tuple(name for _, name in self._bodies)

    def _rgba(self, geom: int) -> Rgba:
        m = self.model
        rgba = m.mat_rgba[m.geom_matid[geom]] if m.geom_matid[geom] >= 0 else m.geom_rgba[geom]
        return (float(rgba[0]), float(rgba[1]), float(rgba[2]), float(rgba[3]))

    def _arena(self) -> Polyline:
        if self.world is not None:
            x, y = self.world.arena_x_m, self.world.arena_y_m
        else:  # not a lab world: the floor plane's outline
            m = self.model
            planes = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE]
            if planes:
                c, s = m.geom_pos[planes[0]], m.geom_size[planes[0]]
                x, y = (c[0] - s[0], c[0] + s[0]), (c[1] - s[1], c[1] + s[1])
            else:
                x, y = (-1.0, 1.0), (-1.0, 1.0)
        return Polyline("arena", _rectangle((float(x[0]), float(x[1])), (float(y[0]), float(y[1])), _OUTLINE_Z_M),
                        _OUTLINE_RGBA, 0.02, closed=True)

    def _water(self) -> Box | None:
        w = self.world
        if w is None or w.water_x_m is None:
            return None
        (x0, x1), (y0, y1), d = w.water_x_m, w.arena_y_m, w.water_depth_m
        return Box("water", ((x0 + x1) / 2, (y0 + y1) / 2, d / 2), (1.0, 0.0, 0.0, 0.0), (x1 - x0, y1 - y0, d),
                   _WATER_RGBA)

    def pose_qpos(self, qpos: Sequence[float], stamp_ns: int) -> None:
        """Pose the robot from the model's whole qpos vector (lockstep ``/sim/tick``) at sim time ``stamp_ns``."""
        if len(qpos) != self.model.nq:
            raise ValueError(f"qpos has {len(qpos)} values, the model on /sim/description has nq = {self.model.nq}")
        if not np.all(np.isfinite(qpos)):
            raise ValueError("qpos holds non-finite values")
        self.data.qpos[:] = qpos
        self._update(stamp_ns)

    def pose_joints(self, names: Sequence[str], positions: Sequence[float], stamp_ns: int) -> None:
        """Pose the robot from joint name -> position [m or rad] (``/sim/state``); unknown names are ignored.

        Raises ValueError, before touching the pose, for unequal lengths or non-finite values.
        """
        if len(names) != len(positions):
            raise ValueError(f"name has {len(names)} entries and position {len(positions)}, expected equal lengths")
        if not np.all(np.isfinite(positions)):
            raise ValueError("position holds non-finite values")
        for name, q in zip(names, positions, strict=True):
            adr = self._qpos_adr.get(name)
            if adr is not None:
                self.data.qpos[adr] = q
        self._update(stamp_ns)

    def _update(self, stamp_ns: int) -> None:
        mujoco.mj_kinematics(self.model, self.data)
        self._stamp_ns = int(stamp_ns)
        led = _vec(self.data.site_xpos[self._led])
        if self._trace:
            step = float(np.linalg.norm(np.subtract(led, self._trace[-1])))
            if step > _TRACE_JUMP_M:
                self._trace.clear()
            elif step < self._trace_spacing_m:
                return
        self._trace.append(led)
        if len(self._trace) > self._trace_points:
            del self._trace[: len(self._trace) - self._trace_points]

    def clear_trace(self) -> None:
        """Forget where the LED has been."""
        self._trace.clear()

    def snapshot(self) -> SceneSnapshot:
        """The scene of the current pose."""
        d = self.data
        frames = tuple(Frame(name, _vec(d.xpos[b]), tuple(float(v) for v in d.xquat[b])) for b, name in self._bodies)
        boxes = []
        for g, name in self._boxes:
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, d.geom_xmat[g])
            boxes.append(Box(name, _vec(d.geom_xpos[g]), tuple(float(v) for v in quat), self._box_size[g],
                             self._box_rgba[g]))
        trace = Polyline("led_trace", tuple(self._trace), _TRACE_RGBA, 0.01)
        return SceneSnapshot(self._stamp_ns, frames, tuple(boxes), trace, self.arena, self.water)
