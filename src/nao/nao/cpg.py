"""NAO's Matsuoka CPG (seed 001, sec. 4.3.2, fig. 4.10): a chain hip → knee → ankle on both legs.

The thesis builds "a Central Pattern Generator using a chain architecture and the Matsuoka
oscillator", finds that a GA on all its parameters converges "to a movement that did not
correspond to a walking motion", and then entrains it to the trajectory gait's signals
"step-wise, starting by the hip joints, followed by the knee and ankle joints"; the entrained
CPG walks (table 4.6: 0.14 m/s, as the trajectory gait). Fig. 4.10 is an image the OCR lost;
what we built from the text:

- Ten two-neuron Matsuoka oscillators, one per leg joint (``CHAIN_SIGNALS``), in three
  stages (``STAGES``): the four hips, the two knees, the four ankles. Each oscillator is
  driven only by earlier ones (``DRIVERS``): the left hip pitch is the pacemaker, the right
  hip pitch follows it, the hip rolls follow both hip pitches, each knee its leg's hip pitch
  and roll, each ankle pitch its leg's knee and hip pitch (the sole's pitch follows both),
  each ankle roll its leg's knee and hip roll. Nothing feeds back, so the oscillators can be
  fitted one after the other with the earlier ones fixed: the thesis' step-wise
  entrainment, hips, then knees, then ankles, taken down to single oscillators.
  Why not table 4.4's hip network (all four hips coupled both ways) as the hip stage: fitted
  to the hips it reaches only eq. 4.2 ≈ 4.4-8 (rms 0.17-0.3 of the ±1 signals) with a GA and
  CMA-ES polish, as four mutually coupled oscillators must find their relative phases from one
  fixed start; a driven oscillator locks to its driver and only its shape and lag are left to
  fit (rms 0.01-0.1 here). Per oscillator: tr, ta, b, s, an output gain g and an output
  offset o (a stance joint that holds still is both neurons silent, o), the two weights of
  its pair, 4 weights per driver: 148 parameters.
- Outputs: oscillator i's g_i (y_{2i} − y_{2i+1}) + o_i is its joint's normalized signal; the
  setpoint is mid_i + half_i × that (the normalization of the reference it was fitted to,
  ``nao.oscillators.References``). The arms hold ``nao.gait.ARM_POSE_RAD``.
- The board: the same init state machine as the trajectory gait (fig. 4.6: from standing
  to the start pose over the init duration), then the CPG's setpoints. The CPG starts from
  its fixed start state ``settle_ticks + delay_ticks`` periods before the walk's first tick,
  so that it is on its fitted cycle, at the fitted phase, when the walk begins (if that is
  before power-on, the board integrates the backlog at its first tick). One Runge-Kutta
  integration per 5 ms period, ``nao.oscillators.SUBSTEPS`` steps, the fit's integrator.

Units: rad, s; the oscillators in cycle time (``nao.oscillators``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nao.gait import ARM_POSE_RAD
from nao.model import JOINT_INDEX, JOINT_NAMES, LEG_JOINTS
from nao.oscillators import MatsuokaNetwork, integrate, walk_start_tick
from nao.sim import CONTROL_PERIOD_S

Vector = NDArray[np.float64]

CHAIN_SIGNALS: tuple[str, ...] = (
    "left_hip_pitch", "right_hip_pitch", "left_hip_roll", "right_hip_roll",
    "left_knee_pitch", "right_knee_pitch",
    "left_ankle_pitch", "left_ankle_roll", "right_ankle_pitch", "right_ankle_roll",
)
"""The chain's oscillators, in the order they are fitted: oscillator i makes this joint's setpoint and is
driven by earlier ones only (``DRIVERS``)."""
STAGES: tuple[tuple[int, ...], ...] = ((0, 1, 2, 3), (4, 5), (6, 7, 8, 9))
"""The oscillators of the hip, knee and ankle stages (fitted in this order, one oscillator after the other)."""
STAGE_NAMES: tuple[str, ...] = ("hip", "knee", "ankle")


def _drivers() -> dict[int, tuple[int, ...]]:
    """Oscillator -> the (earlier) oscillators whose neurons drive it, besides its own partner neuron."""
    return {
        0: (),  # left hip pitch: the pacemaker
        1: (0,),  # right hip pitch <- left hip pitch
        2: (0, 1), 3: (0, 1),  # hip rolls <- both hip pitches
        4: (0, 2), 5: (1, 3),  # knees <- their leg's hip pitch and roll
        6: (4, 0), 8: (5, 1),  # ankle pitches <- their leg's knee and hip pitch (the sole's pitch follows both)
        7: (4, 2), 9: (5, 3),  # ankle rolls <- their leg's knee and hip roll
    }


DRIVERS: dict[int, tuple[int, ...]] = _drivers()


def chain_mask(n_osc: int = len(CHAIN_SIGNALS)) -> NDArray[np.bool_]:
    """The inhibition matrix's free entries (receiving neuron, sending neuron) of the first ``n_osc`` oscillators."""
    mask = np.zeros((2 * n_osc, 2 * n_osc), bool)
    for i in range(n_osc):
        rows = [2 * i, 2 * i + 1]
        mask[rows[0], rows[1]] = mask[rows[1], rows[0]] = True
        for j in DRIVERS[i]:
            if j < n_osc:
                mask[np.ix_(rows, [2 * j, 2 * j + 1])] = True
    return mask


