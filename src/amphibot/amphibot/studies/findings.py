"""The eight findings of seed 000 sec. VIII, each under the seed's own criterion, on the seed's data and on ours.

Every finding (:func:`findings`) quotes the seed's sentence (``seed_results.yaml``,
``findings:``), states its criterion and where the threshold comes from, applies that
test to the seed's own numbers (``seed_holds``, ``seed_evidence``) and to this
emulator's results (``holds``, ``evidence``). The rule: a criterion that the seed's own
data fail is not the seed's finding, so every threshold is read off the seed's numbers
where it gives them; where it gives none, the finding is *measured* (``holds`` None)
and the number is reported instead of a verdict.

What the seed's text and numbers say, finding by finding:

1. *Media* ("considerably different from one medium to the other"): two optima differ
   when one parameter differs by more than ``SIMILAR_FRACTION`` (10 %) of its search
   range. The scale is the seed's: every pair of optima it calls similar (sim_up and
   sim_down at the two frequencies, A and Φ on flat ground, VII-C/D) differs by less
   (largest: sim_up's A, 5.9 of 60 deg = 9.8 %), and its closest "different" media
   (crawl and swim at 1 Hz: Φ 1.24 vs 1.05, 12.7 %) by more. Media are compared within
   one robot (the real robot: crawl, swim; the simulated one: flat, up, down): a real
   and a simulated optimum differ by the model as well. Every pair must differ (the
   sentence is universal; the seed's 8 pairs all do).
2. *Slopes*: up, A exceeds the flat optimum's by more than the similarity scale (seed:
   +20 and +10 deg); down, A <= ``SMALL_AMPLITUDE_DEG`` (15 deg: the issue's acceptance
   threshold for sim_down, half-way between the grid's two smallest amplitudes; the
   seed's 0.2 and 0.3 deg pass, against ~40 deg on flat ground). Tested on Powell's
   optimum, as the seed's; the grid's best cell is reported beside it.
3. *Phase lag*: swimming's Φ at 0.4 Hz shorter than crawling's by more than the
   similarity scale (seed: 0.45 vs 0.87, and 1.05 for crawling's second optimum).
4. *Frequency and speed* ("with all other parameters fixed ... generally leads to an
   increase"): the grids of both frequencies, cell by cell, only where the robot moves
   forward at both (a slide backwards, down to tens of m/s on the slope, is not a speed
   of locomotion); "generally" = a majority of those cells, in every medium. The seed
   tabulates no cells: its frequency pairs are the grid maxima and the optima, and the
   same test passes on them (every medium faster at 1 Hz). (The crawl's ``online``
   distance is unsigned, so every crawl cell counts as moving forward.)
5. *Optimum and frequency* ("the optimal gaits change with the frequency"): the seed
   itself calls sim_up's and sim_down's optima similar at both frequencies, so a test
   that needs every medium fails the seed. Its meaning, from its numbers: the optimum
   moves (the scale of 1.) in a majority of the media; the seed's optima: 3 of 5 (crawl,
   swim, sim_flat's α₁).
6. *Peaked*: the seed gives no threshold and no grid table (and itself reports two
   distinct crawl optima of nearly equal speed, 0.178 / 0.169 m/s): measured only, the
   mean speed of the best grid cell's four neighbours below the best.
7. *Evaluations* ("an order of magnitude less" than 216; "in average 20"): the median
   over the conditions of the evaluations per run <= 216 / 10; the seed's: median 17,
   mean 18.7.
8. *Grid* ("Powell's method can obtain similar results"; VII-A calls crawling's 0.178
   against 0.201 m/s "slightly lower quality ... not a problem"): the median run's best
   / the grid maximum >= the seed's own lowest ratio (0.169 / 0.201 = 0.841, floored to
   0.84), in every condition; the seed's number per condition is the lowest speed it
   reports for its runs (the second optimum, the average over the runs where it gives one).

Downhill (``sim_down``): the seed's 118.7 m/s cannot come from its protocol (from rest,
settle 10 s, measure 20 s: even a frictionless slide averages 50.8 m/s down 15 deg);
:func:`sim_down_bounds` computes both bounds. The downhill speeds are therefore kept out
of the speed-ratio verdicts (4., 6.'s median, 8.) on both sides and reported beside
them; the condition is compared on the optimum's shape (2.: a tiny amplitude, a straight
body), which the seed's model and ours can share.
"""

