"""`ros2 bag`: record, play, info, with ros2bag's syntax and output, on rosbag2's directory format.

A bag is a folder with `metadata.yaml` (rosbag2 version 9) and one storage file, MCAP
by default (zstd-compressed chunks, like rosbag2's MCAP plugin) or sqlite3, written and
read by the pure-Python `rosbags` library. What is stored is what rosbag2 stores: per
topic its type, the CDR bytes of each message as they came off the wire (raw
subscriptions), the publishers' QoS profiles, the type's RIHS01 hash and its message
definition text assembled from the installed `.msg` files the way rosbag2's
LocalMessageDefinitionSource does, so that other tools (rosbag2 itself, rosbags,
MCAP viewers) can decode the bag without this workspace.

Record: a node named `rosbag2_recorder` subscribes to the requested topics (or, with
-a, to every non-hidden topic that has a publisher, re-scanning the graph every
--polling-interval ms) with the publishers' reliability and durability (latched
topics transient-local, so their last message is recorded too) and keep-all history,
so that a Python callback slower than a burst drops nothing. The bag timestamp is the
receive time, taken when the callback runs (rclpy's EventsExecutor hands raw
callbacks no message info), kept strictly increasing so that the bag order is the
order of reception. SIGINT or SIGTERM stops discovery, takes what is still queued
(until nothing came for DRAIN_IDLE_S, at most DRAIN_MAX_S, or a second signal) and
closes the bag.

Play: publishes each message's bytes at its recorded time offset divided by --rate,
with the recorded QoS (rosbag2's adapt_offer_to_recorded_offers); --clock publishes
/clock at a fixed rate from the bag's time.

info and play read a bag only through bag_files.py, which checks that it is what it
claims (metadata, storage files, every message for play) and refuses it with one line
before any node starts. rclpy and rosbags are imported by the verbs that use them:
`ros2 bag info` reads metadata.yaml and the ends of the storage files only.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from amphibot_ros2cli.bag_files import STORAGES, error, open_checked, read_metadata

DEFAULT_POLLING_MS = 100
WORKSPACE_DISTRO = "jazzy"
"""The ROS 2 distribution this workspace is built for (ros_ws/bootstrap.sh), recorded where ROS_DISTRO is unset."""
DEFAULT_CLOCK_HZ = 40.0
PLAYBACK_DEPTH = 1000
"""History depth of the playback publishers (rosbag2 uses 10; a Python subscriber may lag further)."""
DRAIN_IDLE_S = 0.3
DRAIN_MAX_S = 2.0
INDENT = 19
"""The column of the values of `ros2 bag info` (the longest label, "Topic information:", plus one)."""
DELIMITER = "=" * 80 + "\n"
SERVICE_EVENT_SUFFIX = "/_service_event"
MAX_DEFINITION_DEPTH = 50
PRIMITIVE_TYPES = frozenset(
    ("bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
     "int64", "uint64", "string")
)
# rosbag2_cpp/message_definitions/local_message_definition_source.cpp, as Python regexes.
PACKAGE_TYPENAME_RE = re.compile(r"^([a-zA-Z0-9_]+)/(?:msg/|srv/)?([a-zA-Z0-9_]+)$")
MSG_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
IDL_FIELD_TYPE_RE = re.compile(r"(?:^|\n)#include\s+(?:\"|<)([a-zA-Z0-9_/]+)\.idl(?:\"|>)")


# --- info ---------------------------------------------------------------------------


def format_duration(ns: int) -> str:
    """Seconds with nine decimals: 1500000000 -> '1.500000000'."""
    seconds, fraction = divmod(ns, 1_000_000_000)
    return f"{seconds}.{fraction:09d}"


def format_time_point(ns: int) -> str:
    """rosbag2's time point: local date and time with nanoseconds, then seconds since the epoch."""
    seconds, fraction = divmod(ns, 1_000_000_000)
    local = time.localtime(seconds)
    return f"{time.strftime('%b %e %Y', local)} {time.strftime('%H:%M:%S', local)}.{fraction:09d} ({format_duration(ns)})"


def format_file_size(size: int) -> str:
    """Bytes in binary units, one decimal above 1 KiB: 512 -> '512 B', 1536 -> '1.5 KiB'."""
    value, index = float(size), 0
    units = ("B", "KiB", "MiB", "GiB", "TiB")
    while value >= 1024 and index < len(units) - 1:
        value /= 1024
        index += 1
    return f"{value:.{0 if index == 0 else 1}f} {units[index]}"


