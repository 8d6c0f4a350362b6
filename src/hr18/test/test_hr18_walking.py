"""The trajectory generator: eq. 1's hip sway, eqs. 2-3's lift, the feet, the ramp schedule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hr18.kinematics import leg_fk
from hr18.params import INITIAL_PARAMS, STEP_PERIOD_S, TICKS_PER_STEP, WalkParams
from hr18.walking import (
    FIRST_STEP_TICKS,
    GRAVITY_M_S2,
    HIP_HEIGHT_M,
    START_TICKS,
    ZMP_LATERAL_FRACTION,
    GaitSample,
    WalkingGenerator,
    drop_down,
    lift_up,
    ramp_step_lengths_m,
    time_constant_s,
)
from lab_core.robot import CONTROL_PERIOD_S


def _walk(params: WalkParams, lengths: list[float]) -> list[GaitSample]:
    generator = WalkingGenerator(params)
    generator.start(lengths)
    samples = []
    while generator.walking:
        samples.append(generator.advance())
    return samples


def test_hip_y_in_a_steady_step_is_eq1_periodic_closed_form() -> None:
    samples = _walk(INITIAL_PARAMS, [0.15] * 6)
    step = [s for s in samples if s.phase == "step" and s.step_index == 3]
    assert len(step) == TICKS_PER_STEP
    a = ZMP_LATERAL_FRACTION * INITIAL_PARAMS.lateral_position_m * (1.0 if step[0].stance == "left" else -1.0)
    tc = math.sqrt(0.29 / GRAVITY_M_S2)
    half = STEP_PERIOD_S / 2.0
    t = (np.arange(TICKS_PER_STEP) + 1) * CONTROL_PERIOD_S
    # y(t) = c1 e^{t/Tc} + c2 e^{-t/Tc} + y_ZMP with y(0) = y(T) = 0, i.e.
    # c1 = -A / (1 + e^{T/Tc}), c2 = -A e^{T/Tc} / (1 + e^{T/Tc})
    grow = math.exp(STEP_PERIOD_S / tc)
    c1, c2 = -a / (1.0 + grow), -a * grow / (1.0 + grow)
    closed = c1 * np.exp(t / tc) + c2 * np.exp(-t / tc) + a
    assert np.allclose([s.hip_m[1] for s in step], closed, atol=1e-12)
    # ... the same curve as A (1 - cosh((t - T/2)/Tc) / cosh(T/(2 Tc)))
    assert np.allclose(closed, a * (1.0 - np.cosh((t - half) / tc) / math.cosh(half / tc)), atol=1e-12)
    assert all(s.zmp_y_m == pytest.approx(a) for s in step)


def test_hip_y_obeys_the_pendulum_between_ticks() -> None:
    samples = _walk(INITIAL_PARAMS, [0.15] * 6)
    step = [s for s in samples if s.phase == "step" and s.step_index == 2]
    y = np.array([s.hip_m[1] for s in step])
    dt = CONTROL_PERIOD_S
    acceleration = (y[2:] - 2.0 * y[1:-1] + y[:-2]) / dt**2
    expected = (y[1:-1] - step[0].zmp_y_m) / time_constant_s() ** 2
    assert np.allclose(acceleration, expected, rtol=2e-3)


def test_the_zmp_sits_under_the_stance_foot_and_alternates() -> None:
    samples = _walk(INITIAL_PARAMS, [0.15] * 4)
    for s in samples:
        if s.phase == "step":
            assert s.zmp_y_m == pytest.approx(ZMP_LATERAL_FRACTION * s.feet_m[s.stance][1])
    stances = [s.stance for s in samples if s.phase == "step" and s.tick_in_step == 0]
    assert stances == ["right", "left", "right", "left", "right"]  # four steps and the closing step


def test_lift_curves_eq2_eq3() -> None:
    tf, height = 0.12, 0.025
    assert lift_up(0.0, tf, height) == 0.0
    assert lift_up(tf, tf, height) == pytest.approx(height)
    for t in np.linspace(0.0, tf, 13):
        assert drop_down(t, tf, height) == pytest.approx(lift_up(tf - t, tf, height))
        # c3 = 0, c4 = 2: z_up = z_height * 2/pi * arccos(1 - t/t_f)
        assert lift_up(t, tf, height) == pytest.approx(height * 2.0 / math.pi * math.acos(1.0 - t / tf))
    # fastest near the ground: the first tenth of the lift climbs more than the last tenth
    assert lift_up(0.1 * tf, tf, height) > height - lift_up(0.9 * tf, tf, height)


def test_swing_foot_peaks_at_p2_and_lands_where_planned() -> None:
    params = INITIAL_PARAMS.with_changes(backward_forward_ratio=-2.0)
    length = 0.18
    samples = _walk(params, [length] * 6)
    step = [s for s in samples if s.phase == "step" and s.step_index == 3]
    swing = "left" if step[0].stance == "right" else "right"
    assert max(s.feet_m[swing][2] for s in step) == pytest.approx(params.step_height_m, rel=0.05)
    last = step[-1]
    front, rear = last.feet_m[swing][0] - last.hip_m[0], last.feet_m[last.stance][0] - last.hip_m[0]
    assert front - rear == pytest.approx(length / 2.0)  # the feet are half a stride apart
    assert rear / front == pytest.approx(-2.0)  # p1 = x_rear / x_front
    assert last.feet_m[swing][1] == pytest.approx((1 if swing == "left" else -1) * params.lateral_position_m)


def test_the_legs_realise_the_feet() -> None:
    samples = _walk(INITIAL_PARAMS, [0.2] * 4)
    for s in samples[:: 7]:
        for side, sign in (("left", 1.0), ("right", -1.0)):
            position, rotation = leg_fk(s.legs_rad[side])
            ankle = s.hip_m + np.array([0.0, sign * 0.05, 0.0]) + position
            sole = ankle + rotation @ np.array([0.0, 0.0, -0.035])
            assert np.allclose(sole, s.feet_m[side], atol=1e-9)


def test_start_and_stop_phases_and_standing_at_the_end() -> None:
    lengths = [0.12] * 3
    samples = _walk(INITIAL_PARAMS, lengths)
    phases = [s.phase for s in samples]
    assert phases[:START_TICKS] == ["start"] * START_TICKS
    assert phases[-START_TICKS:] == ["stop"] * START_TICKS
    n_steps = len(lengths) + 1  # and the closing step
    assert len(samples) == 2 * START_TICKS + 2 * FIRST_STEP_TICKS + (n_steps - 2) * TICKS_PER_STEP
    end = samples[-1]
    assert end.hip_m[1] == pytest.approx(0.0, abs=1e-12)
    assert end.hip_m[2] == HIP_HEIGHT_M
    # at rest the hip stands midway between the feet
    assert end.hip_m[0] == pytest.approx(0.5 * (end.feet_m["left"][0] + end.feet_m["right"][0]))


def test_ramp_schedule() -> None:
    ramp = ramp_step_lengths_m()
    assert len(ramp) == 54
    assert ramp[:4] == pytest.approx((0.110, 0.110, 0.115, 0.115))
    assert ramp[-2:] == pytest.approx((0.240, 0.240))
    assert ramp[52] == pytest.approx(0.240) and ramp[51] == pytest.approx(0.235)  # 240 mm after 52 steps
    assert len(set(round(v, 6) for v in ramp)) == 27
    assert all(ramp[2 * k] == ramp[2 * k + 1] for k in range(27))
    assert np.allclose(np.diff(ramp[::2]), 0.005)
