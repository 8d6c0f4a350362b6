"""`amphibot launch --robot hr18` (issue 24): the HR18's body, board and tracker as real nodes over DDS.

What the issue asks of the graph: ``/cpg/setpoints`` at 90-110 Hz (``ros2 topic hz``), the HR18's
joints on ``/joint_states`` and a walk of at least 1 m with table 2's initial set without falling
(the trunk's marker stays up).
"""

from __future__ import annotations

import os
import re
import signal
import statistics
import subprocess
import time

import pytest

from graph_util import descendants, run_cli, wait_for
from hr18.model import JOINT_NAMES

STANDING_MARKER_Z_M = 0.2
"""The trunk's marker is ~0.28 m up on a standing robot and ~0.08 m on a fallen one."""


def _marker(env=None) -> tuple[float, float, float]:
    out = run_cli(["ros2", "topic", "echo", "--once", "/sim/led"], timeout=30)
    assert out.returncode == 0, out.stderr[-1000:]
    x, y, z = (float(re.search(rf"\b{k}: (\S+)", out.stdout.split("point:")[1]).group(1)) for k in "xyz")
    return x, y, z


@pytest.mark.graph
def test_the_hr18_graph_walks_a_metre_at_100_hz(tmp_path):
    log = open(tmp_path / "launch.log", "w")  # noqa: SIM115
    proc = subprocess.Popen(["amphibot", "launch", "--robot", "hr18"], stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, cwd=tmp_path)
    log.close()
    try:
        wait_for(lambda: "HR18 board ready" in (tmp_path / "launch.log").read_text() or proc.poll() is not None,
                 60.0, 0.5, "the HR18 board")
        assert proc.poll() is None, (tmp_path / "launch.log").read_text()[-2000:]
        x0, _, _ = _marker()
        hz = subprocess.Popen(["ros2", "topic", "hz", "/cpg/setpoints", "--window", "200"], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, start_new_session=True)
        time.sleep(6.0)
        os.killpg(hz.pid, signal.SIGINT)
        rates = [float(r) for r in re.findall(r"average rate: ([0-9.]+)", hz.communicate(timeout=10)[0])]
        assert rates and 90.0 <= statistics.median(rates) <= 110.0, rates  # a window may dip on a loaded 2-core VM
        joints = run_cli(["ros2", "topic", "echo", "--once", "/joint_states"], timeout=30)
        names = re.search(r"name:\n((?:- .*\n)+)", joints.stdout).group(1)
        assert [n[2:].strip() for n in names.splitlines()] == list(JOINT_NAMES)
        walked: list[tuple[float, float, float]] = []

        def far_enough() -> bool:
            walked.append(_marker())
            assert walked[-1][2] > STANDING_MARKER_Z_M, f"the robot fell: marker at {walked[-1]}"
            return walked[-1][0] - x0 >= 1.0

        wait_for(far_enough, 40.0, 1.0, "a walk of 1 m")
        assert proc.poll() is None
    finally:
        nodes = descendants(proc.pid)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
        for pid in nodes:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
