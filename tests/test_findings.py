"""The findings of seed sec. VIII under the seed's own criteria (amphibot.studies.findings), on synthetic results.

Fast: no simulation. The rule the tests hold the criteria to: a criterion that the seed's own
numbers fail is not the seed's finding, so every finding with a threshold holds on the seed's data.
"""

from __future__ import annotations

import copy

import pytest

from amphibot.studies.conditions import CONDITIONS, seed_results
from amphibot.studies.findings import findings, seed_optima, sim_down_bounds
from amphibot.studies.reproduce_report import _markdown, readme_block

KEYS = {"id", "claim", "seed_section", "seed_sentence", "seed_context", "criterion", "holds", "verdict", "evidence",
        "key", "seed_holds", "seed_evidence"}
AMPLITUDES = (10.0, 20.0, 30.0, 40.0, 50.0, 60.0)
LAGS = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5)


def _summaries(optima: dict[str, dict], evaluations: float = 17, ratio: float = 0.95) -> dict[str, dict]:
    """Summaries as summarize_condition writes them, the runs' best = ``optima``, the grid maximum at (30, 0.75)."""
    out = {}
    for name, best in optima.items():
        grid_best = {"amplitude_deg": 30.0, "phase_lag": 0.75, "amplitude_gain": 1.0,
                     "speed_mps": best["speed_mps"] / ratio, "speed_blps": best["speed_mps"] / ratio / 0.77}
        out[name] = {"name": name, "medium": CONDITIONS[name].medium, "preset": CONDITIONS[name].preset,
                     "frequency_hz": CONDITIONS[name].frequency_hz, "best": dict(best), "grid_best": grid_best,
                     "runs": [{"run": 0, "evaluations": evaluations}], "median_vs_grid": ratio}
    return out


def _grid(speed) -> list[dict]:
    """A full 6 x 6 grid of every condition; ``speed(name, A, Phi)`` gives each cell's speed."""
    return [{"condition": n, "amplitude_deg": a, "phase_lag": p, "amplitude_gain": 1.0, "speed_mps": speed(n, a, p),
             "speed_blps": None, "voided": 0} for n in CONDITIONS for a in AMPLITUDES for p in LAGS]


def _peak(name: str, a: float, p: float) -> float:
    """Faster at 1 Hz everywhere, best at (30, 0.75)."""
    return CONDITIONS[name].frequency_hz * (1.0 - abs(a - 30) / 100 - abs(p - 0.75) / 2)


def _by_id(found: list[dict]) -> dict[str, dict]:
    return {f["id"]: f for f in found}


def test_every_finding_quotes_the_seed_and_carries_both_verdicts():
    texts = seed_results()["findings"]
    for found in (findings({}, []), findings(_summaries(seed_optima()), _grid(_peak))):
        assert len(found) == 8 and [f["id"] for f in found] == list(texts)
        for f in found:
            assert set(f) == KEYS, f["id"]
            assert f["seed_sentence"] == texts[f["id"]]["sentence"] and f["seed_section"]
            assert f["criterion"] and f["seed_evidence"] and f["evidence"]
            assert f["verdict"] in ("true", "false", "measured", "not tested")
    # No results: nothing is tested, and nothing reads as false.
    assert {f["verdict"] for f in findings({}, [])} == {"not tested"}
    assert {f["holds"] for f in findings({}, [])} == {None}


def test_every_criterion_with_a_threshold_holds_on_the_seeds_own_data():
    for f in findings({}, []):
        if f["id"] == "peaked":  # the seed gives no threshold
            assert f["seed_holds"] is None and "no threshold" in f["criterion"]
        else:
            assert f["seed_holds"] is True, (f["id"], f["criterion"], f["seed_evidence"])


def test_the_seeds_optima_as_our_results_get_the_seeds_verdicts():
    found = _by_id(findings(_summaries(seed_optima(), evaluations=17, ratio=0.9), _grid(_peak)))
    for fid, f in found.items():
        if fid != "peaked":
            assert f["holds"] is f["seed_holds"] is True, (fid, f["evidence"])
    # The seed calls sim_up's and sim_down's optima similar at both frequencies: 3 of 5 media move.
    assert found["frequency_optimum"]["key"] == "3 of 5 media"


