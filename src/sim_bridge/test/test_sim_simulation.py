"""Simulation: ticks and sim time, reset, servos, state readers, water, determinism."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from lab_core.worlds import WORLDS
from sim_bridge import robot as sim_robot
from sim_bridge.mjcf import wheel_regularization_m_s
from sim_bridge.sim import Simulation, compute_n_substeps
from sim_bridge.speed import bare_mujoco_steps_per_s, simulation_steps_per_s


def _wave(t_s: float) -> np.ndarray:
    """The issue's gait written out: 1 Hz, 40 deg, Phi = 0.75, alpha = 1."""
    return math.radians(40.0) * np.cos(2 * math.pi * 1.0 * t_s - np.arange(1, 8) * 2 * math.pi * 0.75 / 7)


@pytest.mark.parametrize("dt", [0.003, 0.0015, 0.02, 0.0])
def test_the_physics_step_must_divide_the_control_period(dt: float) -> None:
    with pytest.raises(ValueError, match="physics_dt_s"):
        Simulation("flat", physics_dt_s=dt)


@pytest.mark.parametrize(
    ("period", "dt", "n"), [(0.01, 0.001, 10), (0.01, 0.0005, 20), (0.01, 0.002, 5), (0.01, 0.01, 1)]
)
def test_substeps_per_tick(period: float, dt: float, n: int) -> None:
    assert compute_n_substeps(period, dt) == n


def test_step_advances_exactly_one_tick_of_physics() -> None:
    sim = Simulation("flat", physics_dt_s=0.002)
    assert sim.n_substeps == 5
    for k in range(1, 4):
        sim.step(np.zeros(7))
        assert sim.tick == k
        assert sim.time_s == pytest.approx(0.01 * k)
        assert sim.data.time == pytest.approx(0.01 * k, abs=1e-12)


@pytest.mark.parametrize(
    "bad", [np.zeros(6), np.zeros((7, 1)), np.array([0.0] * 6 + [math.nan]), np.array([math.inf] * 7)]
)
def test_step_rejects_bad_setpoints(bad: np.ndarray) -> None:
    sim = Simulation("flat")
    with pytest.raises(ValueError, match="setpoints_rad"):
        sim.step(bad)
    assert sim.tick == 0


@pytest.mark.parametrize("world", sorted(WORLDS))
def test_reset_puts_the_robot_at_the_start_pose_straight_and_at_rest_keeping_the_clock(world: str) -> None:
    sim = Simulation(world)
    start = WORLDS[world].start_pose
    assert sim.head_pose() == pytest.approx(start)
    for _ in range(50):
        sim.step(_wave(sim.time_s))
    assert sim.head_pose() != pytest.approx(start)
    sim.reset()
    assert sim.tick == 50 and sim.time_s == pytest.approx(0.5) and sim.data.time == pytest.approx(0.5)
    assert sim.head_pose() == pytest.approx(start)
    assert sim.joint_positions_rad() == pytest.approx(np.zeros(7))
    assert np.all(sim.data.qvel == 0.0)
    assert sim.in_arena()
    sim.reset(time=True)
    assert sim.tick == 0 and sim.time_s == 0.0 and sim.data.time == 0.0


def test_reset_to_a_given_pose() -> None:
    sim = Simulation("flat")
    sim.reset(pose=(2.0, -1.0, math.pi / 2))
    assert sim.head_pose() == pytest.approx((2.0, -1.0, math.pi / 2))
    tail = sim.element_positions()[-1]
    assert tail == pytest.approx([2.0, -1.0 - 7 * sim.spec.element_length_m])
    sim.reset(pose=(0.3, 0.0, 0.0))
    assert not sim.in_arena(), "head in, but the tail sticks out over the arena's edge"
    with pytest.raises(ValueError, match="pose"):
        sim.reset(pose=(math.nan, 0.0, 0.0))


@pytest.mark.parametrize("world", ["flat", "water"])
def test_servo_tracks_a_step_setpoint(world: str) -> None:
    sim = Simulation(world)
    target = np.zeros(7)
    target[3] = 0.3
    for _ in range(100):
        sim.step(target)
    q = sim.joint_positions_rad()
    assert q[3] == pytest.approx(0.3, abs=math.radians(1.0))
    assert np.all(np.abs(np.delete(q, 3)) < math.radians(1.0))
    assert np.all(np.abs(sim.joint_velocities_rad_s()) < 0.05)


