"""The --qos-* options of `ros2 topic echo|hz|pub` and the QoSProfile they build, as ros2topic builds it."""

from __future__ import annotations

import argparse
import copy

from rclpy.node import Node
from rclpy.qos import (
    QoSDurabilityPolicy,
    QoSHistoryPolicy,
    QoSPresetProfiles,
    QoSProfile,
    QoSReliabilityPolicy,
)


def add_qos_arguments(parser: argparse.ArgumentParser, verb: str, default_profile: str) -> None:
    parser.add_argument(
        "--qos-profile",
        choices=QoSPresetProfiles.short_keys(),
        default=default_profile,
        help=f"Quality of service preset profile to {verb} with (default: {default_profile})",
    )
    parser.add_argument(
        "--qos-depth",
        metavar="N",
        type=int,
        help=f"Queue size setting to {verb} with (overrides depth of --qos-profile option)",
    )
    parser.add_argument(
        "--qos-history",
        choices=QoSHistoryPolicy.short_keys(),
        help=f"History of samples setting to {verb} with (overrides history value of --qos-profile option)",
    )
    parser.add_argument(
        "--qos-reliability",
        choices=QoSReliabilityPolicy.short_keys(),
        help=f"Quality of service reliability setting to {verb} with (overrides reliability value of --qos-profile option)",
    )
    parser.add_argument(
        "--qos-durability",
        choices=QoSDurabilityPolicy.short_keys(),
        help=f"Quality of service durability setting to {verb} with (overrides durability value of --qos-profile option)",
    )


def _explicit_qos(args: argparse.Namespace) -> bool:
    return any(v is not None for v in (args.qos_depth, args.qos_history, args.qos_reliability, args.qos_durability))


def qos_from_args(args: argparse.Namespace) -> QoSProfile:
    """The preset --qos-profile with the --qos-* overrides applied (as ros2topic builds it)."""
    # A copy: the presets are shared module-level objects.
    profile = copy.copy(QoSPresetProfiles.get_from_short_key(args.qos_profile))
    if args.qos_history:
        profile.history = QoSHistoryPolicy.get_from_short_key(args.qos_history)
    if args.qos_reliability:
        profile.reliability = QoSReliabilityPolicy.get_from_short_key(args.qos_reliability)
    if args.qos_durability:
        profile.durability = QoSDurabilityPolicy.get_from_short_key(args.qos_durability)
    if args.qos_depth is not None and args.qos_depth >= 0:
        profile.depth = args.qos_depth
    elif profile.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL and profile.depth == 0:
        profile.depth = 1
    return profile


def subscription_qos(node: Node, topic: str, args: argparse.Namespace) -> QoSProfile:
    """ros2topic's choice for echo/hz: explicit --qos-* options, else the preset adapted to the publishers.

    Reliable only if every publisher is reliable, transient-local only if every one is,
    so that the subscription matches all of them.
    """
    profile = qos_from_args(args)
    if _explicit_qos(args):
        return profile
    publishers = node.get_publishers_info_by_topic(topic)
    if not publishers:
        return profile
    reliable = sum(p.qos_profile.reliability == QoSReliabilityPolicy.RELIABLE for p in publishers)
    transient = sum(p.qos_profile.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
    if 0 < reliable < len(publishers):
        print(
            "Some, but not all, publishers are offering QoSReliabilityPolicy.RELIABLE. Falling back to "
            "QoSReliabilityPolicy.BEST_EFFORT as it will connect to all publishers"
        )
    if 0 < transient < len(publishers):
        print(
            "Some, but not all, publishers are offering QoSDurabilityPolicy.TRANSIENT_LOCAL. Falling back to "
            "QoSDurabilityPolicy.VOLATILE as it will connect to all publishers"
        )
    profile.reliability = (
        QoSReliabilityPolicy.RELIABLE if reliable == len(publishers) else QoSReliabilityPolicy.BEST_EFFORT
    )
    profile.durability = (
        QoSDurabilityPolicy.TRANSIENT_LOCAL if transient == len(publishers) else QoSDurabilityPolicy.VOLATILE
    )
    return profile
