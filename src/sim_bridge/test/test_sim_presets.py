"""Robot presets (issue 19): versioned data files, read only and checked before use."""

from __future__ import annotations

from dataclasses import replace

import pytest

from sim_bridge.presets import load_preset, preset_document, preset_names
from sim_bridge.robot import RobotSpec


def test_the_sim_preset_is_the_seeds_simulator_exactly():
    preset = load_preset("sim")
    assert preset.spec == RobotSpec() and preset.name == "sim"
    assert "sim" in preset_names() and "real" in preset_names()


def test_the_real_preset_loads_with_its_provenance():
    preset = load_preset("real")
    assert preset.spec != RobotSpec()
    for key in ("targets", "optimizer", "evaluations", "date", "code_version"):
        assert key in preset.provenance, key


def test_a_preset_written_reads_back_to_the_same_spec(tmp_path):
    spec = replace(RobotSpec(), mu_parallel=0.08, back_emf_damping_nm_s_per_rad=0.03,
                   kp_nm_per_rad=(1.0, 2.0, 3.0, 4.0, 3.0, 2.0, 1.0), fluid_coefficients=(0.5, 0.3, 1.5, 0.8, 1.0))
    path = tmp_path / "mine.yaml"
    path.write_text(preset_document("mine", spec, "a test", {"by": "hand"}))
    assert load_preset(path).spec == spec


@pytest.mark.parametrize("text, message", [
    ("format: amphibot-preset/1\nname: x\nrobot: amphibot\nparameters: {mu_paralel: 0.1}\n",
     "unknown parameter(s) mu_paralel"),
    ("format: amphibot-preset/1\nname: x\nrobot: amphibot\nparameters: {mu_parallel: 7}\n",
     "RobotSpec.mu_parallel must be in [0.0, 5.0], got 7"),
    ("format: amphibot-preset/1\nname: x\nrobot: amphibot\nparameters: {mu_parallel: null}\n",
     "parameter mu_parallel has no value"),
    ("format: amphibot-preset/1\nname: x\nrobot: amphibot\n", "the preset has no 'parameters'"),
    ("format: something-else\n", "not a robot preset"),
    ("format: amphibot-preset/1\nname: x\nrobot: hr18\nparameters: {}\n", "a preset of robot 'hr18'"),
    ("{{{", "not a readable preset"),
])
def test_a_bad_preset_file_is_one_error_naming_the_file_and_the_field(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    before = path.read_bytes()
    with pytest.raises(ValueError) as info:
        load_preset(path)
    assert str(path) in str(info.value) and message in str(info.value), str(info.value)
    assert path.read_bytes() == before


def test_an_unknown_preset_name_lists_the_shipped_ones():
    with pytest.raises(ValueError, match="unknown preset 'rael', allowed: real, sim"):
        load_preset("rael")
