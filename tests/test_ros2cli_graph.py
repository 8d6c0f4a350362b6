"""Every graph verb of the `ros2` CLI against a real node in another process (tests/ros2cli_demo_node.py).

Each CLI call is a fresh process that has to discover the graph (0.5-3 s here), so the
calls are all started when the module starts, at most WORKERS at a time, and each test
checks the output of its own calls (`topic hz` runs alone, after them). Calls that depend on each other (param set, then
get) run in order within one job. Own ROS_DOMAIN_ID, localhost-only discovery.
Skipped where a system ros2cli is installed: amphibot_ros2cli is not built there.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from concurrent.futures import Future, ThreadPoolExecutor

import pytest
import yaml
from ros2cli_check import SKIP_REASON, is_ours

from graph_util import PYTHON, REPO, private_domain_env, processes

# Linux-safe ids are 0-101 and 215-232 (others can collide with ephemeral ports); the session's
# conftest takes 1-101, so this module takes 215-232.
DOMAIN_ID = 215 + os.getpid() % 18
ENV = {**os.environ, "ROS_DOMAIN_ID": str(DOMAIN_ID), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
WORKERS = 6
DEMO = "/ros2cli_demo"

pytestmark = [pytest.mark.graph, pytest.mark.skipif(not is_ours(ENV), reason=SKIP_REASON)]


class Call:
    """One finished `ros2` call: its output, exit status and wall time."""

    def __init__(self, args: tuple[str, ...], result: subprocess.CompletedProcess, elapsed_s: float) -> None:
        self.args, self.stdout, self.stderr, self.rc, self.elapsed_s = (
            args,
            result.stdout,
            result.stderr,
            result.returncode,
            elapsed_s,
        )

    def __repr__(self) -> str:
        return f"ros2 {' '.join(self.args)} -> rc={self.rc} in {self.elapsed_s:.1f} s\n{self.stdout}\nstderr: {self.stderr}"


def ros2(*args: str, timeout: float = 40.0) -> Call:
    start = time.monotonic()
    result = subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=timeout, env=ENV)
    return Call(args, result, time.monotonic() - start)


JOBS: dict[str, list[tuple[str, ...]]] = {
    "topic_list": [("topic", "list", "-t")],
    "echo_gait": [("topic", "echo", "/demo/gait", "--once")],
    "echo_typed_best_effort": [
        ("topic", "echo", "/demo/chatter", "std_msgs/msg/String", "--once", "--qos-reliability", "best_effort")
    ],
    "echo_field": [("topic", "echo", "/demo/gait", "--once", "--field", "header.stamp")],
    "echo_unknown": [("topic", "echo", "/demo/nothing", "--spin-time", "1")],
    "info": [("topic", "info", "/demo/loop")],
    "info_verbose": [("topic", "info", "/demo/loop", "-v")],
    "info_unknown": [("topic", "info", "/demo/nothing", "--spin-time", "1")],
    "pub_then_echo": [
        ("topic", "pub", "--once", "/demo/command", "std_msgs/msg/String", "{data: 'from the cli'}"),
        ("topic", "echo", "/demo/heard", "--once"),
    ],
    "pub_no_subscriber": [
        ("topic", "pub", "-1", "/demo/nobody", "std_msgs/String", "data: x", "--max-wait-time-secs", "1")
    ],
    "pub_bad_field": [("topic", "pub", "-1", "/demo/command", "std_msgs/msg/String", "{nope: 1}")],
    "node_list": [("node", "list", "--spin-time", "20")],
    "node_info": [("node", "info", DEMO)],
    "node_info_unknown": [("node", "info", "/nobody", "--spin-time", "1")],
    "param_list": [("param", "list", DEMO)],
    "param_sequence": [
        ("param", "get", DEMO, "gain"),
        ("param", "set", DEMO, "gain", "500.0"),
        ("param", "set", DEMO, "gain", "55.5"),
        ("param", "get", DEMO, "gain"),
    ],
    "param_wrong_type": [("param", "set", DEMO, "gain", "7")],
    "param_unknown": [("param", "get", DEMO, "no_such_parameter")],
    "service_list": [("service", "list", "-t")],
    "service_call": [("service", "call", "/demo/trigger", "std_srvs/srv/Trigger")],
    "service_call_values": [("service", "call", "/demo/reposition", "amphibot_msgs/srv/Reposition", "{}")],
    "action_list": [("action", "list", "-t")],
    "send_goal": [
        (
            "action",
            "send_goal",
            "/demo/optimize",
            "amphibot_msgs/action/Optimize",
            "{world: flat, budget: 2}",
            "--feedback",
        )
    ],
}


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The demo node, running until the module's tests are done."""
    with processes(tmp_path_factory.mktemp("ros2cli")) as procs:
        proc = procs.start("demo", [PYTHON, str(REPO / "tests" / "ros2cli_demo_node.py")], env=ENV)
        deadline = time.monotonic() + 30.0
        while DEMO not in ros2("node", "list", "--spin-time", "3").stdout.split():
            assert proc.poll() is None and time.monotonic() < deadline, procs.log("demo")
        yield proc


