"""The operator node's safety (issue 22): a foreign, damaged or missing library stops it at start-up with one
line naming the file and nothing written; bad commands are refused with a throttled line; a burst of
/operator/reoptimize calls is each answered.

The node runs in this process on a DDS domain of its own (graph_util.private_domain_env); one subprocess
checks what `ros2 run optimizer_node operator` prints and its exit status.
"""

from __future__ import annotations

import math
import os
import subprocess
import time
from pathlib import Path

import pytest
from test_library_safety import _foreign, _library, _snapshot

from graph_util import private_domain_env
from optimizer_node.library import LibraryError
from optimizer_node.operator_core import environment_functions

pytestmark = pytest.mark.serial

_DOMAINS = 70  # private_domain_env offsets of this module: clear of test_boundaries' and test_node_parameters'


@pytest.mark.parametrize("kind", ["run store", "other sqlite", "another gaits table", "truncated", "newer", "empty"])
def test_the_operators_library_is_checked_read_only(kind, tmp_path):
    """Regression: the operator started on a run store wrote the gaits table into it; a corrupt library
    gave a DatabaseError traceback."""
    folder = tmp_path / "data"
    folder.mkdir()
    path = folder / "lib.sqlite"
    needle = _foreign(kind, path)
    before = _snapshot(folder)
    with pytest.raises(LibraryError) as info:
        environment_functions(path, "flat")
    assert str(info.value).startswith(f"{path}: ") and needle in str(info.value)
    assert _snapshot(folder) == before
    with pytest.raises(LibraryError, match="no such gait library"):
        environment_functions(tmp_path / "none.sqlite", "flat")
    assert not (tmp_path / "none.sqlite").exists()


def _operator_executable() -> str:
    prefix = os.environ["AMENT_PREFIX_PATH"].split(os.pathsep)
    for root in prefix:
        exe = Path(root) / "lib" / "optimizer_node" / "operator"
        if exe.is_file():
            return str(exe)
    pytest.skip("the operator executable is not installed")


def test_the_operator_process_refuses_a_run_store_in_one_line(tmp_path):
    store = tmp_path / "store.sqlite"
    _foreign("run store", store)
    before = _snapshot(tmp_path)
    proc = subprocess.run([_operator_executable(), "--ros-args", "-p", f"library_path:={store}"], capture_output=True,
                          text=True, timeout=30, env=private_domain_env(_DOMAINS))
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert lines == [f"[operator] error: {store}: not a gait library (it holds tables evaluations, runs; "
                     "a gait library holds the table gaits) -- not started"], lines
    assert _snapshot(tmp_path) == before


@pytest.fixture
def operator(tmp_path):
    """An OperatorNode in this process on a private domain, its library the two flat gaits of _library."""
    import rclpy

    from optimizer_node.operator_node import OperatorNode

    path = _library(tmp_path / "lib.sqlite")
    domain = int(private_domain_env(_DOMAINS + 1)["ROS_DOMAIN_ID"])
    rclpy.init(args=["--ros-args", "-p", f"library_path:={path}"], domain_id=domain)
    node = OperatorNode()
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def test_a_flood_of_bad_commands_logs_one_line_per_two_seconds(operator, capfd):
    """Regression: 5000 NaN Twists on /operator/command gave 201 error lines, unthrottled (here 1000, in process)."""
    from geometry_msgs.msg import Twist

    from optimizer_node.operator_node import REFUSAL_EVERY_S

    capfd.readouterr()
    msg = Twist()
    msg.linear.x = math.nan
    t0 = time.monotonic()
    for _ in range(1000):
        operator._on_command(msg)
    elapsed = time.monotonic() - t0
    err = capfd.readouterr().err
    lines = [line for line in err.splitlines() if "/operator/command ignored" in line]
    assert 1 <= len(lines) <= 1 + elapsed / REFUSAL_EVERY_S, (elapsed, lines[:5])
    assert "linear.x = nan must be finite" in lines[0]


def test_a_burst_of_reoptimize_calls_is_each_answered(operator):
    """Regression: of 100 concurrent /operator/reoptimize calls, 10 were answered (the default queue depth)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger

    from optimizer_node.operator_node import SERVICE_QOS

    client_node = rclpy.create_node("reoptimize_burst")
    client = client_node.create_client(Trigger, "/operator/reoptimize", qos_profile=SERVICE_QOS)
    executor = SingleThreadedExecutor()
    executor.add_node(operator)
    executor.add_node(client_node)
    try:
        deadline = time.monotonic() + 20.0
        while not client.service_is_ready() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert client.service_is_ready()
        futures = [client.call_async(Trigger.Request()) for _ in range(100)]  # all sent before the server spins
        deadline = time.monotonic() + 20.0
        while not all(f.done() for f in futures) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        answered = [f.result() for f in futures if f.done()]
        assert len(answered) == 100
        assert all(not r.success and "not moving" in r.message for r in answered)
    finally:
        executor.shutdown(timeout_sec=1.0)
        client_node.destroy_node()
