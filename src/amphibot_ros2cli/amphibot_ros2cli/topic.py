"""`ros2 topic`: list, type, find, info, echo, hz, pub, with ros2topic's options and output.

This module is the verbs' argument table. The verbs: topic_graph.py (list, type, find,
info, and the topic lookups the others share), topic_echo.py, topic_hz.py,
topic_pub.py; topic_qos.py holds the --qos-* options and the profile they build.
"""

from __future__ import annotations

import argparse

from amphibot_ros2cli import topic_echo, topic_graph, topic_hz, topic_pub
from amphibot_ros2cli.graph import graph_verbs
from amphibot_ros2cli.topic_qos import add_qos_arguments

DEFAULT_TRUNCATE_LENGTH = 128
DEFAULT_WINDOW_SIZE = 10000
DEFAULT_MAX_WAIT_S = 5.0


def _unsigned_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError("value must be non-negative integer")
    return value


def _positive_int(text: str) -> int:
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError("value must be a positive integer")
    return value


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError("value must be positive")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the topic verbs."""
    verb = graph_verbs(parser)

    p = verb("list", "Output a list of available topics")
    p.add_argument("-t", "--show-types", action="store_true", help="Additionally show the topic type")
    p.add_argument("-c", "--count-topics", action="store_true", help="Only display the number of topics discovered")
    p.add_argument("--include-hidden-topics", "-a", "--all", action="store_true", help="Consider hidden topics as well")
    p.add_argument("-v", "--verbose", action="store_true", help="List full details about each topic")
    p.set_defaults(main=topic_graph.list_topics)

    p = verb("type", "Print a topic's type")
    p.add_argument("topic_name", help="Name of the ROS topic to get type (e.g. '/chatter')")
    p.set_defaults(main=topic_graph.show_type)

    p = verb("find", "Output a list of available topics of a given type")
    p.add_argument("topic_type", help="Name of the ROS topic type to filter for (e.g. 'std_msgs/msg/String')")
    p.add_argument("-c", "--count-topics", action="store_true", help="Only display the number of topics discovered")
    p.add_argument("--include-hidden-topics", "-a", "--all", action="store_true", help="Consider hidden topics as well")
    p.set_defaults(main=topic_graph.find_topics)

    p = verb("info", "Print information about a topic")
    p.add_argument("topic_name", help="Name of the ROS topic to get info (e.g. '/chatter')")
    p.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="Prints detailed information like the node name, node namespace, topic type, GUID and QoS Profile of the publishers and subscribers to this topic",
    )
    p.set_defaults(main=topic_graph.show_info)

    p = verb("echo", "Output messages from a topic")
    p.add_argument("topic_name", help="Name of the ROS topic to listen to (e.g. '/chatter')")
    p.add_argument("message_type", nargs="?", help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    add_qos_arguments(p, "subscribe", "sensor_data")
    p.add_argument(
        "--field", help="Echo a selected field of a message. Use '.' to select sub-fields (e.g. 'header.stamp')"
    )
    p.add_argument(
        "--full-length",
        "-f",
        action="store_true",
        help="Output all elements for arrays, bytes, and string with a length > '--truncate-length'",
    )
    p.add_argument(
        "--truncate-length",
        "-l",
        type=_unsigned_int,
        default=DEFAULT_TRUNCATE_LENGTH,
        help=f"The length to truncate arrays, bytes, and string to (default: {DEFAULT_TRUNCATE_LENGTH})",
    )
    p.add_argument("--no-arr", action="store_true", help="Don't print array fields of messages")
    p.add_argument("--no-str", action="store_true", help="Don't print string fields of messages")
    p.add_argument("--flow-style", action="store_true", help="Print collections in the flow style")
    p.add_argument("--once", action="store_true", help="Print the first message received and then exit.")
    p.add_argument("--timeout", metavar="N", type=_positive_float, help="Set a timeout in seconds for waiting")
    p.set_defaults(main=topic_echo.main)

    p = verb("hz", "Print the average receiving rate to screen")
    p.add_argument("topic_name", help="Name of the ROS topic to listen to (e.g. '/chatter')")
    p.add_argument(
        "--window",
        "-w",
        dest="window_size",
        type=_positive_int,
        default=DEFAULT_WINDOW_SIZE,
        metavar="WINDOW",
        help=f"window size, in # of messages, for calculating rate (default: {DEFAULT_WINDOW_SIZE})",
    )
    p.add_argument(
        "--wall-time",
        dest="use_wtime",
        action="store_true",
        help="calculates rate using wall time which can be helpful when clock is not published during simulation",
    )
    p.add_argument(
        "--duration", type=_positive_float, metavar="S", help="Exit after S seconds (not in ros2cli; for scripts)"
    )
    p.add_argument(
        "-n",
        "--num-reports",
        type=_positive_int,
        metavar="N",
        help="Exit after printing N reports (not in ros2cli; for scripts)",
    )
    add_qos_arguments(p, "subscribe", "sensor_data")
    p.set_defaults(main=topic_hz.main)

    p = verb("pub", "Publish a message to a topic")
    p.add_argument("topic_name", help="Name of the ROS topic to publish to (e.g. '/chatter')")
    p.add_argument("message_type", help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    p.add_argument(
        "values",
        nargs="?",
        default="{}",
        help="Values to fill the message with in YAML format (e.g. 'data: Hello World'), otherwise the message will be published with default values",
    )
    p.add_argument(
        "-r", "--rate", metavar="N", type=_positive_float, default=1.0, help="Publishing rate in Hz (default: 1)"
    )
    p.add_argument(
        "-p", "--print", metavar="N", type=int, default=1, help="Only print every N-th published message (default: 1)"
    )
    times = p.add_mutually_exclusive_group()
    times.add_argument("-1", "--once", action="store_true", help="Publish one message and exit")
    times.add_argument(
        "-t", "--times", type=_unsigned_int, default=0, help="Publish this number of times and then exit"
    )
    p.add_argument(
        "-w",
        "--wait-matching-subscriptions",
        type=_unsigned_int,
        help='Wait until finding the specified number of matching subscriptions. Defaults to 1 when using "-1"/"--once"/"--times", otherwise defaults to 0.',
    )
    p.add_argument(
        "--max-wait-time-secs",
        type=_positive_float,
        default=DEFAULT_MAX_WAIT_S,
        help=f"Longest wait for -w matching subscriptions, then fail (default: {DEFAULT_MAX_WAIT_S:g}; ros2cli waits forever)",
    )
    p.add_argument(
        "--keep-alive",
        metavar="N",
        type=_positive_float,
        default=0.1,
        help="Keep publishing node alive for N seconds after the last msg (default: 0.1)",
    )
    p.add_argument("-n", "--node-name", help="Name of the created publishing node")
    add_qos_arguments(p, "publish", "default")
    p.set_defaults(main=topic_pub.main)