@pytest.fixture(scope="module")
def calls(demo):
    """Every job of JOBS, started at once; a job's future gives its list of Calls."""
    with ThreadPoolExecutor(max_workers=WORKERS) as pool:
        futures: dict[str, Future] = {
            name: pool.submit(lambda commands: [ros2(*c) for c in commands], commands)
            for name, commands in JOBS.items()
        }
        yield {name: future.result for name, future in futures.items()}


def one(calls, name: str) -> Call:
    (call,) = calls[name]()
    return call


def yaml_documents(text: str) -> list:
    return [doc for doc in yaml.safe_load_all(text) if doc is not None]


def test_topic_list_shows_names_and_types(calls):
    call = one(calls, "topic_list")
    assert call.rc == 0, call
    lines = call.stdout.splitlines()
    assert all(re.fullmatch(r"/\S+ \[[\w/]+(, [\w/]+)*\]", line) for line in lines), call
    assert "/demo/chatter [std_msgs/msg/String]" in lines
    assert "/demo/gait [amphibot_msgs/msg/GaitParameters]" in lines
    assert "/parameter_events [rcl_interfaces/msg/ParameterEvent]" in lines
    assert lines == sorted(lines)
    assert not any("/_action/" in line for line in lines), "hidden topics are listed only with -a"


def test_echo_once_prints_one_yaml_document(calls):
    call = one(calls, "echo_gait")
    assert call.rc == 0, call
    assert call.stdout.endswith("\n---\n") and call.stdout.count("---") == 1
    (doc,) = yaml_documents(call.stdout)
    assert list(doc) == [
        "header",
        "frequency_hz",
        "amplitude_left_rad",
        "amplitude_right_rad",
        "phase_lag_cycles",
        "amplitude_gain",
        "restart",
    ]
    assert doc["header"]["frame_id"] == "demo"
    assert set(doc["header"]["stamp"]) == {"sec", "nanosec"} and doc["header"]["stamp"]["sec"] > 0
    assert doc["phase_lag_cycles"] == 0.75
    assert call.stdout.startswith("header:\n  stamp:\n    sec: ")


def test_echo_with_type_qos_and_field(calls):
    typed = one(calls, "echo_typed_best_effort")
    assert typed.rc == 0, typed
    (doc,) = yaml_documents(typed.stdout)
    assert re.fullmatch(r"hello \d+", doc["data"])
    field = one(calls, "echo_field")
    assert field.rc == 0, field
    assert list(yaml_documents(field.stdout)[0]) == ["sec", "nanosec"]


def test_echo_and_info_of_an_unknown_topic_fail_clearly(calls):
    echo = one(calls, "echo_unknown")
    assert (echo.rc, echo.stderr.strip()) == (1, "Could not determine the type for the passed topic"), echo
    info = one(calls, "info_unknown")
    assert (info.rc, info.stderr.strip(), info.stdout) == (1, "Unknown topic '/demo/nothing'", ""), info


def test_topic_info(calls):
    call = one(calls, "info")
    assert call.rc == 0, call
    assert call.stdout == "Type: std_msgs/msg/String\nPublisher count: 1\nSubscription count: 1\n"