from __future__ import annotations

import math
import statistics
from typing import Any

from amphibot.studies.conditions import CONDITIONS, MEDIA, seed_results
from lab_core.worlds import GRAVITY_M_S2, get_world
from optimizer_node.protocols import make_protocol
from optimizer_node.space import DEFAULT_LOWER, DEFAULT_UPPER
from sim_bridge.presets import load_preset

SIMILAR_FRACTION = 0.1
"""Two optima differ when one parameter differs by more than this share of its search range (the seed's scale)."""

SMALL_AMPLITUDE_DEG = 15.0
"""A "very small" downhill amplitude [deg] (the seed: 0.2 and 0.3 deg)."""

SLIDE = "sim_down"
"""The medium whose speeds are gravity's slide (kept out of the speed-ratio verdicts)."""

FREQS = ("0.4", "1.0")
PARAMS = {"amplitude_deg": "A", "phase_lag": "Φ", "amplitude_gain": "α₁"}
SPANS = {"amplitude_deg": math.degrees(DEFAULT_UPPER[0] - DEFAULT_LOWER[0]),
         "phase_lag": DEFAULT_UPPER[1] - DEFAULT_LOWER[1], "amplitude_gain": DEFAULT_UPPER[2] - DEFAULT_LOWER[2]}


def _robots() -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for c in CONDITIONS.values():
        media = out.setdefault(c.preset, [])
        if c.medium not in media:
            media.append(c.medium)
    return out


ROBOTS = _robots()
"""The media of each robot by preset (``sim``: flat, up, down; ``real``: crawl, swim): media are compared within one."""

Optima = dict[str, dict]
"""Condition name -> gait dict (amplitude_deg, phase_lag, amplitude_gain, speed_mps)."""


def _moved(a: dict, b: dict) -> list[str]:
    """Parameters in which gaits ``a`` and ``b`` differ by more than SIMILAR_FRACTION of the range."""
    return [k for k, span in SPANS.items() if abs(a[k] - b[k]) > SIMILAR_FRACTION * span]


def _largest(a: dict, b: dict) -> str:
    """The parameter in which ``a`` and ``b`` differ most (as a share of its range), with both values."""
    k = max(SPANS, key=lambda k: abs(a[k] - b[k]) / SPANS[k])
    digits = 1 if k == "amplitude_deg" else 2
    return f"{PARAMS[k]} {a[k]:.{digits}f} vs {b[k]:.{digits}f} ({abs(a[k] - b[k]) / SPANS[k]:.1%} of its range)"


def gait(best: dict | None) -> str:
    if best is None:
        return "none"
    return (f"A = {best['amplitude_deg']:.1f} deg, Phi = {best['phase_lag']:.2f}, alpha_1 = {best['amplitude_gain']:.2f} "
            f"({best['speed_mps']:.3f} m/s)")


def _where(section: str) -> str:
    return "the abstract" if section == "abstract" else f"sec. {section}"


def _verdict(holds: bool | None) -> str:
    return {True: "true", False: "false", None: "not tested"}[holds]


# --- the tests, each applied to the seed's numbers and to ours: (holds, evidence, key) ----------


def media_differ(optima: Optima) -> tuple[bool | None, str, str]:
    pairs, alike = [], []
    for f in FREQS:
        for media in ROBOTS.values():
            present = [m for m in media if optima.get(f"{m}_{f}")]
            for i, m in enumerate(present):
                for n in present[i + 1:]:
                    a, b = optima[f"{m}_{f}"], optima[f"{n}_{f}"]
                    pairs.append(f"{m}/{n} {f} Hz: {_largest(a, b)}")
                    if not _moved(a, b):
                        alike.append(pairs[-1])
    if not pairs:
        return None, "needs two media of one robot at one frequency", "no pair"
    key = f"{len(pairs) - len(alike)} of {len(pairs)} pairs differ"
    return not alike, f"{key}; " + "; ".join(pairs) + (f". Alike: {'; '.join(alike)}" if alike else ""), key


