"""`amphibot library add|list|show|export|build|plot` as a user runs them (real runs, real SQLite).

The commands run through ``amphibot.cli.main`` in this process (each `amphibot` process start
costs seconds of imports); ``build`` still optimizes in its worker processes.
"""

from __future__ import annotations

import csv
import json
import math
import sqlite3
from pathlib import Path

import pytest

from amphibot.cli import main

REPO = Path(__file__).resolve().parents[1]


def run_cli(argv: list[str], check: bool = False, timeout: float = 0.0):
    """``amphibot ARGV`` in process: an object with returncode, stdout and stderr."""
    import contextlib
    import io
    from types import SimpleNamespace

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv[1:])
    if check and code != 0:
        pytest.fail(f"amphibot {' '.join(argv[1:])} exited {code}: {err.getvalue()}")
    return SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


def test_build_add_list_show_export_plot(tmp_path):
    lib = str(tmp_path / "lib.sqlite")
    build = run_cli(["amphibot", "library", "build", "--world", "flat", "--frequencies", "0.6,1.2", "--budget", "2",
                     "--jobs", "2", "--library", lib, "--runs-dir", str(tmp_path / "runs"), "--json"], timeout=240)
    assert build.returncode == 0, build.stderr
    built = json.loads(build.stdout)
    assert [r["frequency_hz"] for r in built["runs"]] == [0.6, 1.2]
    assert all(r["evaluations"] == 2 and r["best_speed_mps"] > 0.05 for r in built["runs"])

    run = run_cli(["amphibot", "optimize", "--mode", "inprocess", "--world", "water", "--budget", "2", "--no-video",
                   "--out", str(tmp_path / "runs"), "--run-id", "swim-test", "--json"], timeout=240)
    assert run.returncode == 0, run.stderr
    added = run_cli(["amphibot", "library", "add", str(tmp_path / "runs" / "swim-test"), str(REPO / "docs" / "reproduce"),
                     "--library", lib])
    assert added.returncode == 0, added.stderr
    assert added.stdout.count("added ") == 11  # the run, and the ten conditions' best runs

    rows = json.loads(run_cli(["amphibot", "library", "list", "--library", lib, "--json"], check=True).stdout)
    flat = {r["frequency_hz"]: r for r in rows if r["environment"] == "flat"}
    assert sorted(flat) == [0.4, 0.6, 1.0, 1.2]
    assert flat[0.6]["preset"] == "build" and flat[0.6]["protocol"] == "online"
    assert flat[1.0]["preset"] in ("crawl_1.0", "sim_flat_1.0")
    water_run = json.loads(run.stdout)["best"]
    water = {r["frequency_hz"]: r for r in rows if r["environment"] == "water"}
    assert water[1.0]["speed_mps"] >= water_run["speed_mps"]  # the faster of the run and the study
    everything = json.loads(run_cli(["amphibot", "library", "list", "--all", "--library", lib, "--json"], check=True).stdout)
    assert len(everything) == 13 and any(r["run_id"] == "swim-test" for r in everything)

    shown = json.loads(run_cli(["amphibot", "library", "show", "flat", "--library", lib, "--json"], check=True).stdout)
    nus = [r["frequency_hz"] for r in shown["interface"]]
    assert nus == sorted(nus) and shown["interface"][-1]["speed_mps"] == shown["max_speed_mps"]

    out = tmp_path / "gaits.csv"
    run_cli(["amphibot", "library", "export", "--library", lib, "-o", str(out)], check=True)
    with open(out, newline="") as fh:
        exported = list(csv.DictReader(fh))
    assert len(exported) == len(rows) and math.isclose(float(exported[0]["amplitude_rad"]),
                                                      math.radians(float(exported[0]["amplitude_deg"])))
    png = tmp_path / "interface.png"
    run_cli(["amphibot", "library", "plot", "--library", lib, "--environments", "flat,water", "-o", str(png)], check=True)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    missing = run_cli(["amphibot", "library", "show", "ice", "--library", lib])
    assert missing.returncode == 2 and "environment = 'ice' has no gait" in missing.stderr
    assert sqlite3.connect(lib).execute("SELECT COUNT(*) FROM best").fetchone()[0] == len(rows)
