"""`amphibot reproduce --robot hr18` (issue 24): seed 002's Algorithm 1 on the speed ramp, as a study.

The experiments are real (the MuJoCo HR18 and its board, ``hr18.experiment``); the budget is the
initial design alone (11 experiments, ~10 s), where the design's shape is the seed's.
"""

from __future__ import annotations

import json

import pytest

from amphibot.cli import main
from hr18.params import INITIAL, LOWER, UPPER

ARGS = ["reproduce", "--robot", "hr18", "--budget", "11", "--no-video", "--json"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("hr18") / "study"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main([*ARGS, "--out", str(out)]) == 0
    return out, json.loads(buf.getvalue())


def test_the_initial_design_is_the_seeds_and_the_best_is_the_best_measured(study):
    _, s = study
    ex = s["experiments"]
    assert [e["index"] for e in ex] == list(range(11))
    assert ex[0]["parameters"] == list(INITIAL)
    for k, e in enumerate(ex[1:]):  # each parameter moved on its own by +-10 % of its range
        d, sign = divmod(k, 2)
        moved = [i for i in range(5) if e["parameters"][i] != INITIAL[i]]
        assert moved == [d]
        assert abs(e["parameters"][d] - INITIAL[d]) == pytest.approx(0.1 * (UPPER[d] - LOWER[d]))
    best = max(ex, key=lambda e: e["score_m"])
    assert s["best"]["parameters"] == best["parameters"] and s["best"]["score"] == best["score_m"]
    assert ex[0]["score_m"] > 0  # the expert's initial set walks (the seed: a positive distance on the ramp)
    assert all(e["score_m"] >= 0 for e in ex) and any(e["fell"] for e in ex)
    assert set(s["held_out"]) == {"initial", "candidate_1", "candidate_2"}
    v = s["best"]["constant_step_speed_mps"]
    assert v is None or 0.05 < v < 1.0
    assert s["wall_s"] > 0 and (study[0] / "report.md").is_file() and (study[0] / "fig09_objective.png").is_file()


def test_a_killed_study_resumes_to_the_same_result(study, tmp_path, capsys):
    out, whole = study
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "study.json").write_text((out / "study.json").read_text())
    (cut / "units.jsonl").write_text("".join((out / "units.jsonl").read_text().splitlines(keepends=True)[:-1]))
    assert main([*ARGS, "--out", str(cut)]) == 0
    captured = capsys.readouterr()
    resumed = json.loads(captured.out)
    assert "resuming" in captured.err
    assert resumed["experiments"] == whole["experiments"] and resumed["best"] == whole["best"]


@pytest.mark.parametrize("args, message", [
    (["--conditions", "crawl_0.4"], "--conditions: the AmphiBot study's (--robot amphibot), not --robot hr18's"),
    (["--preset", "real"], "--preset: the AmphiBot study's"),
    (["--budget", "5"], "--budget 5: at least 11 for --robot hr18"),
])
def test_flags_of_the_amphibot_study_are_refused_in_one_line(args, message, tmp_path, capsys):
    assert main(["reproduce", "--robot", "hr18", *args, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and not (tmp_path / "x").exists()


def test_compare_runs_the_optimizers_on_the_ramp_and_resumes(tmp_path, capsys):
    args = ["compare", "--robot", "hr18", "--seeds", "1", "--budget", "6", "--optimizers", "powell,cmaes", "--json",
            "--out", str(tmp_path / "c")]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    by_name = {o["name"]: o for o in first["optimizers"]}
    assert set(by_name) == {"powell", "cmaes"} and all(o["runs"] == 1 for o in by_name.values())
    assert first["best_any_m"] == max(max(o["final_best_m"]) for o in by_name.values()) > 0
    assert first["target_m"] == pytest.approx(0.95 * first["best_any_m"])
    log = (tmp_path / "c" / "units.jsonl").read_text().splitlines()
    powell = json.loads(next(line for line in log if '"run/powell/0"' in line))
    assert powell["rows"][0]["parameters"] == list(INITIAL) and len(powell["rows"]) == 6
    assert main(args) == 0  # everything logged: nothing measured again, the same summary
    again = json.loads(capsys.readouterr().out)
    assert again["optimizers"] == first["optimizers"]
    assert main([*args[:-1], str(tmp_path / "d"), "--world", "water"]) == 2
    assert "--world: the AmphiBot comparison's (--robot amphibot), not --robot hr18's" in capsys.readouterr().err
