"""sim_bridge._step_c's direct run: libmujoco's own mj_step from C, MuJoCo's errors intercepted as the binding does."""

from __future__ import annotations

import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from sim_bridge import _step_c
from sim_bridge.sim import DIRECT_MJ_STEP, Simulation

N_JOINTS = 7

_CHAIN = "".join(f'<body pos="0.12 0 0"><joint name="j{i}" axis="0 0 1"/><geom type="capsule" fromto="0 0 0 .1 0 0" '
                 f'size=".02"/>' for i in range(N_JOINTS)) + "</body>" * N_JOINTS
_BOXES = "".join(f'<body pos="{0.25 * i} 1 0.3"><freejoint/><geom type="box" size=".1 .1 .1"/></body>' for i in range(10))
_MOTORS = "".join(f'<motor joint="j{i}"/>' for i in range(N_JOINTS))


def _model(memory: str) -> mujoco.MjModel:
    """Seven motors on a chain beside ten falling boxes; with a small arena (8K) mj_step runs out of stack
    while the MjData can still be made: MuJoCo's error in the middle of a step."""
    return mujoco.MjModel.from_xml_string(
        f'<mujoco><size memory="{memory}"/><worldbody><geom type="plane" size="3 3 .1"/><body>{_CHAIN}</body>'
        f"{_BOXES}</worldbody><actuator>{_MOTORS}</actuator></mujoco>")


def _direct(m: mujoco.MjModel, d: mujoco.MjData, rows: np.ndarray, nstep: int = 10) -> int:
    return _step_c.step_rows(None, m._address, d._address, nstep, d.ctrl, d.actuator_velocity, -1, 0, 0.0,
                             bytes(N_JOINTS), rows)


pytestmark = pytest.mark.skipif(not DIRECT_MJ_STEP, reason="this build has no direct mj_step (no MuJoCo headers)")


def test_the_direct_run_is_the_bindings_mj_step_bit_for_bit():
    m = _model("1M")
    rows = 0.3 * np.sin(np.arange(50)[:, None] * 0.1 + np.arange(N_JOINTS)[None, :])
    one, run = mujoco.MjData(m), mujoco.MjData(m)
    for row in rows:
        one.ctrl[:N_JOINTS] = row
        mujoco.mj_step(m, one, nstep=10)
    assert _direct(m, run, rows) == len(rows)
    for field in ("qpos", "qvel", "qacc_warmstart", "ctrl"):
        assert np.array_equal(getattr(run, field), getattr(one, field)), field
    assert run.time == one.time


def test_a_mujoco_error_inside_the_direct_run_is_mujocos_fatal_error_and_everything_works_after_it():
    small = _model("8K")
    rows = np.zeros((200, N_JOINTS))
    with pytest.raises(mujoco.FatalError) as binding:
        mujoco.mj_step(small, mujoco.MjData(small), nstep=2000)
    with pytest.raises(mujoco.FatalError) as direct:
        _direct(small, mujoco.MjData(small), rows)
    assert str(direct.value) == str(binding.value) and "mj_stackAlloc" in str(direct.value)
    # the handlers are back as they were: the binding, a direct run and a Simulation all step afterwards
    good = _model("1M")
    d = mujoco.MjData(good)
    mujoco.mj_step(good, d, nstep=10)
    assert _direct(good, d, rows[:5]) == 5
    sim = Simulation("flat", visuals=False)
    sim.step_rows(np.zeros((5, N_JOINTS)))
    assert sim.tick == 5
    with pytest.raises(mujoco.FatalError):  # and the binding's own interception still raises
        mujoco.mj_step(small, mujoco.MjData(small), nstep=2000)


def test_direct_arguments_are_checked():
    m = _model("1M")
    d = mujoco.MjData(m)
    with pytest.raises(ValueError, match="nstep >= 1"):
        _direct(m, d, np.zeros((1, N_JOINTS)), nstep=0)
    with pytest.raises(ValueError, match="addresses"):
        _step_c.step_rows(None, 0, d._address, 10, d.ctrl, d.actuator_velocity, -1, 0, 0.0, bytes(N_JOINTS),
                          np.zeros((1, N_JOINTS)))


_STATE = """
import hashlib, numpy as np
from sim_bridge.sim import DIRECT_MJ_STEP, Simulation
sim = Simulation("slope_up", visuals=False)
t = np.arange(200)[:, None] * 0.01
sim.step_rows(0.5 * np.sin(2 * np.pi * (t - np.arange(7)[None, :] / 7)))
print(DIRECT_MJ_STEP, hashlib.sha256(sim.data.qpos.tobytes() + sim.data.qvel.tobytes()).hexdigest())
"""


def test_amphibot_direct_mj_step_0_keeps_the_binding_and_the_same_state():
    """AMPHIBOT_DIRECT_MJ_STEP=0 steps through mujoco.mj_step, one call per row: the same state to the bit."""
    runs = {}
    for flag in ("0", "1"):
        out = subprocess.run([sys.executable, "-c", _STATE], capture_output=True, text=True, check=True,
                             env={**os.environ, "AMPHIBOT_DIRECT_MJ_STEP": flag}).stdout.split()
        runs[flag] = out
    assert runs["0"][0] == "False" and runs["1"][0] == "True"
    assert runs["0"][1] == runs["1"][1]
