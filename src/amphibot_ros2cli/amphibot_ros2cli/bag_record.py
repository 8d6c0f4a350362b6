"""`ros2 bag record`: a node that writes what it receives on the selected topics into a new bag.

A node named `rosbag2_recorder` subscribes to the requested topics (or, with -a, to
every non-hidden topic that has a publisher, re-scanning the graph every
--polling-interval ms) with the publishers' reliability and durability (latched topics
transient-local, so their last message is recorded too) and keep-all history, so that a
Python callback slower than a burst drops nothing. Each topic's connection stores its
type, RIHS01 hash, message definition (bag_definitions.py) and the publishers' QoS
profiles; each message its CDR bytes as they came off the wire (raw subscriptions). The
bag timestamp is the receive time, taken when the callback runs (rclpy's EventsExecutor
hands raw callbacks no message info), kept strictly increasing so that the bag order is
the order of reception. SIGINT or SIGTERM stops discovery, takes what is still queued
(until nothing came for DRAIN_IDLE_S, at most DRAIN_MAX_S, or a second signal) and
closes the bag.
"""

from __future__ import annotations

import argparse
import datetime
import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from amphibot_ros2cli import bag_signals
from amphibot_ros2cli.bag_definitions import installed_type_hash, message_definition
from amphibot_ros2cli.bag_files import error
from amphibot_ros2cli.bag_qos import Policies, bag_qos, policies_of, rclpy_qos, subscription_policies

WORKSPACE_DISTRO = "jazzy"
"""The ROS 2 distribution this workspace is built for (ros_ws/bootstrap.sh), recorded where ROS_DISTRO is unset."""
DRAIN_IDLE_S = 0.3
DRAIN_MAX_S = 2.0


def is_hidden(name: str) -> bool:
    """ROS 2's rule: a name is hidden if any of its tokens starts with '_' (graph.py's, which imports rclpy)."""
    return any(token.startswith("_") for token in name.split("/"))


@dataclass(frozen=True)
class TopicSelection:
    """Which discovered topics `ros2 bag record` takes (rosbag2's TopicFilter, for topics)."""

    topics: tuple[str, ...] = ()
    all_topics: bool = False
    regex: str = ""
    exclude_regex: str = ""
    exclude_topics: tuple[str, ...] = ()
    include_hidden: bool = False

    def wants(self, name: str) -> bool:
        if name in self.exclude_topics or (self.exclude_regex and re.search(self.exclude_regex, name)):
            return False
        if name in self.topics:
            return True
        if not (self.all_topics or self.regex):
            return False
        if is_hidden(name) and not self.include_hidden:
            return False
        return self.all_topics or bool(re.search(self.regex, name))

    @property
    def complete_when_all_listed(self) -> bool:
        """Only listed topics: discovery can stop once each has a subscription."""
        return bool(self.topics) and not (self.all_topics or self.regex)


