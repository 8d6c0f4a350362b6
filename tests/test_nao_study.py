"""The NAO's GA study (issue 25, seed 001 sec. 4.2): a small run of ``run_nao``, real walks of 5 s.

4 individuals x 3 generations (10 walks, a few seconds on 2 cores) from the hand-designed gait.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json

import numpy as np
import pytest

from amphibot.studies.nao_walk import breed, initial_population, run_nao
from nao.experiment import fitness, walk
from nao.gait import TrajectoryGait, sinusoid_gait

SETTINGS = {"population": 4, "generations": 3, "seconds": 5.0, "seed": 1,
            # the oscillator part, tiny: table 4.4 with 2 x parameters x 2 generations, the entrainment 2 x 2 with
            # 40 polish evaluations, one refinement generation (10 walks), the unsupervised GA 2 x 1
            "fit_generations": 2, "fit_population_per_parameter": 2, "entrain_generations": 2,
            "entrain_population_per_parameter": 2, "polish_evaluations": 40, "refine_generations": 1,
            "unsupervised_population": 2, "unsupervised_generations": 1}


def _run(out, **extra) -> tuple[int, dict]:
    args = argparse.Namespace(out=str(out), json=True, no_video=True, **{**SETTINGS, **extra})
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = run_nao(args)
    return rc, json.loads(buf.getvalue().splitlines()[-1])


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("nao") / "study"
    rc, summary = _run(out)
    assert rc == 0
    return out, summary


def test_the_study_writes_its_files_and_the_best_gait_walks(study) -> None:
    out, s = study
    for name in ("report.md", "fig_fitness.png", "summary.json", "best_gait.json", "units.jsonl"):
        assert (out / name).is_file(), name
    assert json.loads((out / "summary.json").read_text())["trajectory_gait"] == s["trajectory_gait"]
    t = s["trajectory_gait"]
    assert set(t) >= {"speed_mps", "fell", "seconds", "lateral_drift_m"}
    assert t["seconds"] == 5.0 and not t["fell"]
    assert t["speed_mps"] >= 0.10
    assert abs(t["lateral_drift_m"]) < 0.1 * t["distance_m"]
    assert s["wall_s"] > 0
    assert s["ga"]["population"] == 4 and s["ga"]["generations"] == 3 and s["ga"]["walks"] == 4 + 2 * 3
    assert s["ga"]["crossover_probability"] == 0.7 and s["ga"]["mutation_probability"] == 0.05
    report = (out / "report.md").read_text()
    assert "0.14" in report and "0.16" in report and f"{t['speed_mps']:.3f}" in report


def test_the_study_reports_table_4_4_and_the_cpg_gait_and_its_file_walks_as_reported(study) -> None:
    from nao.cpg import CpgGait
    from nao.gait import load_gait

    out, s = study
    assert {name: row["parameters"] for name, row in s["oscillators"].items()} == {
        "van_der_pol": 28, "rayleigh": 28, "duffing": 44, "matsuoka": 76}
    for row in s["oscillators"].values():
        assert row["fitness"] > 0 and row["relative_to_van_der_pol"] == row["fitness"] / s["oscillators"]["van_der_pol"]["fitness"]
        assert row["population"] == 2 * row["parameters"] and len(row["history"]) == 2
    assert sorted(row["rank"] for row in s["oscillators"].values()) == [1, 2, 3, 4]
    assert s["oscillators"]["matsuoka"]["thesis"]["relative_to_van_der_pol"] == pytest.approx(18.06 / 27.25)
    c = s["cpg_gait"]
    assert set(c) >= {"speed_mps", "fell", "seconds"} and c["seconds"] == 5.0
    assert [r["signal"] for r in s["entrainment"]][:2] == ["left_hip_pitch", "right_hip_pitch"]
    cpg = load_gait(str(out / "cpg_gait.json"))
    assert isinstance(cpg, CpgGait)
    again = walk(cpg, seconds=5.0)
    assert (again.speed_mps, again.fell, fitness(again)) == (c["speed_mps"], c["fell"], c["fitness"])
    assert s["unsupervised"]["walks"] == 2 and s["unsupervised"]["genes"] == len(cpg.params) + 7
    for name in ("fig_table_4_4.png", "fig_cpg_signals.png", "cpg_entrained.json"):
        assert (out / name).is_file(), name
    report = (out / "report.md").read_text()
    assert "Table 4.4" in report and "0.663" in report and f"{c['speed_mps']:.3f}" in report


def test_elitism_keeps_the_best_and_the_best_is_reproducible(study) -> None:
    _, s = study
    best = [g["best_fitness"] for g in s["generations"]]
    assert len(best) == 3 and all(b <= a for a, b in zip(best, best[1:], strict=False))
    assert s["trajectory_gait"]["fitness"] == best[-1] <= s["start_gait"]["fitness"]
    again = walk(TrajectoryGait.from_vector(s["best_parameters"]), seconds=5.0)
    assert fitness(again) == s["trajectory_gait"]["fitness"]
    assert again.speed_mps == s["trajectory_gait"]["speed_mps"]
    assert s["start_gait"]["speed_mps"] > 0.15 and not s["start_gait"]["fell"]


def test_a_rerun_resumes_from_the_log_and_other_settings_are_refused(study) -> None:
    out, s = study
    lines = (out / "units.jsonl").read_text().splitlines()
    assert len(lines) == 3 + 2 + 1 + 1  # GA generations, table 4.4 and the entrainment, refinement, unsupervised
    rc, again = _run(out)
    assert rc == 0 and (out / "units.jsonl").read_text().splitlines() == lines
    assert again["trajectory_gait"] == s["trajectory_gait"] and again["best_parameters"] == s["best_parameters"]
    with pytest.raises(ValueError, match="population"):
        _run(out, population=5)


def test_breeding_keeps_the_elite_first_and_the_genes_in_the_unit_box() -> None:
    rng = np.random.default_rng(0)
    genes = initial_population(6, rng)
    assert genes.shape == (6, 57) and np.all((0 <= genes) & (genes <= 1))
    assert TrajectoryGait.from_vector(  # individual 0 is the hand gait
        np.asarray(sinusoid_gait().to_vector())).to_vector() == pytest.approx(sinusoid_gait().to_vector())
    children = breed(genes, np.array([-3.0, -9.0, -1.0, -2.0, -5.0, 0.0]), rng)
    assert children.shape == genes.shape and np.all((0 <= children) & (children <= 1))
    assert children[0].tolist() == genes[1].tolist()  # the lowest fitness is the elite


TINY_OSCILLATOR_FLAGS = ["--fit-generations", "1", "--fit-population-per-parameter", "2", "--entrain-generations", "1",
                         "--entrain-population-per-parameter", "2", "--polish-evaluations", "0",
                         "--refine-generations", "0", "--unsupervised-generations", "0", "--seconds", "3"]


def test_amphibot_oscillators_robot_nao_fits_a_given_trajectory_gait(study, tmp_path, capsys) -> None:
    from amphibot.cli import main

    out, s = study
    folder = tmp_path / "osc"
    rc = main(["oscillators", "--robot", "nao", "--gait", str(out / "best_gait.json"), "--out", str(folder), "--json",
               *TINY_OSCILLATOR_FLAGS])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert set(summary["oscillators"]) == {"van_der_pol", "rayleigh", "duffing", "matsuoka"}
    assert summary["cpg_gait"]["seconds"] == 3.0 and summary["cpg_gait"]["refined"] is False
    assert summary["unsupervised"] is None
    for name in ("report.md", "summary.json", "cpg_gait.json", "fig_cpg_signals.png", "fig_table_4_4.png"):
        assert (folder / name).is_file(), name
    # a CPG gait file is not a trajectory gait to fit to; the snake's flags are refused for the NAO
    assert main(["oscillators", "--robot", "nao", "--gait", str(folder / "cpg_gait.json"), "--out",
                 str(tmp_path / "x"), *TINY_OSCILLATOR_FLAGS]) != 0
    assert "trajectory gait" in capsys.readouterr().err
    assert main(["oscillators", "--robot", "nao", "--quick", "--out", str(tmp_path / "y")]) != 0
    assert "--fit-generations" in capsys.readouterr().err


def test_the_walks_run_on_dask_with_the_same_results(study, tmp_path) -> None:
    _, s = study
    # the GA's walks and the entrained CPG's walk on a LocalCluster (no refinement, no unsupervised GA: shorter)
    rc, on_dask = _run(tmp_path / "dask", scheduler="local", jobs=2, refine_generations=0, unsupervised_generations=0)
    assert rc == 0
    for key in ("trajectory_gait", "cpg_entrained_walk", "best_parameters", "generations"):
        assert on_dask[key] == s[key], key
