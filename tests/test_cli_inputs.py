"""Every `amphibot` input is refused before any work starts, in one line naming the flag and the range (issue 22).

Regressions: `video -o /nonexistent/x.mp4` created /nonexistent and `-o` a folder ended in a
traceback after the whole simulation and render; `--gait 100,...` was refused as
`amplitude_left_rad = 0.87` in radians of half the amplitude; `optimize --start 400,0.75,1`
reported `x0[0] = 6.98` after the progress bar started; `optimize --link-loss 1.0` ran 18 s
and blamed /cpg/gait_ack; `--fps 0`, `--width 17`, `--seconds -1`, `--noise nan`, ... were
accepted. Each case is called in this process through the entry point's main().
"""

from __future__ import annotations

import math
import os

import pytest

from amphibot.cli import build_parser, main
from lab_core.gait import AMPLITUDE_GAIN_MAX, AMPLITUDE_SIDE_MAX_RAD, PHASE_LAG_MAX_CYCLES
from optimizer_node.space import DEFAULT_UPPER

GAIT = ["--gait", "33,0.75,0.88"]
SMALL = ["--seconds", "0.1", "--fps", "10", "--width", "32", "--height", "32"]  # fast if it did run
INPROCESS = ["optimize", "--mode", "inprocess", "--no-video", "--protocol", "simulation",
             "--protocol-settings", "settle_s=0.5,measure_s=0.5", "--budget", "1"]


