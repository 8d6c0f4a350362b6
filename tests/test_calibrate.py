"""`amphibot calibrate` (issue 19): residuals against the seed's targets, and a killed calibration resumes.

The physics is replaced here by a closed-form landscape of the candidate's parameters (the
command's own pool, replay and log are what is tested; the model terms have tests of their own
in src/sim_bridge/test/test_sim_model_terms.py, the fit itself runs in `amphibot calibrate`).
"""

from __future__ import annotations

import json
import math

import pytest

from amphibot.cli import main
from amphibot.studies import calibrate

ARGS = ["calibrate", "--budget", "6", "--popsize", "3", "--stages", "crawl", "--jobs", "1", "--no-checks", "--json"]


def fake_speed(job):
    """A smooth landscape: the grid peaks where A and Phi meet the candidate's mu_perp and torque limit."""
    spec, g = job
    a0 = 20.0 + 40.0 * spec.torque_limit_nm
    return 0.3 * math.exp(-((g.amplitude_deg - a0) / 25.0) ** 2 - (g.phase_lag - spec.mu_perpendicular) ** 2) * g.gain


KILL_AT: list[float] = []
"""The torque limit of the candidate whose scoring dies (set before the command forks its workers)."""


def dying_speed(job):
    """fake_speed, except for the candidate in KILL_AT: its workers die as under a kill."""
    if KILL_AT and job[0].torque_limit_nm == KILL_AT[0]:
        raise RuntimeError("killed")
    return fake_speed(job)


def test_residuals_of_a_perfect_emulator_are_zero():
    seed = calibrate.CONDITIONS["crawl_0.4"].seed()
    gaits = calibrate.gaits_of("crawl_0.4")
    speeds = [0.0] * len(gaits)
    cells = [i for i, g in enumerate(gaits) if not g.optimum]
    best = min(cells, key=lambda i: abs(gaits[i].amplitude_deg - 50) + abs(gaits[i].phase_lag - 1.0))
    speeds[best] = seed["grid_max"]["speed_mps"]
    optima = [i for i, g in enumerate(gaits) if g.optimum]
    for i, o in zip(optima, [seed["optimum"], *seed["other_optima"]], strict=True):
        speeds[i] = o["speed_mps"]
    terms = calibrate.residuals("crawl_0.4", gaits, speeds)
    assert calibrate.loss(terms) == pytest.approx(0.0, abs=1e-24), terms
    speeds[best] = None  # a voided cell is never the grid's best
    assert calibrate.residuals("crawl_0.4", gaits, speeds)["crawl_0.4/grid_max_mps"][1] < seed["grid_max"]["speed_mps"]


