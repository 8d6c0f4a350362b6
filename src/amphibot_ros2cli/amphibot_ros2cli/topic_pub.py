"""`ros2 topic pub`: publish a message filled from YAML, once, N times or at a rate."""

from __future__ import annotations

import argparse
import time
from typing import Any

import rclpy
from rclpy.duration import Duration
from rclpy.qos import QoSReliabilityPolicy
from rclpy.task import Future

from amphibot_ros2cli import CliError
from amphibot_ros2cli.graph import cli_node
from amphibot_ros2cli.topic_graph import expand_topic, message_class
from amphibot_ros2cli.topic_qos import qos_from_args
from amphibot_ros2cli.values import fill_message

ACK_TIMEOUT_S = 2.0


def _wait_for_subscriptions(publisher: Any, wanted: int, max_wait_s: float | None) -> None:
    if publisher.get_subscription_count() >= wanted:
        return
    print(f"Waiting for at least {wanted} matching subscription(s)...")
    deadline = None if max_wait_s is None else time.monotonic() + max_wait_s
    while publisher.get_subscription_count() < wanted:
        if deadline is not None and time.monotonic() > deadline:
            raise CliError(
                f"Timed out waiting for subscribers: Expected {wanted} subscribers but only got "
                f"{publisher.get_subscription_count()} subscribers"
            )
        time.sleep(0.02)


def main(args: argparse.Namespace) -> None:
    if args.once and args.times:
        raise CliError("Cannot pass both -1 and -t <times>")
    times = 1 if args.once else args.times
    msg_class = message_class(args.message_type)
    msg = msg_class()
    stampers = fill_message(msg, args.values, stamps=True)
    wanted = args.wait_matching_subscriptions
    if wanted is None:
        wanted = 1 if times else 0
    qos = qos_from_args(args)
    with cli_node(args, node_name=args.node_name) as node:
        topic = expand_topic(node, args.topic_name)
        publisher = node.create_publisher(msg_class, topic, qos)
        _wait_for_subscriptions(publisher, wanted, args.max_wait_time_secs)
        print("publisher: beginning loop")
        count = 0
        done = Future()

        def publish() -> None:
            nonlocal count
            if done.done():
                return
            stamp = node.get_clock().now().to_msg()
            for stamper in stampers:
                stamper(stamp)
            count += 1
            if args.print and count % args.print == 0:
                print(f"publishing #{count}: {msg!r}\n")
            publisher.publish(msg)
            if times and count >= times:
                done.set_result(True)

        # The first message goes out at once, then one per period.
        publish()
        node.create_timer(1.0 / args.rate, publish)
        rclpy.spin_until_future_complete(node, done)
        time.sleep(args.keep_alive)
        if qos.reliability == QoSReliabilityPolicy.RELIABLE:
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
