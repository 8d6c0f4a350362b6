"""`ros2 topic hz`: the receiving rate of a topic, with ros2topic's statistics and report."""

from __future__ import annotations

import argparse
import math
from collections import deque
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.task import Future

from amphibot_ros2cli.graph import cli_node
from amphibot_ros2cli.topic_graph import expand_topic, find_topic_type
from amphibot_ros2cli.topic_qos import subscription_qos


class RateMonitor:
    """ros2topic's hz statistics: intervals between receptions over a sliding window.

    Times are integer nanoseconds; a report is due once the newest message is at least
    one second newer than the one of the previous report.
    """

    def __init__(self, window_size: int) -> None:
        self.intervals: deque[int] = deque(maxlen=window_size)
        self.first_ns = -1
        self.last_ns = 0
        self.reported_ns = 0

    def add(self, now_ns: int) -> None:
        """Record one reception at time now_ns (0 = no time yet, ignored; going back resets)."""
        if now_ns == 0:
            if self.intervals:
                print("time has reset, resetting counters")
                self.intervals.clear()
            return
        if self.first_ns < 0 or self.first_ns > now_ns:
            self.first_ns = self.last_ns = now_ns
            self.intervals.clear()
            return
        self.intervals.append(now_ns - self.last_ns)
        self.last_ns = now_ns

    def report(self) -> str | None:
        """The report text if one is due, in ros2topic's format, else None."""
        if not self.intervals:
            return None
        if self.reported_ns == 0:
            self.reported_ns = self.last_ns
            return None
        if self.last_ns < self.reported_ns + 1_000_000_000:
            return None
        self.reported_ns = self.last_ns
        n = len(self.intervals)
        mean = sum(self.intervals) / n
        rate = 1.0 / mean if mean > 0.0 else 0.0
        std_dev = math.sqrt(sum((x - mean) ** 2 for x in self.intervals) / n)
        return (
            f"average rate: {rate * 1e9:.3f}\n\tmin: {min(self.intervals) * 1e-9:.3f}s "
            f"max: {max(self.intervals) * 1e-9:.3f}s std dev: {std_dev * 1e-9:.5f}s window: {n}"
        )


def main(args: argparse.Namespace) -> None:
    with cli_node(args) as node:
        topic = expand_topic(node, args.topic_name)
        msg_class = find_topic_type(node, args, topic)
        monitor = RateMonitor(args.window_size)
        clock = Clock(clock_type=ClockType.SYSTEM_TIME) if args.use_wtime else node.get_clock()
        done = Future()
        reports = 0

        def on_message(_msg: Any) -> None:
            nonlocal reports
            monitor.add(clock.now().nanoseconds)
            text = monitor.report()
            if text is not None:
                print(text)
                reports += 1
                if args.num_reports is not None and reports >= args.num_reports and not done.done():
                    done.set_result(True)

        # raw: the statistics need only the arrival, not the deserialized message.
        node.create_subscription(msg_class, topic, on_message, subscription_qos(node, topic, args), raw=True)
        if args.duration is not None:
            node.create_timer(args.duration, lambda: done.done() or done.set_result(True))
        rclpy.spin_until_future_complete(node, done)
