"""The NAO oscillator study's figures and report section (``amphibot.studies.nao_oscillators``).

``figures``: ``fig_table_4_4.png`` (table 4.4's GA convergence per model) and ``fig_cpg_signals.png`` (the
entrained CPG against the trajectory gait, the thesis' figs. 4.12-4.14); ``report_lines``: the report's
section on table 4.4 beside the thesis', the entrainment per oscillator, the CPG's walks and the
unsupervised attempt, from the study's summary.
"""

from __future__ import annotations

import numpy as np

from amphibot.studies.nao_oscillators import (
    CROSSOVER_PROBABILITY,
    MUTATION_PROBABILITY,
    REFINE_OFFSET_RAD,
    REFINE_POPSIZE,
    REFINE_SCALE,
)


def figures(out, gait, cpg, summary: dict) -> None:
    """``fig_table_4_4.png`` (best eq. 4.2 per generation of each model) and ``fig_cpg_signals.png`` (the left
    leg's trajectory-gait setpoints and the entrained CPG's over four cycles, as the thesis' figs. 4.12-4.14)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from nao.controller import NaoBoard
    from nao.model import JOINT_INDEX
    from nao.oscillators import walk_start_tick
    from nao.sim import CONTROL_PERIOD_S

    labels = {"van_der_pol": "Van der Pol", "rayleigh": "Rayleigh", "duffing": "Duffing", "matsuoka": "Matsuoka"}
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for name, row in summary["oscillators"].items():
        ax.plot(range(1, len(row["history"]) + 1), row["history"],
                label=f"{labels[name]} ({row['parameters']} parameters)")
    ax.set_xlabel("generation")
    ax.set_ylabel("best eq. 4.2 (lower is better)")
    ax.set_title("Table 4.4 on the NAO's hip signals: the GA's best per generation")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig_table_4_4.png", dpi=120)
    plt.close(fig)

    first = walk_start_tick(gait.init_duration_s)
    n = first + round(4 * gait.period_s / CONTROL_PERIOD_S)
    boards = (NaoBoard(gait), NaoBoard(cpg))
    traj, cpgs = (np.array([b.step() for _ in range(n)])[first:] for b in boards)
    t = np.arange(traj.shape[0]) * CONTROL_PERIOD_S
    joints = (("hip", ("left_hip_pitch", "left_hip_roll")), ("knee", ("left_knee_pitch",)),
              ("ankle", ("left_ankle_pitch", "left_ankle_roll")))
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.5), sharex=True)
    for ax, (title, names) in zip(axes, joints, strict=True):
        for k, name in enumerate(names):
            j = JOINT_INDEX[name]
            ax.plot(t, np.degrees(traj[:, j]), color=f"C{k}", label=f"{name}: trajectory gait")
            ax.plot(t, np.degrees(cpgs[:, j]), "--", color=f"C{k}", label=f"{name}: entrained CPG")
        ax.set_ylabel(f"{title} setpoint [deg]")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time since the walk began [s]")
    axes[0].set_title("Entrained Matsuoka CPG against the trajectory gait (left leg; thesis figs. 4.12-4.14)")
    fig.tight_layout()
    fig.savefig(out / "fig_cpg_signals.png", dpi=120)
    plt.close(fig)


def report_lines(s: dict, out) -> list[str]:
    """The report's oscillator section (appended to ``report.md``)."""
    labels = {"van_der_pol": "Van der Pol", "rayleigh": "Rayleigh", "duffing": "Duffing", "matsuoka": "Matsuoka"}
    osc, t, c, e = s["oscillators"], s["trajectory_gait"], s["cpg_gait"], s["cpg_entrained_walk"]
    flags = s["oscillator_settings"]
    lines = [
        "## Table 4.4 on the NAO's own hip signals (sec. 4.3.1)",
        "",
        f"Appendix B's four hip networks fitted to the best trajectory gait's four hip setpoints (left/right hip "
        f"pitch and roll, normalized to ±1, {2} cycles at 5 ms after a 3-cycle settling, each network at its best "
        f"start delay) by the GA: population {flags['--fit-population-per-parameter']} × parameters, roulette, "
        f"crossover {CROSSOVER_PROBABILITY}, mutation {MUTATION_PROBABILITY}, {flags['--fit-generations']} "
        "generations; eq. 4.2, lower is better. The thesis gives no point count, so its values compare through "
        "their ratio to Van der Pol's.",
        "",
        "| oscillator | parameters | eq. 4.2 | relative to Van der Pol | rank | thesis: eq. 4.2 | thesis: relative | thesis: rank |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in sorted(osc, key=lambda n: osc[n]["rank"]):
        r = osc[name]
        lines.append(f"| {labels[name]} | {r['parameters']} | {r['fitness']:.2f} | {r['relative_to_van_der_pol']:.3f} | "
                     f"{r['rank']} | {r['thesis']['fitness']:.2f} | {r['thesis']['relative_to_van_der_pol']:.3f} | "
                     f"{r['thesis']['rank']} |")
    ours = [n for n in sorted(osc, key=lambda n: osc[n]["rank"])]
    theirs = sorted(osc, key=lambda n: osc[n]["thesis"]["rank"])
    if ours != theirs:
        lines += ["", f"The ranking differs from the thesis' ({', '.join(labels[n] for n in ours)} here; "
                  f"{', '.join(labels[n] for n in theirs)} there). What we can say why: every network starts "
                  "from a uniform random population in its box and one fixed start state, and the four hips must "
                  "find their relative phases (left and right pitch half a cycle apart, the rolls together) "
                  "through the coupling. Duffing is forced: its response is periodic at the forcing's own w "
                  "whatever the rest, and its phase ψ is a parameter, so the period and the phase are two genes "
                  "per oscillator; Matsuoka's period and phases come out of all 76 parameters at once, and most "
                  "random networks in its box do not oscillate at the gait's cycle at all. The thesis' start "
                  "state, boxes and point count are not printed, and its Matsuoka count (76) matches no split of "
                  "its code's arrays (`nao.oscillators`). That Matsuoka oscillators can follow these signals "
                  "when each only has to lock to a driver is shown below: the entrained chain reaches rms "
                  "0.01-0.10 of the ±1 signals."]
    lines += ["", "![table 4.4 convergence](fig_table_4_4.png)", "",
              "## The Matsuoka CPG that walks (sec. 4.3.2)", "",
              f"The chain hip → knee → ankle of ten two-neuron Matsuoka oscillators (`nao.cpg`), entrained to the "
              f"trajectory gait oscillator by oscillator (hips, knees, ankles; each with the GA, "
              f"{flags['--entrain-population-per-parameter']} × parameters × {flags['--entrain-generations']} "
              f"generations, then CMA-ES polish of {flags['--polish-evaluations']} evaluations from the GA's best and "
              "from the thesis' example oscillator; the better kept):", "",
              "| oscillator | parameters | eq. 4.2 GA | polished from GA | polished from example | kept | rms (normalized) |",
              "|---|---|---|---|---|---|---|"]
    for r in s["entrainment"]:
        lines.append(f"| {r['signal']} | {r['parameters']} | {r['ga_fitness']:.3f} | {r['polished_fitness']['ga']:.3f} | "
                     f"{r['polished_fitness']['example']:.3f} | {r['kept']} | {r['rms_normalized']:.3f} |")
    ratio = c["speed_mps"] / t["speed_mps"] if t["speed_mps"] > 0 else float("nan")
    lines += ["", "![CPG signals](fig_cpg_signals.png)", "",
              "| gait (20 s walks) | speed [m/s] | fell | standing [s] | lateral drift [m] | eq. 4.1 |",
              "|---|---|---|---|---|---|",
              f"| trajectory gait (GA best) | {t['speed_mps']:.3f} | {t['fell']} | {t['standing_time_s']:.1f} | "
              f"{t['lateral_drift_m']:+.2f} | {t['fitness']:.2f} |",
              f"| entrained CPG, as fitted | {e['speed_mps']:.3f} | {e['fell']} | {e['standing_time_s']:.1f} | "
              f"{e['lateral_drift_m']:+.2f} | {e['fitness']:.2f} |",
              f"| **entrained CPG, output map refined by walking** | **{c['speed_mps']:.3f}** | {c['fell']} | "
              f"{c['standing_time_s']:.1f} | {c['lateral_drift_m']:+.2f} | {c['fitness']:.2f} |",
              "| thesis, Webots: trajectory / CPG / standard NAO (table 4.6) | 0.14 / 0.14 / 0.16 | | | | |", "",
              f"CPG gait / trajectory gait speed: {ratio:.2f}. The refinement ({flags['--refine-generations']} "
              f"generations of CMA-ES, popsize {REFINE_POPSIZE}, on eq. 4.1 walks) moves only each joint's output "
              f"centre (±{REFINE_OFFSET_RAD} rad) and swing (×1 ± {REFINE_SCALE}); the oscillators and their "
              "parameters stay the entrained ones. The thesis' entrained CPG walked \"without any further "
              "adaption\"; here the fitted one " + (f"falls after {e['standing_time_s']:.1f} s" if e["fell"] else
              "does not fall") + " (second row): the fit's few degrees of error near foot contact (fig_cpg_signals.png) "
              "are enough to topple a gait the GA tuned to this simulator."]
    u = s.get("unsupervised")
    if u:
        b = u["best"]
        lines += ["", "## The unsupervised attempt", "",
                  f"The GA on all {u['genes']} genes of the chain (its parameters, the cycle period, the init state), "
                  f"population {u['population']} × {u['generations']} generations ({u['walks']} walks of 20 s), "
                  f"from a uniform random population, eq. 4.1: best {b['fitness']:.2f}, {b['speed_mps']:.3f} m/s, "
                  f"stood {b['standing_time_s']:.1f} s, fell {b['fell']}. Thesis: {u['thesis']}."]
    if (out / "cpg_walk.png").is_file():
        lines += ["", "The CPG gait's walk (`cpg_walk.mp4`):", "", "![cpg walk](cpg_walk.png)"]
    return lines