def slopes(optima: Optima) -> tuple[bool | None, str, str]:
    parts, ok, keys = [], [], []
    step = SIMILAR_FRACTION * SPANS["amplitude_deg"]
    for f in FREQS:
        flat, up, down = (optima.get(f"{m}_{f}") for m in ("sim_flat", "sim_up", "sim_down"))
        if flat and up:
            ok.append(up["amplitude_deg"] - flat["amplitude_deg"] > step)
            parts.append(f"{f} Hz up A = {up['amplitude_deg']:.1f} vs flat {flat['amplitude_deg']:.1f} deg "
                         f"({up['amplitude_deg'] - flat['amplitude_deg']:+.1f}, needs > +{step:.0f})")
            keys.append(f"up {f} Hz {up['amplitude_deg'] - flat['amplitude_deg']:+.1f} deg")
        if down:
            ok.append(down["amplitude_deg"] <= SMALL_AMPLITUDE_DEG)
            parts.append(f"{f} Hz down A = {down['amplitude_deg']:.1f} deg (needs <= {SMALL_AMPLITUDE_DEG:.0f})")
            keys.append(f"down {f} Hz A = {down['amplitude_deg']:.1f} deg")
    if not ok:
        return None, "needs sim_up with sim_flat, or sim_down", "no slope"
    return all(ok), "; ".join(parts), ", ".join(keys)


def phase_lag(optima: Optima) -> tuple[bool | None, str, str]:
    swim, crawl = optima.get("swim_0.4"), optima.get("crawl_0.4")
    if not (swim and crawl):
        return None, "needs swim_0.4 and crawl_0.4", "no pair"
    step = SIMILAR_FRACTION * SPANS["phase_lag"]
    diff = crawl["phase_lag"] - swim["phase_lag"]
    text = f"Φ swim {swim['phase_lag']:.2f} vs crawl {crawl['phase_lag']:.2f} ({-diff:+.2f}, needs < -{step:.2f})"
    return diff > step, text, f"Φ {swim['phase_lag']:.2f} vs {crawl['phase_lag']:.2f}"


def frequency_speed(pairs: dict[str, list[tuple[float, float]]], unit: str) -> tuple[bool | None, str, str]:
    """``pairs``: medium -> (speed at 0.4 Hz, speed at 1.0 Hz) at equal other parameters (``unit`` names them)."""
    parts, ok, keys = [], [], []
    for m, vs in pairs.items():
        forward = [(a, b) for a, b in vs if a > 0 and b > 0]
        faster = sum(b > a for a, b in forward)
        text = (f"{m}: {faster} of the {len(forward)} {unit} that move forward at both frequencies are faster at "
                f"1.0 Hz" + (f" ({len(vs) - len(forward)} of {len(vs)} move backwards at one at least)"
                             if len(forward) < len(vs) else ""))
        if m == SLIDE:
            parts.append(text + " [gravity's slide: not in the verdict]")
            continue
        ok.append(2 * faster > len(forward))
        parts.append(text)
        keys.append(f"{m} {faster}/{len(forward)}")
    if not ok:
        return None, "needs both frequencies of a medium", "no medium"
    return all(ok), "; ".join(parts), ", ".join(keys)


def frequency_optimum(optima: Optima) -> tuple[bool | None, str, str]:
    parts, moved = [], []
    for m in MEDIA:
        a, b = optima.get(f"{m}_0.4"), optima.get(f"{m}_1.0")
        if a and b:
            names = [PARAMS[k] for k in _moved(a, b)]
            moved.append(bool(names))
            parts.append(f"{m}: {', '.join(names) or 'none'} moved ({_largest(a, b)})")
    if not moved:
        return None, "needs both frequencies of a medium", "no medium"
    key = f"{sum(moved)} of {len(moved)} media"
    return 2 * sum(moved) > len(moved), f"{key}; " + "; ".join(parts), key