def test_a_killed_calibration_resumes_to_the_uninterrupted_result(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(calibrate, "_speed", fake_speed)
    assert main([*ARGS, "--out", str(tmp_path / "whole")]) == 0
    whole = json.loads(capsys.readouterr().out)
    fourth = json.loads((tmp_path / "whole" / "units.jsonl").read_text().splitlines()[3])["x"]
    KILL_AT[:] = [fourth[[p.name for p in calibrate.STAGES[0].parameters].index("torque_limit_nm")]]
    monkeypatch.setattr(calibrate, "_speed", dying_speed)
    with pytest.raises(RuntimeError, match="killed"):
        main([*ARGS, "--out", str(tmp_path / "cut")])
    KILL_AT.clear()
    logged = (tmp_path / "cut" / "units.jsonl").read_text().splitlines()
    assert len(logged) == 3
    monkeypatch.setattr(calibrate, "_speed", fake_speed)
    assert main([*ARGS, "--out", str(tmp_path / "cut")]) == 0
    captured = capsys.readouterr()
    resumed = json.loads(captured.out)
    assert "resuming" in captured.err and "3 candidates" in captured.err
    for key in ("targets", "parameters"):
        assert resumed[key] == whole[key]
    assert (tmp_path / "cut" / "real.yaml").read_text().split("date:")[0] == \
        (tmp_path / "whole" / "real.yaml").read_text().split("date:")[0]
    assert main([*ARGS[:-1], "--budget", "7", "--out", str(tmp_path / "cut")]) == 2  # other settings: refused
    assert "holds another calibrate study (--budget 6 there, 7 now)" in capsys.readouterr().err


def test_the_preset_it_writes_loads(tmp_path, monkeypatch, capsys):
    from sim_bridge.presets import load_preset

    monkeypatch.setattr(calibrate, "_speed", fake_speed)
    assert main([*ARGS, "--out", str(tmp_path / "p")]) == 0
    out = json.loads(capsys.readouterr().out)
    preset = load_preset(tmp_path / "p" / "real.yaml")
    fitted = {p["name"]: p["value"] for p in out["parameters"]}
    assert preset.spec.torque_limit_nm == fitted["torque_limit_nm"]
    assert preset.spec.kp_nm_per_rad[3] == pytest.approx(12.0 * fitted["gain_scale"])
    for key in ("targets", "optimizer", "evaluations", "date", "code_version", "residuals"):
        assert key in preset.provenance
    assert (tmp_path / "p" / "report.md").is_file() and (tmp_path / "p" / "heatmaps.png").stat().st_size > 1000


@pytest.mark.parametrize("args, message", [
    (["calibrate", "--stages", "wheels"], "--stages 'wheels': allowed a comma-separated list of crawl, swim"),
    (["calibrate", "--start", "rael"], "unknown preset 'rael'"),
    (["optimize", "--preset", "rael"], "--preset 'rael': unknown preset 'rael', allowed: real, sim"),
    (["reproduce", "--preset", "/nonexistent/p.yaml"], "/nonexistent/p.yaml: not a readable preset"),
    *[([*cmd, "--preset", "rael"], "--preset 'rael': unknown preset 'rael', allowed: real, sim")
      for cmd in (["sweep"], ["compare"], ["library", "build"], ["drive"], ["launch"],
                  ["video", "--gait", "30,0.75,0.5", "-o", "/tmp/x.mp4"],
                  ["snapshots", "--gait", "30,0.75,0.5", "-o", "/tmp/x.png"])],
])
def test_bad_calibrate_inputs_are_one_line(args, message, capsys, tmp_path):
    try:
        code = main([*args, "--out", str(tmp_path / "x")])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and not (tmp_path / "x").exists()


@pytest.mark.graph
def test_the_real_preset_runs_the_same_in_process_and_in_the_lockstep_graph(tmp_path):
    """The sim bridge's `preset` parameter and the in-process lab's spec are the same robot, to the bit."""
    from graph_util import run_cli

    runs = {}
    for mode in ("inprocess", "lockstep"):
        out = run_cli(["amphibot", "optimize", "--mode", mode, "--preset", "real", "--protocol", "simulation",
                       "--protocol-settings", "settle_s=1,measure_s=2", "--budget", "2", "--no-video", "--json",
                       "--out", str(tmp_path), "--run-id", mode], timeout=240)
        assert out.returncode == 0, out.stderr[-2000:]
        runs[mode] = json.loads((tmp_path / mode / "evaluations.json").read_text())
    assert runs["inprocess"] == runs["lockstep"]
    log = (tmp_path / "lockstep" / "logs" / "sim_bridge.log").read_text()
    assert "preset:=real" in log


def test_the_media_commands_render_the_preset_they_are_given():
    """`amphibot video/snapshots --preset real` simulate the real preset's robot, not the seed's simulator."""
    from amphibot.media.video import gait_of, record
    from sim_bridge.presets import load_preset

    gait = gait_of(0.5, 0.75, 0.5, 1.0)
    sim = record("flat", gait, [0.5, 1.0])
    real = record("flat", gait, [0.5, 1.0], spec=load_preset("real").spec)
    assert sim.qpos.shape == real.qpos.shape
    assert not (sim.qpos == real.qpos).all()  # the real preset's weaker servos and wheels move it otherwise
    assert (record("flat", gait, [0.5, 1.0], spec=load_preset("sim").spec).qpos == sim.qpos).all()


def test_the_workers_map_in_order_on_the_pool_and_on_a_dask_cluster():
    """`calibrate --scheduler local|ADDR` scores a candidate's gaits through the same Workers as reproduce."""
    from amphibot.studies.workers import Workers

    items = [9.0, 1.0, 4.0, 16.0, 0.25]
    for scheduler in (None, "local"):
        with Workers(2, scheduler) as workers:
            assert workers.map(math.sqrt, items) == [3.0, 1.0, 2.0, 4.0, 0.5]
            assert workers.map(math.sqrt, []) == []


def fake_grid_speed(job):
    """A check's cell: heavier is slower, downhill faster, a cell at A = 10 deg voided."""
    spec, check, amplitude_deg, phase_lag = job
    if amplitude_deg == 10.0:
        return None
    world = {"slope_down": 2.0, "slope_up": 0.5}.get(check.world, 1.0)
    return world * 0.2 * (1.0 - abs(phase_lag - 0.75)) * amplitude_deg / 60.0 * 980.0 / check.spec(spec).density_kg_m3


def test_the_held_out_checks_are_reported_and_resumed(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(calibrate, "_speed", fake_speed)
    monkeypatch.setattr(calibrate, "_grid_speed", fake_grid_speed)
    args = [a for a in ARGS if a != "--no-checks"]
    assert main([*args, "--out", str(tmp_path / "c")]) == 0
    out = json.loads(capsys.readouterr().out)
    checks = {k["name"]: k for k in out["checks"]}
    assert set(checks) == {k.name for k in calibrate.CHECKS} and len(checks) == 14
    up, down = checks["slope_up_1"], checks["slope_down_1"]
    assert down["grid_max_mps"] == pytest.approx(4 * up["grid_max_mps"])
    assert (up["best_amplitude_deg"], up["best_phase_lag"], up["voided_cells"]) == (60.0, 0.75, 6)
    light, heavy = checks["crawl_0.4_mass_x0.8"], checks["crawl_0.4_mass_x1.2"]
    assert light["grid_max_mps"] == pytest.approx(1.5 * heavy["grid_max_mps"])
    assert light["residual"] == pytest.approx((light["grid_max_mps"] - 0.201) / 0.201)
    report = (tmp_path / "c" / "report.md").read_text()
    assert "## Held-out checks (reported, not fitted)" in report and "| crawl_1.0_mass_x1.2 |" in report
    assert [f["name"] for f in out["findings"]] == ["crawl speed ratio 1.0 / 0.4 Hz (grid maxima)",
                                                    "crawl distance per cycle 0.4 -> 1.0 Hz [m] (grid maxima)"]
    logged = (tmp_path / "c" / "units.jsonl").read_text()
    assert logged.count('"unit": "check/') == 14
    monkeypatch.setattr(calibrate, "_grid_speed", lambda job: pytest.fail("a logged check was measured again"))
    assert main([*args, "--out", str(tmp_path / "c")]) == 0
    assert json.loads(capsys.readouterr().out)["checks"] == out["checks"]


def test_the_findings_hold_the_fitted_grids_to_the_seeds_numbers():
    n = len(calibrate.GRID_AMPLITUDES_DEG) * len(calibrate.GRID_PHASE_LAGS)

    def grid(best_index: int, speed: float) -> list[float]:
        return [speed if i == best_index else 0.01 for i in range(n)] + [0.1, 0.1]

    phi = list(calibrate.GRID_PHASE_LAGS)
    crawl = grid(3 * len(phi) + phi.index(1.0), 0.2)
    swim = grid(3 * len(phi) + phi.index(0.5), 0.14)
    found = {f["name"]: f for f in calibrate.findings({"crawl_0.4": crawl, "crawl_1.0": grid(0, 0.276),
                                                       "swim_0.4": swim})}
    ratio = found["crawl speed ratio 1.0 / 0.4 Hz (grid maxima)"]
    assert ratio["value"] == pytest.approx(1.38) and ratio["holds"] is True
    lag = found["at 0.4 Hz swimming uses a shorter phase lag than crawling (best cells' Phi)"]
    assert lag["value"] == "0.50 vs 1.00" and lag["holds"] is True
    assert calibrate.findings({"crawl_0.4": crawl, "crawl_1.0": grid(0, 0.4)})[0]["holds"] is False
