"""The gait library (SQLite) and the interface functions over it: oracles, bounds, errors."""

from __future__ import annotations

import math
import sqlite3

import numpy as np
import pytest

from lab_core.gait import AMPLITUDE_SIDE_MAX_RAD
from optimizer_node.interface import (
    STOP_SPEED_MPS,
    Command,
    DropMonitor,
    InterfaceFunctions,
    Ramp,
    SpeedEstimator,
    command_from_twist,
    warm_start,
)
from optimizer_node.library import SCHEMA_VERSION, GaitLibrary, LibraryGait
from optimizer_node.operator_core import OperatorCore, OperatorSettings


def _gait(env="flat", f=1.0, a_deg=30.0, phi=0.75, gain=1.0, speed=0.4, **kw) -> LibraryGait:
    return LibraryGait(environment=env, frequency_hz=f, amplitude_rad=math.radians(a_deg), phase_lag_cycles=phi,
                       amplitude_gain=gain, speed_mps=speed, world=env if env != "x" else "flat", **kw)


FLAT = [_gait(f=0.2, a_deg=42, phi=0.28, gain=0.5, speed=0.13), _gait(f=0.5, a_deg=29, phi=0.47, speed=0.30),
        _gait(f=0.8, a_deg=29, phi=0.64, speed=0.39), _gait(f=1.1, a_deg=33, phi=0.80, gain=0.93, speed=0.47),
        _gait(f=1.4, a_deg=32, phi=0.87, speed=0.56)]


def test_best_per_frequency_keeps_the_history(tmp_path):
    path = tmp_path / "lib.sqlite"
    with GaitLibrary(path, mode="c") as lib:
        lib.add(_gait(speed=0.40, run_id="a"))
        lib.add(_gait(speed=0.45, run_id="b"))
        lib.add(_gait(speed=0.42, run_id="c"))
        lib.add(_gait(f=0.4, speed=0.2))
        lib.add(_gait(env="water", speed=0.27))
        assert [g.run_id for g in lib.entries("flat")] == ["", "a", "b", "c"]
        assert [(g.frequency_hz, g.run_id) for g in lib.best("flat")] == [(0.4, ""), (1.0, "b")]
        assert lib.lookup("flat", 1.0000000001).run_id == "b"
        assert lib.lookup("flat", 0.7) is None
        assert lib.environments() == ["flat", "water"]
    with GaitLibrary(path) as lib:  # reopened: the same rows, the schema version kept
        assert len(lib.entries()) == 5
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert {r[1] for r in db.execute("PRAGMA table_info(gaits)")} >= {
        "environment", "frequency_hz", "amplitude_rad", "phase_lag_cycles", "amplitude_gain", "speed_mps", "world",
        "optimizer", "protocol", "preset", "run_id", "source", "code_version", "created_utc"}


def test_require_names_the_known_environments(tmp_path):
    with GaitLibrary(tmp_path / "lib.sqlite", mode="c") as lib:
        lib.add(_gait())
        with pytest.raises(ValueError, match=r"'ice' has no gait .*known: flat"):
            lib.require("ice")


@pytest.mark.parametrize("field, value, match", [
    ("frequency_hz", 0.0, "frequency_hz"), ("frequency_hz", 3.5, "frequency_hz"),
    ("amplitude_rad", -0.1, r"amplitude_rad .*0.0 <= amplitude_rad <= 1.4"),
    ("phase_lag_cycles", 2.5, "phase_lag_cycles"), ("amplitude_gain", math.nan, "amplitude_gain"),
    ("speed_mps", math.inf, "speed_mps"), ("environment", " ", "environment")])
def test_bad_rows_name_the_field(field, value, match):
    fields = {"environment": "flat", "frequency_hz": 1.0, "amplitude_rad": 0.5, "phase_lag_cycles": 0.75,
              "amplitude_gain": 1.0, "speed_mps": 0.4, "world": "flat", field: value}
    with pytest.raises(ValueError, match=match):
        LibraryGait(**fields)


def test_interface_passes_through_the_library_and_stays_within_it():
    f = InterfaceFunctions(FLAT)
    for g in FLAT:
        a, phi, gain = f.shape(g.frequency_hz)
        assert (a, phi, gain) == pytest.approx((g.amplitude_rad, g.phase_lag_cycles, g.amplitude_gain))
        assert f.predicted_speed(g.frequency_hz) == pytest.approx(g.speed_mps)
    nu = np.linspace(0.2, 1.4, 241)
    shapes = np.array([f.shape(v) for v in nu])
    for k, g0 in enumerate(FLAT[:-1]):  # PCHIP: monotone between neighbours, no overshoot
        g1 = FLAT[k + 1]
        inside = (nu >= g0.frequency_hz) & (nu <= g1.frequency_hz)
        for col, attr in enumerate(("amplitude_rad", "phase_lag_cycles", "amplitude_gain")):
            lo, hi = sorted((getattr(g0, attr), getattr(g1, attr)))
            assert np.all((shapes[inside, col] >= lo - 1e-12) & (shapes[inside, col] <= hi + 1e-12))
            assert np.all(np.diff(shapes[inside, col]) * np.sign(getattr(g1, attr) - getattr(g0, attr) or 1) >= -1e-12)
    assert f.shape(0.05) == pytest.approx(f.shape(0.2)) and f.shape(2.0) == pytest.approx(f.shape(1.4))
    speeds = [f.predicted_speed(v) for v in np.linspace(0.01, 1.4, 100)]
    assert np.all(np.diff(speeds) >= 0) and f.max_speed_mps == pytest.approx(0.56)


