"""`amphibot reproduce`: the seed-figures data file, a small study end to end, the Dask and lockstep paths."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import pytest

from amphibot.studies.conditions import CONDITIONS, MEDIA, get_conditions, seed_results
from amphibot.studies.study_folder import read_units
from lab_core.robot import BODY_LENGTH_M
from optimizer_node.library import GaitLibrary, LibraryGait
from optimizer_node.space import SEED_START

SMALL = ["--runs", "2", "--budget", "3", "--grid-amplitudes", "10,40", "--grid-phase-lags", "0.75"]


def _reproduce(tmp_path, name, *args):
    out = tmp_path / name
    proc = subprocess.run([sys.executable, "-m", "amphibot.cli", "reproduce", "--out", str(out), "--json", *args],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout), out


def test_seed_results_cover_the_ten_conditions_and_every_speed_pair_checks_with_the_body_length():
    data = seed_results()
    assert set(data["conditions"]) == set(CONDITIONS) and len(CONDITIONS) == 10
    length = data["body_length_m"]
    assert length == pytest.approx(BODY_LENGTH_M)  # the seed agrees with the emulator's robot
    for name, entry in data["conditions"].items():
        assert entry["figure"] == CONDITIONS[name].seed_figure
        assert entry["section"].startswith("VII-")
        pairs = [entry["optimum"], entry["grid_max"], *entry["other_optima"]]
        if "average_speed" in entry:
            pairs.append(entry["average_speed"])
        for pair in pairs:
            # The paper rounds both to 3 significant digits: BL/s = m/s / 0.77 to that rounding.
            assert pair["speed_blps"] == pytest.approx(pair["speed_mps"] / length, rel=6e-3, abs=1.5e-3), (name, pair)
        optimum = entry["optimum"]
        assert 0.0 <= optimum["amplitude_deg"] <= 60.0 and 0.0 < optimum["phase_lag"] <= 1.5
        assert 0.0 < optimum["amplitude_gain"] <= 1.0
        assert 9 <= entry["evaluations"] <= 37 and entry["iterations"] in (1, 2)


def test_condition_names_are_checked():
    assert [c.name for c in get_conditions("swim_0.4,sim_up_1.0")] == ["swim_0.4", "sim_up_1.0"]
    assert len(get_conditions("")) == 10 and {c.medium for c in CONDITIONS.values()} == set(MEDIA)
    with pytest.raises(ValueError, match="unknown condition 'swim_2.0'.*allowed: sim_flat_0.4"):
        get_conditions("swim_2.0")


def test_reproduce_list_and_bad_input(tmp_path):
    run = subprocess.run([sys.executable, "-m", "amphibot.cli", "reproduce", "--list"], capture_output=True, text=True)
    assert run.returncode == 0 and len(run.stdout.splitlines()) == 10 and "sim_down_0.4" in run.stdout
    bad = subprocess.run([sys.executable, "-m", "amphibot.cli", "reproduce", "--runs", "0", "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "--runs '0': expected a whole number 1..100" in bad.stderr


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    return _reproduce(tmp_path_factory.mktemp("reproduce"), "pool", "--conditions", "sim_down_1.0,crawl_1.0", *SMALL)


def test_small_reproduce_writes_the_report_beside_the_seed(small_study):
    summary, out = small_study
    assert [c["name"] for c in summary["conditions"]] == ["sim_down_1.0", "crawl_1.0"]
    assert summary["wall_s"] > 0
    for name in ("report.md", "results.csv", "evaluations.csv", "grid.csv", "summary.json",
                 "fig14_sim_down.png", "fig08_crawl.png"):
        assert (out / name).stat().st_size > 0, name
    report = (out / "report.md").read_text()
    assert "## sim_down_1.0" in report and "| seed | 0.3 | 1.41 | 0.11 | 118.7" in report
    assert "Findings of seed sec. VIII" in report
    for c in summary["conditions"]:
        assert c["grid_cells"] == 2 and c["grid_best"] is not None
        assert c["seed"]["figure"] in (8, 14)
        assert len(c["runs"]) == 2
        for r in c["runs"]:
            assert r["status"] in ("BUDGET_EXHAUSTED", "CONVERGED") and 1 <= r["evaluations"] <= 3
        # Run 0 starts at the seed's point, run 1 at one drawn around it (and with its own noise seed).
        assert c["runs"][0]["start"] == list(SEED_START) and c["runs"][1]["start"] != c["runs"][0]["start"]
        assert c["runs"][0]["best"]["speed_mps"] != c["runs"][1]["best"]["speed_mps"]
    down = summary["conditions"][0]
    # Down a -15 deg slope the body slides: the simulation protocol scores it (never voids) ...
    assert down["grid_voided"] == 0 and all(r["voided"] == 0 for r in down["runs"])
    assert down["grid_best"]["speed_mps"] > 1.0
    # ... and the findings are evaluated where the results allow, and marked untested elsewhere.
    holds = {f["claim"][:40]: f["holds"] for f in summary["findings"]}
    assert len(holds) == 8 and None in holds.values()
    # Each finding under the seed's criterion: the seed's sentence, the test, the seed's data under it.
    for f in summary["findings"]:
        assert f["seed_sentence"] and f["criterion"] and f["seed_sentence"] in report
        assert f["seed_holds"] is (None if f["id"] == "peaked" else True)
    # Downhill: the protocol's bounds, the seed's 118.7 m/s beyond both.
    bounds = summary["sim_down_bounds"]
    assert round(bounds["frictionless_mps"], 1) == 50.8 and round(bounds["with_mu_parallel_mps"], 1) == 41.3
    assert bounds["seed_beyond_both"] and "## sim_down as the seed's protocol makes it" in report


def test_reproduce_with_powell_settings_runs_them_says_so_and_guards_its_folder(small_study, tmp_path):
    summary, out = _reproduce(tmp_path, "symlog", "--conditions", "sim_down_1.0", *SMALL,
                              "--powell", "transform=symlog,ftol=0.005")
    assert summary["powell"] == [["transform", "symlog"], ["ftol", 0.005]]
    assert "Powell with transform=symlog, ftol=0.005" in (out / "report.md").read_text()
    units = [u for u in read_units(out / "units.jsonl")[0] if u["kind"] == "run"]
    assert len(units) == 2 and all(u["settings"] == [["transform", "symlog"], ["ftol", 0.005]] for u in units)
    default_runs = small_study[0]["conditions"][0]["runs"]
    # the same start points (the optimizer tests show that the transform changes the search)
    assert [r["start"] for r in summary["conditions"][0]["runs"]] == [r["start"] for r in default_runs]
    assert small_study[0]["powell"] == [] and "Powell with" not in (small_study[1] / "report.md").read_text()
    resumed = subprocess.run([sys.executable, "-m", "amphibot.cli", "reproduce", "--out", str(out), "--conditions",
                              "sim_down_1.0", *SMALL], capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 2 and "--powell" in resumed.stderr and "unset now" in resumed.stderr


@pytest.mark.parametrize(("text", "message"), [
    ("xtol=0.9", r"--powell xtol=0.9: xtol must be a finite number in \[0.0, 0.5\]"),
    ("transform=rank", r"--powell transform=rank: transform must be one of \['signed', 'symlog'\]"),
    ("xtol", r"--powell: 'xtol' is not name=value"),
    ("ftol=0.1;ftol=0.2", r"one set of settings"),
    ("colour=red", r"colour"),
])
def test_reproduce_refuses_bad_powell_settings_naming_them(tmp_path, text, message):
    bad = subprocess.run([sys.executable, "-m", "amphibot.cli", "reproduce", "--powell", text, "--out",
                          str(tmp_path / "x")], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and re.search(message, bad.stderr), bad.stderr
    assert not (tmp_path / "x").exists()


def test_reproduce_on_a_local_dask_cluster_gives_the_same_numbers(small_study, tmp_path):
    summary, _ = small_study
    dask_summary, _ = _reproduce(tmp_path, "dask", "--conditions", "sim_down_1.0,crawl_1.0", *SMALL,
                                 "--scheduler", "local", "--jobs", "2")
    assert dask_summary["scheduler"] == "local"
    for a, b in zip(summary["conditions"], dask_summary["conditions"], strict=True):
        assert a["grid_best"] == b["grid_best"]
        assert [r["best"] for r in a["runs"]] == [r["best"] for r in b["runs"]]


@pytest.mark.graph
def test_reproduce_through_the_lockstep_graph_gives_the_same_numbers(tmp_path):
    # One short run of the seed's simulation protocol (tracker following the robot off the arena).
    tiny = ["--conditions", "sim_down_1.0", "--runs", "1", "--budget", "2", "--grid-amplitudes", "10",
            "--grid-phase-lags", "0.75"]
    in_process, _ = _reproduce(tmp_path, "inprocess", *tiny)
    graph, _ = _reproduce(tmp_path, "lockstep", *tiny, "--mode", "lockstep")
    (a,), (b,) = in_process["conditions"], graph["conditions"]
    assert graph["mode"] == "lockstep" and b["runs"][0]["status"] == "BUDGET_EXHAUSTED"
    assert [r["best"] for r in a["runs"]] == [r["best"] for r in b["runs"]]
    assert [r["evaluations"] for r in a["runs"]] == [r["evaluations"] for r in b["runs"]] == [2]


def test_compare_scores_each_optimizer_against_the_grid_of_the_same_command(tmp_path):
    out = tmp_path / "compare"
    proc = subprocess.run([sys.executable, "-m", "amphibot.cli", "compare", "--world", "slope_down", "--optimizers",
                           "powell,grid", "--seeds", "2", "--budget", "4", "--grid-amplitudes", "20,50",
                           "--grid-phase-lags", "0.5,1.0", "--out", str(out), "--json"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads(proc.stdout)
    assert summary["protocol"] == "simulation" and summary["grid_best"]["speed_mps"] > 1.0 and summary["grid_cells"] == 4
    names = [o["name"] for o in summary["optimizers"]]
    assert names == ["powell", "grid"]
    for o in summary["optimizers"]:
        assert o["runs"] == 2 and o["evaluations_median"] == 4
        assert set(o) >= {"evals_to_95_median", "final_fraction_median", "evaluations_median"}
        # Evaluations-to-95 % agree with the final best: a run reached it iff its final best did.
        for n, final in zip(o["evals_to_95"], o["final_best_mps"], strict=True):
            target = 0.95 * summary["grid_best"]["speed_mps"]
            assert (n is not None) == (final >= target) and (n is None or 1 <= n <= 4)
        assert o["reached_95"] == sum(n is not None for n in o["evals_to_95"])
    for name in ("compare.md", "compare.json", "runs.csv", "best_so_far.png"):
        assert (out / name).stat().st_size > 0
    bad = subprocess.run([sys.executable, "-m", "amphibot.cli", "compare", "--optimizers", "simplex"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown optimizer 'simplex'" in bad.stderr


def test_compare_warm_starts_from_the_library_without_the_condition_under_test(tmp_path):
    library = tmp_path / "gaits.sqlite"
    with GaitLibrary(library, mode="c") as lib:
        for f, a_deg, speed in ((0.4, 12.0, 30.0), (1.0, 55.0, 99.0)):  # the 1 Hz gait is the condition under test
            lib.add(LibraryGait(environment="slope_down", frequency_hz=f, amplitude_rad=math.radians(a_deg),
                                phase_lag_cycles=0.6, amplitude_gain=0.8, speed_mps=speed, world="slope_down",
                                protocol="simulation"))
    out = tmp_path / "warm"
    proc = subprocess.run([sys.executable, "-m", "amphibot.cli", "compare", "--world", "slope_down", "--optimizers",
                           "powell", "--seeds", "2", "--budget", "1", "--grid-amplitudes", "20",
                           "--grid-phase-lags", "0.5", "--warm-start", str(library), "--no-cache", "--out", str(out),
                           "--json"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads(proc.stdout)
    center = [math.radians(12.0), 0.6, 0.8]
    assert summary["start"]["point"] == pytest.approx(center) and "0.4 Hz" in summary["start"]["from"]
    runs = {r["run"]: r for r in read_units(out / "units.jsonl")[0] if r["kind"] == "run"}
    assert runs[0]["start"] == pytest.approx(center)  # run 0 at the warm start, run 1 drawn around it
    assert runs[1]["start"] != pytest.approx(center)
    assert all(abs(a - c) <= 0.1 * span + 1e-12 for a, c, span in zip(runs[1]["start"], center,
                                                                        (math.radians(60), 1.5, 1.0), strict=True))
    first = runs[0]["rows"][0]
    assert (first["amplitude_rad"], first["phase_lag"], first["amplitude_gain"]) == pytest.approx(center)
    assert "warm start A = 12.0 deg" in (out / "compare.md").read_text()
    # the physics floor: every unit's sim time in 1 ms steps, at bare MuJoCo's cost measured in the same command
    results = read_units(out / "units.jsonl")[0]
    assert summary["physics_steps"] == sum(round(r["sim_s"] / 0.001) for r in results) >= 3 * 30_000
    assert 1.0 < summary["bare_step_us"]["slope_down/sim"] < 1000.0
    assert summary["physics_floor_s"] == pytest.approx(summary["physics_steps"] * summary["bare_step_us"]["slope_down/sim"]
                                                       * 1e-6 / summary["physics_cores"])
    assert summary["wall_vs_physics_floor"] == pytest.approx(summary["wall_s"] / summary["physics_floor_s"])
    assert summary["wall_vs_physics_floor"] > 1.0
    water = subprocess.run([sys.executable, "-m", "amphibot.cli", "compare", "--world", "water", "--warm-start",
                            str(library), "--out", str(tmp_path / "never")], capture_output=True, text=True)
    assert water.returncode == 2 and "no library gait of world 'water' under protocol 'swim'" in water.stderr
    assert not (tmp_path / "never").exists()
