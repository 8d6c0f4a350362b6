"""`ros2 bag play`: publish a bag's messages again at their recorded pace.

Each message's bytes go out at its recorded time offset divided by --rate, with the
recorded QoS (rosbag2's adapt_offer_to_recorded_offers); --clock publishes /clock at a
fixed rate from the bag's time. The bag is read through bag_files.open_checked, which
reads every message once and refuses a damaged bag with one line before any node starts.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from amphibot_ros2cli import bag_signals
from amphibot_ros2cli.bag_files import open_checked
from amphibot_ros2cli.bag_qos import playback_policies, rclpy_qos

PLAYBACK_DEPTH = 1000
"""History depth of the playback publishers (rosbag2 uses 10; a Python subscriber may lag further)."""


def due_ns(stamp_ns: int, origin_ns: int, start_ns: int, rate: float) -> int:
    """The wall time (monotonic ns) at which a message recorded at ``stamp_ns`` goes out.

    A message recorded ``stamp_ns - origin_ns`` after the start of playback in the bag
    is due that long divided by ``rate`` after ``start_ns``.
    """
    return start_ns + round((stamp_ns - origin_ns) / rate)


def bag_time_ns(now_ns: int, origin_ns: int, start_ns: int, rate: float) -> int:
    """The bag's time at wall time ``now_ns`` (the inverse of :func:`due_ns`): what --clock publishes."""
    return origin_ns + round((now_ns - start_ns) * rate)


class Player:
    """Publishers for a bag's topics and the wall clock of one pass through it."""

    def __init__(self, node: Any, reader: Any, args: argparse.Namespace, stop: bag_signals.StopFlag) -> None:
        from amphibot_ros2cli.message_yaml import get_message

        self.node, self.reader, self.args, self.stop = node, reader, args, stop
        self.log = node.get_logger()
        self.publishers: dict[str, Any] = {}
        self.connections = []
        for conn in reader.connections:
            if args.topics and conn.topic not in args.topics:
                continue
            try:
                msg_class = get_message(conn.msgtype)
            except ValueError:
                self.log.warning(f"Ignoring topic '{conn.topic}' of unknown type '{conn.msgtype}'")
                continue
            policies, mixed = playback_policies(list(conn.ext.offered_qos_profiles))
            if mixed:
                self.log.warning(
                    f"Not all original publishers on topic {conn.topic} offered the same QoS profiles. Rosbag2 "
                    "cannot yet choose an adapted profile to offer for this mixed case. Falling back to the "
                    "rosbag2_storage default publisher offer.")
            if conn.topic not in self.publishers:
                self.publishers[conn.topic] = node.create_publisher(
                    msg_class, conn.topic, rclpy_qos(policies, depth=PLAYBACK_DEPTH))
            self.connections.append(conn)
        self.clock_pub = None
        if args.clock:
            from rclpy.qos import QoSProfile, ReliabilityPolicy
            from rosgraph_msgs.msg import Clock

            self._clock_msg = Clock()
            self.clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))

    def _publish_clock(self, bag_ns: int) -> None:
        self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = divmod(bag_ns, 1_000_000_000)
        self.clock_pub.publish(self._clock_msg)

    def play_once(self) -> int:
        """One pass through the bag in time order; returns the messages published."""
        rate = self.args.rate
        origin = self.reader.start_time + round(self.args.start_offset * 1e9)
        start = time.monotonic_ns()
        clock_period = round(1e9 / self.args.clock) if self.clock_pub is not None else 0
        next_clock = start
        published = 0
        if not self.connections:  # rosbags reads every topic for an empty selection
            return published
        for conn, stamp, raw in self.reader.messages(connections=self.connections, start=origin):
            due = due_ns(stamp, origin, start, rate)
            while True:
                now = time.monotonic_ns()
                if self.stop:
                    return published
                if clock_period and next_clock <= now:
                    self._publish_clock(bag_time_ns(now, origin, start, rate))
                    next_clock += clock_period
                    continue
                if now >= due:
                    break
                wake = min(due, next_clock) if clock_period else due
                time.sleep(min((wake - now) / 1e9, 0.1))
            self.publishers[conn.topic].publish(bytes(raw))
            published += 1
        return published


def main(args: argparse.Namespace) -> None:
    """`ros2 bag play BAG_PATH`: check the whole bag, then play it."""
    with open_checked(Path(args.bag_path), args.storage) as reader:
        _play_checked(reader, args)


def _play_checked(reader: Any, args: argparse.Namespace) -> None:
    """Play an open bag that passed bag_files' checks: the node starts only now."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import ReliabilityPolicy

    stop = bag_signals.StopFlag()
    bag_signals.init_rclpy()
    node = None
    try:
        node = rclpy.create_node("rosbag2_player", start_parameter_services=False)
        player = Player(node, reader, args, stop)
        log = node.get_logger()
        if args.rate != 1.0:
            log.info(f"Set rate to {args.rate:g}")
        log.info("Playback until timestamp: -1")
        while not stop:
            if args.delay > 0:
                log.info(f"Sleep {round(args.delay * 1e9)} ns")
                deadline = time.monotonic() + args.delay
                while not stop and time.monotonic() < deadline:
                    time.sleep(min(0.1, deadline - time.monotonic()))
            player.play_once()
            if not args.loop:
                break
        if args.wait_for_all_acked >= 0 and not stop:
            for topic, publisher in player.publishers.items():
                if publisher.qos_profile.reliability == ReliabilityPolicy.RELIABLE and not publisher.wait_for_all_acked(
                    Duration(nanoseconds=args.wait_for_all_acked * 1_000_000)
                ):
                    log.error(f"Timed out while waiting for all published messages to be acknowledged for topic {topic}")
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
