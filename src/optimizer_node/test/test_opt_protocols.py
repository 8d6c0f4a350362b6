"""Evaluation protocols: windows, swim stop rules, voiding, stale observations."""

from __future__ import annotations

import math

import pytest

from lab_core.robot import BODY_LENGTH_M
from optimizer_node.protocols import PROTOCOL_NAMES, make_protocol, online, reset, simulation, swim

FPS = 15.0


def feed(protocol, t0, trajectory, visible=lambda t: True, in_arena=lambda t: True, until=60.0):
    """Observations every 1/15 s from ``t0`` (as the camera); returns the outcome."""
    k = 0
    while True:
        t = t0 + k / FPS
        if t > t0 + until:
            raise AssertionError("the protocol never ended")
        x, y = trajectory(t)
        outcome = protocol.observe(t, x, y, visible(t), in_arena(t))
        if outcome is not None:
            return outcome
        k += 1


def straight(speed, heading=0.0, origin=(0.0, 0.0), t_origin=0.0):
    return lambda t: (
        origin[0] + speed * (t - t_origin) * math.cos(heading),
        origin[1] + speed * (t - t_origin) * math.sin(heading),
    )


def test_online_skips_3_s_then_measures_10_s_euclidean():
    protocol = online()
    assert not protocol.needs_reposition
    protocol.begin(100.0)
    outcome = feed(protocol, 100.0, straight(0.2, heading=0.7, t_origin=100.0))
    assert not outcome.voided and outcome.reason == ""
    assert outcome.t_sent_s == 100.0
    assert outcome.t_start_s == pytest.approx(103.0)
    assert outcome.t_end_s == pytest.approx(113.0)
    assert outcome.duration_s == pytest.approx(10.0)
    assert outcome.distance_m == pytest.approx(2.0)
    assert outcome.speed_mps == pytest.approx(0.2)
    assert outcome.speed_blps == pytest.approx(0.2 / BODY_LENGTH_M)
    assert outcome.start_xy_m == pytest.approx((0.6 * math.cos(0.7), 0.6 * math.sin(0.7)))


def test_window_duration_is_the_time_between_the_actual_observations():
    protocol = online(settle_s=1.0, measure_s=2.0)
    protocol.begin(0.0)
    times = [0.0, 0.4, 0.8, 1.3, 2.0, 2.9, 3.6]  # irregular frames
    outcomes = [protocol.observe(t, t, 0.0, True, True) for t in times]
    done = [o for o in outcomes if o is not None]
    assert len(done) == 1 and outcomes[-1] is done[0]
    assert done[0].t_start_s == 1.3 and done[0].t_end_s == 3.6
    assert done[0].duration_s == pytest.approx(2.3)
    assert done[0].speed_mps == pytest.approx(1.0)


def test_net_displacement_not_path_length():
    protocol = online(settle_s=0.0, measure_s=4.0)
    protocol.begin(0.0)
    # A lateral head oscillation over whole cycles adds path but no displacement.
    outcome = feed(protocol, 0.0, lambda t: (0.1 * t, 0.05 * math.sin(2 * math.pi * t)))
    assert outcome.distance_m == pytest.approx(0.4, abs=1e-9)


def test_reset_repositions_settles_10_s_and_measures_20_s():
    protocol = reset()
    assert protocol.needs_reposition
    protocol.begin(5.0)
    outcome = feed(protocol, 5.0, straight(0.1, t_origin=5.0))
    assert outcome.t_start_s == pytest.approx(15.0)
    assert outcome.duration_s == pytest.approx(20.0)
    assert outcome.speed_mps == pytest.approx(0.1)


def test_swim_stops_15_cm_before_the_aquarium_end():
    protocol = swim()
    assert protocol.needs_reposition
    protocol.begin(0.0)
    outcome = feed(protocol, 0.0, straight(0.5))  # reaches 2.35 m at 4.7 s
    assert not outcome.voided
    # 1.5 s is not a whole number of frames: the window opens at the next frame.
    assert 1.5 <= outcome.t_start_s < 1.5 + 1.0 / FPS
    assert outcome.end_xy_m[0] >= 2.35 and outcome.end_xy_m[0] - 2.35 < 0.5 / FPS
    assert outcome.t_end_s == pytest.approx(4.7, abs=1.0 / FPS)
    assert outcome.distance_m == pytest.approx(outcome.end_xy_m[0] - outcome.start_xy_m[0])
    assert outcome.speed_mps == pytest.approx(0.5)


