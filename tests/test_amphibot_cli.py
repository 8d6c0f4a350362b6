"""The amphibot entry script: launch shuts everything down on SIGTERM, reports dead nodes; --json schema."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import time

import pytest

from graph_util import PYTHON, descendants, private_domain_env, processes, run_cli, wait_for

NODES = ("sim_bridge", "cpg_node", "tracker_node", "optimizer_node")




def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _start_launch(tmp_path, *extra: str) -> subprocess.Popen:
    log = open(tmp_path / "launch.log", "w")  # noqa: SIM115
    proc = subprocess.Popen(["amphibot", "launch", "--mode", "realtime", *extra], stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True, cwd=tmp_path)
    wait_for(lambda: len(descendants(proc.pid)) >= 4 or proc.poll() is not None, 30.0, what="four node processes")
    return proc


@pytest.mark.graph
def test_launch_stops_every_node_on_sigterm(tmp_path):
    proc = _start_launch(tmp_path)
    try:
        log = tmp_path / "launch.log"
        wait_for(lambda: sum(" ready" in line for line in log.read_text().splitlines()) >= len(NODES), 60.0, 0.5,
                 "all four nodes up")
        nodes = descendants(proc.pid)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(20) == 0
        wait_for(lambda: not any(_alive(p) for p in nodes), 10.0, what="no orphan node process")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    log = (tmp_path / "launch.log").read_text()
    for name in NODES:
        assert f"[{name}]" in log, "prefixed logs of every node"


@pytest.mark.graph
def test_launch_exits_nonzero_naming_a_node_that_died(tmp_path):
    proc = _start_launch(tmp_path)
    try:
        wait_for(lambda: "CPG ready" in (tmp_path / "launch.log").read_text() or proc.poll() is not None, 60.0, 0.2,
                 "the CPG up")
        by_name = {}
        for pid in descendants(proc.pid):
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                by_name[fh.read().decode(errors="replace")] = pid
        cpg = next(pid for cmd, pid in by_name.items() if "lib/cpg_node/cpg_node" in cmd)
        nodes = list(by_name.values())
        os.kill(cpg, signal.SIGKILL)
        assert proc.wait(20) == 1
        wait_for(lambda: not any(_alive(p) for p in nodes), 10.0, what="the other nodes stopped too")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    text = (tmp_path / "launch.log").read_text()
    [line] = [ln for ln in text.splitlines() if "node cpg_node exited with code -9" in ln]
    logs = next((tmp_path / "runs").glob("launch-*/logs"))  # the default log folder, under the cwd
    assert f"its log: {logs.relative_to(tmp_path)}/cpg_node.log" in line, line
    assert {p.name for p in logs.iterdir()} == {f"{name}.log" for name in NODES}
    assert "CPG ready" in (logs / "cpg_node.log").read_text(), "the node's own output, not only the prefixed copy"


@pytest.mark.serial
@pytest.mark.graph
def test_launch_refuses_a_domain_where_a_graph_runs_naming_a_free_one(tmp_path):
    """Regression (issue 23): a second graph in the domain of a running one talked to it (~180 'bridge waits
    at tick 16227, the MCU expected tick 807' lines in 15 s). Now one line, exit 1, within 10 s."""
    env = private_domain_env(40)
    domain = env["ROS_DOMAIN_ID"]
    spin = "import rclpy; rclpy.init(); rclpy.spin(rclpy.create_node('cpg_node'))"
    with processes(tmp_path) as procs:
        procs.start("cpg_node", [PYTHON, "-c", spin], env=env)
        wait_for(lambda: "/cpg_node" in subprocess.run(["ros2", "node", "list"], capture_output=True, text=True,
                                                       env=env, timeout=30).stdout, 30.0, 0.2, "the fake graph node")
        start = time.monotonic()
        out = subprocess.run(["amphibot", "launch", "--no-optimizer"], capture_output=True, text=True, env=env,
                             timeout=30, cwd=tmp_path)
        took = time.monotonic() - start
    assert out.returncode == 1 and took < 10.0, (out.returncode, took, out.stderr)
    [line] = out.stderr.splitlines()
    assert f"ROS_DOMAIN_ID {domain}" in line and "/cpg_node" in line, line
    free = re.search(r"ROS_DOMAIN_ID=(\d+) amphibot launch", line)
    assert free and free.group(1) != domain, line
    assert not (tmp_path / "runs").exists(), "nothing started"


def test_optimize_json_schema_and_run_folder(tmp_path):
    out = run_cli(["amphibot", "optimize", "--mode", "inprocess", "--budget", "3", "--json", "--out", str(tmp_path),
                   "--run-id", "schema"], timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    summary = json.loads(out.stdout)
    for key in ("amplitude_deg", "phase_lag", "amplitude_gain", "speed_mps", "speed_blps"):
        assert isinstance(summary["best"][key], float), key
    assert summary["evaluations"] == 3 and isinstance(summary["voided"], int)
    assert summary["wall_s"] > 0 and summary["sim_s"] > 30.0
    assert 0.0 <= summary["best"]["amplitude_deg"] <= 60.0
    assert summary["best"]["speed_blps"] == pytest.approx(summary["best"]["speed_mps"] / 0.77)
    folder = tmp_path / "schema"
    assert json.loads((folder / "summary.json").read_text()) == summary
    assert (folder / "store.sqlite").stat().st_size > 0
    assert (folder / "evaluations.png").read_bytes()[:4] == b"\x89PNG"
    assert (folder / "best_snapshots.png").read_bytes()[:4] == b"\x89PNG"  # the one run here that renders them
    assert (folder / "best.mp4").read_bytes()[4:8] == b"ftyp"


def test_bad_arguments_get_a_clear_error():
    out = run_cli(["amphibot", "optimize", "--mode", "inprocess", "--frequency", "9", "--json"])
    assert out.returncode == 2 and "--frequency '9'" in out.stderr and "3 Hz" in out.stderr  # the flag the user typed


@pytest.mark.serial
@pytest.mark.graph
def test_realtime_optimization_with_the_camera_tracker(tmp_path):
    """The realtime graph end to end, speed measured from rendered 800 x 600 camera images."""
    out = run_cli(["amphibot", "optimize", "--mode", "realtime", "--tracker", "camera", "--budget", "1", "--json",
                   "--no-video", "--out", str(tmp_path), "--run-id", "rt-camera"], timeout=240)
    assert out.returncode == 0, out.stderr[-3000:]
    summary = json.loads(out.stdout)
    assert summary["mode"] == "realtime" and summary["evaluations"] == 1
    assert 0.1 < summary["best"]["speed_mps"] < 1.0
    # realtime: the 13 s evaluation took about 13 s of wall time
    assert summary["wall_s"] > 12.0


def test_the_runs_sim_seconds_are_its_duration_not_the_clock_at_its_end():
    """Regression (issue 23): "133 s sim" was the graph's sim clock at the end of an --attach run."""
    from amphibot.report import Row, run_duration_s, summary

    rows = [Row(0, 0, 0.5, 0.75, 0.5, 0.3, False, "", 113.0, 100.0), Row(1, 0, 0.6, 0.75, 0.5, 0.35, False, "", 133.0,
                                                                        113.0)]
    assert run_duration_s(rows) == 33.0 and summary(rows)["sim_s"] == 33.0
    old = [Row(0, 0, 0.5, 0.75, 0.5, 0.3, False, "", 13.0)]  # a folder written before the send time was kept
    assert run_duration_s(old) == 13.0


def _commands(parser, path=("amphibot",)):
    import argparse

    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _commands(sub, (*path, name))


def test_every_option_has_help_and_help_shows_the_defaults():
    """Regression (issue 23): `--help` showed no defaults and `launch --mode` had no help text."""
    import argparse

    from amphibot.cli import build_parser

    for path, parser in _commands(build_parser()):
        text = " ".join(parser.format_help().split())
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            assert action.help, f"{' '.join(path)} {action.option_strings or action.dest}: no help text"
            if action.option_strings and action.default not in (None, False, ""):
                flag = action.option_strings[-1]
                entry = " ".join(parser._get_formatter()._format_action(action).split())
                assert "default" in entry, f"{' '.join(path)} {flag}: the help shows no default ({entry})"
        assert text
    launch = " ".join(build_parser()._subparsers._group_actions[0].choices["launch"].format_help().split())
    assert "lockstep: deterministic" in launch and "(default: realtime)" in launch
