"""The camera tracker on the simulated lab: the tracker's own copy of the sim's model, posed from its state.

The bridge publishes the model it runs (``/sim/description``, MJCF) and its
state (every dof: ``/sim/state`` by joint name, or the lockstep ``/sim/tick`` as
qpos in the model's order). This front end builds a private MjData of exactly
that model, poses it, and renders the overhead camera through
:class:`tracker_node.camera.CameraTracker`, calibrated on the plane of the LED
(its height above the surface at the start pose).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco

from lab_core.robot import CAMERA_NAME, LED_SITE, START_KEY, TRACKER_RATE_HZ
from lab_core.worlds import Rect
from tracker_node.camera import CameraTracker
from tracker_node.observation import Observation
from tracker_node.projection import Plane


class CameraFrontend:
    """Render-and-track on the model ``mjcf`` (the bridge's ``/sim/description``).

    ``observe(names, positions, stamp_s)`` or ``observe_qpos(qpos, stamp_s)`` per frame.
    """

    def __init__(self, mjcf: str, width: int = 800, height: int = 600, threshold: int = 192,
                 rate_hz: float = TRACKER_RATE_HZ, bounds: Rect | None = None) -> None:
        self.model = mujoco.MjModel.from_xml_string(mjcf)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(START_KEY).id)
        mujoco.mj_forward(self.model, self.data)
        led_z = float(self.data.site_xpos[self.model.site(LED_SITE).id][2])
        self.tracker = CameraTracker(self.model, CAMERA_NAME, width, height, threshold, rate_hz,
                                     plane=Plane.horizontal(led_z), arena_bounds=bounds)
        self._qpos_adr = {self.model.joint(j).name: int(self.model.jnt_qposadr[j]) for j in range(self.model.njnt)}

    def check_state(self, names: Sequence[str], positions: Sequence[float]) -> None:
        """Raise ValueError (naming the field) unless ``names``/``positions`` can pose the model.

        Equal lengths, joints of the model only, each once, finite values [m, rad].
        """
        if len(names) != len(positions):
            raise ValueError(f"name has {len(names)} entries and position {len(positions)}, expected equal lengths")
        unknown = [n for n in names if n not in self._qpos_adr]
        if unknown:
            raise ValueError(f"name holds joints the model on /sim/description lacks: {unknown}")
        if len(set(names)) != len(names):
            raise ValueError("name repeats joints")
        if not all(math.isfinite(q) for q in positions):
            raise ValueError("position holds non-finite values")

    def check_qpos(self, qpos: Sequence[float]) -> None:
        """Raise ValueError unless ``qpos`` is a finite qpos vector of the model (nq values)."""
        if len(qpos) != self.model.nq:
            raise ValueError(f"qpos has {len(qpos)} values, the model on /sim/description has nq = {self.model.nq}")
        if not all(math.isfinite(q) for q in qpos):
            raise ValueError("qpos holds non-finite values")

    def observe(self, names: Sequence[str], positions: Sequence[float], stamp_s: float) -> Observation:
        """Pose the robot (joint name -> qpos value), render, and track the LED.

        Raises ValueError (before touching the pose) for what :meth:`check_state` refuses.
        """
        self.check_state(names, positions)
        for name, q in zip(names, positions, strict=True):
            self.data.qpos[self._qpos_adr[name]] = q
        return self._render(stamp_s)

    def observe_qpos(self, qpos: Sequence[float], stamp_s: float) -> Observation:
        """Pose the robot from the model's whole qpos vector, render, and track the LED."""
        self.check_qpos(qpos)
        self.data.qpos[:] = qpos
        return self._render(stamp_s)

    def _render(self, stamp_s: float) -> Observation:
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        return self.tracker.observe(self.data, stamp_s)

    def close(self) -> None:
        self.tracker.close()
