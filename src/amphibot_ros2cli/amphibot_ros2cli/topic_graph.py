"""`ros2 topic list|type|find|info`: the verbs that only read the graph.

Also the lookups of a topic's name and type that echo, hz and pub share.
"""

from __future__ import annotations

import argparse
from typing import Any

from rclpy.exceptions import InvalidTopicNameException
from rclpy.expand_topic_name import expand_topic_name
from rclpy.node import Node

from amphibot_ros2cli import CliError
from amphibot_ros2cli.graph import GraphSnapshot, cli_node, is_hidden, settle
from amphibot_ros2cli.message_yaml import get_message


def expand_topic(node: Node, topic: str) -> str:
    """The fully qualified name of ``topic`` for ``node``; CliError if it is not a valid topic name."""
    try:
        return expand_topic_name(topic, node.get_name(), node.get_namespace())
    except (ValueError, InvalidTopicNameException) as e:
        raise CliError(f"Invalid topic name '{topic}': {e}") from None


def find_topic_type(node: Node, args: argparse.Namespace, topic: str) -> Any:
    """Wait until the topic has a publisher (or --spin-time passes) and import its single type."""
    graph = settle(node, args, until=lambda g: g.publisher_count(topic) > 0, quiet_s=0.0, by_node=False)
    types = graph.types_of_topic(topic)
    if not types:
        raise CliError("Could not determine the type for the passed topic")
    if len(types) > 1:
        raise CliError(f"Cannot subscribe to topic '{topic}', as it contains more than one type: [{', '.join(types)}]")
    return message_class(types[0])


def message_class(type_name: str) -> Any:
    """The installed message class of 'pkg/msg/Name'; CliError (ros2topic's line) if there is none."""
    try:
        return get_message(type_name)
    except ValueError:
        raise CliError("The passed message type is invalid") from None


def _require_topic(node: Node, args: argparse.Namespace, topic: str) -> tuple[GraphSnapshot, list[str]]:
    graph = settle(node, args, until=lambda g: bool(g.types_of_topic(topic)))
    types = graph.types_of_topic(topic)
    if not types:
        raise CliError(f"Unknown topic '{topic}'")
    return graph, types


def list_topics(args: argparse.Namespace) -> None:
    with cli_node(args) as node:
        graph = settle(node, args)
    topics = [t for t in sorted(graph.topics) if args.include_hidden_topics or not is_hidden(t.name)]
    if args.count_topics:
        print(len(topics))
    elif args.verbose:
        for title, noun, count_of in (
            ("Published", "publisher", lambda t: t.publishers),
            ("Subscribed", "subscriber", lambda t: t.subscriptions),
        ):
            print(f"{title} topics:")
            for t in topics:
                if count_of(t):
                    print(f" * {t.name} [{', '.join(t.types)}] {count_of(t)} {noun}{'s' if count_of(t) > 1 else ''}")
            print()
    else:
        for t in topics:
            print(f"{t.name} [{', '.join(t.types)}]" if args.show_types else t.name)


def show_type(args: argparse.Namespace) -> None:
    with cli_node(args) as node:
        _, types = _require_topic(node, args, expand_topic(node, args.topic_name))
    print(*types, sep="\n")


def find_topics(args: argparse.Namespace) -> None:
    wanted = args.topic_type if args.topic_type.count("/") == 2 else args.topic_type.replace("/", "/msg/", 1)
    with cli_node(args) as node:
        graph = settle(node, args)
    matches = [n for n, types in graph.topic_types(args.include_hidden_topics) if wanted in types]
    if args.count_topics:
        print(len(matches))
    elif matches:
        print(*matches, sep="\n")


def show_info(args: argparse.Namespace) -> None:
    with cli_node(args) as node:
        topic = expand_topic(node, args.topic_name)
        _, types = _require_topic(node, args, topic)
        line_end = "\n\n" if args.verbose else "\n"
        print(f"Type: {types[0] if len(types) == 1 else types}", end=line_end)
        print(f"Publisher count: {node.count_publishers(topic)}", end=line_end)
        if args.verbose:
            for info in node.get_publishers_info_by_topic(topic):
                print(info, end=line_end)
        print(f"Subscription count: {node.count_subscribers(topic)}", end=line_end)
        if args.verbose:
            for info in node.get_subscriptions_info_by_topic(topic):
                print(info, end=line_end)