class Recorder:
    """The recording node's state: one raw subscription and one bag connection per topic."""

    def __init__(self, node: Any, writer: Any, selection: TopicSelection) -> None:
        self.node = node
        self.writer = writer
        self.selection = selection
        self.log = node.get_logger()
        self.subscriptions: dict[str, Any] = {}
        self.policies: dict[str, Policies] = {}
        self.skipped: set[str] = set()
        self.warned: set[str] = set()
        self.received = 0
        self._last_ns = 0
        self.discovering = True

    def scan(self) -> None:
        """Subscribe to every wanted topic that has publishers and no subscription yet."""
        from amphibot_ros2cli.message_yaml import get_message

        for name, types in sorted(self.node.get_topic_names_and_types()):
            if name in self.subscriptions:
                self._warn_if_incompatible(name)
                continue
            if name in self.skipped or not self.selection.wants(name):
                continue
            publishers = self.node.get_publishers_info_by_topic(name)
            if not publishers:
                continue
            if len(types) != 1:
                self.log.warning(f"Topic '{name}' has several types associated. Only topics with one type are supported")
                self.skipped.add(name)
                continue
            type_name = types[0]
            try:
                msg_class = get_message(type_name)
            except ValueError:
                self.log.warning(f"Topic '{name}' has unknown type '{type_name}'. Only topics with known type are supported")
                self.skipped.add(name)
                continue
            self._subscribe(name, type_name, msg_class, publishers)
        if self.selection.complete_when_all_listed and all(t in self.subscriptions for t in self.selection.topics):
            self.log.info("All requested topics are subscribed. Stopping discovery...")
            self.discovering = False

    def _subscribe(self, name: str, type_name: str, msg_class: Any, publishers: list[Any]) -> None:
        encoding, definition = message_definition(type_name)
        hashes = {str(p.topic_type_hash) for p in publishers} - {"INVALID"}
        type_hash = next(iter(hashes)) if len(hashes) == 1 else installed_type_hash(type_name)
        if not type_hash:
            self.log.warning(f"Topic '{name}': no type description hash for '{type_name}'; not recorded")
            self.skipped.add(name)
            return
        if encoding == "unknown":
            self.log.error(f"Message type name '{type_name}' not understood by type definition search, "
                           "definition will be left empty in bag.")
        offered = [p.qos_profile for p in publishers]
        policies, warnings = subscription_policies(name, [policies_of(q) for q in offered])
        for text in warnings:
            self.log.warning(text)
        connection = self.writer.add_connection(
            name, type_name, msgdef=definition, rihs01=type_hash, serialization_format="cdr",
            offered_qos_profiles=[bag_qos(q) for q in offered],
        )
        self.subscriptions[name] = self.node.create_subscription(
            msg_class, name, self._writer_for(connection), rclpy_qos(policies, depth=None), raw=True
        )
        self.policies[name] = policies
        self.log.info(f"Subscribed to topic '{name}'")

    def _writer_for(self, connection: Any) -> Callable[[bytes], None]:
        def write(data: bytes) -> None:
            # Strictly increasing: the bag's time order is the order of reception, also per topic.
            self._last_ns = max(time.time_ns(), self._last_ns + 1)
            self.writer.write(connection, self._last_ns, data)
            self.received += 1

        return write

    def _warn_if_incompatible(self, name: str) -> None:
        if name in self.warned:
            return
        used = self.policies[name]
        for p in self.node.get_publishers_info_by_topic(name):
            offer = policies_of(p.qos_profile)
            if used.reliable and not offer.reliable:
                self.log.warning(
                    f"A new publisher for subscribed topic {name} was found offering "
                    "RMW_QOS_POLICY_RELIABILITY_BEST_EFFORT, but rosbag already subscribed requesting "
                    "RMW_QOS_POLICY_RELIABILITY_RELIABLE. Messages from this new publisher will not be recorded.")
            elif used.transient_local and not offer.transient_local:
                self.log.warning(
                    f"A new publisher for subscribed topic {name} was found offering "
                    "RMW_QOS_POLICY_DURABILITY_VOLATILE, but rosbag2 already subscribed requesting "
                    "RMW_QOS_POLICY_DURABILITY_TRANSIENT_LOCAL. Messages from this new publisher will not be recorded.")
            else:
                continue
            self.warned.add(name)
            return


def _open_writer(path: Path, storage: str, custom_data: dict[str, str]) -> Any:
    """A rosbags Writer of a new bag folder ``path``; close it with :func:`_close_writer`.

    :raises CliError: if ``path`` exists (a bag is never overwritten) or cannot be created.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

    try:
        writer = Writer(path, version=9, storage_plugin=StoragePlugin[storage.upper()])
        if storage == "mcap":
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for key, value in custom_data.items():
            writer.set_custom_data(key, value)
        writer.open()
    except WriterError as e:  # the folder appeared after main looked, or rosbags refused an option
        raise error(f"Output folder '{path}' already exists." if path.exists() else f"{path}: {e}") from None
    except OSError as e:
        raise error(f"Output folder '{path}' cannot be created: {e.strerror}") from None
    return writer


def recorded_distro() -> str:
    """The ROS distribution a recorded bag names: ROS_DISTRO where a ROS 2 is sourced, else the workspace's."""
    return os.environ.get("ROS_DISTRO") or WORKSPACE_DISTRO


