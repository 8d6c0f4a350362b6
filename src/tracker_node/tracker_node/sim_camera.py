"""The camera tracker on the simulated lab: the tracker's own copy of the world, posed from the sim's state.

The bridge publishes every dof of its model (``/sim/state``); this front end sets
them by joint name in a private MjData of the same world and renders the overhead
camera through :class:`tracker_node.camera.CameraTracker`, calibrated on the plane
of the LED (its height above the surface at the start pose).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

from lab_core.robot import LED_SITE, START_KEY
from lab_core.worlds import World
from sim_bridge.robot import RobotSpec, build_mjcf
from tracker_node.camera import CameraTracker
from tracker_node.observation import ArenaBounds, Observation
from tracker_node.projection import Plane


class CameraFrontend:
    """Render-and-track for one world; ``observe(names, positions, stamp_s)`` per frame."""

    def __init__(self, world: World, width: int = 800, height: int = 600, threshold: int = 192,
                 rate_hz: float = 15.0, bounds: ArenaBounds | None = None, spec: RobotSpec | None = None) -> None:
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(spec or RobotSpec(), world))
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(START_KEY).id)
        mujoco.mj_forward(self.model, self.data)
        led_z = float(self.data.site_xpos[self.model.site(LED_SITE).id][2])
        self.tracker = CameraTracker(self.model, "overhead", width, height, threshold, rate_hz,
                                     plane=Plane.horizontal(led_z), arena_bounds=bounds)
        self._qpos_adr = {self.model.joint(j).name: int(self.model.jnt_qposadr[j]) for j in range(self.model.njnt)}

    def observe(self, names: Sequence[str], positions: Sequence[float], stamp_s: float) -> Observation:
        """Pose the robot (joint name -> qpos value), render, and track the LED."""
        for name, q in zip(names, positions, strict=True):
            adr = self._qpos_adr.get(name)
            if adr is not None:
                self.data.qpos[adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        return self.tracker.observe(self.data, stamp_s)

    def close(self) -> None:
        self.tracker.close()
