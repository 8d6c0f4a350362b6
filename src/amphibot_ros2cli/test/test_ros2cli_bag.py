"""`ros2 bag` without DDS: info's layout (rosbag2_py's format_bag_meta_data), message definitions
and type hashes of the installed interfaces, QoS adaptation, topic selection, playback timing,
and a bag written by the recorder's code path and read back by rosbags."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from amphibot_ros2cli import CliError, bag_definitions, bag_files, bag_info, bag_play, bag_qos, bag_record, cli

METADATA = {
    "version": 9,
    "storage_identifier": "mcap",
    "relative_file_paths": ["run_0.mcap", "run_1.mcap"],
    "duration": {"nanoseconds": 12_500_000_001},
    "starting_time": {"nanoseconds_since_epoch": 1_700_000_000_000_000_123},
    "message_count": 17,
    "topics_with_message_count": [
        {"topic_metadata": {"name": "/sim/tick", "type": "amphibot_msgs/msg/SimTick", "serialization_format": "cdr"},
         "message_count": 10},
        {"topic_metadata": {"name": "/sim/reposition/_service_event", "type": "amphibot_msgs/srv/Reposition_Event",
                            "serialization_format": "cdr"}, "message_count": 2},
        {"topic_metadata": {"name": "/clock", "type": "rosgraph_msgs/msg/Clock", "serialization_format": "cdr"},
         "message_count": 5},
    ],
    "ros_distro": "jazzy",
}

# What rosbag2_py prints for METADATA in UTC (std::put_time's "%b %e %Y" pads the day with a space).
EXPECTED = """
Files:             run_0.mcap
                   run_1.mcap
Bag size:          1.5 KiB
Storage id:        mcap
ROS Distro:        jazzy
Duration:          12.500000001s
Start:             Nov 14 2023 22:13:20.000000123 (1700000000.000000123)
End:               Nov 14 2023 22:13:32.500000124 (1700000012.500000124)
Messages:          15
Topic information: Topic: /sim/tick | Type: amphibot_msgs/msg/SimTick | Count: 10 | Serialization Format: cdr
                   Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 5 | Serialization Format: cdr