def evaluations(per_condition: dict[str, float], runs: list[float]) -> tuple[bool | None, str, str]:
    """``per_condition``: evaluations per run of each condition (the mean of its runs); ``runs``: every run's."""
    if not per_condition:
        return None, "no run", "no run"
    full = seed_results()["grid_3d_evaluations"]
    med = statistics.median(per_condition.values())
    spread = f"single runs {min(runs):g}..{max(runs):g}" if runs else "no single runs"
    text = (f"median over {len(per_condition)} conditions {med:g} evaluations per run (needs <= {full / 10:g}), "
            f"mean {statistics.mean(per_condition.values()):.1f}, {spread}; {full / med:.1f}x fewer than {full}")
    return med <= full / 10, text, f"median {med:g} per run (needs <= {full / 10:g})"


def grid_similar(ratios: dict[str, float], tolerance: float) -> tuple[bool | None, str, str]:
    """``ratios``: condition -> a run's best / the grid maximum (None where no positive grid maximum)."""
    kept = {n: r for n, r in ratios.items() if r is not None and CONDITIONS[n].medium != SLIDE}
    parts = [f"{n}: {r:.3f}" for n, r in kept.items()]
    parts += [f"{n}: {r:.3f} [gravity's slide: not in the verdict]" for n, r in ratios.items()
              if r is not None and CONDITIONS[n].medium == SLIDE]
    if not kept:
        return None, "needs a grid and runs", "no condition"
    low = min(kept, key=kept.get)
    apart = [f"{n} {r:.3f}" for n, r in ratios.items() if r is not None and CONDITIONS[n].medium == SLIDE]
    key = f"lowest {low} {kept[low]:.3f}" + (f" ({', '.join(apart)}: a slide, apart)" if apart else "")
    return all(r >= tolerance for r in kept.values()), "; ".join(parts), key


def _prefixed(text: str, result: tuple) -> tuple:
    return result[0], text + result[1], result[2]


# --- the seed's side ---------------------------------------------------------------------


def seed_optima() -> Optima:
    return {n: c["optimum"] for n, c in seed_results()["conditions"].items()}


def seed_ratios() -> dict[str, float]:
    """Per condition the lowest speed the seed reports for its runs (optima, averages) / its grid maximum."""
    out = {}
    for n, c in seed_results()["conditions"].items():
        speeds = [c["optimum"]["speed_mps"], *(o["speed_mps"] for o in c["other_optima"])]
        if "average_speed" in c:
            speeds.append(c["average_speed"]["speed_mps"])
        out[n] = min(speeds) / c["grid_max"]["speed_mps"]
    return out


def grid_tolerance() -> float:
    """The seed's own lowest run/grid ratio outside the slide, floored to two digits (0.84)."""
    low = min(r for n, r in seed_ratios().items() if CONDITIONS[n].medium != SLIDE)
    return math.floor(low * 100 + 1e-9) / 100


def _seed_frequency_pairs() -> dict[str, list[tuple[float, float]]]:
    c = seed_results()["conditions"]
    return {m: [(c[f"{m}_0.4"][k]["speed_mps"], c[f"{m}_1.0"][k]["speed_mps"]) for k in ("grid_max", "optimum")]
            for m in MEDIA}


# --- ours ----------------------------------------------------------------------------------


def _grid_pairs(grid: list[dict]) -> dict[str, list[tuple[float, float]]]:
    cells: dict[str, dict[tuple, dict[float, float]]] = {}
    for g in grid:
        cond = CONDITIONS[g["condition"]]
        if g["speed_mps"] is not None:
            key = (g["amplitude_deg"], g["phase_lag"])
            cells.setdefault(cond.medium, {}).setdefault(key, {})[cond.frequency_hz] = g["speed_mps"]
    return {m: [(v[0.4], v[1.0]) for v in sorted_cells.values() if len(v) == 2]
            for m, sorted_cells in cells.items() if any(len(v) == 2 for v in sorted_cells.values())}


def neighbour_drops(summaries: dict[str, dict], grid: list[dict]) -> dict[str, float]:
    """Per condition: 1 - (mean speed of the best grid cell's neighbours, one grid step in A or Φ) / best."""
    out = {}
    for name, s in summaries.items():
        g = s["grid_best"]
        if g is None or g["speed_mps"] <= 0:
            continue
        cells = {(c["amplitude_deg"], c["phase_lag"]): c["speed_mps"] for c in grid
                 if c["condition"] == name and c["speed_mps"] is not None}
        if (g["amplitude_deg"], g["phase_lag"]) not in cells:
            continue
        amps, lags = sorted({a for a, _ in cells}), sorted({p for _, p in cells})
        i, j = amps.index(g["amplitude_deg"]), lags.index(g["phase_lag"])
        around = [(i + di, j + dj) for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1))]
        values = [cells.get((amps[a], lags[p])) for a, p in around if 0 <= a < len(amps) and 0 <= p < len(lags)]
        values = [v for v in values if v is not None]
        if values:
            out[name] = 1.0 - statistics.mean(values) / g["speed_mps"]
    return out


