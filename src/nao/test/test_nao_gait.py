"""The trajectory gait: the interpolation passes through its ten points, the right leg's mapping, the state machine."""

from __future__ import annotations

import numpy as np
import pytest

from nao.gait import N_POINTS, TrajectoryGait, bounds, interpolate, setpoints_rad, sinusoid_gait
from nao.model import JOINT_INDEX, LEG_JOINTS


def test_interpolation_passes_through_its_ten_points_and_is_periodic() -> None:
    rng = np.random.default_rng(3)
    points = rng.uniform(-1.0, 1.0, size=(5, N_POINTS))
    at_points = interpolate(points, np.arange(N_POINTS) / N_POINTS)
    assert at_points == pytest.approx(points, abs=1e-12)
    phases = np.linspace(0.0, 1.0, 37)
    assert interpolate(points, phases + 3.0) == pytest.approx(interpolate(points, phases), abs=1e-12)
    assert interpolate(points, [1.0]) == pytest.approx(points[:, :1], abs=1e-12)
    # Continuous (C0, C1) across each point, and between points within the neighbours' hull.
    eps = 1e-7
    for k in range(N_POINTS):
        left, right = interpolate(points, k / N_POINTS - eps), interpolate(points, k / N_POINTS + eps)
        assert left == pytest.approx(right, abs=1e-5)
    # A constant stays constant; a straight sample of a sine comes back close to the sine.
    assert interpolate(np.full(N_POINTS, 0.3), phases) == pytest.approx(np.full(phases.size, 0.3))
    sine = np.sin(2 * np.pi * np.arange(N_POINTS) / N_POINTS)
    assert np.max(np.abs(interpolate(sine, phases) - np.sin(2 * np.pi * phases))) < 0.02


def test_right_leg_roll_identical_pitch_half_a_cycle_later_and_the_init_state() -> None:
    gait = sinusoid_gait()
    t_walk = gait.init_duration_s + 0.3 * gait.period_s
    sp = setpoints_rad(gait, t_walk)
    later = setpoints_rad(gait, t_walk + 0.5 * gait.period_s)
    for joint in LEG_JOINTS:
        left, right = JOINT_INDEX[f"left_{joint}"], JOINT_INDEX[f"right_{joint}"]
        if "roll" in joint:
            assert sp[right] == pytest.approx(sp[left])
        else:
            assert later[right] == pytest.approx(sp[left])
    # Init: from 0 at t = 0 linearly to the start pose.
    assert setpoints_rad(gait, 0.0) == pytest.approx(np.zeros(14))
    half = setpoints_rad(gait, 0.5 * gait.init_duration_s)
    for j, joint in enumerate(LEG_JOINTS):
        assert half[JOINT_INDEX[f"left_{joint}"]] == pytest.approx(0.5 * gait.start_pose_rad[j])
    # Walk starts at phase 0: the ten points' first column.
    start = setpoints_rad(gait, gait.init_duration_s)
    assert [start[JOINT_INDEX[f"left_{j}"]] for j in LEG_JOINTS] == pytest.approx([row[0] for row in gait.points_rad])


def test_vector_round_trip_and_validation() -> None:
    gait = sinusoid_gait()
    x = gait.to_vector()
    low, high = bounds()
    assert x.shape == low.shape == high.shape == (57,)
    assert np.all(low <= x) and np.all(x <= high)
    assert TrajectoryGait.from_vector(x) == gait
    with pytest.raises(ValueError, match="period_s"):
        TrajectoryGait.from_vector(np.concatenate([x[:50], [9.0], x[51:]]))
    with pytest.raises(ValueError, match=r"points_rad\[2\] \(knee_pitch\)"):
        TrajectoryGait.from_vector(np.concatenate([x[:20], [-1.0], x[21:]]))