def test_topic_info_verbose_lists_the_endpoints(calls):
    call = one(calls, "info_verbose")
    assert call.rc == 0, call
    blocks = call.stdout.split("\n\n")
    assert blocks[:2] == ["Type: std_msgs/msg/String", "Publisher count: 1"]
    publisher = blocks[2].splitlines()
    assert publisher[:3] == ["Node name: ros2cli_demo", "Node namespace: /", "Topic type: std_msgs/msg/String"]
    assert publisher[3].startswith("Topic type hash: RIHS01_")
    assert publisher[4] == "Endpoint type: PUBLISHER"
    assert re.fullmatch(r"GID: [0-9a-f]{2}(\.[0-9a-f]{2})+", publisher[5])
    assert publisher[6:9] == ["QoS profile:", "  Reliability: RELIABLE", "  History (Depth): UNKNOWN"]
    assert blocks[3] == "Subscription count: 1"
    assert "Endpoint type: SUBSCRIPTION" in blocks[4]


def test_pub_once_reaches_the_node(calls):
    pub, echo = calls["pub_then_echo"]()
    assert pub.rc == 0, pub
    assert "publisher: beginning loop\npublishing #1: std_msgs.msg.String(data='from the cli')\n" in pub.stdout
    assert echo.rc == 0, echo
    assert yaml_documents(echo.stdout) == [{"data": "from the cli"}]


def test_pub_errors(calls):
    lonely = one(calls, "pub_no_subscriber")
    assert lonely.rc == 1, lonely
    assert "Timed out waiting for subscribers: Expected 1 subscribers but only got 0" in lonely.stderr
    bad = one(calls, "pub_bad_field")
    assert bad.rc == 1 and bad.stderr.startswith("Failed to populate field:"), bad


def test_node_list_settles_without_waiting_for_spin_time(calls):
    call = one(calls, "node_list")
    assert call.rc == 0, call
    assert DEMO in call.stdout.splitlines()
    assert not any(name.startswith("/_") for name in call.stdout.split()), "hidden nodes are listed only with -a"
    # --spin-time 20 is only the cap: the call returns once the graph is quiet.
    assert call.elapsed_s < 12.0, call


def test_node_info_blocks(calls):
    call = one(calls, "node_info")
    assert call.rc == 0, call
    text = call.stdout
    titles = ["Subscribers", "Publishers", "Service Servers", "Service Clients", "Action Servers", "Action Clients"]
    assert [line for line in text.splitlines() if line and not line.startswith("    ")] == [DEMO] + [
        f"  {t}:" for t in titles
    ]
    section: dict[str, list[str]] = {}
    for line in text.splitlines()[1:]:
        if line.startswith("  ") and not line.startswith("    "):
            section[line.strip().rstrip(":")] = current = []
        else:
            current.append(line)
    assert "    /demo/command: std_msgs/msg/String" in section["Subscribers"]
    assert "    /demo/gait: amphibot_msgs/msg/GaitParameters" in section["Publishers"]
    assert "    /demo/trigger: std_srvs/srv/Trigger" in section["Service Servers"]
    assert "    /ros2cli_demo/set_parameters: rcl_interfaces/srv/SetParameters" in section["Service Servers"]
    # An empty section is one blank line, as ros2node prints it.
    assert section["Service Clients"] == section["Action Clients"] == [""]
    assert section["Action Servers"] == ["    /demo/optimize: amphibot_msgs/action/Optimize"]
    assert "_action" not in text


def test_node_info_unknown(calls):
    call = one(calls, "node_info_unknown")
    assert (call.rc, call.stderr.strip()) == (1, "Unable to find node '/nobody'"), call


def test_param_list(calls):
    call = one(calls, "param_list")
    assert call.rc == 0, call
    assert {"  gain", "  use_sim_time"} <= set(call.stdout.splitlines())


def test_param_get_set_success_and_rejection(calls):
    get_before, set_bad, set_good, get_after = calls["param_sequence"]()
    assert (get_before.rc, get_before.stdout) == (0, "Double value is: 40.0\n"), get_before
    assert set_bad.rc == 1, set_bad
    assert set_bad.stderr.strip() == "Setting parameter failed: gain must be in [0, 100], got 500.0"
    assert (set_good.rc, set_good.stdout) == (0, "Set parameter successful\n"), set_good
    assert (get_after.rc, get_after.stdout) == (0, "Double value is: 55.5\n"), get_after


