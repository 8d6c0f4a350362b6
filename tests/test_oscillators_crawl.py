"""Seed 001's oscillator models on the robot: each crawls forward on flat ground, and `amphibot oscillators`.

Across packages (the CPG models of cpg_node in amphibot's in-process lab with sim_bridge's
body), so here and not in cpg_node's tests: a node package's tests may not import another
node package, and cpg_node declaring amphibot would make a dependency cycle for colcon.
"""

from __future__ import annotations

import json
import math

import pytest

from amphibot.cli import main
from amphibot.inprocess import InProcessLab
from amphibot.studies.fitting import BEST_FLAT_GAIT
from cpg_node.oscillators import MODELS, OscillatorCpg


@pytest.mark.parametrize("name", [*MODELS, "phase"])
def test_each_model_crawls_forward_on_flat_ground(name: str) -> None:
    lab = InProcessLab("flat", BEST_FLAT_GAIT, oscillator=name)
    assert (name == "phase") != isinstance(lab.mcu.cpg, OscillatorCpg)
    lab.run(1.0)
    x0, y0, _ = lab.sim.head_pose()
    lab.run(3.0)
    x1, y1, _ = lab.sim.head_pose()
    assert x1 - x0 > 0.6  # 0.2 m/s for 3 s, head first: a crawl, not a drift
    assert abs(y1 - y0) < 0.5 * (x1 - x0)


def test_oscillators_quick_run_writes_its_report(tmp_path, capsys) -> None:
    assert main(["oscillators", "--quick", "--generations", "1", "--seconds", "3", "--settle", "1",
                 "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(out["models"]) == set(MODELS)
    for entry in out["models"].values():
        assert set(entry["fits"]) == {"phase", "square"}
        assert all(math.isfinite(f["fitness"]) and f["evaluations"] == 2 * entry["parameters"] for f in entry["fits"].values())
        assert entry["crawl_mps"]["phase"] > 0.2
    assert out["jumps"]["sine"]["max_switch_excess_deg"] > max(10.0, 3 * out["jumps"]["phase"]["max_switch_excess_deg"])
    names = {p.name for p in tmp_path.iterdir()}
    assert {"results.json", "report.md", "switches.png", *(f"{m}.png" for m in MODELS)} <= names
    assert "27.25" in (tmp_path / "report.md").read_text()  # beside the thesis' table 4.4


def test_oscillators_rejects_a_settle_beyond_the_crawl(capsys) -> None:
    assert main(["oscillators", "--quick", "--seconds", "2", "--settle", "3"]) == 2
    assert "--settle" in capsys.readouterr().err