Service:           1
Service information: Service: /sim/reposition | Type: amphibot_msgs/srv/Reposition | Event Count: 2 | Serialization Format: cdr
"""


@pytest.fixture
def utc(monkeypatch):
    monkeypatch.setenv("TZ", "UTC")
    time.tzset()
    yield
    monkeypatch.undo()
    time.tzset()


def test_info_layout_is_rosbag2s(utc):
    assert bag_info.format_bag_metadata(METADATA, 1536) == EXPECTED


def test_info_of_an_empty_bag(utc):
    empty = {**METADATA, "relative_file_paths": [], "topics_with_message_count": [], "message_count": 0,
             "ros_distro": ""}
    text = bag_info.format_bag_metadata(empty, 0)
    assert "\nFiles:             \nBag size:          0 B\n" in text
    assert "ROS Distro:        unknown\n" in text
    assert text.endswith("Messages:          0\nTopic information: \nService:           0\nService information: ")


@pytest.mark.parametrize(
    "size, text",
    [(0, "0 B"), (1023, "1023 B"), (1024, "1.0 KiB"), (1536, "1.5 KiB"), (5 * 1024**2 + 1, "5.0 MiB"),
     (3 * 1024**4, "3.0 TiB"), (2048 * 1024**4, "2048.0 TiB")],
)
def test_file_size(size, text):
    assert bag_info.format_file_size(size) == text


@pytest.mark.parametrize("ns, text", [(0, "0.000000000"), (1, "0.000000001"), (1_500_000_000, "1.500000000")])
def test_duration(ns, text):
    assert bag_info.format_duration(ns) == text


@pytest.mark.parametrize(
    "type_name, dependencies",
    [
        ("amphibot_msgs/msg/SimTick", ["builtin_interfaces/Time", "geometry_msgs/Point"]),
        ("sensor_msgs/msg/JointState", ["std_msgs/Header", "builtin_interfaces/Time"]),
        ("rcl_interfaces/msg/Log", ["builtin_interfaces/Time"]),
        ("std_msgs/msg/String", []),
    ],
)
def test_message_definition_is_rosbag2s_and_hashes_like_the_installed_type(type_name, dependencies):
    """The .msg files concatenated like rosbag2; rosbags' RIHS01 of that text is the installed type's hash."""
    encoding, text = bag_definitions.message_definition(type_name)
    assert encoding == "ros2msg"
    package, _, name = type_name.split("/")
    own = (Path(bag_definitions.get_package_share_directory(package)) / "msg" / f"{name}.msg").read_text()
    assert text.startswith(own)
    headers = [line[len("MSG: "):] for line in text.splitlines() if line.startswith("MSG: ")]
    assert headers == dependencies
    assert text.count("=" * 80 + "\nMSG: ") == len(dependencies)
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(text, type_name))
    expected = bag_definitions.installed_type_hash(type_name)
    assert expected and expected.startswith("RIHS01_")
    assert store.hash_rihs01(type_name) == expected


def test_types_without_definitions():
    assert bag_definitions.message_definition("no_such_pkg/msg/Nothing") == ("unknown", "")
    assert bag_definitions.message_definition("amphibot_msgs/action/Optimize_FeedbackMessage") == ("unknown", "")
    assert bag_definitions.installed_type_hash("no_such_pkg/msg/Nothing") is None
    assert bag_definitions.installed_type_hash("amphibot_msgs/action/Optimize_Goal").startswith("RIHS01_")


@pytest.mark.parametrize(
    "offers, expected, warnings",
    [
        ([], (True, False), 0),
        ([(True, True)], (True, True), 0),
        ([(True, True), (True, False)], (True, False), 1),
        ([(False, False), (True, False)], (False, False), 1),
        ([(False, True), (True, False)], (False, False), 2),
    ],
)
def test_subscription_qos_adapts_to_every_publisher(offers, expected, warnings):
    policies, notes = bag_qos.subscription_policies("/x", [bag_qos.Policies(*o) for o in offers])
    assert (policies.reliable, policies.transient_local) == expected
    assert len(notes) == warnings and all('on topic "/x"' in note for note in notes)


def _offer(reliability, durability):
    return bag_qos.bag_qos(QoSProfile(depth=1, reliability=reliability, durability=durability))


def test_recorded_qos_and_playback_offer():
    latched = _offer(ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)
    assert latched.reliability == QosReliability.RELIABLE and latched.durability == QosDurability.TRANSIENT_LOCAL
    assert bag_qos.playback_policies([latched, latched]) == (bag_qos.Policies(True, True), False)
    best_effort = _offer(ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
    assert bag_qos.playback_policies([best_effort]) == (bag_qos.Policies(False, False), False)
    assert bag_qos.playback_policies([latched, best_effort]) == (bag_qos.Policies(True, False), True)
    assert bag_qos.playback_policies([]) == (bag_qos.Policies(True, False), False)


def test_topic_selection():
    every = bag_record.TopicSelection(all_topics=True, exclude_topics=("/rosout",))
    assert every.wants("/sim/tick") and not every.wants("/rosout")
    assert not every.wants("/optimize/_action/status")
    assert bag_record.TopicSelection(all_topics=True, include_hidden=True).wants("/optimize/_action/status")
    listed = bag_record.TopicSelection(topics=("/sim/tick",))
    assert listed.wants("/sim/tick") and not listed.wants("/clock") and listed.complete_when_all_listed
    regex = bag_record.TopicSelection(regex="^/sim/", exclude_regex="led")
    assert regex.wants("/sim/tick") and not regex.wants("/sim/led") and not regex.wants("/clock")


@pytest.mark.serial
@pytest.mark.parametrize("rate", [0.5, 1.0, 4.0])
def test_playback_timing(rate):
    origin, start = 1_700_000_000_000_000_000, 5_000_000_000
    due = bag_play.due_ns(origin + 2_000_000_000, origin, start, rate)
    assert due == start + round(2e9 / rate)
    assert bag_play.bag_time_ns(due, origin, start, rate) == origin + 2_000_000_000


class FakeNode:
    """The graph of a recorder: topics with their publishers' endpoint info; subscriptions are recorded."""

    def __init__(self, publishers: dict[str, list[SimpleNamespace]]) -> None:
        self.publishers = publishers
        self.subscriptions: dict[str, tuple] = {}
        self.logged: list[str] = []

    def get_topic_names_and_types(self):
        return [(name, sorted({p.topic_type for p in pubs}) or ["std_msgs/msg/String"])
                for name, pubs in self.publishers.items()]

    def get_publishers_info_by_topic(self, name):
        return self.publishers[name]

    def create_subscription(self, msg_class, name, callback, qos, raw=False):
        assert raw
        self.subscriptions[name] = (msg_class, callback, qos)
        return object()

    def get_logger(self):
        return SimpleNamespace(**{level: self.logged.append for level in ("info", "warning", "error")})


