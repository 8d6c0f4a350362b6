"""The CLI's DDS-free logic: graph settling (on a scripted fake graph and clock), hz statistics,
definition-line parsing of `interface show`, and the fast path that must not import rclpy."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from types import SimpleNamespace

import pytest

from amphibot_ros2cli.graph import (
    QUIET_S,
    UNKNOWN_NODE_NAME,
    absolute_node_name,
    is_hidden,
    settle,
    split_node_name,
)
from amphibot_ros2cli.interface import DefinitionLine
from amphibot_ros2cli.topic_hz import RateMonitor


class FakeClock:
    """Stands in for the time module in graph.py: sleep() advances monotonic()."""

    def __init__(self) -> None:
        self.now = 0.0

    def monotonic(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds


class FakeNode:
    """A graph cache that learns about remote entities at scripted times: [(t, node_name, topic)]."""

    def __init__(self, clock: FakeClock, arrivals: list[tuple[float, str, str]]) -> None:
        self.clock = clock
        self.arrivals = arrivals

    def _known(self) -> list[tuple[str, str]]:
        known = [(n, t) for when, n, t in self.arrivals if when <= self.clock.now]
        # "?a": an endpoint of node a before a's participant has told its node names.
        return [(n, t) for n, t in known if not (n[0] == "?" and (n[1:], t) in known)]

    def get_fully_qualified_name(self) -> str:
        return "/_ros2cli_1"

    def get_node_names_and_namespaces(self) -> list[tuple[str, str]]:
        return [("_ros2cli_1", "/")] + [(n, "/") for n, _ in self._known() if n[0] != "?"]

    def get_topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        return [(t, ["std_msgs/msg/String"]) for _, t in self._known()]

    def get_publishers_info_by_topic(self, topic: str) -> list[SimpleNamespace]:
        return [
            SimpleNamespace(node_name=UNKNOWN_NODE_NAME if n[0] == "?" else n) for n, t in self._known() if t == topic
        ]

    def get_subscriptions_info_by_topic(self, topic: str) -> list[SimpleNamespace]:
        return []

    def get_publisher_names_and_types_by_node(self, name: str, namespace: str) -> list[tuple[str, list[str]]]:
        return [(t, ["std_msgs/msg/String"]) for n, t in self._known() if n == name]

    def get_subscriber_names_and_types_by_node(self, name: str, namespace: str) -> list[tuple[str, list[str]]]:
        return []

    def get_service_names_and_types(self) -> list[tuple[str, list[str]]]:
        return []

    get_service_names_and_types_by_node = get_client_names_and_types_by_node = get_subscriber_names_and_types_by_node


@pytest.fixture
def clock(monkeypatch) -> FakeClock:
    fake = FakeClock()
    monkeypatch.setattr("amphibot_ros2cli.graph.time", fake)
    return fake


ARGS = argparse.Namespace(spin_time=5.0)


def test_listing_returns_once_quiet_after_the_last_change(clock):
    node = FakeNode(clock, [(0.8, "a", "/a"), (1.1, "b", "/b")])
    snap = settle(node, ARGS)
    assert snap.nodes == {"/a", "/b"}
    assert 1.1 + QUIET_S <= clock.now < 1.1 + QUIET_S + 0.2


def test_other_ros2_calls_neither_delay_nor_end_a_listing(clock):
    """Hidden nodes (other ros2 calls) come and go all the time: they must not count as discovery."""
    churn = [(0.05 + 0.2 * i, f"_ros2cli_{i}", f"/demo/chatter{i % 3}") for i in range(25)]
    node = FakeNode(clock, [(1.5, "a", "/a"), *churn])
    snap = settle(node, ARGS)
    assert "/a" in snap.nodes
    assert 1.5 + QUIET_S <= clock.now < 1.5 + QUIET_S + 0.2


def test_endpoints_of_a_node_not_yet_named_keep_the_wait_going(clock):
    # The topic is seen at 0.2 s, but its node is named only at 1.2 s.
    node = FakeNode(clock, [(0.2, "?a", "/a"), (1.2, "a", "/a")])
    snap = settle(node, ARGS, until=lambda g: bool(g.types_of_topic("/a")), quiet_s=0.0)
    assert "/a" in snap.nodes and 1.2 <= clock.now < 1.3
    # A subscriber (echo, hz) needs only the type: it does not wait for the node's name.
    clock.now = 0.0
    snap = settle(node, ARGS, until=lambda g: bool(g.types_of_topic("/a")), quiet_s=0.0, by_node=False)
    assert snap.types_of_topic("/a") and 0.2 <= clock.now < 0.3


def test_until_returns_as_soon_as_the_entity_appears(clock):
    node = FakeNode(clock, [(0.3, "a", "/a"), (0.7, "b", "/b")])
    snap = settle(node, ARGS, until=lambda g: g.publisher_count("/b") > 0, quiet_s=0.0)
    assert snap.types_of_topic("/b") == ["std_msgs/msg/String"]
    assert 0.7 <= clock.now < 0.8


def test_empty_graph_or_missing_entity_gives_up_at_spin_time(clock):
    assert settle(FakeNode(clock, []), argparse.Namespace(spin_time=2.0)).nodes == frozenset()
    assert 2.0 <= clock.now < 2.1
    clock.now = 0.0
    snap = settle(FakeNode(clock, [(0.2, "a", "/a")]), ARGS, until=lambda g: "/nope" in g.nodes)
    assert snap.nodes == {"/a"} and 5.0 <= clock.now < 5.1


def test_own_node_and_hidden_names():
    assert is_hidden("/demo/optimize/_action/status")
    assert is_hidden("/_ros2cli_12")
    assert not is_hidden("/demo/chatter")
    assert split_node_name("/ns/sub/talker") == ("/ns/sub", "talker")
    assert split_node_name("/talker") == ("/", "talker")
    assert absolute_node_name("talker") == "/talker"


def test_rate_monitor_reports_like_ros2_topic_hz():
    monitor = RateMonitor(window_size=10000)
    reports = []
    for i in range(1, 60):
        # 20 Hz with +-1 ms jitter, in integer nanoseconds
        monitor.add(i * 50_000_000 + (1_000_000 if i % 2 else -1_000_000))
        text = monitor.report()
        if text:
            reports.append(text)
    assert len(reports) == 2
    match = re.fullmatch(
        r"average rate: (\d+\.\d{3})\n\tmin: (\d\.\d{3})s max: (\d\.\d{3})s std dev: (\d\.\d{5})s window: (\d+)",
        reports[-1],
    )
    assert match, reports[-1]
    assert float(match[1]) == pytest.approx(20.0, rel=1e-3)
    assert (match[2], match[3], match[4]) == ("0.048", "0.052", "0.00200")


def test_rate_monitor_window_is_sliding():
    monitor = RateMonitor(window_size=5)
    for i in range(1, 100):
        monitor.add(i * 10_000_000)
    assert len(monitor.intervals) == 5


@pytest.mark.parametrize(
    ("text", "nested", "code"),
    [
        ("GaitParameters start    # start point", "amphibot_msgs/msg/GaitParameters", "GaitParameters start"),
        ("EvaluationRecord[] evaluations", "amphibot_msgs/msg/EvaluationRecord", "EvaluationRecord[] evaluations"),
        ("geometry_msgs/Point[<=3] p", "geometry_msgs/msg/Point", "geometry_msgs/Point[<=3] p"),
        ("builtin_interfaces/Time stamp", "builtin_interfaces/msg/Time", "builtin_interfaces/Time stamp"),
        ("Header header", "std_msgs/msg/Header", "Header header"),
        ("float64[3] xyz  # m", None, "float64[3] xyz"),
        ("string<=8 name", None, "string<=8 name"),
        ("uint8 SOURCE_CAMERA=0   # constant", None, "uint8 SOURCE_CAMERA=0"),
        ('string tag "a#b"  # default with a hash', None, 'string tag "a#b"'),
        ("---", None, "---"),
    ],
)
def test_definition_lines(text, nested, code):
    line = DefinitionLine(text, "amphibot_msgs")
    assert line.nested_type == nested
    assert line.without_comment == code
    assert not line.is_blank_or_comment


@pytest.mark.parametrize("text", ["", "# a comment", "   # indented comment"])
def test_blank_and_comment_lines(text):
    line = DefinitionLine(text, "amphibot_msgs")
    assert line.is_blank_or_comment and line.nested_type is None


def test_help_run_pkg_and_interface_do_not_import_rclpy():
    """`ros2 --help`, `ros2 run` and the index verbs stay fast: no rclpy (about 0.5 s) on their path."""
    code = (
        "import sys\n"
        "from amphibot_ros2cli import cli, run, pkg, interface\n"
        "cli.build_parser('interface'); cli.build_parser('run')\n"
        "sys.exit('rclpy' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_a_second_node_of_the_same_name_keeps_a_listing_waiting_and_is_counted(clock):
    """Regression (issue 23): with two graphs in one domain `ros2 topic list -t` gave 6, 12, then 17 topics on
    three calls and `ros2 node list` hid the duplicates: the quiet window watched the per-node view only,
    which a second node of the same name with the same endpoints does not change."""
    node = FakeNode(clock, [(0.3, "a", "/a"), (0.6, "a", "/a")])
    snap = settle(node, ARGS)
    assert 0.6 + QUIET_S <= clock.now < 0.6 + QUIET_S + 0.2
    assert snap.duplicates == ("/a",) and snap.publisher_count("/a") == 2
