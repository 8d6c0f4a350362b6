"""The operator core driving the in-process lab (real MuJoCo, no DDS): speed, turning, speed drops.

Also the two ways the environment changes under the robot: the friction_change world's floor
and a blocked joint (a damaged module whose servo holds zero).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from amphibot.inprocess import InProcessLab
from amphibot.library import gaits_from_reproduce
from lab_core.gait import GaitParams
from lab_core.worlds import get_world
from optimizer_node.interface import InterfaceFunctions
from optimizer_node.operator_core import OperatorCore, OperatorSettings
from sim_bridge.robot import RobotSpec
from sim_bridge.sim import Simulation

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def flat():
    rows = [g for g in gaits_from_reproduce(REPO / "docs" / "reproduce", None, "test") if g.environment == "flat"]
    best = {}
    for g in rows:
        if g.frequency_hz not in best or g.speed_mps > best[g.frequency_hz].speed_mps:
            best[g.frequency_hz] = g
    return InterfaceFunctions(list(best.values()))


def _drive(functions, world: str, commands, spec=None, settings=None):
    """Run (speed, yaw, seconds) commands through the operator core on an in-process lab; per command the motion."""
    lab = InProcessLab(world, spec=spec, follow=True)
    core = OperatorCore(functions, settings or OperatorSettings())
    drops = []

    def react(obs):
        r = core.on_frame(obs.stamp_s, obs.x_m, obs.y_m, obs.visible)
        if r.gait is not None:
            lab.send_gait(r.gait)
        if r.drop is not None:
            drops.append(r.drop)

    out = []
    for speed, yaw, seconds in commands:
        core.on_twist(speed, yaw)
        lab.run(seconds, react)
        out.append(core.motion)
    return out, drops


def test_commanded_speed_and_turning_in_process(flat):
    (slow, fast, left, right), drops = _drive(flat, "flat", [(0.15, 0.0, 10.0), (0.42, 0.0, 10.0),
                                                             (0.3, 0.5, 8.0), (0.3, -0.5, 8.0)])
    print(f"\nin process: 0.15 m/s wanted -> {slow.speed_mps:.3f} measured; 0.42 -> {fast.speed_mps:.3f}; "
          f"turn +0.5 -> {left.yaw_rate_rad_s:+.2f} rad/s, -0.5 -> {right.yaw_rate_rad_s:+.2f} rad/s")
    assert slow.speed_mps == pytest.approx(0.15, rel=0.25)
    assert fast.speed_mps == pytest.approx(0.42, rel=0.15)
    assert left.yaw_rate_rad_s > 0.3 and right.yaw_rate_rad_s < -0.3
    assert drops == [], "the library's gaits on their own floor: no speed drop"


def test_the_carpet_is_detected_as_a_speed_drop(flat):
    change = get_world("friction_change").friction_change
    _, drops = _drive(flat, "friction_change", [(0.44, 0.0, 30.0)], settings=OperatorSettings(drop_window_s=5.0))
    assert len(drops) == 1
    d = drops[0]
    print(f"\nfriction_change: {d.measured_mps:.3f} m/s against {d.predicted_mps:.3f} predicted from {d.since_s:.1f} s")
    assert change.at_s <= d.since_s <= change.at_s + 8.0 and d.ratio < 0.7


def test_friction_change_scales_the_wheel_dampers_at_its_time():
    sim = Simulation("friction_change", visuals=False)
    change = sim.world.friction_change
    n = sim.model.nu
    wheel = slice(7, n)
    setpoints = np.zeros(7)
    ticks = round(change.at_s / sim.control_period_s)
    for _ in range(ticks + 1):
        sim.step(setpoints + 0.3 * math.sin(sim.time_s * 2 * math.pi))
        if not sim.friction_changed:
            along, across = sim.data.ctrl[wheel][0::2], sim.data.ctrl[wheel][1::2]
            assert np.array_equal(along, across)
    along, across = sim.data.ctrl[wheel][0::2], sim.data.ctrl[wheel][1::2]
    assert sim.friction_changed
    np.testing.assert_allclose(across, along * change.mu_perpendicular_scale / change.mu_parallel_scale)
    assert change.mu_parallel_scale != change.mu_perpendicular_scale  # the check above has something to see


def test_a_blocked_joint_holds_zero_and_slows_the_crawl():
    gait = GaitParams.straight(1.0, math.radians(33.0), 0.75, 0.88)
    speeds, peaks = {}, {}
    for blocked in ((), (4,)):
        lab = InProcessLab("flat", gait, spec=RobotSpec(blocked_joints=blocked), follow=True)
        lab.run(4.0)
        x0, peak = lab.sim.head_pose(), np.zeros(7)
        for _ in range(600):
            lab.step()
            peak = np.maximum(peak, np.abs(lab.sim.joint_positions_rad()))
        x1 = lab.sim.head_pose()
        speeds[blocked], peaks[blocked] = math.hypot(x1[0] - x0[0], x1[1] - x0[1]) / 6.0, peak
    print(f"\nblocked joint 4: {speeds[()]:.3f} -> {speeds[(4,)]:.3f} m/s")
    assert peaks[(4,)][3] < 0.1 * peaks[()][3], "the damaged servo holds its joint near 0 rad"
    assert speeds[(4,)] < 0.9 * speeds[()]
    with pytest.raises(ValueError, match=r"blocked_joints must be a tuple of joint numbers in \[1, 7\]"):
        RobotSpec(blocked_joints=(8,))
