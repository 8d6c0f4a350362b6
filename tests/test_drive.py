"""`amphibot drive` in a real terminal (tmux on its own socket): keys in, screen text out.

The teleop starts the lockstep graph and the operator node; pressing w speeds the robot up,
a turns it left, e switches the library environment, q quits and stops the graph.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from amphibot.library import gaits_from_reproduce
from optimizer_node.library import GaitLibrary

pytestmark = [pytest.mark.graph, pytest.mark.serial]
REPO = Path(__file__).resolve().parents[1]


def _tmux(socket: str, *args: str) -> str:
    return subprocess.run(["tmux", "-L", socket, *args], capture_output=True, text=True, timeout=10).stdout


def _screen_until(socket: str, pattern: str, timeout_s: float) -> re.Match:
    deadline = time.monotonic() + timeout_s
    screen = ""
    while time.monotonic() < deadline:
        screen = _tmux(socket, "capture-pane", "-p")
        if (m := re.search(pattern, screen)) is not None:
            return m
        time.sleep(0.2)
    raise AssertionError(f"no {pattern!r} on the screen within {timeout_s} s:\n{screen}")


@pytest.mark.skipif(shutil.which("tmux") is None, reason="tmux is not installed (ros_ws/test.sh installs it)")
def test_drive_steers_the_robot_from_the_keyboard(tmp_path):
    library = tmp_path / "library.sqlite"
    with GaitLibrary(library, mode="c") as lib:
        for g in gaits_from_reproduce(REPO / "docs" / "reproduce", None, "test"):
            if g.environment in ("flat", "water"):
                lib.add(g)
    socket = f"amphibot-drive-test-{os.getpid()}"
    rc = tmp_path / "rc"
    cmd = (f"amphibot drive --mode lockstep --library {library} --out {tmp_path} 2> {tmp_path / 'stderr'}; "
           f"echo $? > {rc}; sleep 60")
    subprocess.run(["tmux", "-L", socket, "new-session", "-d", "-x", "130", "-y", "30", cmd], check=True, timeout=10)
    try:
        _screen_until(socket, r"state driving", 60.0)
        # Regression (issue 23): lockstep ran ~10x real time, too fast to steer; now paced to the wall clock. The
        # pace is timed from a sim time past 0 s: the screen can be up before DDS discovery lets the sim run (it
        # showed 0.0 s for over 2 s in 1 of 3 runs).
        t0, w0 = float(_screen_until(socket, r"sim time ((?!0\.0 )\d+\.\d) s", 30.0).group(1)), time.monotonic()
        time.sleep(3.0)
        t1, w1 = float(_screen_until(socket, r"sim time (\d+\.\d) s", 5.0).group(1)), time.monotonic()
        assert 0.5 < (t1 - t0) / (w1 - w0) < 1.3, (t0, t1, w1 - w0)
        for _ in range(6):
            _tmux(socket, "send-keys", "w")
            time.sleep(0.1)
        _screen_until(socket, r"wanted speed 0\.300 m/s", 5.0)
        measured = _screen_until(socket, r"nu 0\.[5-9]\d* Hz.*\n.*measured (0\.[1-9]\d*) m/s", 30.0)
        print(f"\nat 0.300 m/s wanted the screen shows {measured.group(1)} m/s measured")
        _tmux(socket, "send-keys", "a")
        _screen_until(socket, r"turn \+0\.25\n", 10.0)  # the gait line: A_L > A_R
        yaw = _screen_until(socket, r"yaw rate \+(\d\.\d\d) rad/s", 30.0)
        assert float(yaw.group(1)) > 0.0
        _tmux(socket, "send-keys", "e")
        _screen_until(socket, r"environment water", 15.0)
        _tmux(socket, "send-keys", "q")
        deadline = time.monotonic() + 20.0
        while not rc.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert rc.exists() and rc.read_text().strip() == "0", (tmp_path / "stderr").read_text()
    finally:
        _tmux(socket, "kill-server")


def test_an_interactive_lockstep_drive_is_paced_to_the_wall_clock_and_a_headless_one_is_not(tmp_path):
    from amphibot.cli import build_parser
    from amphibot.drive import drive_graph_specs

    def bridge(*flags: str) -> dict:
        args = build_parser().parse_args(["drive", "--library", str(tmp_path / "lib.sqlite"), *flags])
        return next(s for s in drive_graph_specs(args, tmp_path / "lib.sqlite") if s.name == "sim_bridge").parameters

    assert bridge("--mode", "lockstep")["lockstep_realtime_factor"] == 1.0
    assert "lockstep_realtime_factor" not in bridge("--mode", "lockstep", "--headless")
    assert "lockstep_realtime_factor" not in bridge("--mode", "realtime")


def test_the_screen_says_why_there_is_no_measured_speed():
    """Regression (issue 23): without --follow the screen showed '-' with no explanation once the robot left."""
    from amphibot.drive import screen_lines

    status = {"world": "flat", "environment": "flat", "state": "driving", "t_s": 50.0, "top_speed_mps": 0.5,
              "command": {"speed_mps": 0.3, "turn": 0.0}, "gait": None, "predicted_mps": 0.3, "measured_mps": None,
              "heading_deg": None, "yaw_rate_rad_s": None, "drop": None, "reoptimization": None}
    gone = "\n".join(screen_lines({**status, "visible": False}, 0.3, 0.0, "", []))
    assert "measured - m/s  (the tracker does not see the robot" in gone and "--follow" in gone
    assert "speed window is not full" in "\n".join(screen_lines({**status, "visible": True}, 0.3, 0.0, "", []))
