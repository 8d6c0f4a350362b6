"""Hr18Board: the start pose, parameters at step boundaries, the gyro PD, tick checks."""

from __future__ import annotations

import numpy as np
import pytest

from hr18.controller import Hr18Board, StabilizerGains
from hr18.model import JOINT_INDEX, start_pose_rad
from hr18.params import INITIAL_PARAMS, TICKS_PER_STEP
from hr18.walking import FIRST_STEP_TICKS, START_TICKS

GRAVITY = np.array([0.0, 0.0, 9.81])
STILL = np.zeros(3)


def test_standing_holds_the_start_pose() -> None:
    board = Hr18Board(INITIAL_PARAMS.with_changes(lateral_position_mm=60.0, body_pitch_deg=5.0))
    for tick in range(20):
        assert np.array_equal(board.step(tick, STILL, GRAVITY), start_pose_rad())
    assert not board.walking


def test_new_params_take_effect_at_the_next_step_boundary() -> None:
    plain, changed = Hr18Board(INITIAL_PARAMS), Hr18Board(INITIAL_PARAMS)
    for board in (plain, changed):
        board.start_walking([0.15] * 6)
    # the first step ends after START_TICKS + FIRST_STEP_TICKS ticks; step 1 runs TICKS_PER_STEP
    boundary = START_TICKS + FIRST_STEP_TICKS + TICKS_PER_STEP
    receive_at = boundary - 10  # in the middle of step 1
    first_difference = None
    for tick in range(boundary + 20):
        if tick == receive_at:
            # the waist starts moving to a new p5 with the first tick of a step
            changed.receive(INITIAL_PARAMS.with_changes(body_pitch_deg=10.0))
        a, b = plain.step(tick, STILL, GRAVITY), changed.step(tick, STILL, GRAVITY)
        if first_difference is None and not np.array_equal(a, b):
            first_difference = tick
    assert first_difference == boundary
    assert changed.params.body_pitch_deg == 10.0 and plain.params.body_pitch_deg == 15.0
    assert changed.last_sample is not None and changed.last_sample.step_index == 2


def test_gyro_pd_correction_on_the_listed_joints() -> None:
    gains = StabilizerGains(ankle_pitch_kp_s=0.2, ankle_pitch_kd_s2=0.01, hip_roll_kp_s=-0.1, waist_pitch_kp_s=0.05)
    board = Hr18Board(INITIAL_PARAMS, gains)
    pose = start_pose_rad()
    first = board.step(0, np.array([0.0, 1.0, 0.0]), GRAVITY)  # no previous sample: no derivative
    assert first[JOINT_INDEX["left_ankle_pitch"]] - pose[JOINT_INDEX["left_ankle_pitch"]] == pytest.approx(0.2)
    assert first[JOINT_INDEX["waist_pitch"]] - pose[JOINT_INDEX["waist_pitch"]] == pytest.approx(0.05)
    assert first[JOINT_INDEX["left_hip_roll"]] == pytest.approx(pose[JOINT_INDEX["left_hip_roll"]])  # roll joint, pitch rate
    second = board.step(1, np.array([0.5, 2.0, 0.0]), GRAVITY)
    # Kp·omega + Kd·(2.0 - 1.0)/0.01 s
    assert second[JOINT_INDEX["right_ankle_pitch"]] - pose[JOINT_INDEX["right_ankle_pitch"]] == pytest.approx(
        0.2 * 2.0 + 0.01 * 100.0
    )
    assert second[JOINT_INDEX["right_hip_roll"]] - pose[JOINT_INDEX["right_hip_roll"]] == pytest.approx(-0.05)
    untouched = [JOINT_INDEX[n] for n in ("left_knee", "left_hip_yaw", "waist_yaw", "left_elbow", "left_arm_yaw")]
    assert np.array_equal(second[untouched], pose[untouched])


def test_ticks_must_follow_each_other_and_inputs_are_checked() -> None:
    board = Hr18Board()
    board.step(5, STILL, GRAVITY)
    with pytest.raises(ValueError, match="tick = 7 does not follow the last tick 5"):
        board.step(7, STILL, GRAVITY)
    with pytest.raises(ValueError, match="gyro_rad_s must be 3 finite numbers"):
        board.step(6, [0.0, np.nan, 0.0], GRAVITY)


def test_gain_validation_names_field_and_range() -> None:
    with pytest.raises(ValueError, match=r"hip_pitch_kp_s = 2.0 is outside \[-1.0, 1.0\] s"):
        StabilizerGains(hip_pitch_kp_s=2.0)
    with pytest.raises(ValueError, match=r"ankle_roll_kd_s2 = 0.1 is outside \[-0.05, 0.05\] s\^2"):
        StabilizerGains(ankle_roll_kd_s2=0.1)


def test_a_fallen_board_stops_and_holds() -> None:
    board = Hr18Board()
    board.start_walking([0.15] * 10)
    on_side = np.array([9.81, 0.0, 0.0])  # gravity along the pelvis's x: lying on its front
    held = None
    for tick in range(60):
        out = board.step(tick, STILL, on_side)
        if board.fallen:
            held = out if held is None else held
            assert np.array_equal(out, held)
    assert board.fallen and not board.walking
    with pytest.raises(RuntimeError, match="fallen"):
        board.start_walking([0.1])


def test_stop_ends_a_walk_without_schedule() -> None:
    board = Hr18Board()
    board.set_step_length_m(0.12)
    board.start_walking()
    for tick in range(200):
        board.step(tick, STILL, GRAVITY)
    assert board.walking
    board.stop()
    for tick in range(200, 400):
        board.step(tick, STILL, GRAVITY)
    assert not board.walking and board.steps_completed > 3