BOX = ((0.0, 0.0, 0.0), (math.radians(60.0), 1.5, 1.0))


def test_a_warm_start_interpolates_the_other_frequencies_and_never_uses_the_one_under_test():
    protocol = {"protocol": "simulation"}
    gaits = [_gait(f=0.2, a_deg=40, phi=0.30, gain=0.5, speed=0.10, **protocol),
             _gait(f=0.2, a_deg=20, phi=0.90, gain=0.9, speed=0.05, **protocol),  # slower at 0.2 Hz: not used
             _gait(f=0.8, a_deg=30, phi=0.70, gain=1.0, speed=0.40, **protocol),
             _gait(f=0.5, a_deg=55, phi=1.40, gain=0.2, speed=9.00, **protocol),  # the frequency under test
             _gait(f=0.8, a_deg=50, phi=0.10, gain=0.1, speed=9.00, protocol="online"),  # another protocol
             _gait(env="water", f=0.8, a_deg=50, phi=0.10, gain=0.1, speed=9.0, **protocol)]  # another world
    start = warm_start(gaits, "flat", "simulation", 0.5, *BOX)
    assert [g.frequency_hz for g in start.gaits] == [0.2, 0.8] and [g.speed_mps for g in start.gaits] == [0.10, 0.40]
    expected = InterfaceFunctions([gaits[0], gaits[2]]).shape(0.5)
    assert start.point == pytest.approx(expected) and not start.clipped
    assert math.radians(30) < start.point[0] < math.radians(40)
    assert "from the library's gaits at 0.2 Hz" in start.describe()
    # beyond the library's frequencies the nearest end's gait, clipped into the search box
    wide = warm_start([_gait(f=0.4, a_deg=70, phi=1.8, gain=1.2, speed=0.1, **protocol)], "flat", "simulation", 1.0, *BOX)
    assert wide.point == pytest.approx(BOX[1]) and wide.clipped and "clipped" in wide.describe()
    with pytest.raises(ValueError, match=r"no library gait of world 'flat' under protocol 'simulation' at a frequency "
                                         r"other than 0.5 Hz .* the library holds flat/simulation 0.5 Hz"):
        warm_start([gaits[3]], "flat", "simulation", 0.5, *BOX)


@pytest.mark.parametrize("wanted", [0.05, 0.13, 0.2, 0.35, 0.5, 0.56])
def test_the_frequency_for_a_speed_inverts_the_prediction(wanted):
    f = InterfaceFunctions(FLAT)
    nu = f.frequency_for_speed(wanted)
    assert f.predicted_speed(nu) == pytest.approx(wanted, abs=2e-3)
    assert f.predicted_speed(nu - 0.002) < wanted  # the lowest such frequency


def test_stop_beyond_and_turning():
    f = InterfaceFunctions(FLAT)
    assert f.gait(0.0, 0.0).amplitude_rad == 0.0 and f.frequency_for_speed(STOP_SPEED_MPS) is None
    assert f.gait(9.0, 0.0).frequency_hz == pytest.approx(1.4)  # beyond the top speed: the fastest gait
    straight, left, right = f.gait(0.3, 0.0), f.gait(0.3, 0.5), f.gait(0.3, -0.5)
    assert left.amplitude_rad == pytest.approx(straight.amplitude_rad) == pytest.approx(right.amplitude_rad)
    assert (left.amplitude_left_rad - left.amplitude_right_rad) / left.amplitude_rad == pytest.approx(0.5)
    assert (right.amplitude_left_rad - right.amplitude_right_rad) / right.amplitude_rad == pytest.approx(-0.5)
    assert left.frequency_hz == straight.frequency_hz and left.phase_lag_cycles == straight.phase_lag_cycles
    with pytest.raises(ValueError, match=r"turn = 1.5 is out of range, allowed -1 <= turn <= 1"):
        f.gait(0.3, 1.5)


