"""`amphibot reproduce --robot nao`: seed 001's trajectory-based gait for the NAO, found by a GA.

The seed (sec. 4.2, eq. 4.1, fig. 4.9, tables 4.5-4.6): ten setpoints per left-leg joint per
walking cycle, the right leg mapped from them, an init state of searched duration and start
pose; a GA with a population of 1500, roulette selection, crossover ratio 0.7 and mutation
probability 0.05 minimizes Fitness = -4·t - d_f + Σ|d_s| and "converged to a walking motion
in 45 generations"; the best trajectory gait walks at 0.04 m/s in SimTwo, 0.13 (table 4.5)
to 0.14 m/s (table 4.6) in Webots, the standard NAO walk 0.16 m/s.

Here: the same gait (``nao.gait``: 57 genes, 50 points, the period, the init duration, five
start angles), each individual walked for 20 s from standing (``nao.experiment.walk``) and
scored by eq. 4.1 (``nao.experiment.fitness``, minimized), the generation's walks in parallel
(``ProcessPoolExecutor``, fork). The GA, one generation:

- roulette selection (``optimizer_node.genetic.roulette_select``) on the weights
  ``shifted_fitness(-fitness)``: the seed minimizes, the roulette needs non-negative weights
  that grow with quality, so the value is the negated fitness shifted by the worst;
- crossover with probability 0.7 (``blend_crossover``, BLX-0.5 on the genes scaled to the unit
  box; the seed's one/two-point crossover only swaps whole points, see ``optimizer_node.genetic``);
- mutation with probability 0.05 per gene. Not ``uniform_mutation``'s redraw over the whole
  box: a redrawn point of a walking gait sends that joint anywhere in its range and nearly
  always topples the robot, and with ~130 walks instead of the seed's 67,500 no generation
  can afford that. A mutated gene moves uniformly within ±``MUTATION_REACH`` (10 %) of its
  range (creep mutation), clipped into the box;
- elitism: the best individual passes unchanged (its walk is not repeated: the simulation is
  deterministic).

The start point: the seed's GA started from random points; with a population of 16 instead
of 1500, ours starts from a hand-designed gait that already walks (``nao.gait.sinusoid_gait``:
sinusoids sampled at the ten points, 0.23 m/s) and 23 copies of it with every gene moved by
a normal draw of ``INITIAL_SPREAD`` (3 %) of its range. (Uniform random gaits in the box, the
seed's start, do not stand: 0 of 60 stood 20 s, median 0.86 s, none past 2.3 s.)

Measured with the defaults (24 x 10 generations, 24 + 9·23 = 231 walks, seed 0; 118 s of wall
time on 2 shared cores, a walk that falls ends early): the best gait walks 0.236 m/s for 20 s
without falling, drifting 0.25 m (5.6 %) over 4.49 m, fitness -83.21 against the hand gait's
-81.57 (0.234 m/s, 0.37 m drift): the GA straightens the walk more than it speeds it up, as
eq. 4.1's weights ask (the 80 of the standing time are the same for both).

Flags (read from ``args`` with defaults, as ``amphibot reproduce`` passes them): ``jobs``, ``scheduler``,
``scheduler_timeout`` (where the walks run), ``population``,
``generations``; ``budget`` (walks in all) stands for generations = 1 + (budget - population) //
(population - 1) when ``generations`` is not given; ``seed`` (the GA's draws), ``seconds``
(each walk's length, 20 s), ``out``, ``json``, ``no_video``.

Each generation is logged as it ends (``units.jsonl`` through
``amphibot.studies.study_folder.open_study``); a killed study resumes: the GA is replayed
from the log with the same random draws (``numpy.random.default_rng(seed)``), so it asks the
same individuals, and only the missing generations are walked.

Output (``--out DIR``): ``report.md`` (the best gait's speed beside tables 4.5/4.6),
``fig_fitness.png`` (best fitness per generation, as fig. 4.9), ``summary.json``
(``trajectory_gait``: the best gait's speed_mps, fell, seconds, lateral_drift_m, ...;
``wall_s``), ``best_gait.json`` (its 57 parameters), ``best_walk.mp4`` and ``best_walk.png`` (the best
gait's walk, a follow-camera video and a side-view strip, a pose per cycle; ``--no-video`` skips them).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from amphibot.studies.study_folder import open_study
from amphibot.studies.workers import SCHEDULER_TIMEOUT_S, Workers

DEFAULT_POPULATION = 24
DEFAULT_GENERATIONS = 10
WALK_SECONDS = 20.0
CROSSOVER_PROBABILITY = 0.7
MUTATION_PROBABILITY = 0.05
MUTATION_REACH = 0.1
"""A mutated gene moves uniformly within ± this fraction of its range."""
INITIAL_SPREAD = 0.03
"""Standard deviation of the initial population's genes around the hand gait, as a fraction of the range."""
THESIS = {"population": 1500, "generations": 45, "crossover": 0.7, "mutation": 0.05,
          "speed_simtwo_mps": 0.04, "speed_webots_table_4_5_mps": 0.13, "speed_trajectory_table_4_6_mps": 0.14,
          "speed_standard_nao_mps": 0.16}


