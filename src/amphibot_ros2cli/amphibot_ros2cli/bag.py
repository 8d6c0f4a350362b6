"""`ros2 bag`: record, play, info, with ros2bag's syntax and output, on rosbag2's directory format.

A bag is a folder with `metadata.yaml` (rosbag2 version 9) and one storage file, MCAP
by default (zstd-compressed chunks, like rosbag2's MCAP plugin) or sqlite3, written and
read by the pure-Python `rosbags` library. What is stored is what rosbag2 stores: per
topic its type, the CDR bytes of each message as they came off the wire (raw
subscriptions), the publishers' QoS profiles, the type's RIHS01 hash and its message
definition text assembled from the installed `.msg` files the way rosbag2's
LocalMessageDefinitionSource does, so that other tools (rosbag2 itself, rosbags,
MCAP viewers) can decode the bag without this workspace.

This module is the verbs' argument table; each verb is a module of its own, and
imports run one way, from the verbs down:

- bag_info.py, bag_record.py, bag_play.py: the verbs;
- bag_definitions.py: what a bag stores about a type (definition text, type hash);
- bag_qos.py: rosbag2's QoS rules, between rclpy and rosbags;
- bag_signals.py: how record and play stop (SIGINT, SIGTERM);
- bag_files.py: info and play read a bag only through it, which checks that it is
  what it claims (metadata, storage files, every message for play) and refuses it
  with one line before any node starts.

rclpy and rosbags are imported by the functions that use them: `ros2 bag info` reads
metadata.yaml and the ends of the storage files only.
"""

from __future__ import annotations

import argparse

from amphibot_ros2cli import bag_info, bag_play, bag_record
from amphibot_ros2cli.bag_files import STORAGES

DEFAULT_POLLING_MS = 100
DEFAULT_CLOCK_HZ = 40.0


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"Value {text} is less than or equal to zero.")
    return value


def _non_negative_float(text: str) -> float:
    value = float(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"Value {text} is less than zero.")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the bag verbs."""
    verbs = parser.add_subparsers(title="Commands", metavar="<verb>", required=True)

    def verb(name: str, summary: str) -> argparse.ArgumentParser:
        return verbs.add_parser(name, help=summary, description=summary)

    p = verb("info", "Print information about a bag to the screen")
    p.add_argument("bag_path", help="Bag to open")
    p.add_argument("-s", "--storage", choices=STORAGES, default="",
                   help="Storage implementation of bag. By default attempts to detect automatically")
    p.add_argument("-t", "--topic-name", action="store_true", help="Only display topic names.")
    p.set_defaults(main=bag_info.main)

    p = verb("record", "Record ROS data to a bag")
    p.add_argument("-o", "--output",
                   help="Destination of the bagfile to create, defaults to a timestamped folder in the current directory.")
    p.add_argument("-s", "--storage", choices=STORAGES, default="mcap",
                   help="Storage identifier to be used, defaults to '%(default)s'.")
    group = p.add_mutually_exclusive_group()
    group.add_argument("topics_positional", default=[], metavar="[Topic ...]", nargs="*",
                       help="Space-delimited list of topics to record. (deprecated)")
    group.add_argument("--topics", default=[], metavar="Topic", nargs="+", help="Space-delimited list of topics to record.")
    p.add_argument("-a", "--all", action="store_true",
                   help="Record all topics (Exclude hidden topic). Services are not recorded here.")
    p.add_argument("--all-topics", action="store_true", help="Record all topics (Exclude hidden topic).")
    p.add_argument("-e", "--regex", default="", help="Record only topics containing provided regular expression.")
    p.add_argument("--exclude-regex", default="", help="Exclude topics containing provided regular expression.")
    p.add_argument("--exclude-topics", metavar="Topic", nargs="+", help="Space-delimited list of topics not being recorded.")
    p.add_argument("--include-hidden-topics", action="store_true", help="Discover and record hidden topics as well.")
    p.add_argument("--no-discovery", action="store_true",
                   help="Disables topic auto discovery during recording: only topics present at startup will be recorded.")
    p.add_argument("-p", "--polling-interval", type=int, default=DEFAULT_POLLING_MS,
                   help="Time in ms to wait between querying available topics for recording.")
    p.add_argument("--node-name", default="rosbag2_recorder", help="Specify the recorder node name. Default is %(default)s.")
    p.add_argument("--custom-data", metavar="KEY=VALUE", nargs="*",
                   help="Space-delimited list of key=value pairs. Store the custom data in metadata.")
    p.set_defaults(main=bag_record.main)

    p = verb("play", "Play back ROS data from a bag")
    p.add_argument("bag_path", help="Bag to open")
    p.add_argument("-s", "--storage", choices=STORAGES, default="",
                   help="Storage implementation of bag. By default attempts to detect automatically")
    p.add_argument("-r", "--rate", type=_positive_float, default=1.0,
                   help="rate at which to play back messages. Valid range > 0.0.")
    p.add_argument("--topics", default=[], metavar="topic", nargs="+", help="Space-delimited list of topics to play.")
    p.add_argument("-l", "--loop", action="store_true",
                   help="enables loop playback when playing a bagfile: it starts back at the beginning on reaching the end and plays indefinitely.")
    p.add_argument("--clock", type=_positive_float, nargs="?", const=DEFAULT_CLOCK_HZ, default=0.0,
                   help="Publish to /clock at a specific frequency in Hz, to act as a ROS Time Source. "
                        "Value must be positive. Defaults to not publishing.")
    p.add_argument("-d", "--delay", type=_non_negative_float, default=0.0,
                   help="Sleep duration before play (each loop), in seconds. Negative durations invalid.")
    p.add_argument("--start-offset", type=_non_negative_float, default=0.0,
                   help="Start the playback player this many seconds into the bag file.")
    p.add_argument("--wait-for-all-acked", type=int, default=-1, metavar="TIMEOUT_MS",
                   help="Wait until all published messages are acknowledged by all subscribers or until the "
                        "timeout elapses in millisecond before play is terminated.")
    p.set_defaults(main=bag_play.main)