def test_a_large_amplitude_clips_the_turn_to_the_side_bound():
    big = InterfaceFunctions([_gait(env="water", f=1.0, a_deg=60.0, speed=0.3)])
    g = big.gait(0.3, 1.0)
    assert g.amplitude_left_rad == pytest.approx(AMPLITUDE_SIDE_MAX_RAD)
    assert g.amplitude_rad == pytest.approx(math.radians(60.0))


def test_one_frequency_scales_the_speed_down_by_the_frequency():
    one = InterfaceFunctions([_gait(f=1.0, speed=0.4)])
    assert one.frequency_for_speed(0.4) == pytest.approx(1.0, abs=1e-3)
    assert one.gait(0.2, 0.0).frequency_hz < 1.0
    assert one.shape(0.5) == one.shape(1.0)


def test_twist_mapping_clips_and_names_fields():
    cmd, notes = command_from_twist(0.2, 0.5, 0.45, 1.0)
    assert cmd == Command(0.2, 0.5) and notes == []
    cmd, notes = command_from_twist(-0.1, 3.0, 0.45, 2.0)
    assert cmd == Command(0.0, 1.0)
    assert "linear.x = -0.1 m/s clipped to the allowed 0..0.450 m/s" in notes[0]
    assert "angular.z = 3 rad/s clipped to the allowed -2..2 rad/s" in notes[1]
    with pytest.raises(ValueError, match="angular.z = nan must be finite"):
        command_from_twist(0.1, math.nan, 0.45, 1.0)


def test_ramp_limits_the_rate():
    r = Ramp(accel_mps2=0.2, turn_rate_per_s=1.0)
    assert r.step(Command(0.0, 0.0), 0.0) == Command(0.0, 0.0)
    c = r.step(Command(0.4, -1.0), 0.5)
    assert c.speed_mps == pytest.approx(0.1) and c.turn == pytest.approx(-0.5)
    assert r.step(Command(0.4, -1.0), 10.0) == Command(0.4, -1.0)


def test_speed_estimator_on_a_line_and_a_circle():
    e = SpeedEstimator(window_s=4.0)
    for k in range(100):  # 15 fps along a line at 0.3 m/s, heading 30 deg
        t = k / 15
        m = e.add(t, 0.3 * t * math.cos(math.pi / 6), 0.3 * t * math.sin(math.pi / 6), True)
    assert m.speed_mps == pytest.approx(0.3) and math.degrees(m.heading_rad) == pytest.approx(30.0)
    assert m.yaw_rate_rad_s == pytest.approx(0.0, abs=1e-9)
    e = SpeedEstimator(window_s=2.0)
    for k in range(60):  # counterclockwise circle, radius 1 m at 0.25 m/s: yaw rate +0.25 rad/s
        t = k / 15
        m = e.add(t, math.sin(0.25 * t), 1 - math.cos(0.25 * t), True)
    assert m.yaw_rate_rad_s == pytest.approx(0.25, rel=1e-2)
    assert e.add(5.0, 0.0, 0.0, False) is None and e.motion() is None


def test_drop_monitor_reports_once_after_its_window():
    d = DropMonitor(ratio=0.7, window_s=5.0, settle_s=2.0)
    d.hold(0.0)
    assert d.update(1.0, 0.0, 0.4, 0.0) is None  # settling
    assert d.update(3.0, 0.30, 0.4, 0.0) is None  # 75 %: fine
    assert d.update(4.0, 0.20, 0.4, 0.0) is None  # below since 4 s
    assert d.update(6.0, 0.20, 0.4, 0.6) is None  # turning: not judged, window restarts
    assert d.update(7.0, 0.20, 0.4, 0.0) is None
    report = d.update(12.0, 0.21, 0.4, 0.0)
    assert report is not None and report.since_s == 7.0 and report.ratio == pytest.approx(0.525)
    assert d.update(20.0, 0.2, 0.4, 0.0) is None  # once
    with pytest.raises(ValueError, match="ratio = 1.5, allowed 0 < ratio < 1"):
        DropMonitor(ratio=1.5)


def test_operator_core_sends_on_change_and_pauses():
    core = OperatorCore(InterfaceFunctions(FLAT), OperatorSettings(accel_mps2=1.0))
    assert core.on_twist(0.3, 0.0) == []
    first = core.on_frame(0.0, 0.0, 0.0, True)
    assert first.gait is not None and first.gait.frequency_hz == pytest.approx(core.functions.frequency_for_speed(0.3))
    assert core.on_frame(1 / 15, 0.01, 0.0, True).gait is None  # unchanged: nothing sent
    core.pause()
    core.on_twist(0.5, 0.0)
    assert core.on_frame(0.2, 0.02, 0.0, True).gait is None
    core.resume()
    assert core.on_frame(0.3, 0.03, 0.0, True).gait is not None
    with pytest.raises(ValueError, match="drop_ratio = 1.2 is out of range"):
        OperatorSettings(drop_ratio=1.2)
