"""Frame clock, head-source tracker and the Observation type."""

import math

import numpy as np
import pytest

from lab_core.worlds import Rect
from tracker_node.frame_clock import FrameClock
from tracker_node.head import HeadTracker
from tracker_node.observation import Observation


@pytest.mark.parametrize("dt_s", [0.01, 0.001, 0.004])
def test_exactly_15_frames_per_sim_second(dt_s: float) -> None:
    # Accumulating the step in float is what a careless caller does; the
    # clock must still give 15 frames in every sim second.
    clock = FrameClock(15.0)
    t = 0.0
    frames = []
    for _ in range(round(10.0 / dt_s)):
        if clock.due(t):
            frames.append(t)
        t += dt_s
    assert len(frames) == 150
    per_second = np.bincount(np.floor(np.asarray(frames) + 1e-9).astype(int), minlength=10)
    assert per_second.tolist() == [15] * 10
    # Each frame is taken at the first tick at or after its nominal time.
    nominal = np.arange(150) / 15.0
    lag = np.asarray(frames) - nominal
    assert lag.min() > -1e-9 and lag.max() < dt_s + 1e-9


def test_clock_skips_missed_frames_and_resets() -> None:
    clock = FrameClock(15.0)
    assert clock.due(0.0)
    assert not clock.due(0.05)
    assert clock.due(1.0)  # 14 frames missed: one is due, not a burst
    assert not clock.due(1.01)
    assert clock.last_index == 15
    assert not clock.due(0.5)  # time went backwards
    clock.reset()
    assert clock.due(0.5)
    assert clock.frame_time_s(3) == pytest.approx(0.2)


@pytest.mark.parametrize("rate", [0.0, -15.0, math.inf, math.nan])
def test_clock_rejects_bad_rate(rate: float) -> None:
    with pytest.raises(ValueError, match="rate_hz"):
        FrameClock(rate)


def test_head_tracker_rate_and_exact_position() -> None:
    tracker = HeadTracker(rate_hz=15.0)
    observations = [tracker.sample(k * 0.01, 0.3, -0.2) for k in range(1000)]
    taken = [o for o in observations if o is not None]
    assert len(taken) == 150
    assert all(o.visible and o.source == "head" for o in taken)
    assert all((o.x_m, o.y_m) == (0.3, -0.2) for o in taken)
    assert taken[1].stamp_s == pytest.approx(0.07)  # first 10 ms tick after 1/15 s


def test_noise_is_seeded_and_has_the_given_std() -> None:
    def run(seed: int) -> np.ndarray:
        tracker = HeadTracker(noise_std_m=0.01, seed=seed)
        return np.array([[o.x_m, o.y_m] for o in (tracker.observe(k / 15.0, 1.0, 2.0) for k in range(20000))])

    a, b, c = run(5), run(5), run(6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    err = a - [1.0, 2.0]
    np.testing.assert_allclose(err.std(axis=0), 0.01, rtol=0.03)
    np.testing.assert_allclose(err.mean(axis=0), 0.0, atol=3e-4)
    assert abs(np.corrcoef(err.T)[0, 1]) < 0.03


def test_noise_sequence_does_not_depend_on_visibility() -> None:
    bounds = Rect(-1.0, 1.0, -1.0, 1.0)
    free = HeadTracker(noise_std_m=0.01, seed=1)
    bounded = HeadTracker(noise_std_m=0.01, seed=1, arena_bounds=bounds)
    xs = [0.0, 5.0, 0.0, 0.0]  # second observation is outside the arena
    ref = [free.observe(0.1 * k, x, 0.0) for k, x in enumerate(xs)]
    got = [bounded.observe(0.1 * k, x, 0.0) for k, x in enumerate(xs)]
    assert not got[1].visible
    for k in (0, 2, 3):
        assert got[k] == ref[k]


def test_outside_arena_is_not_visible() -> None:
    tracker = HeadTracker(arena_bounds=Rect(0.0, 2.5, -0.4, 0.4))
    inside = tracker.observe(1.0, 2.5, 0.4)  # bounds are inclusive
    outside = tracker.observe(1.0, 2.6, 0.0)
    assert inside.visible and (inside.x_m, inside.y_m) == (2.5, 0.4)
    assert not outside.visible and math.isnan(outside.x_m) and math.isnan(outside.y_m)


def test_head_tracker_validation() -> None:
    with pytest.raises(ValueError, match="noise_std_m"):
        HeadTracker(noise_std_m=-0.1)
    with pytest.raises(ValueError, match="finite"):
        HeadTracker().observe(0.0, math.nan, 0.0)


@pytest.mark.parametrize(
    "args",
    [
        (-1.0, 0.0, 0.0, True, "head"),
        (math.nan, 0.0, 0.0, True, "head"),
        (0.0, math.nan, 0.0, True, "camera"),
        (0.0, 0.1, 0.2, False, "camera"),
        (0.0, 0.1, 0.2, True, "gps"),
        (0.0, 0.1, 0.2, 1, "camera"),
    ],
)
def test_observation_validation(args: tuple) -> None:
    with pytest.raises(ValueError):
        Observation(*args)


def test_observation_void_and_frozen() -> None:
    obs = Observation.void(2.0, "head")
    assert not obs.visible and math.isnan(obs.x_m) and obs.stamp_s == 2.0
    with pytest.raises(AttributeError):
        obs.x_m = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("bounds", [(1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 0.0), (0.0, math.inf, 0.0, 1.0)])
def test_arena_rect_validation(bounds: tuple) -> None:
    with pytest.raises(ValueError):
        Rect(*bounds)