def test_servo_torque_never_exceeds_the_limit() -> None:
    sim = Simulation("flat")
    limit = sim.spec.torque_limit_nm
    target = np.array([1.5, -1.5, 1.5, -1.5, 1.5, -1.5, 1.5])
    peak = 0.0
    for _ in range(30):
        sim.step(target)
        peak = max(peak, float(np.abs(sim.joint_torques_nm()).max()))
    assert peak == pytest.approx(limit), "a large step saturates the servos exactly at the limit"


def test_setpoints_are_clamped_to_the_joint_limit() -> None:
    sim = Simulation("water")
    for _ in range(200):
        sim.step(np.full(7, 3.0))
    assert np.all(sim.joint_positions_rad() <= sim.spec.joint_limit_rad + 0.02)


def test_state_readers_are_consistent_with_the_current_state() -> None:
    sim = Simulation("flat")
    for _ in range(37):
        sim.step(_wave(sim.time_s))
    data = mujoco.MjData(sim.model)
    data.qpos[:] = sim.data.qpos
    mujoco.mj_kinematics(sim.model, data)
    mujoco.mj_comPos(sim.model, data)
    head = sim.model.body("head").id
    assert sim.head_pose()[:2] == pytest.approx(tuple(data.xpos[head, :2]))
    assert sim.led_position() == pytest.approx(tuple(data.site_xpos[sim.model.site("led").id]))
    mass = sim.model.body_mass[1:, None]
    assert sim.com_position() == pytest.approx(tuple((mass * data.xipos[1:]).sum(axis=0) / mass.sum()))
    x, y, yaw = sim.head_pose()
    root_yaw = sim.data.qpos[sim.model.jnt_qposadr[sim.model.joint("root_yaw").id]]
    assert yaw == pytest.approx(math.remainder(root_yaw + sim.joint_positions_rad().sum(), 2 * math.pi))
    assert sim.body_length_m == 0.77


def test_lazy_kinematics_match_a_full_forward_whatever_is_read_first() -> None:
    """After a step the poses (LED, head) and the centres of mass are computed when read, in any order."""
    root = sim_robot.BODY_NAMES[-1]  # nested tail first: the tail is the root body
    for first in ("led", "com", "data", "none"):
        sim = Simulation("flat")
        for _ in range(24):
            sim.step(_wave(sim.time_s))
        readers = {"led": sim.led_position, "com": sim.com_position, "data": lambda s=sim: s.data, "none": lambda: None}
        readers[first]()
        sim.step(_wave(sim.time_s))
        readers[first]()
        data = mujoco.MjData(sim.model)
        data.qpos[:] = sim.data.qpos
        mujoco.mj_kinematics(sim.model, data)
        mujoco.mj_comPos(sim.model, data)
        assert sim.led_position() == tuple(data.site_xpos[sim.model.site("led").id].tolist())
        assert sim.com_position() == tuple(data.subtree_com[sim.model.body(root).id].tolist())
        assert np.array_equal(sim.data.subtree_com, data.subtree_com)
        assert np.array_equal(sim.data.xpos, data.xpos) and np.array_equal(sim.data.site_xpos, data.site_xpos)
        assert all(type(v) is float for v in (*sim.led_position(), *sim.head_pose(), *sim.com_position()))


def test_in_water_per_element() -> None:
    assert not Simulation("flat").in_water().any()
    assert Simulation("water").in_water().all()
    sim = Simulation("ground_to_water")
    assert not sim.in_water().any() and not sim.submerged_fraction().any()
    shore = WORLDS["ground_to_water"].water_x_m[0]
    sim.reset(pose=(shore + 0.2, 0.0, 0.0))
    wet = sim.in_water()
    assert wet[:2].all() and not wet[3:].any()
    f = sim.submerged_fraction()
    assert f[0] == 1.0 and f[-1] == 0.0 and 0.0 < f[2] < 1.0


