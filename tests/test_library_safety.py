"""Library safety (issue 22): `amphibot library ...` and `amphibot drive` on a missing, foreign, damaged or
newer library file answer with one line naming the file, exit 2, and leave the file (and its folder)
exactly as they were; reading commands never create a file.

All through ``amphibot.cli.main`` in this process; no graph is started.
"""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path

import pytest
from test_store_safety import _one_line_error, amphibot

from optimizer_node.library import APPLICATION_ID, SCHEMA_VERSION, GaitLibrary, LibraryGait
from optimizer_node.store import RunStore

SUMMARY = {"world": "flat", "frequency_hz": 1.0, "optimizer": "powell", "protocol": "online", "mode": "inprocess",
           "run_id": "r1", "evaluations": 5,
           "best": {"amplitude_deg": 30.0, "phase_lag": 0.75, "amplitude_gain": 1.0, "speed_mps": 0.4}}


def _library(path: Path) -> Path:
    with GaitLibrary(path, mode="c") as lib:
        for f, speed in ((0.4, 0.2), (1.0, 0.4)):
            lib.add(LibraryGait(environment="flat", frequency_hz=f, amplitude_rad=0.5, phase_lag_cycles=0.75,
                                amplitude_gain=1.0, speed_mps=speed, world="flat"))
    return path


def _foreign(kind: str, path: Path) -> str:
    """Write a file of ``kind`` at ``path``; returns what the one line must say about it."""
    if kind == "run store":
        with RunStore(path) as store:
            store.create_run(world="flat", frequency_hz=1.0, optimizer="powell", optimizer_settings={},
                             protocol="online", protocol_settings={})
        return "not a gait library (it holds tables evaluations, runs"
    if kind == "other sqlite":
        db = sqlite3.connect(path)
        db.execute("CREATE TABLE notes (text TEXT)")
        db.commit()
        db.close()
        return "not a gait library (it holds tables notes"
    if kind == "another gaits table":
        db = sqlite3.connect(path)
        db.execute("CREATE TABLE gaits (name TEXT, steps INTEGER)")
        db.execute("INSERT INTO gaits VALUES ('trot', 4)")
        db.commit()
        db.close()
        return "its table gaits lacks the columns id, environment"
    if kind == "garbage":
        path.write_bytes(b"not a database at all " * 300)
        return "not a gait library (not an SQLite database)"
    if kind == "truncated":
        _library(path)
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])
        return "gait library"
    if kind == "damaged page":
        _library(path)
        data = bytearray(path.read_bytes())
        data[4096 + 8: 2 * 4096] = b"\xff" * (4096 - 8)  # page 2 (the gaits table) overwritten
        path.write_bytes(bytes(data))
        return "not a usable gait library ("  # SQLite says "malformed" on open or quick_check names the pages
    if kind == "newer":
        _library(path)
        db = sqlite3.connect(path)
        db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
        db.close()
        return f"schema version {SCHEMA_VERSION + 1} is newer than this program's {SCHEMA_VERSION}"
    if kind == "empty":
        path.write_bytes(b"")
        return "empty (0 bytes)"
    raise AssertionError(kind)


KINDS = ["run store", "other sqlite", "another gaits table", "garbage", "truncated", "damaged page", "newer", "empty"]


def _snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("kind", KINDS)
def test_reading_commands_refuse_a_foreign_or_damaged_file_and_leave_it_as_it_was(kind, tmp_path, capsys):
    """Regression: a run store or another SQLite file got a gaits table, a view and an index; a foreign
    gaits table, a corrupt or a newer file gave a traceback (and the file was switched to WAL)."""
    folder = tmp_path / "data"
    folder.mkdir()
    path = folder / "lib.sqlite"
    needle = _foreign(kind, path)
    before = _snapshot(folder)
    out_csv = tmp_path / "out.csv"
    for command in (["list"], ["list", "--all", "--json"], ["show", "flat"], ["export", "-o", str(out_csv)],
                    ["plot", "-o", str(tmp_path / "plot.png")]):
        out = amphibot(["library", *command, "--library", str(path)], capsys)
        _one_line_error(out, str(path), needle)
        assert _snapshot(folder) == before, command
    assert not out_csv.exists() and not (tmp_path / "plot.png").exists()


