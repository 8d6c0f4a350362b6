"""`amphibot video` writes an MP4 that ffmpeg reads back; `amphibot snapshots` a PNG of the asked size."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from amphibot.media.video import KEY_BAND_PX, composite
from graph_util import run_cli


def test_video_writes_an_mp4_with_the_expected_frames(tmp_path):
    import imageio_ffmpeg

    out = tmp_path / "crawl.mp4"
    run = run_cli(["amphibot", "video", "--world", "flat", "--frequency", "1", "--gait", "33,0.75,0.88",
                   "--seconds", "1", "--fps", "12", "--camera", "side", "--width", "160", "--height", "120",
                   "-o", str(out)], timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "12 frames at 12 fps" in run.stdout
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == 12 and seconds == pytest.approx(1.0, abs=0.05)
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = reader.__next__()
    assert tuple(meta["size"]) == (160, 120) and meta["codec"] == "h264"
    first = np.frombuffer(next(reader), dtype=np.uint8).reshape(120, 160, 3)
    reader.close()
    assert first.std() > 5  # a picture, not a blank frame


def test_snapshots_writes_a_png_of_the_expected_size(tmp_path):
    out = tmp_path / "strip.png"
    run = run_cli(["amphibot", "snapshots", "--world", "water", "--frequency", "1", "--gait", "40,0.5,0.5",
                   "--settle", "0.5", "--seconds", "0.36", "--width", "240", "--height", "80", "-o", str(out)],
                  timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "4 snapshots every 0.12 s" in run.stdout
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    # the IHDR chunk: width, height (the rendered image and the time key's band under it)
    assert struct.unpack(">II", data[16:24]) == (240, 80 + KEY_BAND_PX)


def test_bad_gait_is_a_clear_error(tmp_path, capsys):
    from amphibot.cli import build_parser

    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args(["snapshots", "--gait", "33,0.75", "-o", str(tmp_path / "x.png")])
    assert exit_.value.code == 2 and "--gait '33,0.75': expected A_DEG,PHI,ALPHA1" in capsys.readouterr().err


def test_composite_lays_newer_snapshots_over_older_ones():
    background = np.full((4, 4, 3), 100, dtype=np.uint8)
    old, new = background.copy(), background.copy()
    old[0:2, 0:2] = 30  # the robot where it was
    new[1:3, 1:3] = 30  # ... and where it is: overlapping at pixel (1, 1)
    out = composite(background, [old, new])
    assert (out[3, 3] == 100).all()  # background untouched
    assert not (out[1, 1] == out[0, 0]).all()  # the overlap shows the newest, opaque
    assert (out[1, 1] == out[2, 2]).all()
    assert not (out[0, 0] == 100).all()  # the oldest is there, half transparent