def network(n_osc: int = len(CHAIN_SIGNALS)) -> MatsuokaNetwork:
    """The chain's first ``n_osc`` oscillators (``CHAIN_SIGNALS`` order)."""
    return MatsuokaNetwork(n_osc, chain_mask(n_osc), output_offset=True)


def oscillator_indices(osc: int) -> NDArray[np.int64]:
    """Indices, in the parameter vector of ``network(osc + 1)``, of oscillator ``osc``'s own parameters:
    its (tr, ta, b, s, g) and the weights into its two neurons."""
    net = network(osc + 1)
    rows_pair = np.nonzero(net.pair_mask)[0] // 2
    rows_cross = np.nonzero(net.cross_mask)[0] // 2
    out, at = [], 0
    for block in net.layout:
        if block.name == "a_pair":
            flags = rows_pair == osc
        elif block.name == "a_cross":
            flags = rows_cross == osc
        else:
            flags = np.arange(net.n_osc) == osc
        out.extend(at + k for k in np.flatnonzero(flags))
        at += block.size
    return np.array(out, dtype=np.int64)


def extend(params_before: ArrayLike, osc: int, genes: ArrayLike) -> Vector:
    """The parameter batch of ``network(osc + 1)``: the fitted parameters of oscillators 0..osc − 1
    (``params_before``, a vector of ``network(osc)``; empty for 0) and a batch of ``genes`` of oscillator ``osc``."""
    genes = np.atleast_2d(np.asarray(genes, dtype=np.float64))
    net, idx = network(osc + 1), oscillator_indices(osc)
    if genes.shape[1] != idx.size:
        raise ValueError(f"oscillator {osc} ({CHAIN_SIGNALS[osc]}) has {idx.size} parameters, got {genes.shape[1]}")
    full = np.zeros((genes.shape[0], net.n_parameters))
    full[:, idx] = genes
    if osc > 0:
        rest = np.setdiff1d(np.arange(net.n_parameters), idx)
        full[:, rest] = _reorder(np.asarray(params_before, dtype=np.float64), osc)
    return full


def _reorder(params_before: Vector, osc: int) -> Vector:
    """``network(osc)``'s vector placed in ``network(osc + 1)``'s order, less oscillator ``osc``'s own entries."""
    prev, new = network(osc), network(osc + 1)
    if params_before.shape != (prev.n_parameters,):
        raise ValueError(f"oscillators 0..{osc - 1} have {prev.n_parameters} parameters, got {params_before.shape}")
    p = prev.unpack(params_before)
    parts = []
    for block in new.layout:
        if block.name in ("a_pair", "a_cross"):
            mask_new = new.pair_mask if block.name == "a_pair" else new.cross_mask
            mask_old = prev.pair_mask if block.name == "a_pair" else prev.cross_mask
            rows, cols = np.nonzero(mask_new)
            keep = (rows < 2 * osc) & (cols < 2 * osc)
            full_old = np.zeros((2 * osc, 2 * osc))
            full_old[mask_old] = p[block.name][0]
            parts.append(full_old[rows[keep], cols[keep]])
        else:
            parts.append(p[block.name][0])
    return np.concatenate(parts)