@pytest.mark.parametrize("kind", ["run store", "other sqlite", "another gaits table", "garbage", "newer"])
def test_adding_and_building_refuse_a_foreign_file_before_writing(kind, tmp_path, capsys):
    folder = tmp_path / "data"
    folder.mkdir()
    path = folder / "lib.sqlite"
    needle = _foreign(kind, path)
    before = _snapshot(folder)
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps(SUMMARY))
    out = amphibot(["library", "add", str(run), "--library", str(path)], capsys)
    _one_line_error(out, str(path), needle)
    assert _snapshot(folder) == before
    runs = tmp_path / "runs"
    out = amphibot(["library", "build", "--frequencies", "1.0", "--budget", "1", "--jobs", "1",
                    "--library", str(path), "--runs-dir", str(runs)], capsys)
    _one_line_error(out, str(path), needle)
    assert _snapshot(folder) == before and not runs.exists(), "refused before the build, not after it"


def test_reading_a_missing_library_creates_nothing_and_add_creates_one(tmp_path, capsys):
    """Regression: `library list` on a missing file made an empty library and exited 0."""
    path = tmp_path / "new.sqlite"
    for command in (["list"], ["show", "flat"], ["export"], ["plot"]):
        out = amphibot(["library", *command, "--library", str(path)], capsys)
        _one_line_error(out, str(path), "no such gait library")
    assert list(tmp_path.iterdir()) == []
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps(SUMMARY))
    out = amphibot(["library", "add", str(run), "--library", str(path)], capsys)
    assert out.returncode == 0 and out.stdout.startswith("added flat"), out.stderr
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    db.close()
    out = amphibot(["library", "list", "--json", "--library", str(path)], capsys)
    assert out.returncode == 0 and [g["run_id"] for g in json.loads(out.stdout)] == ["r1"]
    missing_folder = tmp_path / "nowhere" / "lib.sqlite"
    out = amphibot(["library", "add", str(run), "--library", str(missing_folder)], capsys)
    _one_line_error(out, str(missing_folder), "does not exist")


def test_a_library_from_before_the_application_id_still_reads_and_adds(tmp_path, capsys):
    path = _library(tmp_path / "old.sqlite")
    db = sqlite3.connect(path)
    db.execute("PRAGMA application_id = 0")
    db.close()
    assert amphibot(["library", "list", "--library", str(path)], capsys).returncode == 0
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps(SUMMARY))
    assert amphibot(["library", "add", str(run), "--library", str(path)], capsys).returncode == 0
    with GaitLibrary(path) as lib:
        assert len(lib.entries()) == 3


def test_reading_a_wal_library_leaves_no_wal_or_shm_beside_it(tmp_path, capsys):
    folder = tmp_path / "data"
    folder.mkdir()
    path = _library(folder / "lib.sqlite")
    before = _snapshot(folder)
    assert list(before) == ["lib.sqlite"] and before["lib.sqlite"][0][18:20] == b"\x02\x02"  # WAL, closed
    out = amphibot(["library", "list", "--library", str(path)], capsys)
    assert out.returncode == 0 and out.stdout.count("flat") == 2, out.stderr
    assert _snapshot(folder) == before