def _walk(args: tuple[list[float], float, int]) -> dict:
    """One individual's walk and its eq. 4.1 fitness."""
    from nao.experiment import fitness, walk
    from nao.gait import TrajectoryGait

    x, seconds, seed = args
    t0 = time.monotonic()
    r = walk(TrajectoryGait.from_vector(x), seconds=seconds, seed=seed)
    return {"fitness": fitness(r), "speed_mps": r.speed_mps, "distance_m": r.distance_m,
            "lateral_drift_m": r.lateral_drift_m, "fell": r.fell, "standing_time_s": r.standing_time_s,
            "seconds": r.seconds, "wall_s": time.monotonic() - t0}


class _Box:
    def __init__(self) -> None:
        from nao.gait import bounds

        self.low, self.high = bounds()

    def to_unit(self, x: np.ndarray) -> np.ndarray:
        return (np.asarray(x) - self.low) / (self.high - self.low)

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        return np.clip(self.low + np.clip(u, 0.0, 1.0) * (self.high - self.low), self.low, self.high)


def initial_population(size: int, rng: np.random.Generator) -> np.ndarray:
    """(size, 57) unit genes: the hand gait, then copies moved by N(0, INITIAL_SPREAD) per gene."""
    from nao.gait import sinusoid_gait

    u0 = _Box().to_unit(sinusoid_gait().to_vector())
    others = np.clip(u0 + rng.normal(0.0, INITIAL_SPREAD, size=(size - 1, u0.size)), 0.0, 1.0)
    return np.vstack([u0, others])


def breed(genes: np.ndarray, fitness: np.ndarray, rng: np.random.Generator,
          crossover: float = CROSSOVER_PROBABILITY) -> np.ndarray:
    """The next generation's unit genes: the elite (lowest fitness), then roulette/crossover/mutation children
    (``crossover``: the probability that a pair is crossed; the oscillator fits use 0.65)."""
    from optimizer_node.genetic import blend_crossover, roulette_select, shifted_fitness

    size = genes.shape[0]
    weights = shifted_fitness(-np.asarray(fitness))
    children = [genes[int(np.argmin(fitness))]]
    while len(children) < size:
        first, second = genes[roulette_select(weights, rng)], genes[roulette_select(weights, rng)]
        pair = blend_crossover(first, second, rng) if rng.random() < crossover else np.array([first, second])
        mutate = rng.random(pair.shape) < MUTATION_PROBABILITY
        pair = np.where(mutate, pair + rng.uniform(-MUTATION_REACH, MUTATION_REACH, pair.shape), pair)
        children.extend(np.clip(pair, 0.0, 1.0)[: size - len(children)])
    return np.array(children)


