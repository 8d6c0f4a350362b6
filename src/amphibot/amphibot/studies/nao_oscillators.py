"""Seed 001's oscillator study on the NAO's own signals: table 4.4 and the entrained Matsuoka CPG.

Table 4.4 (sec. 4.3.1): Van der Pol, Rayleigh, Duffing and Matsuoka hip networks (appendix B,
``nao.oscillators``: 28, 28, 44 and 76 parameters) are fitted to the trajectory gait's four
hip signals by "a genetic algorithm ... with populations of 15 times the number of search
parameters, roulette selection, crossover ratio of 0.65 and a mutation probability of 0.05 ...
for 50 generations", minimizing eq. 4.2. The GA here is the trajectory study's
(``amphibot.studies.nao_walk.breed``: elitism, roulette on the shifted negated fitness, BLX-0.5
crossover, creep mutation of ±10 % of a gene's range) with these settings, started from a
uniform random population in each model's box (the fits are cheap: a generation is one numpy
integration of the whole population).

The CPG (sec. 4.3.2, ``nao.cpg``): the chain hip → knee → ankle of ten Matsuoka oscillators,
entrained step-wise, one oscillator after the other in ``nao.cpg.CHAIN_SIGNALS`` order (each
driven only by earlier ones, which stay fixed), each fitted to its joint's signal by the GA
(``ENTRAIN_*`` settings) and then polished by CMA-ES (``cma``, ``ENTRAIN_POLISH_EVALUATIONS``
evaluations, step 0.1 of the box) from the GA's best and from the thesis' example oscillator;
the better is kept. The thesis' supervised entrainment names no optimizer beyond the GA, and
a GA leaves the fit well short of what a local search finds from its best (both are
reported). The entrained CPG walks on the board (``nao.controller.NaoBoard``) for the same
20 s as the trajectory gait; ``refine`` then tunes its output map by walking (eq. 4.1).

The thesis' unsupervised attempt (a GA on all the CPG's parameters with eq. 4.1, population
2500, 50 generations, "several days"): run with a budget that fits (``UNSUPERVISED_*``), from
a uniform random population in the chain's box, each individual walked 20 s.

Everything is deterministic for a seed (``numpy.random.default_rng``; ``cma`` seeded).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections.abc import Callable

import numpy as np

CROSSOVER_PROBABILITY = 0.65
MUTATION_PROBABILITY = 0.05
POPULATION_PER_PARAMETER = 15
GENERATIONS = 50
POLISH_POPSIZE = 40
POLISH_SIGMA = 0.1
UNSUPERVISED_POPULATION = 20
UNSUPERVISED_GENERATIONS = 4
ENTRAIN_GENERATIONS = 30
ENTRAIN_POPULATION_PER_PARAMETER = 10
ENTRAIN_POLISH_EVALUATIONS = 2000


@dataclasses.dataclass(frozen=True)
class GaResult:
    best: np.ndarray
    fitness: float
    history: list[float]
    evaluations: int


def ga_minimize(fitness: Callable[[np.ndarray], np.ndarray], low: np.ndarray, high: np.ndarray, population: int,
                generations: int, rng: np.random.Generator, label: str = "") -> GaResult:
    """The study's GA (table 4.4's settings) on a batch fitness over the box [low, high]; lower is better."""
    from amphibot.studies.nao_walk import breed

    span = high - low
    genes = rng.random((population, low.size))
    history: list[float] = []
    best_x, best_f = None, math.inf
    for g in range(generations):
        values = np.asarray(fitness(low + genes * span), dtype=float)
        finite = np.isfinite(values)
        worst = values[finite].max() if finite.any() else 1.0
        scored = np.where(finite, values, worst * 2.0 + 1.0)
        k = int(np.argmin(scored))
        if scored[k] < best_f:
            best_f, best_x = float(scored[k]), low + genes[k] * span
        history.append(best_f)
        if label and (g % 10 == 9 or g == generations - 1):
            print(f"  {label}: generation {g + 1}/{generations}, best eq. 4.2 {best_f:.3f}", file=sys.stderr, flush=True)
        if g < generations - 1:
            genes = breed(genes, scored, rng, crossover=CROSSOVER_PROBABILITY)
    assert best_x is not None
    return GaResult(best_x, best_f, history, population * generations)


def cma_polish(fitness: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, low: np.ndarray, high: np.ndarray,
               evaluations: int, seed: int) -> tuple[np.ndarray, float]:
    """CMA-ES in the unit box from ``x0``; returns the best point and value (never worse than ``x0``'s)."""
    import cma

    span = high - low
    f0 = float(fitness(x0[None])[0])
    es = cma.CMAEvolutionStrategy(list((x0 - low) / span), POLISH_SIGMA,
                                  {"bounds": [0, 1], "popsize": POLISH_POPSIZE, "seed": seed + 1, "verbose": -9})
    best_x, best_f = x0, f0
    for _ in range(max(1, evaluations // POLISH_POPSIZE)):
        u = np.clip(np.array(es.ask()), 0.0, 1.0)
        values = np.asarray(fitness(low + u * span), dtype=float)
        values = np.where(np.isfinite(values), values, 1e6)
        es.tell(list(u), list(values))
        k = int(np.argmin(values))
        if values[k] < best_f:
            best_x, best_f = low + u[k] * span, float(values[k])
    return best_x, best_f


def table_4_4(refs, seed: int, generations: int = GENERATIONS, population_per_parameter: int = POPULATION_PER_PARAMETER
              ) -> dict:
    """Table 4.4 on ``refs`` (the hip references): per model its parameters, best eq. 4.2, the start delay and
    the best vector, and each model's fitness relative to Van der Pol's beside the thesis'."""
    from nao.oscillators import MODELS, THESIS_TABLE_4_4, hip_fitness

    out = {}
    for k, (name, model) in enumerate(MODELS.items()):
        t0 = time.monotonic()
        low, high = model.bounds()
        rng = np.random.default_rng([seed, k])
        res = ga_minimize(lambda x, m=model: hip_fitness(m, x, refs)[0], low, high,
                          population_per_parameter * model.n_parameters, generations, rng, label=name)
        _, delay = hip_fitness(model, res.best[None], refs)
        out[name] = {"parameters": model.n_parameters, "fitness": res.fitness, "delay_ticks": int(delay[0]),
                     "history": res.history, "evaluations": res.evaluations, "best": res.best.tolist(),
                     "population": population_per_parameter * model.n_parameters, "generations": generations,
                     "wall_s": time.monotonic() - t0}
    vdp = out["van_der_pol"]["fitness"]
    thesis_vdp = THESIS_TABLE_4_4["van_der_pol"]["fitness"]
    for name, row in out.items():
        row["relative_to_van_der_pol"] = row["fitness"] / vdp
        row["thesis"] = dict(THESIS_TABLE_4_4[name], relative_to_van_der_pol=THESIS_TABLE_4_4[name]["fitness"] / thesis_vdp)
    ranked = sorted(out, key=lambda n: out[n]["fitness"])
    for rank, name in enumerate(ranked, 1):
        out[name]["rank"] = rank
        out[name]["thesis"]["rank"] = sorted(THESIS_TABLE_4_4, key=lambda n: THESIS_TABLE_4_4[n]["fitness"]).index(name) + 1
    return out


def entrain(gait, seed: int, generations: int = ENTRAIN_GENERATIONS,
            population_per_parameter: int = ENTRAIN_POPULATION_PER_PARAMETER, polish: int = ENTRAIN_POLISH_EVALUATIONS):
    """The step-wise entrainment of the chain CPG to ``gait`` (a ``TrajectoryGait``): oscillator after
    oscillator in ``CHAIN_SIGNALS`` order (hips, knees, ankles), each fitted to its joint's signal with the
    earlier ones fixed. Returns (``nao.cpg.CpgGait``, one report row per oscillator)."""
    from nao.cpg import CHAIN_SIGNALS, STAGE_NAMES, STAGES, CpgGait, extend, network, oscillator_indices
    from nao.oscillators import aligned_eq_4_2, eq_4_2, matsuoka_example, references, simulate

    refs = references(gait, CHAIN_SIGNALS)
    target = refs.normalized
    n_points = target.shape[1]
    n_ticks = refs.settle_ticks + refs.cycle_ticks - 1 + n_points  # the pacemaker's; the others' end at the delay
    rows: list[dict] = []
    fitted = np.zeros(0)
    delay = 0
    for osc, signal in enumerate(CHAIN_SIGNALS):
        t0 = time.monotonic()
        net = network(osc + 1)
        idx = oscillator_indices(osc)
        low_all, high_all = net.bounds()
        low, high = low_all[idx], high_all[idx]

        def fit(genes: np.ndarray, osc=osc, net=net, prev=fitted, delay=delay) -> np.ndarray:
            ticks = n_ticks if osc == 0 else refs.settle_ticks + delay + n_points
            out, _ = simulate(net, extend(prev, osc, genes), ticks, refs.tick_tau)
            out = out[:, refs.settle_ticks:, osc:osc + 1]
            if osc == 0:  # the pacemaker: its start delay is free (nao.oscillators.hip_fitness)
                return aligned_eq_4_2(out, target[osc:osc + 1], refs.cycle_ticks)[0]
            return eq_4_2(out[:, delay:delay + n_points], target[osc:osc + 1])

        stage = next(k for k, group in enumerate(STAGES) if osc in group)
        row: dict = {"oscillator": osc, "signal": signal, "stage": STAGE_NAMES[stage], "parameters": int(idx.size)}
        res = ga_minimize(fit, low, high, population_per_parameter * idx.size, generations,
                          np.random.default_rng([seed, 10 + osc]))
        row["ga_fitness"] = res.fitness
        row["ga"] = f"{population_per_parameter * idx.size} x {generations}"
        starts = {"ga": res.best, "example": matsuoka_example(net)[idx]}
        polished = {name: (cma_polish(fit, x0, low, high, polish, seed + 2 * osc + k) if polish > 0
                           else (x0, float(fit(x0[None])[0])))
                    for k, (name, x0) in enumerate(starts.items())}
        row["polished_fitness"] = {name: f for name, (_, f) in polished.items()}
        row["kept"] = min(polished, key=lambda n: polished[n][1])
        x, f = polished[row["kept"]]
        row["fitness"] = f
        row["rms_normalized"] = f / math.sqrt(n_points)
        full = extend(fitted, osc, x[None])
        if osc == 0:
            out, _ = simulate(net, full, n_ticks, refs.tick_tau)
            delay = int(aligned_eq_4_2(out[:, refs.settle_ticks:], target[:1], refs.cycle_ticks)[1][0])
        fitted = full[0]
        row["wall_s"] = time.monotonic() - t0
        rows.append(row)
        print(f"  cpg {signal}: eq. 4.2 {res.fitness:.3f} (GA), polished from the GA's best {polished['ga'][1]:.3f}, "
              f"from the example {polished['example'][1]:.3f} (rms {row['rms_normalized']:.3f})",
              file=sys.stderr, flush=True)
    cpg = CpgGait(tuple(float(v) for v in fitted), tuple(float(v) for v in refs.mid_rad),
                  tuple(float(v) for v in refs.half_rad), float(gait.period_s), float(gait.init_duration_s),
                  tuple(float(v) for v in gait.start_pose_rad), refs.settle_ticks, delay)
    return cpg, rows


# --- the thesis' unsupervised attempt: a GA on every parameter of the chain, eq. 4.1 ---------------------------

def unsupervised_box() -> tuple[np.ndarray, np.ndarray]:
    """The genes of the unsupervised search: the chain's parameters (``nao.cpg.network().bounds()``), the cycle
    period [s], the init duration [s] and the five start angles [rad] (the trajectory gait's boxes)."""
    from nao.cpg import network
    from nao.gait import INIT_BOUNDS_S, PERIOD_BOUNDS_S, POINT_BOUNDS_RAD
    from nao.model import LEG_JOINTS

    low, high = network().bounds()
    low = np.concatenate([low, [PERIOD_BOUNDS_S[0], INIT_BOUNDS_S[0]], [POINT_BOUNDS_RAD[j][0] for j in LEG_JOINTS]])
    high = np.concatenate([high, [PERIOD_BOUNDS_S[1], INIT_BOUNDS_S[1]], [POINT_BOUNDS_RAD[j][1] for j in LEG_JOINTS]])
    return low, high


def unsupervised_gait(x: np.ndarray):
    """The ``CpgGait`` of one unsupervised individual: no reference is used, each joint's output is mapped onto the
    trajectory gait's box for that joint (mid and half of ``nao.gait.POINT_BOUNDS_RAD``), no settling, no delay."""
    from nao.cpg import CHAIN_SIGNALS, CpgGait, network
    from nao.gait import POINT_BOUNDS_RAD

    n = network().n_parameters
    boxes = [POINT_BOUNDS_RAD[name.split("_", 1)[1]] for name in CHAIN_SIGNALS]
    mid = tuple((lo + hi) / 2.0 for lo, hi in boxes)
    half = tuple((hi - lo) / 2.0 for lo, hi in boxes)
    return CpgGait(tuple(float(v) for v in x[:n]), mid, half, float(x[n]), float(x[n + 1]),
                   tuple(float(v) for v in x[n + 2:]), 0, 0)


def walk_cpg(args: tuple[dict, float]) -> dict:
    """One CPG gait (its ``to_json``) walked for ``seconds``, with eq. 4.1 (a process pool's task)."""
    from nao.cpg import CpgGait
    from nao.experiment import fitness, walk

    data, seconds = args
    t0 = time.monotonic()
    r = walk(CpgGait.from_json(data), seconds=seconds)
    return {"fitness": fitness(r), "speed_mps": r.speed_mps, "distance_m": r.distance_m,
            "lateral_drift_m": r.lateral_drift_m, "fell": r.fell, "standing_time_s": r.standing_time_s,
            "seconds": r.seconds, "wall_s": time.monotonic() - t0}


# --- refinement of the entrained CPG's output map by walking ------------------------------------------------------

REFINE_OFFSET_RAD = 0.05
"""The refinement moves each joint's output centre by up to ± this [rad]."""
REFINE_SCALE = 0.2
"""... and scales its swing by 1 ± this [1]."""
REFINE_POPSIZE = 10
REFINE_GENERATIONS = 20


def refined_gait(cpg, u: np.ndarray):
    """``cpg`` with its output map moved by the unit genes ``u`` (20: per joint an offset, then a swing scale;
    0.5 leaves it as it is). The oscillators, their parameters and their timing stay the entrained ones."""
    n = len(cpg.mid_rad)
    u = np.asarray(u, dtype=float)
    mid = np.asarray(cpg.mid_rad) + (2.0 * u[:n] - 1.0) * REFINE_OFFSET_RAD
    half = np.asarray(cpg.half_rad) * (1.0 + (2.0 * u[n:] - 1.0) * REFINE_SCALE)
    return dataclasses.replace(cpg, mid_rad=tuple(float(v) for v in mid), half_rad=tuple(float(v) for v in half))


def refine(cpg, seed: int, seconds: float, pool, generations: int = REFINE_GENERATIONS,
           popsize: int = REFINE_POPSIZE, log: Callable[[int, list[dict]], None] | None = None,
           replay: Callable[[int], list[dict] | None] | None = None):
    """CMA-ES (``cma``, from the unchanged map, step 0.15 of the box) on eq. 4.1 walks of ``seconds`` over the
    CPG's output map (``refined_gait``): per joint its centre and swing. Returns (best gait, its walk, history).

    ``log(g, results)`` records generation g's walks, ``replay(g)`` returns them from a log (resume)."""
    import cma

    n = 2 * len(cpg.mid_rad)
    es = cma.CMAEvolutionStrategy([0.5] * n, 0.15, {"bounds": [0, 1], "popsize": popsize, "seed": seed + 101,
                                                     "verbose": -9})
    best = (0.5 * np.ones(n), None)
    history = []
    for g in range(generations):
        u = np.clip(np.array(es.ask()), 0.0, 1.0)
        if g == 0:
            u[0] = 0.5  # the entrained map itself is walked first
        results = replay(g) if replay is not None else None
        if results is None:
            results = list(pool.map(walk_cpg, [(refined_gait(cpg, x).to_json(), seconds) for x in u]))
            if log is not None:
                log(g, results)
        values = [r["fitness"] for r in results]
        es.tell(list(u), values)
        k = int(np.argmin(values))
        if best[1] is None or values[k] < best[1]["fitness"]:
            best = (u[k], results[k])
        history.append({"generation": g + 1, "best_fitness": best[1]["fitness"],
                        "fell": sum(r["fell"] for r in results), "best": best[1]})
        print(f"  cpg refinement {g + 1}/{generations}: best eq. 4.1 {best[1]['fitness']:.2f} "
              f"({best[1]['speed_mps']:.3f} m/s, fell {best[1]['fell']})", file=sys.stderr, flush=True)
    return refined_gait(cpg, best[0]), best[1], history


# --- the study's part: table 4.4, the entrained CPG, its refinement, the unsupervised attempt ----------------------

KEEP = ("speed_mps", "fell", "seconds", "lateral_drift_m", "distance_m", "standing_time_s", "fitness")


NAO_OSCILLATOR_FLAGS: tuple[tuple[str, int, str], ...] = (
    ("--fit-generations", 1, "table 4.4's GA generations (default 50, the thesis')"),
    ("--fit-population-per-parameter", 2, "table 4.4's population per parameter (default 15, the thesis')"),
    ("--entrain-generations", 1, "the CPG's entrainment: GA generations per oscillator (default 30)"),
    ("--entrain-population-per-parameter", 2, "the entrainment's population per parameter (default 10)"),
    ("--polish-evaluations", 0, "the entrainment's CMA-ES polish per start and oscillator (default 2000; 0: none)"),
    ("--refine-generations", 0, "CMA-ES generations of 10 walks refining the CPG's output map (default 20; 0: none)"),
    ("--unsupervised-population", 2, "the unsupervised CPG GA's population (default 20)"),
    ("--unsupervised-generations", 0, "the unsupervised CPG GA's generations (default 4; 0: skip it)"),
)
"""The oscillator part's flags (:class:`Settings`): flag, least value, help."""


def add_nao_arguments(p) -> None:
    """The oscillator part's flags on a parser (``amphibot reproduce``, ``amphibot oscillators``)."""
    from amphibot.argtypes import bounded

    for flag, low, text in NAO_OSCILLATOR_FLAGS:
        p.add_argument(flag, type=bounded(flag, low, 100_000, integer=True), default=None, help="--robot nao: " + text)


@dataclasses.dataclass(frozen=True)
class Settings:
    """The oscillator part's budget (defaults: table 4.4 with the thesis' GA settings; see the module docstring)."""

    fit_generations: int = GENERATIONS
    fit_population_per_parameter: int = POPULATION_PER_PARAMETER
    entrain_generations: int = ENTRAIN_GENERATIONS
    entrain_population_per_parameter: int = ENTRAIN_POPULATION_PER_PARAMETER
    polish_evaluations: int = ENTRAIN_POLISH_EVALUATIONS
    refine_generations: int = REFINE_GENERATIONS
    unsupervised_population: int = UNSUPERVISED_POPULATION
    unsupervised_generations: int = UNSUPERVISED_GENERATIONS

    @classmethod
    def from_args(cls, args) -> Settings:
        values = {f.name: getattr(args, f.name, None) for f in dataclasses.fields(cls)}
        return cls(**{k: int(v) for k, v in values.items() if v is not None})

    def flags(self) -> dict:
        return {"--" + f.name.replace("_", "-"): getattr(self, f.name) for f in dataclasses.fields(self)}


def unit_keys(s: Settings) -> list[str]:
    """The study units of this part, in order (``amphibot.studies.study_folder``)."""
    return (["oscillators/table_4_4", "oscillators/entrain"]
            + [f"oscillators/refine/{g}" for g in range(s.refine_generations)]
            + [f"oscillators/unsupervised/{g}" for g in range(s.unsupervised_generations)])


def run_part(study, gait, s: Settings, seed: int, seconds: float, pool) -> dict:
    """Table 4.4 on ``gait``'s hip signals, the entrained CPG and its walks, the unsupervised attempt; each unit
    logged in ``study`` as it ends and replayed from it on a rerun. Returns the summary's entries."""
    from nao.cpg import CpgGait
    from nao.oscillators import references

    out: dict = {}
    key = "oscillators/table_4_4"
    if key not in study.done:
        table = table_4_4(references(gait), seed, s.fit_generations, s.fit_population_per_parameter)
        study.record({"unit": key, "table": table})
    out["oscillators"] = study.done[key]["table"]
    key = "oscillators/entrain"
    if key not in study.done:
        cpg, rows = entrain(gait, seed, s.entrain_generations, s.entrain_population_per_parameter,
                            s.polish_evaluations)
        entrained = walk_cpg((cpg.to_json(), seconds))
        study.record({"unit": key, "cpg": cpg.to_json(), "rows": rows, "walk": entrained})
    logged = study.done[key]
    cpg = CpgGait.from_json(logged["cpg"])
    out["entrainment"] = logged["rows"]
    out["entrained_walk"] = {k: logged["walk"][k] for k in KEEP}
    out["cpg_entrained"] = cpg

    def log(prefix: str):
        return lambda g, results: study.record({"unit": f"oscillators/{prefix}/{g}", "results": results})

    def replay(prefix: str):
        return lambda g: (study.done.get(f"oscillators/{prefix}/{g}") or {}).get("results")

    if s.refine_generations > 0:
        refined, walked, history = refine(cpg, seed, seconds, pool, s.refine_generations, log=log("refine"),
                                          replay=replay("refine"))
        out["cpg_gait"] = {k: walked[k] for k in KEEP}
        out["refinement"] = [{k: h[k] for k in ("generation", "best_fitness", "fell")} for h in history]
        out["cpg_refined"] = refined
    else:
        out["cpg_gait"] = dict(out["entrained_walk"])
        out["refinement"] = []
        out["cpg_refined"] = cpg
    out["cpg_gait"]["refined"] = s.refine_generations > 0
    if s.unsupervised_generations > 0:
        out["unsupervised"] = unsupervised(seed, seconds, pool, s, log("unsupervised"), replay("unsupervised"))
    return out


def unsupervised(seed: int, seconds: float, pool, s: Settings, log, replay) -> dict:
    """The thesis' unsupervised attempt: the trajectory study's GA (``nao_walk.breed``, crossover 0.7) on every
    gene of ``unsupervised_box`` from a uniform random population, eq. 4.1 over walks of ``seconds``."""
    from amphibot.studies.nao_walk import CROSSOVER_PROBABILITY as WALK_CROSSOVER
    from amphibot.studies.nao_walk import breed

    low, high = unsupervised_box()
    rng = np.random.default_rng([seed, 999])
    genes = rng.random((s.unsupervised_population, low.size))
    best: dict | None = None
    history = []
    for g in range(s.unsupervised_generations):
        results = replay(g)
        if results is None:
            tasks = [(unsupervised_gait(low + u * (high - low)).to_json(), seconds) for u in genes]
            results = list(pool.map(walk_cpg, tasks))
            log(g, results)
        values = np.array([r["fitness"] for r in results])
        k = int(np.argmin(values))
        if best is None or values[k] < best["fitness"]:
            best = results[k]
        history.append({"generation": g + 1, "best_fitness": best["fitness"], "fell": sum(r["fell"] for r in results)})
        print(f"  unsupervised CPG GA {g + 1}/{s.unsupervised_generations}: best eq. 4.1 {best['fitness']:.2f} "
              f"({best['speed_mps']:.3f} m/s, stood {best['standing_time_s']:.1f} s)", file=sys.stderr, flush=True)
        if g < s.unsupervised_generations - 1:
            genes = breed(genes, values, rng, crossover=WALK_CROSSOVER)
    assert best is not None
    return {"genes": int(low.size), "population": s.unsupervised_population,
            "generations": s.unsupervised_generations,
            "walks": s.unsupervised_population * s.unsupervised_generations,
            "best": {k: best[k] for k in KEEP}, "history": history,
            "thesis": "650 parameters, population 2500, 50 generations: converged to a motion that is not a walk"}


def run_nao_oscillators(args) -> int:
    """`amphibot oscillators --robot nao [--gait FILE]`: this part alone on a given trajectory gait (default the
    hand-designed one; ``best_gait.json`` of `amphibot reproduce --robot nao` for the study's), into ``--out``."""
    import json
    from pathlib import Path

    from amphibot.studies.nao_oscillators_report import figures, report_lines
    from amphibot.studies.nao_walk import WALK_SECONDS, _walk
    from amphibot.studies.study_folder import open_study
    from amphibot.studies.workers import Workers
    from nao.gait import TrajectoryGait, load_gait, sinusoid_gait

    gait = load_gait(args.gait) if getattr(args, "gait", None) else sinusoid_gait()
    if not isinstance(gait, TrajectoryGait):
        raise ValueError(f"--gait {args.gait}: the oscillators are fitted to a trajectory gait, not a {type(gait).__name__}")
    s = Settings.from_args(args)
    seed = int(getattr(args, "seed", 0) or 0)
    seconds = float(getattr(args, "seconds", None) or WALK_SECONDS)
    out = Path(getattr(args, "out", None) or time.strftime("runs/oscillators-nao-%Y%m%d-%H%M%S"))
    settings = {"--robot": "nao", "--gait": gait.to_vector().tolist(), "--seed": seed, "--seconds": seconds,
                **s.flags()}
    t0 = time.monotonic()
    with Workers(2, None) as pool, open_study(out, "oscillators", settings, unit_keys(s)) as study:
        part = run_part(study, gait, s, seed, seconds, pool)
    trajectory = _walk((gait.to_vector().tolist(), seconds, seed))
    summary = {"robot": "nao", "seed_paper": "001", "seed": seed, "trajectory_gait": {k: trajectory[k] for k in KEEP},
               "oscillators": {name: {k: v for k, v in row.items() if k != "best"}
                               for name, row in part["oscillators"].items()},
               "cpg_gait": part["cpg_gait"], "cpg_entrained_walk": part["entrained_walk"],
               "entrainment": part["entrainment"], "refinement": part["refinement"],
               "unsupervised": part.get("unsupervised"), "oscillator_settings": s.flags()}
    (out / "cpg_gait.json").write_text(json.dumps(part["cpg_refined"].to_json()) + "\n")
    (out / "cpg_entrained.json").write_text(json.dumps(part["cpg_entrained"].to_json()) + "\n")
    figures(out, gait, part["cpg_entrained"], summary)
    summary["wall_s"] = time.monotonic() - t0
    (out / "report.md").write_text("\n".join(["# NAO oscillators (seed 001, sec. 4.3), `amphibot oscillators --robot nao`",
                                              ""] + report_lines(summary, out)) + "\n")
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    if getattr(args, "json", False):
        print(json.dumps(summary, allow_nan=False))
    else:
        c = summary["cpg_gait"]
        print(f"NAO CPG gait {c['speed_mps']:.3f} m/s ({'fell' if c['fell'] else 'did not fall'}) against the trajectory "
              f"gait's {summary['trajectory_gait']['speed_mps']:.3f}; report {out / 'report.md'}")
    return 0