@pytest.mark.parametrize("content, needle", [
    (json.dumps(SUMMARY)[:40], "not a valid run summary (truncated or not JSON"),
    (json.dumps({k: v for k, v in SUMMARY.items() if k != "world"}), "no field 'world'"),
    (json.dumps({**SUMMARY, "best": {**SUMMARY["best"], "phase_lag": "x"}}), "phase_lag_cycles = 'x'"),
    ("[1, 2]", "not a run summary (a JSON list"),
])
def test_adding_a_bad_summary_names_the_file(content, needle, tmp_path, capsys):
    """Regression: a truncated summary.json gave the JSON parser's message without the file's name."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(content)
    path = tmp_path / "lib.sqlite"
    out = amphibot(["library", "add", str(run), "--library", str(path)], capsys)
    _one_line_error(out, str(run / "summary.json"), needle)
    assert not path.exists()


def test_adding_a_truncated_reproduce_report_names_the_file(tmp_path, capsys):
    report = tmp_path / "report"
    report.mkdir()
    (report / "results.csv").write_text("condition,source,speed_mps,amplitude_deg\ncrawl_1.0,powell,0.4")
    out = amphibot(["library", "add", str(report), "--library", str(tmp_path / "lib.sqlite")], capsys)
    _one_line_error(out, str(report / "results.csv"))
    assert not (tmp_path / "lib.sqlite").exists()


@pytest.mark.parametrize("kind", ["run store", "garbage", "newer"])
def test_drive_refuses_a_bad_library_before_starting_a_graph(kind, tmp_path, capsys):
    """Regression: `amphibot drive --headless` on a corrupt library gave a traceback."""
    folder = tmp_path / "data"
    folder.mkdir()
    path = folder / "lib.sqlite"
    needle = _foreign(kind, path)
    before = _snapshot(folder)
    out = amphibot(["drive", "--headless", "--library", str(path), "--out", str(tmp_path / "runs")], capsys)
    _one_line_error(out, str(path), needle)
    assert _snapshot(folder) == before and not (tmp_path / "runs").exists()


@pytest.mark.parametrize("speed", ["nan", "inf", "-0.1", "5"])
def test_drive_refuses_a_speed_outside_the_library_range(speed, tmp_path, capsys):
    """Regression: `amphibot drive --headless --speed nan` was accepted."""
    path = _library(tmp_path / "lib.sqlite")
    out = amphibot(["drive", "--headless", "--speed", speed, "--library", str(path), "--out", str(tmp_path / "runs")],
                   capsys)
    _one_line_error(out, f"--speed {float(speed):g} m/s is out of range, allowed 0 <= --speed <= 0.400 m/s",
                    "environment 'flat'", str(path))
    assert not (tmp_path / "runs").exists()


def test_the_library_modes_and_read_only_add(tmp_path):
    path = _library(tmp_path / "lib.sqlite")
    with GaitLibrary(path) as lib, pytest.raises(ValueError, match="open for reading"):
        lib.add(lib.entries()[0])
    with GaitLibrary(path, mode="w") as lib:  # what the operator stores a re-optimized gait with
        lib.add(LibraryGait(environment="flat+reoptimized", frequency_hz=1.0, amplitude_rad=0.6,
                            phase_lag_cycles=0.7, amplitude_gain=1.0, speed_mps=0.45, world="flat"))
    with GaitLibrary(path) as lib:
        assert lib.environments() == ["flat", "flat+reoptimized"]
    with pytest.raises(ValueError, match="mode = 'x'"):
        GaitLibrary(path, mode="x")
    with pytest.raises(ValueError, match="no such gait library"):
        GaitLibrary(tmp_path / "none.sqlite", mode="w")
    assert not (tmp_path / "none.sqlite").exists()
    os.chmod(path, 0o444)
    try:
        with GaitLibrary(path) as lib:  # a read-only file reads
            assert len(lib.best("flat")) == 2
    finally:
        os.chmod(path, 0o644)


@pytest.mark.serial
@pytest.mark.graph
def test_drive_that_runs_out_of_its_wall_limit_says_so_in_one_line(tmp_path):
    """Regression (issue 22): a node that died under `amphibot drive --headless`, or its --wall-limit running
    out, reached the user as a RuntimeError traceback."""
    import subprocess

    path = _library(tmp_path / "lib.sqlite")
    out = subprocess.run(["amphibot", "drive", "--headless", "--mode", "lockstep", "--wall-limit", "1",
                          "--library", str(path), "--out", str(tmp_path / "runs")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 1, out.stderr[-2000:]
    assert "Traceback" not in out.stderr
    assert "amphibot: error: --headless: no result within --wall-limit 1" in out.stderr, out.stderr[-2000:]
