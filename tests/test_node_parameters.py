"""A node refuses a bad start-up parameter with one line naming it and the allowed range (issue 22, case 12).

Regression: `ros2 run cpg_node cpg_node --ros-args -p amplitude_deg:=abc` ended in a TypeError
traceback (the parameter is dynamically typed, so rclpy let the string through its range);
`amplitude_deg:=400` (an integer, unchecked by rclpy's floating-point range) was refused as
`amplitude_left_rad = 3.49` in radians; `amplitude_deg:=true` started the node with A = 1 deg.
lab_core.ros.spin_node now checks every declared value against its descriptor's range, and
rewrites rclpy's parameter exceptions as `name = value, rule`.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import time

import pytest

from graph_util import private_domain_env
from lab_core.gait import AMPLITUDE_SIDE_MAX_RAD

pytestmark = pytest.mark.serial

A_MAX = f"0..{math.degrees(2 * AMPLITUDE_SIDE_MAX_RAD):g}"
CASES = [
    ("cpg_node", "amplitude_deg:=abc", ["amplitude_deg = 'abc'", f"allowed a number {A_MAX}", "[deg]"]),
    ("cpg_node", "mode:=fast", ["mode = 'fast'", "realtime, lockstep"]),
    ("cpg_node", "amplitude_deg:=400", ["amplitude_deg = 400,", f"allowed a number {A_MAX}"]),
    ("cpg_node", "amplitude_deg:=true", ["amplitude_deg = True,", f"allowed a number {A_MAX}"]),
    ("cpg_node", "amplitude_deg:=400.0", [f"amplitude_deg = 400.0 is out of range, allowed {A_MAX}"]),
    ("cpg_node", "mode:=3", ["mode = 3 is an integer, expected a string"]),
    ("viewer_node", "trace_points:=1", ["trace_points = 1 is out of range, allowed 2..1000000"]),
]
_DOMAINS = 40  # private_domain_env offsets of this module: clear of test_boundaries' 0..20


@pytest.fixture(scope="module")
def runs():
    """(stderr, return code, seconds) of each case, all started at once, each in a DDS domain of its own."""
    started = time.monotonic()
    procs = [subprocess.Popen(["ros2", "run", package, package, "--ros-args", "-p", parameter],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                              env=private_domain_env(_DOMAINS + k), start_new_session=True)
             for k, (package, parameter, _) in enumerate(CASES)]
    out = {}
    for (package, parameter, _), proc in zip(CASES, procs, strict=True):
        try:
            err = proc.communicate(timeout=max(0.1, started + 45.0 - time.monotonic()))[1]
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            err = proc.communicate()[1] + "\n[test: still running after 45 s, killed]"
        out[(package, parameter)] = (err, proc.returncode, time.monotonic() - started)
    return out


@pytest.mark.parametrize("package, parameter, needles", CASES)
def test_a_bad_start_up_parameter_is_one_line_naming_it_and_its_range(runs, package, parameter, needles):
    err, returncode, seconds = runs[(package, parameter)]
    assert returncode == 2, err
    assert seconds < 30.0, f"took {seconds:.1f} s to stop"
    assert "Traceback" not in err, err
    # The CPG's 10 ms thread may have logged its (empty) timing report when the node was destroyed.
    [line] = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("[INFO]")]
    assert line.startswith(f"[{package}] error: ") and line.endswith(" -- not started"), line
    for needle in needles:
        assert needle in line, line