def sim_down_bounds(summaries: dict[str, dict] | None = None) -> dict[str, Any]:
    """The average speed of a straight slide down the sim_down slope under the seed's ``simulation`` protocol.

    From rest, v = a t, so the mean over the window [settle, settle + measure] is a (settle + measure / 2);
    frictionless a = g sin θ, with the wheels' along-body friction μ∥ a = g (sin θ - μ∥ cos θ). The
    protocol's times come from ``optimizer_node.protocols``, θ from the world, μ∥ from the condition's preset.
    Also: the seed's downhill numbers beside both bounds, and ours (speeds and the optimum's shape).
    """
    summaries = summaries or {}
    conds = [c for c in CONDITIONS.values() if c.medium == SLIDE]
    world = get_world(conds[0].world)
    settings = make_protocol(conds[0].protocol).settings()
    preset = next((summaries[c.name]["preset"] for c in conds if c.name in summaries), conds[0].preset)
    mu = load_preset(preset).spec.mu_parallel
    theta = math.radians(abs(world.slope_deg))
    lever = settings["settle_s"] + settings["measure_s"] / 2
    free = GRAVITY_M_S2 * math.sin(theta) * lever
    rolling = max(0.0, GRAVITY_M_S2 * (math.sin(theta) - mu * math.cos(theta))) * lever
    seed = {}
    for c in conds:
        entry = c.seed()
        for what in ("optimum", "grid_max"):
            v = entry[what]["speed_mps"]
            seed[f"{c.name} {what}"] = {"speed_mps": v, "beyond_both": v > free,
                                        "implied_acceleration_mps2": v / lever}
    ours = {}
    for c in conds:
        s = summaries.get(c.name)
        if s is None:
            continue
        b, g = s["best"], s["grid_best"]
        ours[c.name] = {
            "best": b, "grid_best": g,
            "within_mu_bound": None if b is None else b["speed_mps"] <= rolling * 1.001,
            "straight": None if b is None else b["amplitude_deg"] <= SMALL_AMPLITUDE_DEG,
            "grid_straight": None if g is None else g["amplitude_deg"] <= SMALL_AMPLITUDE_DEG,
        }
    return {"world": world.name, "slope_deg": world.slope_deg, "settle_s": settings["settle_s"],
            "measure_s": settings["measure_s"], "preset": preset, "mu_parallel": mu, "gravity_mps2": GRAVITY_M_S2,
            "frictionless_mps": free, "with_mu_parallel_mps": rolling,
            "seed": seed, "seed_beyond_both": all(v["beyond_both"] for v in seed.values()), "emulator": ours}