def run_nao(args: argparse.Namespace) -> int:
    from amphibot.studies import nao_oscillators as osc
    from amphibot.studies import nao_oscillators_report as osc_report
    from nao.gait import TrajectoryGait, sinusoid_gait

    population = int(getattr(args, "population", None) or DEFAULT_POPULATION)
    generations = getattr(args, "generations", None)
    budget = getattr(args, "budget", None)
    if generations is None:
        generations = max(1, 1 + (int(budget) - population) // max(1, population - 1)) if budget else DEFAULT_GENERATIONS
    generations = int(generations)
    if population < 2 or generations < 1:
        raise ValueError(f"--population {population} (>= 2) and --generations {generations} (>= 1) for --robot nao")
    seed = int(getattr(args, "seed", 0) or 0)
    seconds = float(getattr(args, "seconds", None) or WALK_SECONDS)
    out = Path(getattr(args, "out", None) or time.strftime("runs/reproduce-nao-%Y%m%d-%H%M%S"))
    part = osc.Settings.from_args(args)
    settings = {"--robot": "nao", "--population": population, "--generations": generations, "--seed": seed,
                "--seconds": seconds, **part.flags()}
    keys = [f"generation/{g}" for g in range(generations)] + osc.unit_keys(part)
    box = _Box()
    rng = np.random.default_rng(seed)
    t0 = time.monotonic()
    history: list[dict] = []
    jobs = int(getattr(args, "jobs", 0) or 0) or max(1, min(2, os.cpu_count() or 1))
    scheduler = getattr(args, "scheduler", None)
    # the walks of a generation in parallel: a local process pool, or Dask (--scheduler tcp://HOST:PORT | local);
    # the scheduler is reached before the study folder is written
    with Workers(jobs, scheduler, getattr(args, "scheduler_timeout", SCHEDULER_TIMEOUT_S)) as pool, \
            open_study(out, "reproduce", settings, keys) as study:
        genes = initial_population(population, rng)
        elite: tuple[list[float], dict] | None = None
        results: list[dict] = []
        for g in range(generations):
            if g > 0:
                genes = breed(genes, np.array([r["fitness"] for r in results]), rng)
            xs = [box.from_unit(u).tolist() for u in genes]
            key = f"generation/{g}"
            logged = study.done.get(key)
            if logged is not None:
                if logged["parameters"] != xs:
                    raise ValueError(f"{out}: generation {g} in the log differs from the replay's; pick another --out")
                results = logged["results"]
            else:
                todo = [i for i, x in enumerate(xs) if elite is None or x != elite[0]]
                walked = dict(zip(todo, pool.map(_walk, [(xs[i], seconds, seed) for i in todo]), strict=True))
                results = [walked[i] if i in walked else elite[1] for i in range(population)]
                study.record({"unit": key, "parameters": xs, "results": results})
            best = int(np.argmin([r["fitness"] for r in results]))
            elite = (xs[best], results[best])
            history.append({"generation": g + 1, "best_fitness": results[best]["fitness"],
                            "mean_fitness": float(np.mean([r["fitness"] for r in results])),
                            "fell": sum(r["fell"] for r in results), "best": results[best]})
            print(f"nao generation {g + 1}/{generations}: best fitness {results[best]['fitness']:.2f} "
                  f"({results[best]['speed_mps']:.3f} m/s, fell {results[best]['fell']})", flush=True, file=sys.stderr)
        assert elite is not None
        oscillators = osc.run_part(study, TrajectoryGait.from_vector(elite[0]), part, seed, seconds, pool)
    # The hand gait is individual 0 of generation 1 (through the unit box, to rounding).
    first = study.done[keys[0]]
    if not np.allclose(first["parameters"][0], sinusoid_gait().to_vector(), rtol=0.0, atol=1e-9):
        raise AssertionError("generation 1 does not start with the hand-designed gait")
    start = first["results"][0]
    best_x, best = elite
    keep = ("speed_mps", "fell", "seconds", "lateral_drift_m", "distance_m", "standing_time_s", "fitness")
    summary = {
        "robot": "nao", "seed_paper": "001", "seed": seed,
        "ga": {"population": population, "generations": generations, "walks": population + (generations - 1) * (population - 1),
               "crossover_probability": CROSSOVER_PROBABILITY, "mutation_probability": MUTATION_PROBABILITY,
               "mutation_reach": MUTATION_REACH, "initial_spread": INITIAL_SPREAD, "selection": "roulette",
               "start": "hand-designed sinusoid gait (nao.gait.sinusoid_gait)"},
        "trajectory_gait": {k: best[k] for k in keep},
        "start_gait": {k: start[k] for k in keep},
        "generations": [{k: h[k] for k in ("generation", "best_fitness", "mean_fitness", "fell")} for h in history],
        "thesis": THESIS,
        "oscillators": {name: {k: row[k] for k in ("parameters", "fitness", "relative_to_van_der_pol", "rank",
                                                    "delay_ticks", "population", "generations", "history", "thesis",
                                                    "wall_s")}
                        for name, row in oscillators["oscillators"].items()},
        "cpg_gait": oscillators["cpg_gait"],
        "cpg_entrained_walk": oscillators["entrained_walk"],
        "entrainment": oscillators["entrainment"],
        "refinement": oscillators["refinement"],
        "unsupervised": oscillators.get("unsupervised"),
        "oscillator_settings": part.flags(),
        "best_parameters": best_x,
        "out": str(out),
    }
    summary["wall_s"] = time.monotonic() - t0
    (out / "best_gait.json").write_text(json.dumps(best_x) + "\n")
    (out / "cpg_gait.json").write_text(json.dumps(oscillators["cpg_refined"].to_json()) + "\n")
    (out / "cpg_entrained.json").write_text(json.dumps(oscillators["cpg_entrained"].to_json()) + "\n")
    _figure(out / "fig_fitness.png", summary)
    osc_report.figures(out, TrajectoryGait.from_vector(best_x), oscillators["cpg_entrained"], summary)
    if not getattr(args, "no_video", False):
        _best_walk_media(out, TrajectoryGait.from_vector(best_x), seconds, "best_walk")
        _best_walk_media(out, oscillators["cpg_refined"], seconds, "cpg_walk")
    summary["wall_s"] = time.monotonic() - t0
    _report(out / "report.md", summary)
    with (out / "report.md").open("a") as f:
        f.write("\n".join(osc_report.report_lines(summary, out)) + "\n")
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    if getattr(args, "json", False):
        print(json.dumps(summary, allow_nan=False))
    else:
        t = summary["trajectory_gait"]
        print(f"NAO trajectory gait after {generations} generations of {population}: {t['speed_mps']:.3f} m/s "
              f"({'fell' if t['fell'] else 'did not fall'}, drift {t['lateral_drift_m']:+.2f} m over "
              f"{t['distance_m']:.2f} m; thesis 0.14 m/s); CPG gait {summary['cpg_gait']['speed_mps']:.3f} m/s "
              f"({'fell' if summary['cpg_gait']['fell'] else 'did not fall'}); report {out / 'report.md'} "
              f"({summary['wall_s']:.0f} s)")
    return 0


VIDEO_FPS = 20.0
"""Frames per second of sim time of the best walk's video."""


def _best_walk_media(out: Path, gait, seconds: float, stem: str) -> None:
    """A gait (the best trajectory gait, the CPG) walked again, recorded: ``<stem>.mp4`` (follow camera) and
    ``<stem>.png`` (side view, one pose per walking cycle over eight cycles from 5 s on)."""
    from amphibot.media.video import write_walk_media
    from nao.experiment import walk
    from nao.model import build_spec
    from nao.sim import CONTROL_PERIOD_S

    every = max(1, round(1.0 / (VIDEO_FPS * CONTROL_PERIOD_S)))
    frames: list[tuple[float, np.ndarray]] = []
    ticks = [0]

    def keep(sim) -> None:
        ticks[0] += 1
        if ticks[0] % every == 0:
            frames.append((ticks[0] * CONTROL_PERIOD_S, sim.data.qpos.copy()))

    walk(gait, seconds=seconds, on_tick=keep)
    start = min(5.0, seconds / 2)
    write_walk_media(out / f"{stem}.mp4", out / f"{stem}.png", build_spec().to_xml(),
                     np.array([t for t, _ in frames]), np.array([q for _, q in frames]),
                     [start + k * gait.period_s for k in range(9)])


def _figure(path: Path, s: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gens = s["generations"]
    n = [g["generation"] for g in gens]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(n, [g["best_fitness"] for g in gens], "o-", color="C0", label="best")
    ax.plot(n, [g["mean_fitness"] for g in gens], "s--", color="C1", ms=4, label="population mean")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness, eq. 4.1 (lower is better)")
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.set_title("NAO trajectory gait: fitness per generation (seed 001 fig. 4.9)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _report(path: Path, s: dict) -> None:
    t, st, ga = s["trajectory_gait"], s["start_gait"], s["ga"]
    drift = abs(t["lateral_drift_m"]) / t["distance_m"] if t["distance_m"] > 0 else float("inf")
    lines = [
        "# NAO trajectory-based gait (seed 001, sec. 4.2), `amphibot reproduce --robot nao`",
        "",
        f"GA: population {ga['population']} x {ga['generations']} generations ({ga['walks']} walks of "
        f"{t['seconds']:.0f} s), roulette selection, crossover {ga['crossover_probability']}, mutation "
        f"{ga['mutation_probability']} (creep, ±{ga['mutation_reach']:.0%} of the range); thesis: 1500 x 45. "
        "Fitness eq. 4.1, -4·t - d_f + Σ|d_s|, minimized.",
        "",
        "| gait | speed [m/s] | fell | distance [m] | lateral drift [m] | fitness |",
        "|---|---|---|---|---|---|",
        f"| start (hand-designed) | {st['speed_mps']:.3f} | {st['fell']} | {st['distance_m']:.2f} | "
        f"{st['lateral_drift_m']:+.2f} | {st['fitness']:.2f} |",
        f"| **GA best (this emulator)** | **{t['speed_mps']:.3f}** | {t['fell']} | {t['distance_m']:.2f} | "
        f"{t['lateral_drift_m']:+.2f} | {t['fitness']:.2f} |",
        "| thesis, SimTwo (table 4.5) | 0.04 | | | | |",
        "| thesis, Webots (table 4.5) | 0.13 | | | | |",
        "| thesis, trajectory-based (table 4.6) | 0.14 | | | | |",
        "| standard NAO walk (table 4.6) | 0.16 | | | | |",
        "",
        f"Lateral drift of the best gait: {drift:.1%} of its distance. Wall time {s['wall_s']:.0f} s.",
        "",
        "Best fitness per generation: " + ", ".join(f"{g['best_fitness']:.2f}" for g in s["generations"])
        + " (fig_fitness.png).",
        "",
        "![fitness per generation](fig_fitness.png)",
        "",
    ]
    if (path.parent / "best_walk.png").is_file():
        lines += ["The best gait's walk, one pose per cycle over eight cycles (side view), and its video "
                  "`best_walk.mp4`:", "",
                  "![best walk](best_walk.png)", ""]
    path.write_text("\n".join(lines))
