"""The leg's analytic IK against its FK."""

from __future__ import annotations

import numpy as np
import pytest

from hr18.kinematics import DEFAULT_GEOMETRY, LegGeometry, leg_fk, leg_ik


def _random_reachable_joints(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Joint vectors within the leg's working range whose pose has the hip above the sole."""
    found = []
    while len(found) < n:
        q = np.array([
            rng.uniform(-0.8, 0.8),  # hip yaw
            rng.uniform(-0.7, 0.7),  # hip roll
            rng.uniform(-1.5, 1.0),  # hip pitch
            rng.uniform(0.05, 2.5),  # knee (bent)
            rng.uniform(-1.2, 1.2),  # ankle pitch
            rng.uniform(-0.7, 0.7),  # ankle roll
        ])
        position, rotation = leg_fk(q)
        if (rotation.T @ -position)[2] > 0.0:
            found.append(q)
    return found


def test_ik_inverts_fk_to_1e9() -> None:
    rng = np.random.default_rng(7)
    worst = 0.0
    for q in _random_reachable_joints(rng, 2000):
        position, rotation = leg_fk(q)
        worst = max(worst, float(np.max(np.abs(leg_ik(position, rotation) - q))))
    assert worst < 1e-9


def test_fk_of_ik_reaches_random_foot_poses() -> None:
    rng = np.random.default_rng(11)
    for _ in range(500):
        q = _random_reachable_joints(rng, 1)[0]
        target, rotation = leg_fk(q)
        reached, reached_rotation = leg_fk(leg_ik(target, rotation))
        assert np.allclose(reached, target, atol=1e-12) and np.allclose(reached_rotation, rotation, atol=1e-12)


def test_straight_leg_and_signs() -> None:
    g = DEFAULT_GEOMETRY
    position, rotation = leg_fk(np.zeros(6))
    assert np.allclose(position, [0.0, 0.0, -g.max_reach_m]) and np.allclose(rotation, np.eye(3))
    # a bent knee alone puts the foot behind the hip
    position, _ = leg_fk([0.0, 0.0, 0.0, 0.5, 0.0, 0.0])
    assert position[0] < 0.0


def test_out_of_reach_raises_or_clamps() -> None:
    far = np.array([0.0, 0.0, -0.3])
    with pytest.raises(ValueError, match="outside the leg's reach"):
        leg_ik(far, np.eye(3))
    q = leg_ik(far, np.eye(3), clamp=True)
    assert q[3] == pytest.approx(0.0, abs=1e-7)  # knee straight
    position, _ = leg_fk(q)
    assert np.allclose(position, [0.0, 0.0, -DEFAULT_GEOMETRY.max_reach_m], atol=1e-9)


def test_geometry_validation_names_the_field() -> None:
    with pytest.raises(ValueError, match=r"thigh_length_m = -0.1 is outside \(0, 1\] m"):
        LegGeometry(thigh_length_m=-0.1)
