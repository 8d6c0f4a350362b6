"""Eq. 4.1 on a hand-made trajectory, and the default hand-designed gait's walk."""

from __future__ import annotations

import numpy as np
import pytest

from nao.experiment import eq_4_1, fitness, summarize, walk
from nao.gait import sinusoid_gait
from nao.sim import CONTROL_PERIOD_S


def test_eq_4_1_on_a_hand_made_trajectory() -> None:
    # 10 s standing: 1 s init at rest, then 0.1 m/s forward while drifting 0.02 m/s to the left.
    t = np.arange(round(10.0 / CONTROL_PERIOD_S) + 1) * CONTROL_PERIOD_S
    walking = np.clip(t - 1.0, 0.0, None)
    track = np.stack([0.1 * walking, 0.02 * walking], axis=1) + [3.0, -1.0]  # the start need not be 0
    r = summarize(track, fell=False, init_duration_s=1.0, seconds=10.0)
    assert r.distance_m == pytest.approx(0.9)
    assert r.lateral_drift_m == pytest.approx(0.18)
    assert r.speed_mps == pytest.approx(0.1)
    assert r.standing_time_s == pytest.approx(10.0) and not r.fell
    # d_s once a second: 0.02 · (0, 1, ..., 9) m at t = 1..10 s; sum 0.9 m.
    assert r.lateral_samples_m == pytest.approx([0.02 * k for k in range(10)])
    assert fitness(r) == pytest.approx(-4 * 10.0 - 0.9 + 0.9)
    # A fall after 2.5 s (of 10): t = 2.5 s, fewer samples; lower is better, so standing longer wins.
    fallen = summarize(track[: round(2.5 / CONTROL_PERIOD_S) + 1], fell=True, init_duration_s=1.0, seconds=10.0)
    assert fallen.fell and fallen.standing_time_s == pytest.approx(2.5)
    assert fitness(fallen) == pytest.approx(-4 * 2.5 - 0.15 + 0.0 + 0.02)
    assert fitness(r) < fitness(fallen)
    # Drifting to the right costs as much as to the left.
    assert eq_4_1(5.0, 1.0, [0.1, -0.2]) == pytest.approx(-20.0 - 1.0 + 0.3)


def test_the_hand_designed_gait_walks_straight_without_falling() -> None:
    r = walk(sinusoid_gait(), seconds=10.0)
    assert not r.fell and r.standing_time_s == 10.0
    assert r.speed_mps > 0.15
    assert abs(r.lateral_drift_m) < 0.15 * r.distance_m
