"""A study's folder survives a kill and refuses what is not its own (`amphibot.studies.study_folder`, issue 22).

The end-to-end test kills `amphibot reproduce` with SIGKILL at a random unit, checks that
no pool worker outlives it, reruns the same command and compares the report with an
uninterrupted run's, wall times and the folder's name aside.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from amphibot.studies.floor import FLOOR_KEYS
from amphibot.studies.reproduce import add_grid_arguments
from amphibot.studies.study_folder import open_study, read_units
from amphibot.studies.workers import environment_error

CLI = [sys.executable, "-m", "amphibot.cli"]
# One slope condition: 4 Powell runs and 6 grid cells, about 0.3 s each.
TINY = ["--conditions", "sim_down_1.0", "--runs", "4", "--budget", "4", "--grid-amplitudes", "10,30,50",
        "--grid-phase-lags", "0.5,1.0", "--jobs", "2", "--no-cache"]
"""(``--no-cache``: replayed from the evaluation cache, the ten units log in a burst of milliseconds, and a kill
point read from the log can come after the last one.)"""
TINY_UNITS = 10


class _Unit:
    def __init__(self, key: str) -> None:
        self.key = key


def _line(key: str, value: float) -> str:
    return json.dumps({"unit": key, "value": value}) + "\n"


def test_a_torn_last_line_is_dropped_and_the_complete_ones_kept(tmp_path):
    keys = ["a", "b", "c"]
    with open_study(tmp_path / "s", "reproduce", {"--runs": 2}, keys) as study:
        study.record({"unit": "a", "value": 1.0})
    log = tmp_path / "s" / "units.jsonl"
    with open(log, "a") as fh:
        fh.write(_line("b", 2.0)[:9])  # a kill in the middle of b's write
    assert read_units(log) == ([{"unit": "a", "value": 1.0}], len(_line("a", 1.0)))
    with open_study(tmp_path / "s", "reproduce", {"--runs": 2}, keys) as study:
        assert study.resumed == 1 and [u.key for u in study.missing(map(_Unit, keys))] == ["b", "c"]
        study.record({"unit": "b", "value": 2.0})
    assert log.read_text() == _line("a", 1.0) + _line("b", 2.0)


def test_a_study_has_one_writer_at_a_time(tmp_path):
    with open_study(tmp_path / "s", "reproduce", {}, ["a"]):
        with pytest.raises(ValueError, match="another command is running this study now"):
            open_study(tmp_path / "s", "reproduce", {}, ["a"])
    open_study(tmp_path / "s", "reproduce", {}, ["a"]).close()


def test_a_damaged_line_or_a_unit_of_another_study_is_refused(tmp_path):
    with open_study(tmp_path / "s", "reproduce", {}, ["a"]) as study:
        study.record({"unit": "a", "value": 1.0})
    log = tmp_path / "s" / "units.jsonl"
    with pytest.raises(ValueError, match="not one of this study's"):
        open_study(tmp_path / "s", "reproduce", {}, ["b"])
    log.write_text("{not json\n" + _line("a", 1.0))
    with pytest.raises(ValueError, match="units.jsonl: line 1 is not a unit's result"):
        open_study(tmp_path / "s", "reproduce", {}, ["a"])


def test_other_settings_another_command_or_foreign_files_are_refused_and_left_alone(tmp_path):
    open_study(tmp_path / "s", "reproduce", {"--runs": 2, "--noise": 0.01}, []).close()
    with pytest.raises(ValueError, match=r"^--out .*/s holds another reproduce study \(--noise 0.01 there, 0.02 now\)"):
        open_study(tmp_path / "s", "reproduce", {"--runs": 2, "--noise": 0.02}, [])
    with pytest.raises(ValueError, match="study.json there is not an amphibot compare study's"):
        open_study(tmp_path / "s", "compare", {"--runs": 2, "--noise": 0.01}, [])
    foreign = tmp_path / "photos"
    foreign.mkdir()
    (foreign / "holiday.jpg").write_bytes(b"\xff\xd8")
    with pytest.raises(ValueError, match=r"photos: not an amphibot reproduce folder \(no study.json; holds holiday.jpg"):
        open_study(foreign, "reproduce", {}, [])
    assert [p.name for p in foreign.iterdir()] == ["holiday.jpg"]
    with pytest.raises(ValueError, match="not a folder"):
        open_study(foreign / "holiday.jpg", "reproduce", {}, [])


def test_a_scheduler_or_worker_without_the_project_maps_to_one_line():
    addr = "tcp://10.0.0.1:8786"
    mapped = environment_error(RuntimeError("\nError during deserialization of the task graph. This frequently\n"
                                            "occurs if ..."), addr)
    assert "\n" not in str(mapped) and addr in str(mapped) and "source ros_ws/install/setup.bash" in str(mapped)
    assert "Error during deserialization of the task graph" in str(mapped)
    assert environment_error(ModuleNotFoundError("No module named 'amphibot'", name="amphibot"), addr) is not None
    assert environment_error(ModuleNotFoundError("No module named 'scipy'", name="scipy"), addr) is None
    assert environment_error(RuntimeError("a unit failed"), addr) is None


@pytest.mark.parametrize("command", ["reproduce", "compare", "calibrate"])
def test_an_unreachable_scheduler_is_one_line_before_anything_is_written(tmp_path, command):
    out = tmp_path / "study"
    t0 = time.monotonic()
    proc = subprocess.run([*CLI, command, "--scheduler", "tcp://127.0.0.1:1", "--scheduler-timeout", "2",
                           "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr[-2000:]
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("amphibot: error: cannot reach the Dask scheduler at tcp://127.0.0.1:1: ")
    assert line.endswith("(is `dask scheduler` running with the workspace sourced?)")
    assert not out.exists() and time.monotonic() - t0 < 30


def test_a_scheduler_started_without_the_workspace_is_one_line(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", str(port), "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.2)
        proc = subprocess.run([*CLI, "reproduce", *TINY[:2], "--runs", "1", "--budget", "1", "--grid-amplitudes",
                               "10", "--grid-phase-lags", "0.75", "--scheduler", f"tcp://127.0.0.1:{port}",
                               "--out", str(tmp_path / "study")], capture_output=True, text=True, timeout=120)
    finally:
        scheduler.kill()
        scheduler.wait()
    assert proc.returncode == 2, proc.stderr[-2000:]
    line = proc.stderr.strip().splitlines()[-1]
    assert line.startswith(f"amphibot: error: the Dask scheduler at tcp://127.0.0.1:{port} or its workers cannot "
                           "load the study's code") and "source ros_ws/install/setup.bash" in line, proc.stderr


@pytest.mark.parametrize(("flag", "value", "allowed"), [
    ("--budget", "0", "expected a whole number 1..10000"),
    ("--noise", "nan", "expected a number 0..1 m"),
    ("--jobs", "-1", "expected a whole number 0..1024"),
    ("--seed", "-3", "expected a whole number 0..2147483647"),
    ("--scheduler-timeout", "0", "expected a number above 0 up to 600 s"),
    ("--grid-amplitudes", "10,nan", "expected comma-separated numbers 0..60 deg"),
    ("--grid-phase-lags", "2", "expected comma-separated numbers 0..1.5 cycles"),
])
@pytest.mark.parametrize("command", ["reproduce", "compare"])
def test_bad_numbers_are_refused_before_work_starts(capsys, command, flag, value, allowed):
    from amphibot.cli import build_parser

    if command == "compare" and flag == "--seed":
        flag, allowed = "--seeds", "expected a whole number 1..100"
    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args([command, f"{flag}={value}"])
    assert exit_.value.code == 2 and f"{flag} {value!r}: {allowed}" in capsys.readouterr().err.splitlines()[-1]


def test_compare_budget_0_is_one_line_and_no_folder(tmp_path):
    proc = subprocess.run([*CLI, "compare", "--budget", "0", "--out", str(tmp_path / "x")], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2 and "--budget '0': expected a whole number 1..10000" in proc.stderr.splitlines()[-1]
    assert not (tmp_path / "x").exists()


def test_the_search_box_edges_are_allowed_grid_cells():
    p = argparse.ArgumentParser()
    add_grid_arguments(p)
    args = p.parse_args(["--grid-amplitudes", "0,60", "--grid-phase-lags", "0,1.5"])
    assert args.grid_amplitudes == (0.0, 60.0) and args.grid_phase_lags == (0.0, 1.5)


def _measured(summary: dict) -> dict:
    """A study's summary without what depends on the machine and on what this command measured itself: wall times,
    the physics floor, the evaluations the cache replayed."""
    def drop(value):
        if isinstance(value, dict):
            return {k: drop(v) for k, v in value.items() if k not in ("wall_s", "replayed")}
        return [drop(v) for v in value] if isinstance(value, list) else value
    return {k: v for k, v in drop(summary).items() if k not in (*FLOOR_KEYS, "replayed_evaluations")}


def _comparable(folder: Path) -> dict[str, object]:
    """The report's files with the wall times and the folder's own path taken out."""
    root = str(folder.resolve())
    summary = _measured(json.loads((folder / "summary.json").read_text().replace(root, "<out>")))
    report = [line for line in (folder / "report.md").read_text().replace(root, "<out>").splitlines()
              if " s wall on " not in line]
    files = {name: (folder / name).read_bytes() for name in ("results.csv", "evaluations.csv", "grid.csv",
                                                             "fig14_sim_down.png", "snapshots/sim_down_1.0.png")}
    return {"summary": summary, "report": report, **files}


def _reproduce(out: Path) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, "reproduce", *TINY, "--out", str(out)], capture_output=True, text=True, timeout=300)


@pytest.mark.serial
def test_a_study_killed_at_a_random_unit_resumes_to_the_uninterrupted_report(tmp_path):
    whole = _reproduce(tmp_path / "whole")
    assert whole.returncode == 0, whole.stderr[-2000:]
    out = tmp_path / "killed"
    log = out / "units.jsonl"
    kill_at = random.randint(1, TINY_UNITS - 3)
    study = subprocess.Popen([*CLI, "reproduce", *TINY, "--out", str(out)], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    workers: list[psutil.Process] = []
    deadline = time.monotonic() + 120
    while study.poll() is None and time.monotonic() < deadline:
        if log.is_file() and log.read_bytes().count(b"\n") >= kill_at:
            workers = psutil.Process(study.pid).children(recursive=True)
            study.send_signal(signal.SIGKILL)
            break
        time.sleep(0.005)
    study.wait()
    assert study.returncode == -signal.SIGKILL, f"the study ended before unit {kill_at}"
    assert workers, "no pool worker was running at the kill"
    _gone, alive = psutil.wait_procs(workers, timeout=5)
    for p in alive:
        p.kill()  # leave no orphan behind when this fails
    assert not [p for p in alive if p.status() != psutil.STATUS_ZOMBIE], f"workers outlived the kill: {alive}"
    before = log.read_bytes()
    kept = before.count(b"\n")
    assert kill_at <= kept < TINY_UNITS, (kill_at, kept)
    with open(log, "ab") as fh:
        fh.write(b'{"unit": "sim_down_1.0/powell/run')  # and a torn last line, as a kill mid-write leaves it

    resumed = _reproduce(out)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert f"{kept} of {TINY_UNITS} units from its units.jsonl, measuring {TINY_UNITS - kept}" in resumed.stderr
    after = log.read_bytes()
    assert after.startswith(before) and after.count(b"\n") == TINY_UNITS
    keys = [json.loads(line)["unit"] for line in after.splitlines()]
    assert len(set(keys)) == TINY_UNITS
    assert _comparable(out) == _comparable(tmp_path / "whole")

    other = subprocess.run([*CLI, "reproduce", *TINY, "--budget", "5", "--out", str(out)], capture_output=True,
                           text=True, timeout=60)
    assert other.returncode == 2 and other.stderr.strip().splitlines() == [
        f"amphibot: error: --out {out} holds another reproduce study (--budget 4 there, 5 now): rerun with its "
        "settings to resume it, or pick another --out"]
    assert log.read_bytes() == after


def test_compare_resumes_the_units_it_lacks_and_refuses_other_settings(tmp_path):
    args = [*CLI, "compare", "--world", "slope_down", "--optimizers", "powell,cmaes", "--seeds", "2", "--budget", "3",
            "--grid-amplitudes", "20,50", "--grid-phase-lags", "0.75", "--jobs", "2", "--json"]
    whole = subprocess.run([*args, "--out", str(tmp_path / "whole")], capture_output=True, text=True, timeout=300)
    assert whole.returncode == 0, whole.stderr[-2000:]
    out = tmp_path / "cut"
    first = subprocess.run([*args, "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr[-2000:]
    # As a crash leaves it: three units logged, the fourth torn, no tables yet.
    lines = (out / "units.jsonl").read_bytes().splitlines(keepends=True)
    (out / "units.jsonl").write_bytes(b"".join(lines[:3]) + lines[3][:20])
    for name in ("compare.json", "compare.md", "runs.csv", "best_so_far.png"):
        (out / name).unlink()
    resumed = subprocess.run([*args, "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert f"3 of {len(lines)} units from its units.jsonl, measuring {len(lines) - 3}" in resumed.stderr

    def comparable(proc: subprocess.CompletedProcess, folder: Path) -> dict:
        return _measured(json.loads(proc.stdout.replace(str(folder.resolve()), "<out>")))

    assert comparable(resumed, out) == comparable(whole, tmp_path / "whole")
    assert (out / "runs.csv").read_bytes() == (tmp_path / "whole" / "runs.csv").read_bytes()
    other = subprocess.run([*args, "--seeds", "3", "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert other.returncode == 2 and "holds another compare study (--seeds 2 there, 3 now)" in other.stderr


def _recipe_lines() -> list[str]:
    """The README's Dask cluster recipe, its commands without the comments."""
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = text.split("<!-- dask cluster recipe")[1].split("<!-- end of the dask cluster recipe -->")[0]
    return [line.split("  #")[0].strip() for line in block.splitlines() if line.startswith(("dask ", "amphibot "))]