def test_param_wrong_type_and_unknown(calls):
    wrong = one(calls, "param_wrong_type")
    assert wrong.rc == 1 and wrong.stderr.startswith("Setting parameter failed: Wrong parameter type"), wrong
    unknown = one(calls, "param_unknown")
    assert (unknown.rc, unknown.stderr.strip()) == (1, "Parameter not set"), unknown


def test_service_list_and_call(calls):
    listing = one(calls, "service_list")
    assert listing.rc == 0, listing
    assert "/demo/trigger [std_srvs/srv/Trigger]" in listing.stdout.splitlines()
    assert "/demo/reposition [amphibot_msgs/srv/Reposition]" in listing.stdout.splitlines()
    call = one(calls, "service_call")
    assert call.rc == 0, call
    assert "requester: making request: std_srvs.srv.Trigger_Request()\n\nresponse:\n" in call.stdout
    assert re.search(r"std_srvs\.srv\.Trigger_Response\(success=True, message='triggered at tick \d+'\)", call.stdout)
    values = one(calls, "service_call_values")
    assert values.rc == 0, values
    assert "amphibot_msgs.srv.Reposition_Response(success=True, message='placed', x_m=0.5" in values.stdout


def test_action_list_and_send_goal(calls):
    listing = one(calls, "action_list")
    assert (listing.rc, listing.stdout) == (0, "/demo/optimize [amphibot_msgs/action/Optimize]\n"), listing
    goal = one(calls, "send_goal")
    assert goal.rc == 0, goal
    assert re.search(r"Goal accepted with ID: [0-9a-f]{32}\n", goal.stdout)
    # The demo sends its 2 feedbacks the moment the goal starts; a fresh client (ros2cli's too)
    # can miss the first while the server's feedback writer is still matching it.
    assert 1 <= goal.stdout.count("Feedback:\n") <= 2
    assert re.search(r"Feedback:\n    evaluation:\n  run_id: ''\n", goal.stdout)
    assert "Result:\n    success: true\nmessage: world flat\n" in goal.stdout
    assert goal.stdout.endswith("Goal finished with status: SUCCEEDED\n")


def test_echo_streams_until_interrupted(demo):
    proc = subprocess.Popen(
        ["ros2", "topic", "echo", "/demo/chatter"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV
    )
    try:
        separators = 0
        while separators < 3:
            line = proc.stdout.readline()
            assert line, "echo ended early"
            separators += line == "---\n"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    assert "Traceback" not in err


@pytest.mark.serial
def test_hz_measures_20_hz(calls):
    # After the batch: the other calls' start-up load would starve the 20 Hz publisher on 2 cores.
    for result in calls.values():
        result()
    call = ros2("topic", "hz", "/demo/chatter", "--window", "40", "-n", "3")
    assert call.rc == 0, call
    reports = re.findall(
        r"average rate: (\d+\.\d{3})\n\tmin: \d+\.\d{3}s max: \d+\.\d{3}s std dev: \d+\.\d{5}s window: (\d+)\n",
        call.stdout,
    )
    assert len(reports) == 3, call
    rate, window = reports[-1]
    assert float(rate) == pytest.approx(20.0, rel=0.2)
    assert int(window) == 40


@pytest.mark.serial
@pytest.mark.graph
def test_node_list_shows_nodes_that_share_a_name_and_warns_as_ros2node_does(tmp_path):
    """Regression (issue 23): two graphs in one domain showed 4 names; ros2cli lists each node and warns."""
    env = private_domain_env(42)
    spin = "import rclpy; rclpy.init(); rclpy.spin(rclpy.create_node('twin'))"
    with processes(tmp_path) as procs:
        for i in range(2):
            procs.start(f"twin{i}", [PYTHON, "-c", spin], env=env)
        out = None
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            out = subprocess.run(["ros2", "node", "list"], capture_output=True, text=True, env=env, timeout=30)
            if out.stdout.split().count("/twin") == 2:
                break
    assert out.stdout.splitlines() == ["/twin", "/twin"], out
    assert out.stderr.strip() == ("WARNING: Be aware that there are nodes in the graph that share an exact name, "
                                  "which can have unintended side effects."), out.stderr
