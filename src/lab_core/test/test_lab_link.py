"""The radio link model (lab_core.link): loss statistics, determinism, bounds."""

from __future__ import annotations

import math
import random

import pytest

from lab_core.link import DOWNLINK, LATENCY_MAX_S, UPLINK, RadioLink


@pytest.mark.parametrize("loss", [0.0, 0.1, 0.3, 0.7, 1.0])
def test_hashed_loss_rate_matches_the_probability(loss):
    link = RadioLink(loss=loss, seed=3)
    n = 20_000
    lost = sum(link.decide(UPLINK, stamp * 10_000_000, copy).lost for stamp in range(n // 4) for copy in range(4))
    # binomial: 4 standard deviations
    assert abs(lost / n - loss) <= 4 * math.sqrt(loss * (1 - loss) / n) + 1e-12


def test_realtime_draws_have_the_same_rate_and_follow_the_seed():
    link = RadioLink(loss=0.3, latency_s=0.02, jitter_s=0.01, seed=5)
    draws = [link.draw(random.Random(11)) for _ in range(1)]
    rng = random.Random(11)
    many = [link.draw(rng) for _ in range(20_000)]
    assert abs(sum(d.lost for d in many) / len(many) - 0.3) < 4 * math.sqrt(0.21 / len(many))
    assert draws[0] == many[0], "the same seed, the same first draw"
    delays = [d.delay_ns for d in many]
    assert min(delays) >= 20_000_000 and max(delays) < 30_000_000


def test_decisions_are_a_function_of_seed_stamp_copy_direction_and_payload():
    link = RadioLink(loss=0.5, latency_s=0.01, jitter_s=0.05, seed=7)
    again = RadioLink(loss=0.5, latency_s=0.01, jitter_s=0.05, seed=7)
    keys = [(d, s, c) for d in (UPLINK, DOWNLINK) for s in range(0, 5_000_000_000, 10_000_000) for c in range(3)]
    first = [link.decide(d, s, c, b"gait") for d, s, c in keys]
    assert first == [again.decide(d, s, c, b"gait") for d, s, c in keys], "same inputs, same fates"
    assert first != [RadioLink(loss=0.5, latency_s=0.01, jitter_s=0.05, seed=8).decide(d, s, c, b"gait")
                     for d, s, c in keys], "another seed, other fates"
    up = [link.decide(UPLINK, s, 0).lost for s in range(0, 1_000_000_000, 10_000_000)]
    down = [link.decide(DOWNLINK, s, 0).lost for s in range(0, 1_000_000_000, 10_000_000)]
    assert up != down, "the directions draw independently"
    assert [link.decide(UPLINK, 0, c).lost for c in range(64)].count(True) not in (0, 64), "copies draw independently"
    assert link.decide(UPLINK, 0, 0, b"a") != link.decide(UPLINK, 0, 0, b"b") or \
        link.decide(UPLINK, 0, 1, b"a") != link.decide(UPLINK, 0, 1, b"b"), "the payload takes part"


def test_delays_lie_in_latency_plus_jitter():
    link = RadioLink(loss=0.0, latency_s=0.025, jitter_s=0.010, seed=1)
    delays = [link.decide(UPLINK, s, 0).delay_ns for s in range(2000)]
    assert all(25_000_000 <= d <= 35_000_000 for d in delays)
    assert max(delays) - min(delays) > 9_000_000, "the jitter spreads the delays over its range"
    assert not any(link.decide(UPLINK, s, 0).lost for s in range(2000))
    assert RadioLink(latency_s=0.04).decide(DOWNLINK, 123, 0).delay_ns == 40_000_000


def test_a_perfect_link_is_recognized():
    assert RadioLink().perfect
    assert not RadioLink(loss=0.01).perfect and not RadioLink(latency_s=0.001).perfect


@pytest.mark.parametrize("kwargs, field", [
    ({"loss": -0.1}, "loss"), ({"loss": 1.5}, "loss"), ({"loss": math.nan}, "loss"), ({"loss": True}, "loss"),
    ({"loss": "0.3"}, "loss"),
    ({"latency_s": -0.001}, "latency_s"), ({"latency_s": math.inf}, "latency_s"),
    ({"latency_s": LATENCY_MAX_S + 1}, "latency_s"), ({"jitter_s": math.nan}, "jitter_s"),
    ({"jitter_s": -1.0}, "jitter_s"), ({"seed": 1.5}, "seed"),
])
def test_bounds_are_validated_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        RadioLink(**kwargs)


def test_bad_direction_and_copy_are_refused():
    link = RadioLink(loss=0.2)
    with pytest.raises(ValueError, match="direction"):
        link.decide("sideways", 0, 0)
    with pytest.raises(ValueError, match="copy"):
        link.decide(UPLINK, 0, -1)
