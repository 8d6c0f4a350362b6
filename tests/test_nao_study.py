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

SETTINGS = {"population": 4, "generations": 3, "seconds": 5.0, "seed": 1}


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
    assert len(lines) == 3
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