def test_the_frequency_finding_counts_only_cells_that_move_forward():
    def climb(name: str, a: float, p: float) -> float:
        f = CONDITIONS[name].frequency_hz
        if CONDITIONS[name].medium == "sim_up" and a <= 40:  # 24 of 36 cells slide back, to -39 m/s at 1 Hz
            return -1.0 - 38.0 * (f == 1.0)
        return _peak(name, a, p)

    f = _by_id(findings({}, _grid(climb)))["frequency_speed"]
    assert f["holds"] is True and "sim_up 12/12" in f["key"], f["evidence"]
    assert "24 of 36 move backwards" in f["evidence"]

    def slower(name: str, a: float, p: float) -> float:  # forward, but slower at 1 Hz in most crawl cells
        v = _peak(name, a, p)
        return v / 3 if CONDITIONS[name].medium == "crawl" and CONDITIONS[name].frequency_hz == 1.0 and a > 10 else v

    assert _by_id(findings({}, _grid(slower)))["frequency_speed"]["holds"] is False


def test_a_slide_stays_out_of_the_speed_ratio_verdicts_and_the_downhill_shape_counts():
    optima = copy.deepcopy(seed_optima())
    summaries = _summaries(optima)
    summaries["sim_down_0.4"]["median_vs_grid"] = 0.30  # Powell stuck on the slope: reported, not judged
    summaries["sim_down_0.4"]["best"]["amplitude_deg"] = 32.1
    found = _by_id(findings(summaries, _grid(_peak)))
    assert found["grid_similar"]["holds"] is True and "sim_down_0.4: 0.300" in found["grid_similar"]["evidence"]
    assert found["slopes"]["holds"] is False and "down 0.4 Hz A = 32.1 deg" in found["slopes"]["key"]
    summaries["crawl_0.4"]["median_vs_grid"] = 0.83  # below the seed's own lowest ratio, 0.841
    assert _by_id(findings(summaries, _grid(_peak)))["grid_similar"]["holds"] is False


def test_order_of_magnitude_means_a_tenth_of_the_full_grid():
    assert _by_id(findings(_summaries(seed_optima(), evaluations=21), []))["evaluations"]["holds"] is True
    assert _by_id(findings(_summaries(seed_optima(), evaluations=28), []))["evaluations"]["holds"] is False


def test_peaked_is_measured_never_a_verdict():
    f = _by_id(findings(_summaries(seed_optima()), _grid(_peak)))["peaked"]
    assert f["holds"] is None and f["verdict"] == "measured" and "median drop" in f["key"]
    assert _by_id(findings(_summaries(seed_optima()), []))["peaked"]["verdict"] == "not tested"


def test_the_downhill_bounds_of_the_seeds_protocol():
    b = sim_down_bounds()
    assert (b["settle_s"], b["measure_s"], b["slope_deg"], b["mu_parallel"]) == (10.0, 20.0, -15.0, 0.05)
    assert b["frictionless_mps"] == pytest.approx(50.8, abs=0.05)
    assert b["with_mu_parallel_mps"] == pytest.approx(41.3, abs=0.05)
    # The seed's 118.7 m/s and its grid maxima 95.3 / 100.6 m/s are beyond both.
    assert b["seed_beyond_both"] and {v["speed_mps"] for v in b["seed"].values()} == {118.7, 95.3, 100.6}
    ours = sim_down_bounds(_summaries({"sim_down_1.0": {"amplitude_deg": 0.0, "phase_lag": 1.29,
                                                        "amplitude_gain": 0.5, "speed_mps": 41.288}}))
    assert ours["emulator"]["sim_down_1.0"]["within_mu_bound"] and ours["emulator"]["sim_down_1.0"]["straight"]


def test_the_report_and_the_readme_list_each_finding_with_the_seeds_verdict():
    out = {"conditions": [], "runs": 5, "budget": 40, "noise_std_m": 0.01, "seed": 0, "wall_s": 1.0, "jobs": 2,
           "scheduler": "process pool", "mode": "inprocess",
           "findings": findings(_summaries(seed_optima()), _grid(_peak)), "sim_down_bounds": sim_down_bounds()}
    report = _markdown(out)
    for f in out["findings"]:
        assert f"> \"{f['seed_sentence']}\"" in report and f"Criterion: {f['criterion']}" in report
        assert "The seed's own data: **" in report and f"This emulator: **{f['verdict']}**" in report
    block = readme_block(out)
    lines = [line for line in block.splitlines() if line.startswith("- ")]
    assert len(lines) == 8 and all("(the seed's data: " in line for line in lines)
    assert "Optima are peaked" in next(line for line in lines if "**measured**" in line)
    assert "**false**" not in block
