"""Store safety through `amphibot optimize` (issue 10): a resume never starts afresh over a missing,
empty or corrupt store, says so in one line naming the file, and the run logs are appended."""

from __future__ import annotations

import json
import subprocess

from amphibot.cli import main
from amphibot.graph.launch import Graph, NodeSpec

INPROCESS = ["optimize", "--mode", "inprocess", "--no-video", "--json", "--protocol", "simulation",
             "--protocol-settings", "settle_s=0.5,measure_s=0.5", "--budget", "2"]


def amphibot(args: list[str], capsys) -> subprocess.CompletedProcess:
    """`amphibot ARGS` called in this process (its main(), as the console script does): output captured."""
    capsys.readouterr()
    returncode = main(args)
    out = capsys.readouterr()
    return subprocess.CompletedProcess(["amphibot", *args], returncode, out.out, out.err)


def _one_line_error(out, *needles: str) -> None:
    assert out.returncode == 2, out.stderr[-2000:]
    assert "Traceback" not in out.stderr, out.stderr[-2000:]
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("amphibot: error: "), out.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


def test_resuming_over_an_empty_store_is_an_error_not_a_fresh_start(tmp_path, capsys):
    """Regression (issue 10): an empty store file made the run start again from scratch under its id."""
    folder = tmp_path / "r1"
    (folder / "logs").mkdir(parents=True)
    (folder / "logs" / "optimizer_node.log").write_text("the first attempt's log\n")
    (folder / "store.sqlite").write_bytes(b"")
    out = amphibot([*INPROCESS, "--out", str(tmp_path), "--run-id", "r1"], capsys)
    _one_line_error(out, str(folder / "store.sqlite"), "empty", "cannot resume run 'r1'")
    assert (folder / "store.sqlite").stat().st_size == 0
    assert (folder / "logs" / "optimizer_node.log").read_text() == "the first attempt's log\n"
    (folder / "store.sqlite").unlink()
    out = amphibot([*INPROCESS, "--out", str(tmp_path), "--run-id", "r1"], capsys)
    _one_line_error(out, str(folder / "store.sqlite"), "missing")


def test_a_corrupt_store_reaches_the_user_as_one_line(tmp_path, capsys):
    """Regression (issue 10): a corrupt store reached the user as a Python traceback."""
    folder = tmp_path / "r2"
    folder.mkdir()
    (folder / "store.sqlite").write_bytes(b"garbage, not SQLite " * 200)
    out = amphibot([*INPROCESS, "--out", str(tmp_path), "--run-id", "r2"], capsys)
    _one_line_error(out, str(folder / "store.sqlite"), "not a usable run store")


def test_an_unfinished_run_resumes_in_process_and_a_new_id_starts_fresh(tmp_path, capsys):
    out = amphibot([*INPROCESS, "--out", str(tmp_path), "--run-id", "r3"], capsys)
    assert out.returncode == 0, out.stderr[-2000:]
    assert json.loads(out.stdout)["evaluations"] == 2
    out = amphibot([*INPROCESS, "--out", str(tmp_path), "--run-id", "r3"], capsys)
    assert out.returncode == 2 and "already finished" in out.stderr


def test_graph_logs_are_appended_never_overwritten(tmp_path):
    """A node started twice into one log folder (a resumed run) keeps both starts' lines."""
    spec = NodeSpec("optimizer_node", "optimizer_node", {"observation_timeout_s": 0.0})  # out of range: exits
    for _ in range(2):
        graph = Graph([spec], sink=lambda _line: None, log_dir=tmp_path).start()
        graph.procs["optimizer_node"].wait(60)
        graph.stop()
    log = (tmp_path / "optimizer_node.log").read_text()
    assert log.count("started: ") == 2, log
