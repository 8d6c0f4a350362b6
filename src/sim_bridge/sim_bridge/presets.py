"""Robot presets: versioned data files of AmphiBot II's physical parameters, with their provenance.

A preset is a YAML file (``presets/<name>.yaml`` in this package, or any path) holding the
:class:`sim_bridge.robot.RobotSpec` fields that differ from the defaults, and where they come
from. ``sim`` is the seed's simulator (the defaults: nothing differs); ``real`` is the fit to the
seed's real-robot figures (``amphibot calibrate`` writes it, with the targets, the optimizer, the
residuals, the date and the code version it came from).

Format (``format: amphibot-preset/1``)::

    format: amphibot-preset/1
    name: real
    robot: amphibot
    description: one line
    parameters: {mu_parallel: 0.07, kp_nm_per_rad: [..7 numbers..], ...}
    provenance: {...}       # free-form mapping: what the values were fitted to, by what

A file is read only, and checked before use: an unknown field, a missing or out-of-range value,
another format is a ``ValueError`` naming the file and the field (RobotSpec's own bounds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import yaml

from sim_bridge.robot import RobotSpec

PRESET_FORMAT = "amphibot-preset/1"
PRESET_DIR = Path(__file__).resolve().parent / "presets"
"""The presets shipped with the package."""
DEFAULT_PRESET = "sim"


@dataclass(frozen=True)
class Preset:
    """A loaded preset: its ``name``, the robot parameters ``spec``, ``provenance`` (a mapping), its ``path``."""

    name: str
    spec: RobotSpec
    description: str
    provenance: dict[str, Any]
    path: Path


def preset_names() -> tuple[str, ...]:
    """The presets shipped with the package, by name."""
    return tuple(sorted(p.stem for p in PRESET_DIR.glob("*.yaml")))


def preset_path(name_or_path: str | Path) -> Path:
    """The file of a shipped preset's ``name``, or ``name_or_path`` itself when it names a .yaml file."""
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or "/" in text:
        return Path(text)
    path = PRESET_DIR / f"{text}.yaml"
    if not path.is_file():
        raise ValueError(f"unknown preset {text!r}, allowed: {', '.join(preset_names())} or a preset .yaml file")
    return path


def load_preset(name_or_path: str | Path = DEFAULT_PRESET) -> Preset:
    """The preset ``name_or_path`` (a shipped name or a file), checked; ValueError naming the file and field."""
    path = preset_path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ValueError(f"{path}: not a readable preset ({exc.__class__.__name__}: {exc})") from None
    if not isinstance(data, dict) or data.get("format") != PRESET_FORMAT:
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise ValueError(f"{path}: not a robot preset (format {found!r}, expected {PRESET_FORMAT!r})")
    for key in ("name", "robot", "parameters"):
        if key not in data:
            raise ValueError(f"{path}: the preset has no {key!r}")
    if data["robot"] != "amphibot":
        raise ValueError(f"{path}: a preset of robot {data['robot']!r}, expected 'amphibot'")
    parameters = data["parameters"] or {}
    if not isinstance(parameters, dict):
        raise ValueError(f"{path}: parameters must be a mapping of RobotSpec fields, got {type(parameters).__name__}")
    known = {f.name for f in fields(RobotSpec)} - {"blocked_joints"}
    unknown = sorted(set(parameters) - known)
    if unknown:
        raise ValueError(f"{path}: unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(sorted(known))}")
    for name, value in parameters.items():
        if value is None and name != "fluid_coefficients":
            raise ValueError(f"{path}: parameter {name} has no value")
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"{path}: parameter {name} = {value!r} is not finite")
    try:
        spec = replace(RobotSpec(), **{k: tuple(v) if isinstance(v, list) else v for k, v in parameters.items()})
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from None
    provenance = data.get("provenance") or {}
    if not isinstance(provenance, dict):
        raise ValueError(f"{path}: provenance must be a mapping, got {type(provenance).__name__}")
    return Preset(str(data["name"]), spec, str(data.get("description", "")), provenance, path)


def preset_document(name: str, spec: RobotSpec, description: str, provenance: dict[str, Any]) -> str:
    """The YAML text of a preset: the fields of ``spec`` that differ from the defaults, and ``provenance``."""
    default = RobotSpec()
    parameters = {}
    for f in fields(RobotSpec):
        value = getattr(spec, f.name)
        if f.name != "blocked_joints" and value != getattr(default, f.name):
            parameters[f.name] = list(value) if isinstance(value, tuple) else value
    doc = {"format": PRESET_FORMAT, "name": name, "robot": "amphibot", "description": description,
           "parameters": parameters, "provenance": provenance}
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)