def is_service_event_topic(name: str, type_name: str) -> bool:
    """Service introspection topics ('/srv_name/_service_event' of 'pkg/srv/Name_Event')."""
    return (
        len(name) > len(SERVICE_EVENT_SUFFIX)
        and name.endswith(SERVICE_EVENT_SUFFIX)
        and "/srv/" in type_name
        and type_name.endswith("_Event")
    )


def format_bag_metadata(info: dict[str, Any], bag_size: int) -> str:
    """The text `ros2 bag info` prints, as rosbag2_py's format_bag_meta_data writes it.

    ``info`` is the `rosbag2_bagfile_information` mapping of metadata.yaml, ``bag_size``
    the bytes of the bag's folder.
    """
    start = info["starting_time"]["nanoseconds_since_epoch"]
    duration = info["duration"]["nanoseconds"]
    topics = info.get("topics_with_message_count") or []
    services = [t for t in topics if is_service_event_topic(t["topic_metadata"]["name"], t["topic_metadata"]["type"])]
    plain = [t for t in topics if t not in services]
    pad = " " * INDENT

    def listed(lines: list[str], indent: str) -> str:
        return (lines[0] + "\n" + "".join(f"{indent}{line}\n" for line in lines[1:])) if lines else "\n"

    topic_lines = [
        f"Topic: {m['name']} | Type: {m['type']} | Count: {t['message_count']} | "
        f"Serialization Format: {m['serialization_format']}"
        for t in plain
        for m in [t["topic_metadata"]]
    ]
    service_lines = [
        f"Service: {m['name'][: -len(SERVICE_EVENT_SUFFIX)]} | Type: {m['type'][: -len('_Event')]} | "
        f"Event Count: {t['message_count']} | Serialization Format: {m['serialization_format']}"
        for t in services
        for m in [t["topic_metadata"]]
    ]
    files = [str(p) for p in info.get("relative_file_paths") or []]
    text = (
        "\n"
        f"Files:             {listed(files, pad)}"
        f"Bag size:          {format_file_size(bag_size)}\n"
        f"Storage id:        {info.get('storage_identifier', '')}\n"
        f"ROS Distro:        {info.get('ros_distro') or 'unknown'}\n"
        f"Duration:          {format_duration(duration)}s\n"
        f"Start:             {format_time_point(start)}\n"
        f"End:               {format_time_point(start + duration)}\n"
        f"Messages:          {info['message_count'] - sum(t['message_count'] for t in services)}\n"
        f"Topic information: {listed(topic_lines, pad)}"
        f"Service:           {len(services)}\n"
        "Service information: "
    )
    if service_lines:
        text += listed(service_lines, pad + "  ")
    return text


def directory_size(bag: Path) -> int:
    """Bytes of the files directly in the bag folder (rcutils_calculate_directory_size)."""
    return sum(p.stat().st_size for p in bag.iterdir() if p.is_file())


def _info(args: argparse.Namespace) -> None:
    bag = Path(args.bag_path)
    info = read_metadata(bag, args.storage)
    if args.topic_name:
        for t in info.get("topics_with_message_count") or []:
            m = t["topic_metadata"]
            if not is_service_event_topic(m["name"], m["type"]):
                print(m["name"])
        return
    print(format_bag_metadata(info, directory_size(bag)))


# --- what a bag stores about a type -------------------------------------------------


class DefinitionNotFound(Exception):
    """No installed definition file for a type."""


def _definition_file(type_name: str, suffix: str) -> tuple[str, str]:
    """(text, package) of the installed .msg/.idl of 'pkg/Name' or 'pkg/msg/Name'."""
    match = PACKAGE_TYPENAME_RE.match(type_name)
    if match is None:
        raise ValueError(type_name)
    package, name = match.groups()
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise DefinitionNotFound(type_name) from None
    path = share / "msg" / f"{name}{suffix}"
    if not path.is_file():
        raise DefinitionNotFound(type_name)
    return path.read_text(), package


def _dependencies(text: str, package: str, idl: bool) -> list[str]:
    if idl:
        found = {m.group(1) for m in IDL_FIELD_TYPE_RE.finditer(text)}
    else:
        found = {
            t if "/" in t else f"{package}/{t}"
            for t in (m.group(1) for m in MSG_FIELD_TYPE_RE.finditer(text))
            if t not in PRIMITIVE_TYPES
        }
    return sorted(found)  # rosbag2 keeps them in a std::set


