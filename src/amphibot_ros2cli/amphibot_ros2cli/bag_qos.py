"""QoS of the bag verbs: rosbag2's rules for matching the recorded publishers, between rclpy and rosbags.

record subscribes reliable / transient-local only where every publisher offers it
(adapt_request_to_offers) and stores the publishers' profiles in the bag; play offers
the recorded profile where every recorded publisher agreed (adapt_offer_to_recorded_offers).
rclpy and rosbags are imported by the functions that convert to or from them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


def bag_qos(profile: Any) -> Any:
    """An rclpy QoSProfile (a publisher's, from the graph) as a rosbags Qos for the bag's metadata."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def span(duration: Any) -> Any:
        return QosTime(*divmod(duration.nanoseconds, 1_000_000_000))

    return Qos(
        history=QosHistory(int(profile.history)),
        depth=profile.depth,
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=span(profile.deadline),
        lifespan=span(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=span(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


@dataclass(frozen=True)
class Policies:
    """The QoS policies that decide whether endpoints match."""

    reliable: bool
    transient_local: bool


def subscription_policies(topic: str, offers: list[Policies]) -> tuple[Policies, list[str]]:
    """rosbag2's adapt_request_to_offers: reliable / transient-local only if every publisher offers it.

    Returns the policies and rosbag2's warnings for a mixed offer.
    """
    warnings = []
    reliable = sum(o.reliable for o in offers)
    transient = sum(o.transient_local for o in offers)
    if 0 < reliable < len(offers):
        warnings.append(f"Some, but not all, publishers on topic \"{topic}\" are offering "
                        "RMW_QOS_POLICY_RELIABILITY_RELIABLE. Falling back to RMW_QOS_POLICY_RELIABILITY_BEST_EFFORT "
                        "as it will connect to all publishers. Some messages from Reliable publishers could be dropped.")
    if 0 < transient < len(offers):
        warnings.append(f"Some, but not all, publishers on topic \"{topic}\" are offering "
                        "RMW_QOS_POLICY_DURABILITY_TRANSIENT_LOCAL. Falling back to RMW_QOS_POLICY_DURABILITY_VOLATILE "
                        "as it will connect to all publishers. Previously-published latched messages will not be "
                        "retrieved.")
    if not offers:
        return Policies(reliable=True, transient_local=False), warnings
    return Policies(reliable=reliable == len(offers), transient_local=transient == len(offers)), warnings


def playback_policies(offers: list[Any]) -> tuple[Policies, bool]:
    """rosbag2's adapt_offer_to_recorded_offers for rosbags Qos offers: (policies, mixed).

    The recorded profile if every publisher offered the same one (history and lifespan
    aside), else rosbag2's default offer (reliable, volatile) and mixed = True.
    """
    from rosbags.interfaces import QosDurability, QosReliability

    default = Policies(reliable=True, transient_local=False)
    if not offers:
        return default, False

    def key(q: Any) -> tuple:
        return q.reliability, q.durability, q.deadline, q.liveliness, q.liveliness_lease_duration

    if any(key(q) != key(offers[0]) for q in offers[1:]):
        return default, True
    first = offers[0]
    return Policies(reliable=first.reliability != QosReliability.BEST_EFFORT,
                    transient_local=first.durability == QosDurability.TRANSIENT_LOCAL), False


def rclpy_qos(policies: Policies, depth: int | None) -> Any:
    """An rclpy QoSProfile with ``policies``: keep-last ``depth``, or keep-all where ``depth`` is None."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if depth is None else HistoryPolicy.KEEP_LAST,
        depth=depth or 0,
        reliability=ReliabilityPolicy.RELIABLE if policies.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if policies.transient_local else DurabilityPolicy.VOLATILE,
    )


def policies_of(profile: Any) -> Policies:
    """The matching policies of an rclpy QoSProfile (a publisher's, from the graph)."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    return Policies(reliable=profile.reliability == ReliabilityPolicy.RELIABLE,
                    transient_local=profile.durability == DurabilityPolicy.TRANSIENT_LOCAL)
