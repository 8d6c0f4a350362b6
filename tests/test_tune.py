"""`amphibot tune`: candidates parsed and checked, scored against each tuning condition's grid, the choice rule."""

from __future__ import annotations

import argparse
import json

import pytest

from amphibot.studies.conditions import FREQUENCIES_HZ
from amphibot.studies.reproduce import Unit
from amphibot.studies.tune import (
    CANDIDATES,
    KEEP_FRACTION,
    TUNING_CONDITIONS,
    TUNING_FREQUENCIES_HZ,
    _label,
    candidate_list,
    plan,
    score,
    tuning_frequencies,
)

F = TUNING_FREQUENCIES_HZ[0]


def test_the_tuning_frequencies_are_none_the_studies_judge():
    for f in TUNING_FREQUENCIES_HZ:
        assert f not in FREQUENCIES_HZ
        assert min(FREQUENCIES_HZ) < f < max(FREQUENCIES_HZ)
    assert tuning_frequencies("0.55,0.85,0.55") == (0.55, 0.85)
    with pytest.raises(argparse.ArgumentTypeError, match=r"--frequencies '0.55,1.0': 1 Hz is judged by the studies"):
        tuning_frequencies("0.55,1.0")
    assert tuning_frequencies("1.2") == (1.2,)
    with pytest.raises(argparse.ArgumentTypeError, match=r"--frequencies '0': expected comma-separated numbers "
                                                         r"0 < F <= 3 Hz"):
        tuning_frequencies("0")


def test_candidates_are_parsed_typed_and_checked_by_the_optimizer_itself():
    assert candidate_list("powell", "xtol=0.1,ftol=0.05;initial_step=0.5") == [
        {"xtol": 0.1, "ftol": 0.05}, {"initial_step": 0.5}]
    assert candidate_list("powell", "adaptive_step=true;adaptive_step=False") == [
        {"adaptive_step": True}, {"adaptive_step": False}]
    assert candidate_list("kriging", "transform=rank,starts=8") == [{"transform": "rank", "starts": 8}]
    assert candidate_list("powell", None) == [dict(c) for c in CANDIDATES["powell"]]
    with pytest.raises(ValueError, match=r"--candidates xtol=2.0: xtol must be .*\[0.0, 0.5\]"):
        candidate_list("powell", "xtol=2.0")
    with pytest.raises(ValueError, match="unknown powell setting"):
        candidate_list("powell", "speed=1")
    with pytest.raises(ValueError, match="not name=value"):
        candidate_list("powell", "xtol")
    with pytest.raises(ValueError, match="no default candidates"):
        candidate_list("grid", None)


def test_every_candidate_runs_on_every_tuning_condition_with_its_settings_in_the_unit_key(tmp_path):
    candidates = [{"xtol": 0.1}, {"xtol": 0.2}]
    units = plan("powell", candidates, 2, 10, 0.01, 0.1, tmp_path)
    runs = [u for u in units if u.kind == "run"]
    assert len(runs) == len(TUNING_CONDITIONS) * 2 * 2
    assert {u.frequency_hz for u in units} == set(TUNING_FREQUENCIES_HZ)
    assert len({u.key for u in units}) == len(units)  # the settings tell the candidates' runs apart
    assert {u.preset for u in runs if u.protocol == "simulation"} == {"sim"}
    assert {u.preset for u in runs if u.protocol != "simulation"} == {"real"}
    assert Unit("l", "flat", 0.7, "simulation", "run", settings=(("xtol", 0.1),)).key == "l/powell/xtol=0.1/run0"
    two = plan("powell", candidates, 2, 10, 0.01, 0.1, tmp_path, (0.55, 0.85))
    assert {u.frequency_hz for u in two} == {0.55, 0.85}
    assert len({u.key for u in two}) == len(two) == 2 * len(units)  # the label names the frequency