def test_immersion_fluid_and_wheel_scales_are_the_numpy_formulas_bit_for_bit() -> None:
    """The per-tick pool update (Python floats) computes what the documented numpy expressions do."""
    sim = Simulation("ground_to_water", visuals=False)
    near, far = WORLDS["ground_to_water"].water_x_m
    length = sim.spec.element_length_m
    casings = [sim.model.geom(f"{b}_casing").id for b in sim_robot.BODY_NAMES]
    bodies = [sim.model.body(b).id for b in sim_robot.BODY_NAMES]
    edges = [near, far, near - length / 2, near + length / 2, far - length / 2, far + length / 2, near + 0.3 * length]
    wave = _wave(0.3)
    for x0 in [*np.linspace(near - 1.0, far + 1.0, 61), *edges]:
        sim.reset(pose=(float(x0), 0.0, 0.0))
        for _ in range(2):  # after a reset (at rest) and after a step (moving)
            x = sim.data.xpos[bodies, 0]
            f = np.clip((x - near) / length + 0.5, 0.0, 1.0) - np.clip((x - far) / length + 0.5, 0.0, 1.0)
            assert sim.submerged_fraction().tobytes() == f.tobytes()
            v = sim.data.actuator_velocity[7:].reshape(-1, 2)
            sim._update_environment()
            assert sim.model.geom_fluid[casings, 0].tobytes() == np.maximum(f, 1e-12).tobytes()
            reg = wheel_regularization_m_s(sim.spec, sim.world, sim.physics_dt_s)
            scale = reg / np.maximum(np.hypot(v[:, 0], v[:, 1]), reg) * (1.0 - f)
            assert sim.data.ctrl[7:].tobytes() == np.repeat(scale, 2).tobytes()
            sim.step(wave)


def test_water_acts_only_on_immersed_elements() -> None:
    # With the body held planar, the only passive forces are MuJoCo's fluid forces.
    sim = Simulation("ground_to_water")
    for _ in range(30):
        sim.step(_wave(sim.time_s))
    assert np.abs(sim.data.qfrc_passive).max() < 1e-9, "dry elements feel no water"
    assert np.all(sim.data.ctrl[7:] > 0.0)
    shore = WORLDS["ground_to_water"].water_x_m[0]
    sim.reset(pose=(shore + 1.0, 0.0, 0.0))
    for _ in range(30):
        sim.step(_wave(sim.time_s))
    assert np.abs(sim.data.qfrc_passive).max() > 1e-3, "immersed elements do"
    assert np.all(sim.data.ctrl[7:] == 0.0), "afloat, the wheels carry no load"


def test_two_runs_are_bit_identical() -> None:
    runs = []
    for _ in range(2):
        sim = Simulation("ground_to_water")
        sim.reset(pose=(1.3, 0.0, 0.0))
        for _ in range(100):
            sim.step(_wave(sim.time_s))
        runs.append(sim.data.qpos.copy())
    assert np.array_equal(runs[0], runs[1])


def test_benchmark_helpers_report_positive_rates() -> None:
    assert bare_mujoco_steps_per_s("water", 0.05) > 0.0
    assert simulation_steps_per_s("water", 0.05) > 0.0


@pytest.mark.parametrize("world, spec", [("flat", None), ("slope_up", None), ("ground_to_water", None),
                                         ("friction_change", None), ("flat", "blocked")])
def test_step_rows_is_step_row_by_row_bit_for_bit(world, spec):
    """Simulation.step_rows (the C run of ticks: servos, wheel law, mj_step) gives step's state to the bit: on dry
    ground, with a pool (the Python path), across the friction change at 10 s, with a blocked servo."""
    from sim_bridge.robot import RobotSpec

    robot = RobotSpec(blocked_joints=(3,)) if spec == "blocked" else None
    ticks = 1100 if world == "friction_change" else 300  # across its change at tick 1000
    t = np.arange(ticks)[:, None] * 0.01
    rows = 0.5 * np.sin(2 * np.pi * (t - np.arange(7)[None, :] / 7))
    one, run = Simulation(world, robot, visuals=False), Simulation(world, robot, visuals=False)
    for row in rows:
        one.step(row)
    for part in np.array_split(rows, 7):
        run.step_rows(part)
    assert run.tick == one.tick == ticks
    for field in ("qpos", "qvel", "act", "ctrl", "qacc_warmstart"):
        assert np.array_equal(getattr(run.data, field), getattr(one.data, field)), field
    assert run.led_position() == one.led_position()


def test_step_rows_steps_the_rows_before_a_bad_one_and_refuses_it_as_step_does():
    sim = Simulation("flat", visuals=False)
    rows = np.zeros((5, 7))
    rows[3, 2] = np.nan
    with pytest.raises(ValueError, match="finite angles"):
        sim.step_rows(rows)
    assert sim.tick == 3
    with pytest.raises(ValueError, match=r"\(n, 7\)"):
        sim.step_rows(np.zeros((2, 6)))