def test_swim_stops_at_10_s_when_slow():
    protocol = swim()
    protocol.begin(2.0)
    outcome = feed(protocol, 2.0, straight(0.1, t_origin=2.0))
    assert outcome.t_end_s == pytest.approx(12.0)
    assert outcome.duration_s == pytest.approx(12.0 - outcome.t_start_s)
    assert 8.5 - 1.0 / FPS < outcome.duration_s <= 8.5
    assert outcome.speed_mps == pytest.approx(0.1)


def test_swim_measures_along_the_aquarium_axis_only():
    protocol = swim(axis_rad=math.pi / 2, aquarium_end_m=3.0)
    protocol.begin(0.0)
    # Drifting sideways (x) while swimming along +y: only y counts.
    outcome = feed(protocol, 0.0, lambda t: (0.3 * t, 0.2 * t))
    assert outcome.speed_mps == pytest.approx(0.2)
    assert outcome.t_end_s == pytest.approx(10.0)


def test_swim_reaching_the_stop_line_during_acceleration_is_voided():
    protocol = swim()
    protocol.begin(0.0)
    outcome = feed(protocol, 0.0, straight(0.5, origin=(2.0, 0.0)))
    assert outcome.voided and "acceleration" in outcome.reason
    assert outcome.speed_mps is None


@pytest.mark.parametrize(
    ("flag", "reason"),
    [("visible", "visibility lost"), ("in_arena", "left the arena")],
)
@pytest.mark.parametrize("t_loss", [1.0, 7.0])  # in the settle window, in the measuring window
def test_losing_the_robot_voids_the_evaluation(flag, reason, t_loss):
    protocol = online()
    protocol.begin(0.0)
    lost = lambda t: t < t_loss  # noqa: E731
    kwargs = {flag: lost}
    outcome = feed(protocol, 0.0, straight(0.2), **kwargs)
    assert outcome.voided and reason in outcome.reason
    assert outcome.t_end_s == pytest.approx(t_loss, abs=1.0 / FPS)
    assert outcome.distance_m is None and outcome.speed_mps is None and outcome.speed_blps is None
    assert (outcome.t_start_s is None) == (t_loss < 3.0)
    assert not protocol.active
    assert protocol.observe(t_loss + 1.0, 0.0, 0.0, True, True) is None


def test_a_gap_in_the_observations_voids_the_evaluation():
    protocol = online(gap_timeout_s=0.5)
    protocol.begin(0.0)
    assert protocol.observe(0.1, 0.0, 0.0, True, True) is None
    outcome = protocol.observe(0.7, 0.0, 0.0, True, True)
    assert outcome is not None and outcome.voided and "gap" in outcome.reason


def test_check_timeout_notices_a_tracker_that_fell_silent():
    protocol = online(gap_timeout_s=0.5)
    assert protocol.check_timeout(100.0) is None  # not armed
    protocol.begin(0.0)
    assert protocol.check_timeout(0.5) is None
    outcome = protocol.check_timeout(0.6)
    assert outcome.voided and "gap timeout" in outcome.reason and outcome.end_xy_m is None
    assert not protocol.active


def test_observations_before_begin_or_out_of_order_are_ignored():
    protocol = online(settle_s=1.0, measure_s=1.0)
    assert protocol.observe(0.0, 0.0, 0.0, False, False) is None  # not armed
    protocol.begin(10.0)
    # Stale frames of the previous gait (even a lost one) do not count.
    assert protocol.observe(9.9, 5.0, 5.0, False, False) is None
    assert protocol.observe(11.0, 0.0, 0.0, True, True) is None
    assert protocol.observe(10.5, 9.0, 9.0, True, True) is None
    outcome = protocol.observe(12.0, 0.3, 0.4, True, True)
    assert outcome.distance_m == pytest.approx(0.5)


@pytest.mark.parametrize("name", PROTOCOL_NAMES)
def test_settings_round_trip(name):
    protocol = make_protocol(name)
    again = make_protocol(name, **protocol.settings())
    assert again.settings() == protocol.settings()
    assert again.name == name


