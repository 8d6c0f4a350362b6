"""`ros2 topic echo`: print a topic's messages (or one field of them) as YAML."""

from __future__ import annotations

import argparse
from typing import Any

import rclpy
from rclpy.task import Future

from amphibot_ros2cli import CliError
from amphibot_ros2cli.graph import cli_node
from amphibot_ros2cli.message_yaml import msg_to_yaml
from amphibot_ros2cli.topic_graph import expand_topic, find_topic_type, message_class
from amphibot_ros2cli.topic_qos import subscription_qos


class _Echo:
    """The echo subscription's callback: select --field, print YAML, stop after --once."""

    def __init__(self, args: argparse.Namespace, done: Future) -> None:
        self.args = args
        self.done = done
        self.field = [f for f in (args.field or "").split(".") if f]
        self.truncate_length = None if args.full_length else args.truncate_length

    def __call__(self, msg: Any) -> None:
        if self.done.done():
            return
        value = msg
        for name in self.field:
            try:
                value = getattr(value, name)
            except AttributeError as e:
                raise CliError(f"Invalid field '{'.'.join(self.field)}': {e}") from None
        if hasattr(value, "get_fields_and_field_types"):
            text = msg_to_yaml(
                value,
                truncate_length=self.truncate_length,
                no_arr=self.args.no_arr,
                no_str=self.args.no_str,
                flow_style=self.args.flow_style,
            )
            print(text, end="---\n")
        else:
            print(value, end="\n---\n")
        if self.args.once:
            self.done.set_result(True)


def main(args: argparse.Namespace) -> None:
    if args.field is not None and not [f for f in args.field.split(".") if f]:
        raise CliError(f"Invalid field value '{args.field}'")
    with cli_node(args) as node:
        topic = expand_topic(node, args.topic_name)
        if args.message_type is None:
            msg_class = find_topic_type(node, args, topic)
        else:
            msg_class = message_class(args.message_type)
        done = Future()
        node.create_subscription(msg_class, topic, _Echo(args, done), subscription_qos(node, topic, args))
        if args.timeout is not None:
            node.create_timer(args.timeout, lambda: done.done() or done.set_result(False))
        rclpy.spin_until_future_complete(node, done)