def sim_down_lines(bounds: dict[str, Any]) -> list[str]:
    """The report's paragraph on the downhill condition: the protocol's bounds, the seed's numbers, the shapes."""
    sd = seed_results()["sim_down"]
    b = bounds
    seed_amplitudes = " / ".join(f"{c.seed()['optimum']['amplitude_deg']:g}" for c in CONDITIONS.values()
                                 if c.medium == SLIDE)
    seed_speeds = ", ".join(f"{k} {v['speed_mps']} m/s (a mean {v['implied_acceleration_mps2']:.2f} m/s² from rest)"
                            for k, v in b["seed"].items())
    lines = [f"> \"{sd['sentence']}\" (seed sec. {sd['section']})", "",
             f"The seed's protocol (`simulation`: from rest, settle {b['settle_s']:g} s, measure {b['measure_s']:g} s) "
             f"down {abs(b['slope_deg']):g}° bounds the average speed of a straight body sliding along its axis: "
             f"frictionless g sin θ (settle + measure/2) = **{b['frictionless_mps']:.1f} m/s**; with the wheels' "
             f"along-body friction μ∥ = {b['mu_parallel']:g} (preset `{b['preset']}`) g (sin θ − μ∥ cos θ) "
             f"(settle + measure/2) = **{b['with_mu_parallel_mps']:.1f} m/s**. The seed's numbers are "
             + ("**beyond both**" if b["seed_beyond_both"] else "not all beyond both") + f": {seed_speeds} "
             f"(gravity along the slope gives {GRAVITY_M_S2 * math.sin(math.radians(abs(b['slope_deg']))):.2f} m/s²). "
             "They cannot come from this protocol, so the downhill speeds are not compared with the seed's, and "
             "they stay out of the speed-ratio findings (frequency, peaked median, grid) on both sides, listed "
             "beside them. What is comparable is the optimum's shape: a tiny amplitude, a straight body "
             f"(seed: A = {seed_amplitudes} deg; here A <= {SMALL_AMPLITUDE_DEG:g} deg counts as straight).", ""]
    for name, e in b["emulator"].items():
        best, grid = e["best"], e["grid_best"]
        lines.append(f"- {name}: Powell's best {gait(best)}: "
                     + ("–" if best is None else f"{'within' if e['within_mu_bound'] else 'above'} the μ∥ bound, "
                        f"{'straight' if e['straight'] else 'not straight'} (A ≤ {SMALL_AMPLITUDE_DEG:g}°: "
                        f"{'yes' if e['straight'] else 'no'})")
                     + ("" if grid is None else f"; the grid's best cell A = {grid['amplitude_deg']:g}°, "
                        f"{grid['speed_mps']:.2f} m/s ({'straight' if e['grid_straight'] else 'not straight'})"))
    return lines


# --- the findings ----------------------------------------------------------------------------


