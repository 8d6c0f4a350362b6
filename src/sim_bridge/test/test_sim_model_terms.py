"""The model terms of the `real` preset (issue 19), each against a closed form; all off in `sim`."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from lab_core.worlds import get_world
from sim_bridge.mjcf import build_mjcf
from sim_bridge.robot import RobotSpec
from sim_bridge.sim import Simulation

FRICTIONLESS = RobotSpec(mu_parallel=0.0, mu_perpendicular=0.0)


def _dof(sim: Simulation, joint: str) -> int:
    return int(sim.model.jnt_dofadr[sim.model.joint(joint).id])


def test_the_sim_preset_has_none_of_the_terms():
    for world in ("flat", "water", "ground_to_water"):
        xml = build_mjcf(RobotSpec(), get_world(world))
        assert "damping=" not in xml and "<general" not in xml and "fluidcoef" not in xml


@pytest.mark.parametrize("b", [0.5, 1.0])
def test_a_saturated_servo_runs_at_the_no_load_speed_of_its_torque_speed_line(b):
    """Free in the plane (no friction), a servo driven into saturation turns its joint until the back-EMF
    balances the stall torque: dq/dt -> tau_max / b, the no-load speed of tau = tau_max - b dq/dt."""
    sim = Simulation("flat", replace(FRICTIONLESS, back_emf_damping_nm_s_per_rad=b), visuals=False)
    setpoints = np.zeros(7)
    setpoints[3] = 1.5  # kp * 1.5 rad is far beyond tau_max: the voltage saturates
    for _ in range(20):
        sim.step(setpoints)
    speed = sim.joint_velocities_rad_s()[3]
    assert speed == pytest.approx(sim.spec.torque_limit_nm / b, rel=0.01)


@pytest.mark.parametrize("axis, field", [("root_x", "wheel_viscous_parallel_n_s_per_m"),
                                          ("root_y", "wheel_viscous_perpendicular_n_s_per_m")])
def test_a_straight_body_coasting_on_viscous_wheels_slows_exponentially(axis, field):
    """Along and across the straight body, 8 elements of c N s/m each: v(t) = v0 exp(-8 c t / M)."""
    c = 0.3
    sim = Simulation("flat", replace(FRICTIONLESS, **{field: c}), visuals=False)
    sim.data.qvel[_dof(sim, axis)] = 0.5
    for _ in range(50):
        sim.step(np.zeros(7))
    expected = 0.5 * math.exp(-8 * c * 0.5 / sim.spec.robot_mass_kg)
    assert sim.data.qvel[_dof(sim, axis)] == pytest.approx(expected, rel=0.01)


def test_the_tether_drags_the_head_linearly_in_water_only():
    """In the aquarium with the fluid model's coefficients zero, only the tube acts: v(t) = v0 exp(-c t / M)."""
    c = 0.8
    assert "tether" not in build_mjcf(replace(RobotSpec(), tether_drag_n_s_per_m=c), get_world("flat"))
    sim = Simulation("water", replace(FRICTIONLESS, tether_drag_n_s_per_m=c, fluid_coefficients=(0.0,) * 5),
                     visuals=False)
    sim.data.qvel[_dof(sim, "root_x")] = 0.4
    for _ in range(50):
        sim.step(np.zeros(7))
    assert sim.data.qvel[_dof(sim, "root_x")] == pytest.approx(0.4 * math.exp(-c * 0.5 / sim.spec.robot_mass_kg),
                                                               rel=0.01)


def test_the_fluid_coefficients_reach_every_casing():
    coefs = (1.0, 0.5, 2.0, 0.5, 0.0)
    sim = Simulation("water", replace(RobotSpec(), fluid_coefficients=coefs), visuals=False)
    casing = sim.model.geom("head_casing").id
    assert tuple(sim.model.geom_fluid[casing, 1:6]) == coefs  # after the interaction scale


@pytest.mark.parametrize("field, value, message", [
    ("back_emf_damping_nm_s_per_rad", -1.0, "back_emf_damping_nm_s_per_rad must be in [0.0, 10.0]"),
    ("wheel_viscous_parallel_n_s_per_m", math.nan, "wheel_viscous_parallel_n_s_per_m"),
    ("fluid_coefficients", (1.0, 2.0), "fluid_coefficients must be None or 5 numbers"),
])
def test_bad_terms_are_refused_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        replace(RobotSpec(), **{field: value})
