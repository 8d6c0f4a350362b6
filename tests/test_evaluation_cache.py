"""The evaluation cache: a replayed run equals a computed one bit for bit; a changed model, a damaged or a foreign
entry is never trusted; a directory that is not a cache is never written into."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import pytest

from amphibot import evaluation_cache
from amphibot.evaluation_cache import TAG_NAME, EvaluationCache, parse_entry
from amphibot.inprocess import optimize_inprocess
from amphibot.report import rows_from_store
from amphibot.studies.sweep import evaluate_cell
from optimizer_node.campaign import Request
from optimizer_node.store import RunStore
from sim_bridge.robot import RobotSpec


def _run(tmp_path: Path, cache: EvaluationCache | None, name: str, spec: RobotSpec | None = None,
         protocol: str = "simulation", budget: int = 4) -> list[dict]:
    """A short Powell run with tracker noise; every field of every evaluation row, and the run's sim time."""
    request = Request(world="flat", frequency_hz=1.0, optimizer="powell", protocol=protocol, budget=budget, run_id=name)
    with RunStore(tmp_path / f"{name}.sqlite") as store:
        outcome = optimize_inprocess(store, request, noise_std_m=0.01, seed=7, spec=spec, cache=cache)
        return [asdict(r) for r in rows_from_store(store, outcome.driver.run_id)] + [{"sim_s": outcome.sim_s}]


def test_a_replayed_run_equals_a_computed_one_bit_for_bit(tmp_path):
    computed = _run(tmp_path, None, "none")
    cold = EvaluationCache(tmp_path / "cache")
    recorded = _run(tmp_path, cold, "cold")
    assert cold.stats.hits == 0 and cold.stats.stored == cold.stats.misses == len(computed) - 1 == 4
    warm = EvaluationCache(tmp_path / "cache")  # a new process's view: the files only
    replayed = _run(tmp_path, warm, "warm")
    assert warm.stats.hits == 4 and warm.stats.misses == 0
    assert recorded == computed and replayed == computed  # speeds, positions, times, the run's sim time: every bit
    assert len(list((tmp_path / "cache").glob("*.eval"))) == 4
    # the noise is drawn on replay as it is live: another noise seed gives other speeds from the same entries
    request = Request(world="flat", frequency_hz=1.0, optimizer="powell", protocol="simulation", budget=1, run_id="s")
    with RunStore(tmp_path / "other-seed.sqlite") as store:
        outcome = optimize_inprocess(store, request, noise_std_m=0.01, seed=8, cache=warm)
        other = rows_from_store(store, outcome.driver.run_id)[0]
    assert warm.stats.hits == 5 and other.speed_mps != computed[0]["speed_mps"]
    assert other.speed_mps == pytest.approx(computed[0]["speed_mps"], abs=0.003)


def test_a_changed_model_or_code_is_a_miss(tmp_path, monkeypatch):
    cache = EvaluationCache(tmp_path / "cache")
    _run(tmp_path, cache, "first", budget=1)
    heavier = dataclasses.replace(RobotSpec(), density_kg_m3=RobotSpec().density_kg_m3 * 1.05)
    changed = _run(tmp_path, cache, "heavier", spec=heavier, budget=1)
    assert cache.stats.hits == 0 and cache.stats.misses == 2
    assert changed == _run(tmp_path, None, "heavier-computed", spec=heavier, budget=1)
    monkeypatch.setattr(evaluation_cache, "code_version", lambda: "another version of the physics")
    _run(tmp_path, cache, "new-code", budget=1)
    assert cache.stats.hits == 0 and cache.stats.misses == 3


def test_a_damaged_or_foreign_entry_is_computed_again(tmp_path):
    computed = _run(tmp_path, None, "none", budget=1)
    _run(tmp_path, EvaluationCache(tmp_path / "cache"), "cold", budget=1)
    (entry,) = (tmp_path / "cache").glob("*.eval")
    good = entry.read_bytes()
    damaged = bytearray(good)
    damaged[-5] ^= 0x01  # one bit of one position
    for bad in (bytes(damaged), good[: len(good) // 2], b"not an entry", good.replace(b'"key": "', b'"key": "X', 1)):
        entry.write_bytes(bad)
        cache = EvaluationCache(tmp_path / "cache")
        assert _run(tmp_path, cache, f"bad{len(bad)}", budget=1) == computed
        assert cache.stats.rejected == 1 and cache.stats.hits == 0 and cache.stats.stored == 1
        assert entry.read_bytes() == good  # computed again and stored whole
    assert parse_entry(good, "another key") is None


def test_protocols_that_carry_state_are_never_cached(tmp_path):
    cache = EvaluationCache(tmp_path / "cache")
    _run(tmp_path, cache, "online", protocol="online", budget=2)
    assert cache.stats == evaluation_cache.CacheStats()
    assert not list((tmp_path / "cache").glob("*.eval"))


def test_a_directory_that_is_not_a_cache_is_refused(tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("my notes\n")
    with pytest.raises(ValueError, match="not an evaluation cache"):
        EvaluationCache(foreign)
    proc = subprocess.run([sys.executable, "-m", "amphibot.cli", "compare", "--cache", str(foreign), "--out",
                           str(tmp_path / "never")], capture_output=True, text=True)
    assert proc.returncode == 2 and f"--cache {foreign}: a non-empty directory that is not an evaluation cache" \
        in proc.stderr
    assert sorted(p.name for p in foreign.iterdir()) == ["notes.txt"] and not (tmp_path / "never").exists()
    fresh = tmp_path / "fresh"
    EvaluationCache(fresh)
    assert (fresh / TAG_NAME).read_bytes().startswith(b"Signature: 8a477f597d28d172789f06886806bc55")


@pytest.mark.parametrize(("world", "protocol"), [("water", "swim"), ("flat", "online"), ("slope_up", "simulation")])
def test_a_grid_cell_is_kept_whole_under_any_protocol(tmp_path, world, protocol):
    """A noise-free cell is one evaluation from a fresh lab, so even the protocols that carry state keep it."""
    computed = evaluate_cell(world, 1.0, protocol, 40.0, 0.75)
    cold = EvaluationCache(tmp_path / "cache")
    assert evaluate_cell(world, 1.0, protocol, 40.0, 0.75, cache=cold) == computed
    warm = EvaluationCache(tmp_path / "cache")
    assert evaluate_cell(world, 1.0, protocol, 40.0, 0.75, cache=warm) == computed
    assert warm.stats.hits == 1 and warm.stats.misses == 0
    assert evaluate_cell(world, 1.0, protocol, 40.0, 0.80, cache=warm)["speed_mps"] != computed["speed_mps"]
    assert warm.stats.misses >= 1  # another gait: computed