def test_the_readmes_dask_cluster_recipe_gives_the_pools_numbers(tmp_path):
    """Regression (issue 23): the README never said how to run a study on a Dask cluster. Its recipe, run
    here as written (scheduler and worker started from this sourced environment, on loopback)."""
    scheduler_cmd, worker_cmd, study_cmd = _recipe_lines()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]

    def local(cmd: str) -> list[str]:
        return (cmd.replace("0.0.0.0", "127.0.0.1").replace("SCHEDULER_HOST", "127.0.0.1")
                .replace("8786", str(port)).split())

    started = [subprocess.Popen([*local(scheduler_cmd), "--no-dashboard"], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True, cwd=tmp_path)]
    try:
        started.append(subprocess.Popen([*local(worker_cmd), "--no-dashboard"], stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, start_new_session=True, cwd=tmp_path))
        study = local(study_cmd)
        study[study.index("--out") + 1] = str(tmp_path / "cluster")
        assert study[:2] == ["amphibot", "reproduce"] and "--scheduler" in study
        small = ["--runs", "1", "--budget", "2", "--grid-amplitudes", "10", "--grid-phase-lags", "1.0",
                 "--conditions", "sim_down_1.0", "--json"]
        cluster = subprocess.run([*study, *small], capture_output=True, text=True, timeout=180)
        pool = subprocess.run(["amphibot", "reproduce", *small, "--jobs", "2", "--out", str(tmp_path / "pool")],
                              capture_output=True, text=True, timeout=180)
    finally:
        for proc in started:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert cluster.returncode == 0, cluster.stderr[-2000:]
    assert pool.returncode == 0, pool.stderr[-2000:]
    a, b = json.loads(cluster.stdout), json.loads(pool.stdout)
    assert a["scheduler"] == f"tcp://127.0.0.1:{port}"
    for x, y in zip(a["conditions"], b["conditions"], strict=True):
        assert x["grid_best"] == y["grid_best"] and [r["best"] for r in x["runs"]] == [r["best"] for r in y["runs"]]