def _with_distro(metadata: str) -> str:
    return re.sub(r"^(\s*ros_distro:) rosbags$", lambda m: f"{m.group(1)} {recorded_distro()}", metadata,
                  flags=re.MULTILINE)


def _close_writer(writer: Any) -> None:
    """Close the bag: the storage's summary, then metadata.yaml, both naming :func:`recorded_distro`.

    rosbags' Writer writes its own name as the distribution, into metadata.yaml and into
    the copy of the metadata inside the storage file; both texts pass through here.
    """
    storage_close = writer.storage.close
    writer.storage.close = lambda version, metadata: storage_close(version, _with_distro(metadata))
    writer.close()
    metadata = writer.metapath
    staged = metadata.with_suffix(".yaml.tmp")
    staged.write_text(_with_distro(metadata.read_text()))
    staged.replace(metadata)


def _custom_data(pairs: list[str] | None) -> dict[str, str]:
    data = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise error(f"--custom-data: expected KEY=VALUE, got '{pair}'")
        data[key] = value
    return data


def main(args: argparse.Namespace) -> None:
    """`ros2 bag record`: check the options and the output folder, then record until a signal."""
    topics = args.topics or args.topics_positional
    if not (args.all or args.all_topics or topics or args.regex):
        raise error("Need to specify at least one option out of --all, --all-topics, --topics or --regex")
    if args.exclude_regex and not (args.all or args.all_topics or args.regex):
        raise error("--exclude-regex argument requires either --all, --all-topics or --regex")
    if args.exclude_topics and not (args.all or args.all_topics or args.regex):
        raise error("--exclude-topics argument requires either --all, --all-topics or --regex")
    uri = Path(args.output or datetime.datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S"))
    if uri.exists():
        raise error(f"Output folder '{uri}' already exists.")
    custom_data = _custom_data(args.custom_data)

    import rclpy
    from rclpy.expand_topic_name import expand_topic_name
    from rclpy.experimental import EventsExecutor

    stop = bag_signals.StopFlag()
    bag_signals.init_rclpy()
    node = writer = None
    try:
        node = rclpy.create_node(args.node_name, start_parameter_services=False)
        expand = [expand_topic_name(t, node.get_name(), node.get_namespace()) for t in topics]
        selection = TopicSelection(
            topics=tuple(expand), all_topics=args.all or args.all_topics, regex=args.regex,
            exclude_regex=args.exclude_regex,
            exclude_topics=tuple(expand_topic_name(t, node.get_name(), node.get_namespace())
                                 for t in args.exclude_topics or []),
            include_hidden=args.include_hidden_topics,
        )
        writer = _open_writer(uri, args.storage, custom_data)
        recorder = Recorder(node, writer, selection)
        executor = EventsExecutor()
        executor.add_node(node)
        log = node.get_logger()
        log.info("Listening for topics...")
        recorder.scan()
        log.info("Recording...")
        next_scan = time.monotonic() + args.polling_interval / 1000.0
        while not stop:
            executor.spin_once(timeout_sec=0.05)
            if recorder.discovering and not args.no_discovery and time.monotonic() >= next_scan:
                recorder.scan()
                next_scan = time.monotonic() + args.polling_interval / 1000.0
        # Take what is queued already: a run stopped just before keeps its last messages.
        signals, started = stop.count, time.monotonic()
        idle_since, seen = started, recorder.received
        while stop.count == signals and time.monotonic() - idle_since < DRAIN_IDLE_S and time.monotonic() - started < DRAIN_MAX_S:
            executor.spin_once(timeout_sec=0.02)
            if recorder.received != seen:
                idle_since, seen = time.monotonic(), recorder.received
        executor.shutdown(timeout_sec=1.0)
        _close_writer(writer)
        writer = None
        log.info("Recording stopped")
    finally:
        if writer is not None:
            _close_writer(writer)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