def message_definition(type_name: str) -> tuple[str, str]:
    """(encoding, text) of a message type as rosbag2 stores it in a bag.

    The .msg text of the type, then that of every type it uses (depth first, each once,
    dependencies of a file in sorted order) behind a line of 80 '=' and 'MSG: pkg/Name';
    where a .msg is missing, the same from the .idl files ('ros2idl'); ('unknown', '')
    when neither is installed or the name is not 'pkg/msg/Name'.
    """

    def assemble(suffix: str) -> str:
        seen: set[str] = set()
        kind = "IDL" if suffix == ".idl" else "MSG"

        def append(name: str, depth: int) -> str:
            if depth <= 0:
                raise ValueError(f"Reached max recursion depth resolving definition of {type_name}")
            text, package = _definition_file(name, suffix)
            for dep in _dependencies(text, package, idl=suffix == ".idl"):
                if dep not in seen:
                    seen.add(dep)
                    text += "\n" + DELIMITER + f"{kind}: {dep}\n" + append(dep, depth - 1)
            return text

        head = DELIMITER + f"IDL: {type_name}\n" if suffix == ".idl" else ""
        return head + append(type_name, MAX_DEFINITION_DEPTH)

    try:
        try:
            return "ros2msg", assemble(".msg")
        except DefinitionNotFound:
            return "ros2idl", assemble(".idl")
    except (DefinitionNotFound, ValueError):
        return "unknown", ""


def installed_type_hash(type_name: str) -> str | None:
    """The RIHS01 hash of an installed interface type from its type description (share/<pkg>/<kind>/<Name>.json).

    Types generated from a service or action ('pkg/action/Name_Feedback') are looked up in
    the interface's own file.
    """
    parts = type_name.split("/")
    if len(parts) != 3:
        return None
    package, kind, name = parts
    try:
        folder = Path(get_package_share_directory(package)) / kind
    except PackageNotFoundError:
        return None
    for stem in dict.fromkeys((name, name.split("_")[0])):
        path = folder / f"{stem}.json"
        if path.is_file():
            for entry in json.loads(path.read_text()).get("type_hashes", []):
                if entry.get("type_name") == type_name:
                    return entry.get("hash_string")
    return None


# --- QoS ----------------------------------------------------------------------------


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


def _rclpy_qos(policies: Policies, depth: int | None) -> Any:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if depth is None else HistoryPolicy.KEEP_LAST,
        depth=depth or 0,
        reliability=ReliabilityPolicy.RELIABLE if policies.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if policies.transient_local else DurabilityPolicy.VOLATILE,
    )


def _policies_of(profile: Any) -> Policies:
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    return Policies(reliable=profile.reliability == ReliabilityPolicy.RELIABLE,
                    transient_local=profile.durability == DurabilityPolicy.TRANSIENT_LOCAL)


# --- signals ------------------------------------------------------------------------


class StopFlag:
    """SIGINT/SIGTERM set a flag that the loops poll: nothing is interrupted halfway through a write."""

    def __init__(self) -> None:
        self.count = 0
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._on_signal)

    def _on_signal(self, _signum: int, _frame: Any) -> None:
        self.count += 1

    def __bool__(self) -> bool:
        return self.count > 0


def _init_rclpy() -> None:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    # --disable-external-lib-logs: no log file per call; the signals are StopFlag's.
    rclpy.init(args=["--ros-args", "--disable-external-lib-logs"], signal_handler_options=SignalHandlerOptions.NO)


# --- record -------------------------------------------------------------------------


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
        policies, warnings = subscription_policies(name, [_policies_of(q) for q in offered])
        for text in warnings:
            self.log.warning(text)
        connection = self.writer.add_connection(
            name, type_name, msgdef=definition, rihs01=type_hash, serialization_format="cdr",
            offered_qos_profiles=[bag_qos(q) for q in offered],
        )
        self.subscriptions[name] = self.node.create_subscription(
            msg_class, name, self._writer_for(connection), _rclpy_qos(policies, depth=None), raw=True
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
            offer = _policies_of(p.qos_profile)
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
    except WriterError as e:  # the folder appeared after _record looked, or rosbags refused an option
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


def _record(args: argparse.Namespace) -> None:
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

    stop = StopFlag()
    _init_rclpy()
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


# --- play ---------------------------------------------------------------------------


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

    def __init__(self, node: Any, reader: Any, args: argparse.Namespace, stop: StopFlag) -> None:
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
                    msg_class, conn.topic, _rclpy_qos(policies, depth=PLAYBACK_DEPTH))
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


def _play(args: argparse.Namespace) -> None:
    with open_checked(Path(args.bag_path), args.storage) as reader:
        _play_checked(reader, args)


def _play_checked(reader: Any, args: argparse.Namespace) -> None:
    """Play an open bag that passed bag_files' checks: the node starts only now."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import ReliabilityPolicy

    stop = StopFlag()
    _init_rclpy()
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


# --- arguments ----------------------------------------------------------------------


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
    p.set_defaults(main=_info)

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
    p.set_defaults(main=_record)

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
    p.set_defaults(main=_play)