@dataclasses.dataclass(frozen=True)
class CpgGait:
    """An entrained chain CPG and its init state machine (a ``nao.controller.GaitProgram``).

    Attributes:
        params: the 148 parameters of ``network()``.
        mid_rad, half_rad: (10,) each signal's centre and half range [rad] (``CHAIN_SIGNALS`` order).
        period_s: the cycle the CPG was fitted at [s] (its cycle time is t / period_s).
        init_duration_s, start_pose_rad: the init state (as ``nao.gait.TrajectoryGait``'s).
        settle_ticks, delay_ticks: periods the CPG runs before the walk's first tick (settling, then the
            fitted start delay).
    """

    params: tuple[float, ...]
    mid_rad: tuple[float, ...]
    half_rad: tuple[float, ...]
    period_s: float
    init_duration_s: float
    start_pose_rad: tuple[float, ...]
    settle_ticks: int
    delay_ticks: int

    def __post_init__(self) -> None:
        n = network().n_parameters
        if len(self.params) != n or not np.all(np.isfinite(self.params)):
            raise ValueError(f"params must be {n} finite numbers, got {len(self.params)}")
        for name in ("mid_rad", "half_rad"):
            if len(getattr(self, name)) != len(CHAIN_SIGNALS):
                raise ValueError(f"{name} must have {len(CHAIN_SIGNALS)} entries")
        if not (math.isfinite(self.period_s) and self.period_s > 0):
            raise ValueError(f"period_s = {self.period_s!r} must be > 0 s")
        if len(self.start_pose_rad) != len(LEG_JOINTS):
            raise ValueError(f"start_pose_rad must have {len(LEG_JOINTS)} angles")
        if self.settle_ticks < 0 or self.delay_ticks < 0:
            raise ValueError("settle_ticks and delay_ticks must be >= 0")

    def program(self):
        """The board's setpoint source (``nao.controller.GaitProgram``)."""
        return _CpgProgram(self)

    def to_json(self) -> dict:
        return {"kind": "matsuoka_cpg", **{f.name: getattr(self, f.name) for f in dataclasses.fields(self)}}

    @classmethod
    def from_json(cls, data: dict) -> CpgGait:
        fields = {f.name for f in dataclasses.fields(cls)}
        missing = fields - set(data)
        if missing:
            raise ValueError(f"missing {sorted(missing)}")
        kw = {k: data[k] for k in fields}
        for k in ("params", "mid_rad", "half_rad", "start_pose_rad"):
            kw[k] = tuple(float(v) for v in kw[k])
        kw["period_s"], kw["init_duration_s"] = float(kw["period_s"]), float(kw["init_duration_s"])
        kw["settle_ticks"], kw["delay_ticks"] = int(kw["settle_ticks"]), int(kw["delay_ticks"])
        return cls(**kw)


class _CpgProgram:
    """Tick-by-tick setpoints of a :class:`CpgGait` (the init state, then the integrated chain)."""

    def __init__(self, gait: CpgGait) -> None:
        self.gait = gait
        self.net = network()
        self.params = self.net.prepare(self.net.unpack(gait.params))  # once: the board reuses them every tick
        self.state: Vector | None = None
        self.walk_tick = walk_start_tick(gait.init_duration_s)
        self.start_tick = self.walk_tick - gait.settle_ticks - gait.delay_ticks
        self.tick_tau = CONTROL_PERIOD_S / gait.period_s
        self.last = np.zeros(len(CHAIN_SIGNALS))
        self.idx = np.array([JOINT_INDEX[n] for n in CHAIN_SIGNALS])
        self.mid, self.half = np.asarray(gait.mid_rad), np.asarray(gait.half_rad)
        self.arms = np.zeros(len(JOINT_NAMES))  # every setpoint starts from the arms' pose (the legs overwritten)
        for side in ("left", "right"):
            for joint, angle in ARM_POSE_RAD.items():
                self.arms[JOINT_INDEX[f"{side}_{joint}"]] = angle

    def _advance(self, ticks: int) -> None:
        out, self.state = integrate(self.net, self.params, ticks, self.tick_tau, state=self.state)
        self.last = out[0, -1]

    def __call__(self, tick: int) -> Vector:
        g = self.gait
        out = self.arms.copy()
        if tick >= self.start_tick:
            # the setpoint of this period is the CPG's output after (tick - start_tick + 1) integrated periods
            # (the fit's output index settle + delay + k for walk tick k)
            backlog = (tick - self.start_tick + 1) if self.state is None else 1
            if self.state is None:
                self.state = self.net.start_state(1)
            self._advance(backlog)
        if tick < self.walk_tick:  # init: standing straight -> the start pose
            blend = min(1.0, tick * CONTROL_PERIOD_S / g.init_duration_s)
            for j, joint in enumerate(LEG_JOINTS):
                for side in ("left", "right"):
                    out[JOINT_INDEX[f"{side}_{joint}"]] = blend * g.start_pose_rad[j]
            return out
        if np.all(np.isfinite(self.last)):
            out[self.idx] = self.mid + self.half * self.last
        return out