@pytest.mark.parametrize(
    ("name", "settings", "field"),
    [
        ("online", {"measure_s": 0.0}, "measure_s"),
        ("online", {"settle_s": -1.0}, "settle_s"),
        ("online", {"reposition": True}, "reposition"),
        ("reset", {"gap_timeout_s": "soon"}, "gap_timeout_s"),
        ("swim", {"max_run_s": 1.0}, "max_run_s"),
        ("swim", {"stop_margin_m": -0.1}, "stop_margin_m"),
        ("swim", {"settle_s": 3.0}, "settle_s"),
        ("crawl", {}, "online"),
        ("simulation", {"voids": True}, "voids"),
        ("simulation", {"reposition": False}, "reposition"),
        ("simulation", {"axis_rad": None}, "axis_rad"),
        ("reset", {"voids": False}, "voids"),
    ],
)
def test_invalid_protocol_settings_are_rejected_naming_the_field(name, settings, field):
    with pytest.raises(ValueError, match=field):
        make_protocol(name, **settings)


def test_simulation_protocol_from_the_start_pose_settle_10_s_measure_20_s_signed_along_x():
    protocol = simulation()
    assert protocol.needs_reposition and not protocol.voids
    protocol.begin(50.0)
    outcome = feed(protocol, 50.0, straight(0.3, heading=0.5, t_origin=50.0))
    assert not outcome.voided
    assert outcome.t_start_s == pytest.approx(60.0) and outcome.duration_s == pytest.approx(20.0)
    # Signed displacement along +x only: the lateral drift does not count.
    assert outcome.speed_mps == pytest.approx(0.3 * math.cos(0.5))


def test_simulation_protocol_scores_a_slide_back_as_a_negative_speed_and_never_voids():
    protocol = simulation()
    protocol.begin(0.0)
    # Sliding down a slope backwards, far off any arena, with frames where the robot is out of view.
    outcome = feed(protocol, 0.0, straight(-2.0), in_arena=lambda t: False, visible=lambda t: int(t * FPS) % 7 != 3)
    assert not outcome.voided
    assert outcome.speed_mps == pytest.approx(-2.0)
    assert outcome.distance_m == pytest.approx(-40.0, rel=0.01)


def test_simulation_protocol_voids_only_a_tracker_that_stays_blind():
    protocol = simulation()
    protocol.begin(0.0)
    outcome = feed(protocol, 0.0, straight(0.1), visible=lambda t: t < 12.0)
    assert outcome.voided and "no observation" in outcome.reason


def test_real_robot_protocols_still_void_when_the_robot_leaves():
    for protocol in (online(), reset(), swim()):
        assert protocol.voids
        protocol.begin(0.0)
        outcome = feed(protocol, 0.0, straight(0.1), in_arena=lambda t: t < 5.0)
        assert outcome.voided and "left the arena" in outcome.reason


@pytest.mark.parametrize("blind", [lambda t: True, lambda t: int(t * FPS) % 5 != 2, lambda t: t < 12.0 or t > 13.5])
def test_simulation_protocol_ends_no_evaluation_before_the_time_it_promised(blind):
    """quiet_until_s, the optimizer's lockstep horizon: no observation before it ends the evaluation, and the one
    that ends it comes less than a frame and the gap timeout after the promise (it is not needlessly short)."""
    protocol = simulation(settle_s=2.0, measure_s=3.0)
    protocol.begin(0.0)
    promised, k = protocol.quiet_until_s(), 0
    while True:
        t = k / FPS
        outcome = protocol.observe(t, 0.1 * t, 0.0, blind(t), True)
        if outcome is not None:
            break
        assert promised is not None
        promised, k = max(promised, protocol.quiet_until_s()), k + 1
    assert t >= promised, (t, promised)
    assert t - promised < 1.0 + 1 / FPS


def test_protocols_that_void_on_what_they_see_promise_nothing():
    for protocol in (online(), reset(), swim()):
        protocol.begin(0.0)
        assert protocol.quiet_until_s() is None
    idle = simulation()
    assert idle.quiet_until_s() is None, "no evaluation under way"