def _endpoint(type_name, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE):
    return SimpleNamespace(topic_type=type_name, topic_type_hash="INVALID",
                           qos_profile=QoSProfile(depth=1, reliability=reliability, durability=durability))


def test_recorder_writes_a_bag_that_info_and_rosbags_read(tmp_path, capsys):
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    node = FakeNode({
        "/robot_description": [_endpoint("std_msgs/msg/String", durability=DurabilityPolicy.TRANSIENT_LOCAL)],
        "/clock": [_endpoint("rosgraph_msgs/msg/Clock", ReliabilityPolicy.BEST_EFFORT)],
        "/mixed": [_endpoint("std_msgs/msg/String"), _endpoint("rosgraph_msgs/msg/Clock")],
        "/no_publisher": [],
        "/_hidden": [_endpoint("std_msgs/msg/String")],
    })
    path = tmp_path / "bag"
    writer = bag_record._open_writer(path, "mcap", {"run": "test"})
    recorder = bag_record.Recorder(node, writer, bag_record.TopicSelection(all_topics=True))
    recorder.scan()
    assert sorted(node.subscriptions) == ["/clock", "/robot_description"]
    assert any("several types" in line for line in node.logged)
    qos = {name: s[2] for name, s in node.subscriptions.items()}
    assert qos["/robot_description"].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos["/clock"].reliability == ReliabilityPolicy.BEST_EFFORT
    clocks = [Clock() for _ in range(3)]
    for i, c in enumerate(clocks):
        c.clock.sec = i
        node.subscriptions["/clock"][1](serialize_message(c))
    node.subscriptions["/robot_description"][1](serialize_message(String(data="<mujoco/>")))
    bag_record._close_writer(writer)

    with Reader(path) as reader:
        types = {c.topic: c for c in reader.connections}
        assert types["/clock"].digest == bag_definitions.installed_type_hash("rosgraph_msgs/msg/Clock")
        assert types["/clock"].ext.offered_qos_profiles[0].reliability == QosReliability.BEST_EFFORT
        messages = list(reader.messages())
        stamps = [t for _, t, _ in messages]
        assert stamps == sorted(stamps) and len(set(stamps)) == 4  # strictly increasing: the reception order
        store = get_typestore(Stores.EMPTY)
        for c in reader.connections:
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        seconds = [store.deserialize_cdr(raw, c.msgtype).clock.sec for c, _, raw in messages if c.topic == "/clock"]
        assert seconds == [0, 1, 2]
    metadata = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["custom_data"] == {"run": "test"} and metadata["message_count"] == 4

    assert cli.main(["bag", "info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 3 | Serialization Format: cdr" in out
    assert "Topic: /robot_description | Type: std_msgs/msg/String | Count: 1 | Serialization Format: cdr" in out
    assert "Messages:          4\n" in out and "Storage id:        mcap\n" in out
    assert cli.main(["bag", "info", "-t", str(path)]) == 0
    assert capsys.readouterr().out.split() == ["/clock", "/robot_description"]


def test_info_errors(tmp_path, capsys):
    with pytest.raises(CliError, match=r"\[ERROR\] \[ros2bag\]: Could not find metadata in bag directory"):
        bag_files.read_metadata(tmp_path)
    with pytest.raises(CliError, match="does not exist"):
        bag_files.read_metadata(tmp_path / "missing")
    (tmp_path / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": METADATA}))
    with pytest.raises(CliError, match="not sqlite3"):
        bag_files.read_metadata(tmp_path, "sqlite3")
    assert cli.main(["bag", "record", "-o", str(tmp_path)]) == 1
    assert "Need to specify at least one option" in capsys.readouterr().err
    assert cli.main(["bag", "record", "-a", "-o", str(tmp_path)]) == 1
    assert f"Output folder '{tmp_path}' already exists." in capsys.readouterr().err


def test_bag_info_does_not_import_rclpy():
    code = (
        "import sys\n"
        "from amphibot_ros2cli import cli\n"
        "cli.build_parser('bag')\n"
        "sys.exit('rclpy' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