def refused(args: list[str], capsys) -> str:
    """The one stderr line of `amphibot ARGS`, which must exit 2 without a traceback and print nothing else."""
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        main(args)
    out = capsys.readouterr()
    assert exit_.value.code == 2, out.err[-2000:]
    assert "Traceback" not in out.err and out.out == "", out
    lines = [line for line in out.err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("amphibot: error: "), out.err
    return lines[0]


# --- case 8: -o is checked before the simulation ---------------------------------------------------------
def test_an_output_in_a_missing_folder_is_refused_and_nothing_is_created(tmp_path, capsys):
    target = tmp_path / "missing" / "x.mp4"
    line = refused(["video", *GAIT, *SMALL, "-o", str(target)], capsys)
    assert f"-o '{target}': no folder {target.parent} (create it first)" in line, line
    assert list(tmp_path.iterdir()) == []


def test_an_output_that_is_a_folder_is_refused(tmp_path, capsys):
    line = refused(["video", *GAIT, *SMALL, "-o", str(tmp_path)], capsys)
    assert f"-o '{tmp_path}': is a folder, expected a file name" in line, line


def test_an_output_under_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    line = refused(["snapshots", *GAIT, "-o", str(tmp_path / "notes.txt" / "x.png")], capsys)
    assert "notes.txt is not a folder" in line, line
    assert (tmp_path / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("command, name, allowed", [
    ("video", "clip.png", "expected a .mp4/.mkv/.mov file"),
    ("snapshots", "strip.mp4", "expected a .png file"),
])
def test_an_output_with_the_wrong_suffix_is_refused(tmp_path, capsys, command, name, allowed):
    line = refused([command, *GAIT, "-o", str(tmp_path / name)], capsys)
    assert allowed in line, line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_an_output_in_a_read_only_folder_is_refused(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir(mode=0o500)
    line = refused(["video", *GAIT, *SMALL, "-o", str(folder / "x.mp4")], capsys)
    assert "cannot be written" in line, line


def test_an_existing_output_file_may_be_replaced_and_the_check_leaves_it_as_it_was(tmp_path):
    from amphibot.media.video import output_problem

    old = tmp_path / "old.mp4"
    old.write_bytes(b"an earlier clip")
    assert output_problem(old, (".mp4",)) is None
    assert old.read_bytes() == b"an earlier clip"
    assert output_problem(tmp_path / "new.mp4", (".mp4",)) is None
    assert list(tmp_path.iterdir()) == [old]


# --- case 13: a gait and a start point inside their boxes, in the units typed --------------------------
A_MAX_DEG = "80.214"  # A's upper edge, 2 x AMPLITUDE_SIDE_MAX_RAD = 80.21409 deg, rounded into the range


def test_the_amplitude_edge_is_printed_inside_the_range():
    assert math.radians(float(A_MAX_DEG)) <= 2 * AMPLITUDE_SIDE_MAX_RAD < math.radians(float(A_MAX_DEG) + 1e-3)


@pytest.mark.parametrize("gait, message", [
    ("100,0.75,0.5", f"--gait '100,0.75,0.5': A = 100 deg is outside a gait's range 0..{A_MAX_DEG} deg"),
    ("33,2.5,0.5", f"Phi = 2.5 cycles is outside a gait's range {-PHASE_LAG_MAX_CYCLES:g}..{PHASE_LAG_MAX_CYCLES:g} "
                   "cycles"),
    ("33,0.75,1.6", f"alpha_1 = 1.6 is outside a gait's range 0..{AMPLITUDE_GAIN_MAX:g}"),
    ("33,0.75,nan", "alpha_1 = nan is outside"),
    ("-5,0.75,0.5", "A = -5 deg is outside"),
])
@pytest.mark.parametrize("command", ["video", "snapshots"])
def test_a_gait_outside_its_range_is_refused_in_degrees(tmp_path, capsys, command, gait, message):
    suffix = ".mp4" if command == "video" else ".png"
    line = refused([command, f"--gait={gait}", "-o", str(tmp_path / f"x{suffix}")], capsys)
    assert message in line, line


def test_a_gait_on_the_edge_of_its_range_is_accepted(tmp_path):
    edge = f"{A_MAX_DEG},{PHASE_LAG_MAX_CYCLES:g},{AMPLITUDE_GAIN_MAX:g}"
    args = build_parser().parse_args(["video", "--gait", edge, "-o", str(tmp_path / "x.mp4")])
    assert args.gait == pytest.approx((math.radians(float(A_MAX_DEG)), PHASE_LAG_MAX_CYCLES, AMPLITUDE_GAIN_MAX))


@pytest.mark.parametrize("start, message", [
    ("400,0.75,1", f"--start '400,0.75,1': A = 400 deg is outside the search box 0..{math.degrees(DEFAULT_UPPER[0]):g}"
                   " deg"),
    ("30,0.75,1.2", f"alpha_1 = 1.2 is outside the search box 0..{DEFAULT_UPPER[2]:g}"),
    ("30,-0.1,0.5", f"Phi = -0.1 cycles is outside the search box 0..{DEFAULT_UPPER[1]:g} cycles"),
])
def test_a_start_point_outside_the_search_box_is_refused_before_the_run(tmp_path, capsys, start, message):
    line = refused([*INPROCESS, "--out", str(tmp_path), "--start", start], capsys)
    assert message in line, line
    assert list(tmp_path.iterdir()) == []


def test_the_search_box_says_why_it_is_narrower_than_a_gaits_range(tmp_path, capsys):
    """Regression (issue 23): the box allowed 60 deg while gaits up to ~80 deg were accepted, unexplained."""
    line = refused([*INPROCESS, "--out", str(tmp_path), "--start", "70,0.75,1"], capsys)
    assert "A = 70 deg is outside the search box 0..60 deg (the seed's search box" in line, line
    assert f"gaits up to {float(A_MAX_DEG):.1f} deg" in line, line


# --- case 15: an optimization over a radio that loses everything ---------------------------------------
def test_optimize_refuses_a_link_that_loses_every_copy(tmp_path, capsys):
    line = refused([*INPROCESS, "--out", str(tmp_path), "--link-loss", "1.0"], capsys)
    assert ("--link-loss '1.0': expected a number 0 <= P < 1: at 1 every copy is lost and no gait ever reaches "
            "the robot") in line, line
    assert list(tmp_path.iterdir()) == []


def test_launch_keeps_a_dead_radio_as_a_fault_experiment():
    assert build_parser().parse_args(["launch", "--link-loss", "1.0"]).link_loss == 1.0


# --- the other numbers: nan, inf, negative seconds, zero fps or pixels -----------------------------------
@pytest.mark.parametrize("args, message", [
    (["video", "--fps", "0"], "--fps '0': expected a number 1..120"),
    (["video", "--fps", "nan"], "--fps 'nan': expected a number 1..120"),
    (["video", "--seconds", "-1"], "--seconds '-1': expected a number 0 < S <= 3600 s"),
    (["video", "--seconds", "inf"], "--seconds 'inf': expected a number 0 < S <= 3600 s"),
    (["video", "--width", "0"], "--width '0': expected a whole number 16..4096 px"),
    (["video", "--height", "31"], "--height '31': expected an even number of pixels"),
    (["video", "--settle", "-1"], "--settle '-1': expected a number 0..3600 s"),
    (["video", "--frequency", "nan"], "--frequency 'nan': expected a number 0 < F <= 3 Hz"),
    (["snapshots", "--frequency", "0"], "--frequency '0': expected a number 0 < F <= 3 Hz"),
    (["snapshots", "--every", "0"], "--every '0': expected a number 0.01..60 s"),
    (["snapshots", "--seconds", "-0.5"], "--seconds '-0.5': expected a number 0..600 s"),
    (["snapshots", "--width", "1e9"], "--width '1e9': expected a whole number 16..4096 px"),
])
def test_video_and_snapshot_numbers_are_bounded(tmp_path, capsys, args, message):
    suffix = ".mp4" if args[0] == "video" else ".png"
    line = refused([*args, *GAIT, "-o", str(tmp_path / f"x{suffix}")], capsys)
    assert message in line, line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, message", [
    (["optimize", "--frequency", "0"], "--frequency '0': expected a number 0 < F <= 3 Hz"),
    (["optimize", "--frequency", "inf"], "--frequency 'inf'"),
    (["optimize", "--noise", "nan"], "--noise 'nan': expected a number 0..1 m"),
    (["optimize", "--noise", "-0.01"], "--noise '-0.01'"),
    (["optimize", "--seed", "-1"], "--seed '-1': expected a whole number 0..2147483647"),
    (["sweep", "--frequency", "-1"], "--frequency '-1'"),
    (["sweep", "--jobs", "-2"], "--jobs '-2': expected a whole number 0..1024"),
    (["bench", "--seconds", "0"], "--seconds '0': expected a number 0 < S <= 3600 s"),
    (["bench", "--seconds", "nan"], "--seconds 'nan'"),
])
def test_other_numbers_are_bounded(tmp_path, capsys, args, message):
    line = refused(args, capsys)
    assert message in line, line


# --- flags that took any number (a negative step, a zero wall limit, a budget the operator refuses later) ---
@pytest.mark.parametrize("args, message", [
    (["oscillators", "--generations", "0"], "--generations '0': expected a whole number 1..1000"),
    (["oscillators", "--seed", "-1"], "--seed '-1': expected a whole number 0..2147483647"),
    (["oscillators", "--seconds", "0"], "--seconds '0': expected a number 0 < S <= 3600 s"),
    (["oscillators", "--settle", "nan"], "--settle 'nan': expected a number 0..3600 s"),
    (["drive", "--speed-step", "-0.05"], "--speed-step '-0.05': expected a number 0 < D <= 1 m/s"),
    (["drive", "--turn-step", "0"], "--turn-step '0': expected a number 0 < T <= 2"),
    (["drive", "--turn-full-scale", "0"], "--turn-full-scale '0': expected a number 0.01..100 rad/s"),
    (["drive", "--seconds", "inf"], "--seconds 'inf': expected a number 0 < S <= 86400 s"),
    (["drive", "--wall-limit", "0"], "--wall-limit '0': expected a number 0 < W <= 86400 s"),
    (["drive", "--drop-window", "-1"], "--drop-window '-1': expected a number 0..600 s"),
    (["drive", "--drop-ratio", "1.5"], "--drop-ratio '1.5': expected a number 0.01..0.99"),
    (["drive", "--budget", "0"], "--budget '0': expected a whole number 1..200"),
    (["library", "build", "--budget", "-1"], "--budget '-1': expected a whole number 0..10000"),
    (["library", "build", "--jobs", "-1"], "--jobs '-1': expected a whole number 0..1024"),
    (["optimize", "--budget", "10001"], "--budget '10001': expected a whole number 0..10000"),
])
def test_steps_limits_and_budgets_are_bounded(capsys, args, message):
    line = refused(args, capsys)
    assert message in line, line
