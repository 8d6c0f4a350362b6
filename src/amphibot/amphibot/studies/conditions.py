"""The ten experimental conditions of seed 000 (sec. VII) and what the seed reports for each.

Each condition is a world, a CPG frequency and an evaluation protocol:

- ``sim_flat_*``, ``sim_up_*``, ``sim_down_*``: the seed's simulated crawling on flat
  ground and on +/-15 degree slopes (sec. VII-C, D): the ``simulation`` protocol, every
  evaluation from the initial pose, settle 10 s, measure 20 s, signed speed along the
  world's forward axis, never voided;
- ``crawl_*``: the real-robot crawl on linoleum (sec. VII-A): the ``online`` protocol,
  no reset, a 10 s window, voided when the robot leaves the surface or the camera's view;
- ``swim_*``: the real-robot aquarium runs (sec. VII-B): the ``swim`` protocol.

each at 0.4 and 1.0 Hz. The seed's numbers are in ``seed_results.yaml`` beside this
module (one data file, with section and figure references and the uncertain readings).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import yaml

FREQUENCIES_HZ: tuple[float, ...] = (0.4, 1.0)
"""The seed's two CPG frequencies [Hz]."""

SEED_RESULTS_PATH = Path(__file__).with_name("seed_results.yaml")


@dataclass(frozen=True)
class Condition:
    """One experimental condition: ``world`` (lab_core.worlds), ``frequency_hz`` [Hz], ``protocol``.

    ``medium`` groups the two frequencies of one experiment (``sim_flat``, ``crawl``, ...);
    ``description`` is one line for humans; ``seed_figure`` is the seed's figure number.
    """

    medium: str
    world: str
    frequency_hz: float
    protocol: str
    description: str
    seed_figure: int

    @property
    def name(self) -> str:
        """Registry name, e.g. ``sim_up_0.4``."""
        return f"{self.medium}_{self.frequency_hz:.1f}"

    @property
    def preset(self) -> str:
        """The robot preset it runs on (sim_bridge.presets): the seed's simulator (``sim``) for the seed's
        simulated conditions, the fit to its robot (``real``, ``amphibot calibrate``) for the real-robot ones."""
        return "sim" if self.protocol == "simulation" else "real"

    def seed(self) -> dict[str, Any]:
        """What the seed reports for this condition (see ``seed_results.yaml``)."""
        return seed_results()["conditions"][self.name]


_MEDIA: tuple[tuple[str, str, str, str, int], ...] = (
    ("sim_flat", "flat", "simulation", "simulated crawl on flat ground (mu_perp = 1, mu_par = 0.05)", 11),
    ("sim_up", "slope_up", "simulation", "simulated crawl up a +15 deg slope", 13),
    ("sim_down", "slope_down", "simulation", "simulated crawl down a -15 deg slope", 14),
    ("crawl", "flat", "online", "real-robot crawl on linoleum, online, 10 s window", 8),
    ("swim", "water", "swim", "real-robot swim in the 2.5 x 0.8 m aquarium", 10),
)

CONDITIONS: dict[str, Condition] = {
    c.name: c
    for c in (
        Condition(medium, world, f, protocol, text, figure)
        for medium, world, protocol, text, figure in _MEDIA
        for f in FREQUENCIES_HZ
    )
}
"""The ten conditions by name."""

MEDIA: tuple[str, ...] = tuple(m[0] for m in _MEDIA)
"""The five experiments, each run at both frequencies."""


def get_conditions(names: str | None) -> list[Condition]:
    """Conditions from a comma-separated list of names (None or empty: all ten, in registry order).

    Raises ``ValueError`` naming an unknown condition and the allowed names.
    """
    if not names:
        return list(CONDITIONS.values())
    out = []
    for name in (n.strip() for n in names.split(",") if n.strip()):
        if name not in CONDITIONS:
            raise ValueError(f"--conditions: unknown condition {name!r}; allowed: {', '.join(CONDITIONS)}")
        out.append(CONDITIONS[name])
    return out


@cache
def seed_results() -> dict[str, Any]:
    """The seed's reported numbers (``seed_results.yaml``), parsed once."""
    with open(SEED_RESULTS_PATH, encoding="utf-8") as fh:
        return yaml.safe_load(fh)