def _results(fractions: dict[str, list[float]], evaluations: dict[str, int]) -> list[dict]:
    """Grid maxima of 1 m/s and, per candidate text, one run per tuning condition with best = that fraction."""
    out = [{"kind": "grid", "condition": _label(w, p, F), "speed_mps": 1.0} for w, p, _ in TUNING_CONDITIONS]
    for text, per_condition in fractions.items():
        name, value = text.split("=")
        for (w, p, _), fraction in zip(TUNING_CONDITIONS, per_condition, strict=True):
            out.append({"kind": "run", "condition": _label(w, p, F), "settings": [[name, float(value)]],
                        "best": {"speed_mps": fraction}, "evaluations": evaluations[text],
                        "rows": [{"voided": False, "speed_mps": fraction}]})
    return out


def test_the_chosen_candidate_keeps_95_percent_everywhere_with_the_fewest_evaluations():
    n = len(TUNING_CONDITIONS)
    fractions = {"xtol=0.1": [1.0] * n, "xtol=0.2": [1.0] * (n - 1) + [0.5], "xtol=0.15": [0.97] * n}
    evaluations = {"xtol=0.1": 30, "xtol=0.2": 12, "xtol=0.15": 18}
    candidates = [{"xtol": 0.1}, {"xtol": 0.2}, {"xtol": 0.15}]
    summary = score("powell", candidates, _results(fractions, evaluations))
    rows = {r["text"]: r for r in summary["candidates"]}
    assert not rows["xtol=0.2"]["qualifies"]  # fewest evaluations, but one condition at half the grid maximum
    assert rows["xtol=0.2"]["worst_median_fraction"] == 0.5
    assert rows["xtol=0.15"]["qualifies"] and rows["xtol=0.15"]["worst_median_fraction"] >= KEEP_FRACTION
    assert summary["chosen"] == {"xtol": 0.15}
    assert rows["xtol=0.1"]["conditions"][_label("flat", "online", F)]["reached_95"] == 1
    assert rows["xtol=0.1"]["median_evals_to_95"] == 1


def test_budget_bound_candidates_are_told_apart_by_how_soon_they_reach_95_percent():
    n = len(TUNING_CONDITIONS)
    results = _results({"xtol=0.1": [1.0] * n, "xtol=0.15": [1.0] * n}, {"xtol=0.1": 40, "xtol=0.15": 40})
    for r in results:  # the same final best, reached later by xtol=0.1
        if r["kind"] == "run" and r["settings"] == [["xtol", 0.1]]:
            r["rows"] = [{"voided": False, "speed_mps": 0.5}] * 5 + [{"voided": False, "speed_mps": 1.0}]
    summary = score("powell", [{"xtol": 0.1}, {"xtol": 0.15}], results)
    assert [r["median_evals_to_95"] for r in summary["candidates"]] == [6, 1]
    assert summary["chosen"] == {"xtol": 0.15}


def test_run_tune_writes_the_table_and_the_json_of_what_it_measured(tmp_path, monkeypatch, capsys):
    from amphibot.cli import main
    from amphibot.studies import tune

    n = len(TUNING_CONDITIONS)
    measured = _results({"xtol=0.1": [1.0] * n, "xtol=0.2": [0.9] * n}, {"xtol=0.1": 20, "xtol=0.2": 12})
    seen = {}

    def study(out, command, settings, units, *rest):
        seen.update(command=command, settings=settings, units=len(units))
        return measured

    monkeypatch.setattr(tune, "measure_study", study)
    out = tmp_path / "tune"
    out.mkdir()
    assert main(["tune", "--candidates", "xtol=0.1;xtol=0.2", "--runs", "1", "--no-cache", "--out", str(out),
                 "--json"]) == 0
    assert seen["command"] == "tune" and seen["settings"]["--candidates"] == ["xtol=0.1", "xtol=0.2"]
    summary = json.loads((out / "tune.json").read_text())
    assert summary["chosen"] == {"xtol": 0.1} and json.loads(capsys.readouterr().out)["chosen"] == {"xtol": 0.1}
    table = (out / "tune.md").read_text()
    assert "Chosen: **xtol=0.1**" in table and "| xtol=0.2 | 12 |" in table