def findings(summaries: dict[str, dict], grid: list[dict]) -> list[dict[str, Any]]:
    """The eight claims of seed sec. VIII, each under the seed's criterion, on the seed's numbers and on ours.

    Each dict: ``id``, ``claim``, ``seed_section``, ``seed_sentence`` (quoted), ``seed_context`` (further
    sentences the criterion reads), ``criterion``, ``holds`` (bool, or None: no threshold in the seed or no
    data), ``verdict`` (true/false/measured/not tested), ``evidence``, ``key`` (the number in one phrase),
    ``seed_holds``, ``seed_evidence``.
    """
    texts = seed_results()["findings"]
    ours: Optima = {n: s["best"] for n, s in summaries.items() if s["best"] is not None}
    seed = seed_optima()
    tol = grid_tolerance()
    full = seed_results()["grid_3d_evaluations"]
    out: list[dict[str, Any]] = []

    def add(fid: str, claim: str, criterion: str, mine: tuple, theirs: tuple, verdict: str | None = None) -> None:
        """``mine``/``theirs``: (holds, evidence, key) on our results / on the seed's numbers."""
        t = texts[fid]
        out.append({"id": fid, "claim": claim, "seed_section": t["section"], "seed_sentence": t["sentence"],
                    "seed_context": [f"{_where(a['section'])}: \"{a['sentence']}\"" for a in t.get("also", [])],
                    "criterion": criterion, "holds": mine[0], "verdict": verdict or _verdict(mine[0]),
                    "evidence": mine[1], "key": mine[2], "seed_holds": theirs[0], "seed_evidence": theirs[1]})

    sim = f"{SIMILAR_FRACTION:.0%} of its search range (the seed's scale: the optima it calls similar differ by less)"
    add("media_differ", "The fastest gaits differ from one medium to the other",
        f"every pair of media of one robot (real: crawl, swim; simulated: flat, up, down), at each frequency, has "
        f"optima that differ in a parameter by more than {sim}", media_differ(ours), media_differ(seed))
    slope_mine = slopes(ours)
    downhill = [f"{n}: grid's best cell A = {summaries[n]['grid_best']['amplitude_deg']:g} deg" for n in summaries
                if CONDITIONS[n].medium == SLIDE and summaries[n]["grid_best"] is not None]
    if downhill:
        slope_mine = (slope_mine[0], slope_mine[1] + " (" + "; ".join(downhill) + ")", slope_mine[2])
    add("slopes", "Crawling up a slope needs larger amplitudes than on flat ground, down a slope very small ones",
        f"Powell's optimum: up, A above the flat optimum's by more than {SIMILAR_FRACTION:.0%} of the amplitude "
        f"range; down, A <= {SMALL_AMPLITUDE_DEG:g} deg (the issue's acceptance threshold; the seed: 0.2 and 0.3 "
        f"deg, flat ~40 deg)", slope_mine, slopes(seed))
    add("phase_lag", "At 0.4 Hz swimming uses a shorter phase lag than crawling",
        f"Φ of swim_0.4's optimum below crawl_0.4's by more than {sim}; the seed gives no margin",
        phase_lag(ours), phase_lag(seed))
    add("frequency_speed", "With the other parameters fixed, a higher frequency (0.4 -> 1.0 Hz) generally gives a "
        "higher speed", "per medium, the grid cells (A, Φ) where the robot moves forward at both frequencies: a "
        "majority faster at 1.0 Hz, in every medium ('generally'; the seed gives no share); sim_down (a slide) "
        "listed, not counted", frequency_speed(_grid_pairs(grid), "cells"),
        _prefixed("the seed tabulates no cells; its frequency pairs are the grid maxima and the optima: ",
                  frequency_speed(_seed_frequency_pairs(), "pairs")))
    add("frequency_optimum", "The optimal gait changes with the frequency",
        f"in a majority of the media the optimum moves between 0.4 and 1.0 Hz, a parameter by more than "
        f"{SIMILAR_FRACTION:.0%} of its range (as for the media); not every medium: the seed itself calls sim_up's and "
        f"sim_down's optima similar at both frequencies",
        frequency_optimum(ours), frequency_optimum(seed))
    drops = neighbour_drops(summaries, grid)
    kept = [d for n, d in drops.items() if CONDITIONS[n].medium != SLIDE]
    text = ("; ".join(f"{n}: -{d:.0%}" + (" [slide]" if CONDITIONS[n].medium == SLIDE else "") for n, d in drops.items())
            or "no grid")
    peak = (None, ("median " + f"-{statistics.median(kept):.0%} (without the slide); " if kept else "") + text,
            f"median drop {statistics.median(kept):.0%}" if kept else "no grid")
    c04 = seed_results()["conditions"]["crawl_0.4"]
    add("peaked", "Optima are peaked: one grid step away from the best cell the speed drops",
        "the seed gives no threshold: measured, the mean speed of the best grid cell's 4 neighbours (one step in A "
        "or Φ) below the best, no verdict", peak,
        (None, f"no threshold and no grid table in the seed; it reports two distinct crawl_0.4 optima of nearly "
         f"equal speed ({c04['optimum']['speed_mps']} / {c04['other_optima'][0]['speed_mps']} m/s: "
         f"{_largest(c04['optimum'], c04['other_optima'][0])})", ""), verdict="measured" if drops else "not tested")
    per_cond = {n: statistics.mean(r["evaluations"] for r in s["runs"]) for n, s in summaries.items() if s["runs"]}
    add("evaluations", f"Powell needs an order of magnitude fewer evaluations than a 6 x 6 x 6 grid ({full})",
        f"median over the conditions of the evaluations per run (mean of a condition's runs, as the seed's) <= "
        f"{full}/10 = {full / 10:g} ('an order of magnitude'); the seed: 'in average 20'",
        evaluations(per_cond, [r["evaluations"] for s in summaries.values() for r in s["runs"]]),
        evaluations({n: c["evaluations"] for n, c in seed_results()["conditions"].items()},
                    seed_results()["powell_evaluations_range"]))
    add("grid_similar", "Powell's method obtains results similar to the grid's",
        f"median run's best / grid maximum >= {tol:.2f} in every condition but sim_down: {tol:.2f} is the seed's own "
        f"lowest ratio (crawl_0.4's second optimum, 0.169 / 0.201 = 0.841, 'slightly lower quality ... not a "
        f"problem'), floored; the grid fixes α₁ = 1, so a ratio may exceed 1",
        grid_similar({n: s["median_vs_grid"] for n, s in summaries.items()}, tol), grid_similar(seed_ratios(), tol))
    return out
