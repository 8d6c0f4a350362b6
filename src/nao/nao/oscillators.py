"""Seed 001's four oscillator models as appendix B codes them, batched, on the NAO's hip signals.

Sec. 4.3.1 of the thesis fits Van der Pol, Rayleigh, Duffing and Matsuoka oscillators to "the
hip control signals obtained for the trajectory-based gait" (table 4.4: 28, 28, 76 and 44
parameters; best eq. 4.2 values 27.25, 26.32, 18.06, 19.42). Appendix B's Matlab functions
are networks of four hip oscillators (Matsuoka: four two-neuron oscillators, eight neurons)
with a coupling matrix. Here they are, for a batch of parameter vectors at once (a GA's whole
population in one numpy integration).

Time is *cycle time* τ = t / T (T the gait's walking cycle [s]): a network fitted to one gait
runs at another cycle by the time scaling dz/dt = F(z) / T, and its frequencies are in
rad per cycle (a harmonic oscillator of the gait's own cycle has w = 2π).

The four hip signals (``HIP_SIGNALS``): left hip pitch, left hip roll, right hip pitch,
right hip roll, in that order: oscillator i makes signal i.

The models (state per oscillator (x, v = dx/dτ); k a 4 × 4 matrix; i = 1..4)::

    Van der Pol (B.1)  dv_i = a_i (p_i² − (k x)_i²) v_i − w_i² x_i               out x_i
    Rayleigh    (B.2)  dv_i = a_i (p_i² − (k v)_i²) v_i − w_i² x_i               out x_i
    Duffing     (B.4)  dv_i = −p_i v_i − q_i x_i − b_i x_i² − r_i x_i³
                              + s_i cos(w_i τ + ψ_i) − (k x)_i x_{partner(i)}     out x_i
    Matsuoka    (B.3)  tr_n dx_n = −x_n − (A y)_n − b_n f_n + s_n,  ta_n df_n = −f_n + y_n,
                       y_n = max(0, x_n) (n = 1..8)                              out g_i (y_{2i−1} − y_{2i})

What the OCR and the counts left to reasoning, and what we concluded:

- Van der Pol and Rayleigh: 4 × (a, p, w) + the 16 entries of k = 28, table 4.4's count,
  exactly the code's arrays. Rayleigh's printed dy(2) line is the Van der Pol one (a copy);
  its neuronOut = the velocities y(2), y(4), ... makes the damping act on (k v)_i, the
  Rayleigh form (eq. 2.3), which is what is coded here.
- Duffing: the code's arrays p, q, b, r, s, w and k give 4 × 6 + 16 = 40; table 4.4 says 44.
  The four missing ones we take as a forcing phase ψ_i per oscillator: the printed forcing
  cos(w t) starts all four in phase, and the hips' signals are not. The code's product
  coupling −(k x)_i · x_j couples oscillator 1 with 2, 2 with 1, 3 with 2 and 4 with 1; we
  read the last two as a copy slip and pair 3 with 4 and 4 with 3 (``DUFFING_PARTNER``).
- Matsuoka: the code has per-neuron arrays tr, ta, b, s (8 each, 32) and an 8 × 8 matrix a
  (64): 96, not 76. The split that gives 76 and keeps the code's equations: each two-neuron
  oscillator's neurons share (tr, ta, b, s) (Matsuoka's own symmetric oscillator, fig. 2.3;
  4 × 4 = 16), the full matrix without its diagonal (a neuron's self-inhibition is its
  fatigue b; 56), and an output gain g_i per oscillator (4) that maps the firing-rate
  difference y_{2i−1} − y_{2i} (the code shows no output line; this is the usual one) onto
  the signal: 16 + 56 + 4 = 76.
- Start state: the code's y0 is not printed. Every network starts from one fixed state that
  does not look at the reference: oscillator i at the angle θ_i = (i − 1)·π/2 of a unit
  circle, (x, v) = (cos θ_i, −2π sin θ_i) for the 2-D models, (x_{2i−1}, x_{2i}) =
  ½(cos θ_i, sin θ_i) and f = 0 for Matsuoka (identical starts would keep identical
  oscillators in phase for ever).
- Eq. 4.2: fitness = √Σ (X_i − X̄_i)² over all points of all four signals, the references
  normalized ("centered around 0 and have an amplitude between −1 and 1"): (ref − mid) / half
  with mid and half the centre and half the range of each signal. The points: the
  oscillators run ``SETTLE_CYCLES`` = 1 cycle from their start state, then are compared over
  ``COMPARE_CYCLES`` = 2 cycles, one point per 5 ms controller period (the thesis does not
  give its n, so its values compare through their ratios). The networks are compared at
  their best start delay within one cycle (``hip_fitness``): they are autonomous, so where
  their cycle sits in time is set by when they are started.

Integration: classical Runge-Kutta, ``SUBSTEPS`` = 2 steps per 5 ms controller period
(h = 2.5 ms), the same on the board (``nao.cpg``). The stiffest rate in the boxes is
Matsuoka's 1/tr with tr ≥ 0.01 cycle, 3 ms at the shortest cycle (0.3 s): h/tr ≤ 0.83, inside
RK4's stability (2.8); the example-based start (tr ≈ 0.057 cycle) has h/tr ≈ 0.1 at the study's
0.41 s cycle. A diverging or non-finite run scores ``inf``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nao.sim import CONTROL_PERIOD_S

Vector = NDArray[np.float64]

HIP_SIGNALS: tuple[str, ...] = ("left_hip_pitch", "left_hip_roll", "right_hip_pitch", "right_hip_roll")
"""The four hip joints whose signals the networks make, oscillator i making signal i."""
N_HIP = len(HIP_SIGNALS)
SETTLE_CYCLES: int = 3
"""Cycles the oscillators run from their start state before the compared window."""
COMPARE_CYCLES: int = 2
"""Cycles compared with the reference (eq. 4.2)."""
SUBSTEPS: int = 2
"""Runge-Kutta steps per 5 ms controller period (see the module docstring)."""
DIVERGED: float = 1e3
"""|state| beyond which a run counts as diverged (fitness ``inf``)."""
DUFFING_PARTNER: tuple[int, ...] = (1, 0, 3, 2)
"""Oscillator whose x multiplies oscillator i's coupling term in Duffing (0-based; see above)."""
_TWO_PI = 2.0 * math.pi


def start_angles(n: int) -> Vector:
    """θ_i = (i − 1)·π/2 for oscillators 1..n: the fixed start state's angles [rad]."""
    return np.arange(n) * (math.pi / 2.0)


@dataclasses.dataclass(frozen=True)
class Param:
    """One named block of a model's parameter vector: ``size`` values in [low, high]."""

    name: str
    size: int
    low: float
    high: float


class HipModel(ABC):
    """One of appendix B's four hip networks; subclasses give the block layout and the equations.

    A parameter *vector* is the concatenation of the blocks in ``layout`` order; a batch is
    (B, n_parameters). States are (B, 2, n_osc) for the 2-D models: [:, 0] = x, [:, 1] = v.
    """

    name: str = ""
    layout: tuple[Param, ...] = ()
    n_osc: int = N_HIP

    @property
    def n_parameters(self) -> int:
        return sum(p.size for p in self.layout)

    def bounds(self) -> tuple[Vector, Vector]:
        """The search box (lower, upper), one entry per parameter."""
        low = np.concatenate([np.full(p.size, p.low) for p in self.layout])
        high = np.concatenate([np.full(p.size, p.high) for p in self.layout])
        return low, high

    def unpack(self, params: ArrayLike) -> dict[str, Vector]:
        """The blocks of a (B, n_parameters) batch, each (B, size)."""
        x = np.atleast_2d(np.asarray(params, dtype=np.float64))
        if x.shape[1] != self.n_parameters:
            raise ValueError(f"{self.name}: a parameter vector has {self.n_parameters} entries, got {x.shape[1]}")
        out, at = {}, 0
        for p in self.layout:
            out[p.name] = x[:, at:at + p.size]
            at += p.size
        return out

    def start_state(self, batch: int) -> Vector:
        theta = start_angles(self.n_osc)
        one = np.stack([np.cos(theta), -_TWO_PI * np.sin(theta)])
        return np.broadcast_to(one, (batch, 2, self.n_osc)).copy()

    @abstractmethod
    def derivative(self, state: Vector, p: dict[str, Vector], tau: float) -> Vector:
        """d(state)/dτ of a batch (each model its own equations)."""

    def prepare(self, p: dict[str, Vector]) -> dict[str, Vector]:
        """The arrays the derivative needs, computed once per run from the unpacked blocks (here: the blocks)."""
        return p

    def output(self, state: Vector, p: dict[str, Vector]) -> Vector:
        """The signals (B, n_osc)."""
        return state[:, 0]


def _coupled(k: Vector, signal: Vector) -> Vector:
    """(k s)_i for a batch: k (B, n·n) row-major, s (B, n)."""
    n = signal.shape[1]
    return np.einsum("bij,bj->bi", k.reshape(-1, n, n), signal)


class VanDerPol(HipModel):
    name = "van_der_pol"
    layout = (Param("a", N_HIP, 0.0, 10.0), Param("p", N_HIP, 0.0, 2.0), Param("w", N_HIP, 0.0, 4 * math.pi),
              Param("k", N_HIP * N_HIP, -2.0, 2.0))
    coupled: int = 0
    """The state the damping's coupling reads: 0 the positions (B.1), 1 the velocities (B.2, Rayleigh)."""

    def derivative(self, state, p, tau):
        x, v = state[:, 0], state[:, 1]
        inter = _coupled(p["k"], state[:, self.coupled])
        return np.stack([v, p["a"] * (p["p"] ** 2 - inter ** 2) * v - p["w"] ** 2 * x], axis=1)


class Rayleigh(VanDerPol):
    name = "rayleigh"
    layout = (Param("a", N_HIP, 0.0, 10.0), Param("p", N_HIP, 0.0, 16.0), Param("w", N_HIP, 0.0, 4 * math.pi),
              Param("k", N_HIP * N_HIP, -2.0, 2.0))
    coupled = 1


class Duffing(HipModel):
    name = "duffing"
    layout = (Param("p", N_HIP, 0.0, 10.0), Param("q", N_HIP, 0.0, 80.0), Param("b", N_HIP, -20.0, 20.0),
              Param("r", N_HIP, 0.0, 80.0), Param("s", N_HIP, -80.0, 80.0), Param("w", N_HIP, 0.0, 4 * math.pi),
              Param("psi", N_HIP, 0.0, 2 * math.pi), Param("k", N_HIP * N_HIP, -10.0, 10.0))

    def derivative(self, state, p, tau):
        x, v = state[:, 0], state[:, 1]
        inter = _coupled(p["k"], x)
        forcing = p["s"] * np.cos(p["w"] * tau + p["psi"])
        dv = -p["p"] * v - p["q"] * x - p["b"] * x ** 2 - p["r"] * x ** 3 + forcing - inter * x[:, DUFFING_PARTNER]
        return np.stack([v, dv], axis=1)


class MatsuokaNetwork(HipModel):
    """Matsuoka neurons in two-neuron oscillators; the hip network of table 4.4 is ``MatsuokaNetwork()``.

    State (B, 2, n_neurons): [:, 0] membrane x, [:, 1] fatigue f. Oscillator i is neurons
    2i, 2i + 1 (0-based), sharing (tr, ta, b, s); ``weights`` is the inhibition matrix A
    (B, n·n, row-major, diagonal ignored); output g_i (y_{2i} − y_{2i+1}).

    ``weight_mask`` (n × n booleans) says which entries of A are parameters (default: all off
    the diagonal, 56 for the hips); the others are 0. The chain CPG (``nao.cpg``) uses masks.
    """

    name = "matsuoka"

    def __init__(self, n_osc: int = N_HIP, weight_mask: ArrayLike | None = None, output_offset: bool = False) -> None:
        self.n_osc = n_osc
        self.output_offset = output_offset
        n = 2 * n_osc
        mask = np.ones((n, n), bool) if weight_mask is None else np.array(weight_mask, bool)
        if mask.shape != (n, n):
            raise ValueError(f"weight_mask must be ({n}, {n}), got {mask.shape}")
        np.fill_diagonal(mask, False)
        pair = np.zeros((n, n), bool)
        for i in range(n_osc):
            pair[2 * i, 2 * i + 1] = pair[2 * i + 1, 2 * i] = True
        self.pair_mask = mask & pair
        self.cross_mask = mask & ~pair
        self.weight_mask = mask
        blocks = matsuoka_blocks(n_osc, int(self.pair_mask.sum()), int(self.cross_mask.sum()))
        if output_offset:
            blocks += (("o", n_osc, -1.5, 1.5),)
        self.layout = tuple(Param(*spec) for spec in blocks)

    def weights(self, p: dict[str, Vector]) -> Vector:
        """The full (B, n, n) inhibition matrices."""
        n = 2 * self.n_osc
        full = np.zeros((p["a_pair"].shape[0], n, n))
        full[:, self.pair_mask] = p["a_pair"]
        full[:, self.cross_mask] = p["a_cross"]
        return full

    def start_state(self, batch: int) -> Vector:
        theta = start_angles(self.n_osc)
        x = 0.5 * np.stack([np.cos(theta), np.sin(theta)], axis=1).reshape(-1)
        one = np.stack([x, np.zeros_like(x)])
        return np.broadcast_to(one, (batch, 2, x.size)).copy()

    def neuron(self, p: dict[str, Vector], name: str) -> Vector:
        """A per-oscillator block repeated for both neurons, (B, 2 n_osc)."""
        return np.repeat(p[name], 2, axis=1)

    def derivative(self, state, p, tau):
        x, f = state[:, 0], state[:, 1]
        y = np.maximum(0.0, x)
        inter = np.einsum("bij,bj->bi", p["_A"], y)
        dx = (-x - inter - p["_b"] * f + p["_s"]) / p["_tr"]
        df = (-f + y) / p["_ta"]
        return np.stack([dx, df], axis=1)

    def prepare(self, p: dict[str, Vector]) -> dict[str, Vector]:
        """The per-neuron arrays the derivative needs (computed once per run)."""
        q = dict(p)
        q["_A"] = self.weights(p)
        for name in ("tr", "ta", "b", "s"):
            q["_" + name] = self.neuron(p, name)
        return q

    def output(self, state, p):
        y = np.maximum(0.0, state[:, 0])
        out = p["g"] * (y[:, 0::2] - y[:, 1::2])
        return out + p["o"] if self.output_offset else out


def matsuoka_blocks(n_osc: int, n_pair: int, n_cross: int) -> tuple[tuple, ...]:
    """The Matsuoka layout: per oscillator tr, ta, b, s, g (each ``n_osc``), the ``n_pair`` free entries of A
    within the oscillators (mutual inhibition) and its ``n_cross`` free entries between them."""
    return (("tr", n_osc, 0.01, 0.3), ("ta", n_osc, 0.02, 1.0), ("b", n_osc, 0.0, 5.0), ("s", n_osc, 0.0, 5.0),
            ("g", n_osc, 0.0, 5.0), ("a_pair", n_pair, 0.0, 5.0), ("a_cross", n_cross, -1.0, 1.0))


MODELS: dict[str, HipModel] = {m.name: m for m in (VanDerPol(), Rayleigh(), Duffing(), MatsuokaNetwork())}
"""Table 4.4's four networks, by name."""
THESIS_TABLE_4_4: dict[str, dict[str, float]] = {
    "van_der_pol": {"parameters": 28, "fitness": 27.25},
    "rayleigh": {"parameters": 28, "fitness": 26.32},
    "matsuoka": {"parameters": 76, "fitness": 18.06},
    "duffing": {"parameters": 44, "fitness": 19.42},
}


def simulate(model: HipModel, params: ArrayLike, n_ticks: int, tick_tau: float, substeps: int = SUBSTEPS,
             state: Vector | None = None) -> tuple[Vector, Vector]:
    """Integrate a batch for ``n_ticks`` controller periods of ``tick_tau`` cycles each (RK4, ``substeps`` per tick).

    Returns (outputs (B, n_ticks, n_osc) at the end of each tick, the final state). A member
    whose state leaves ±``DIVERGED`` or turns non-finite gets NaN outputs from then on.
    """
    return integrate(model, model.prepare(model.unpack(params)), n_ticks, tick_tau, substeps, state)


def integrate(model: HipModel, p: dict[str, Vector], n_ticks: int, tick_tau: float, substeps: int = SUBSTEPS,
              state: Vector | None = None) -> tuple[Vector, Vector]:
    """:func:`simulate` on parameters already unpacked and prepared (``model.prepare(model.unpack(x))``), for a
    caller that integrates the same network tick after tick (the board)."""
    batch = next(iter(p.values())).shape[0]
    z = model.start_state(batch) if state is None else np.array(state, dtype=np.float64)
    h = tick_tau / substeps
    out = np.empty((batch, n_ticks, model.n_osc))
    tau = 0.0
    dead = np.zeros(batch, bool)
    with np.errstate(all="ignore"):
        for tick in range(n_ticks):
            for _ in range(substeps):
                k1 = model.derivative(z, p, tau)
                k2 = model.derivative(z + 0.5 * h * k1, p, tau + 0.5 * h)
                k3 = model.derivative(z + 0.5 * h * k2, p, tau + 0.5 * h)
                k4 = model.derivative(z + h * k3, p, tau + h)
                z = z + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
                tau += h
            bad = ~np.all(np.isfinite(z) & (np.abs(z) < DIVERGED), axis=(1, 2))
            if bad.any():
                dead |= bad
                z[bad] = 0.0
            out[:, tick] = model.output(z, p)
            out[dead, tick] = np.nan
    return out, z


@dataclasses.dataclass(frozen=True)
class References:
    """Normalized reference signals of a gait over the compared window.

    Attributes:
        names: the joints, one per signal.
        values_rad: (n_signals, n_points) the setpoints [rad] at the compared ticks.
        mid_rad, half_rad: (n_signals,) centre and half range of each signal [rad].
        period_s: the gait's cycle [s]; tick_tau: one controller period in cycles.
        settle_ticks: periods run before the window.
    """

    names: tuple[str, ...]
    values_rad: Vector
    mid_rad: Vector
    half_rad: Vector
    period_s: float
    settle_ticks: int

    @property
    def cycle_ticks(self) -> int:
        """Controller periods in one walking cycle (rounded)."""
        return round(self.period_s / CONTROL_PERIOD_S)

    @property
    def tick_tau(self) -> float:
        return CONTROL_PERIOD_S / self.period_s

    @property
    def normalized(self) -> Vector:
        """(n_signals, n_points) in [−1, 1]."""
        return (self.values_rad - self.mid_rad[:, None]) / self.half_rad[:, None]


def references(gait, names: Sequence[str] = HIP_SIGNALS) -> References:
    """The trajectory gait's setpoints of ``names`` over ``COMPARE_CYCLES`` walking cycles from its first walk tick.

    ``gait``: a ``nao.gait.TrajectoryGait``; the window's ticks are the board's (5 ms), so
    the references are exactly the setpoints the trajectory gait's board would send.
    """
    from nao.gait import setpoints_rad
    from nao.model import JOINT_INDEX

    first = walk_start_tick(gait.init_duration_s)
    n = round(COMPARE_CYCLES * gait.period_s / CONTROL_PERIOD_S)
    idx = [JOINT_INDEX[name] for name in names]
    values = np.array([setpoints_rad(gait, (first + k) * CONTROL_PERIOD_S)[idx] for k in range(n)]).T
    high, low = values.max(axis=1), values.min(axis=1)
    half = np.maximum((high - low) / 2.0, 1e-9)
    return References(tuple(names), values, (high + low) / 2.0, half, float(gait.period_s),
                      round(SETTLE_CYCLES * gait.period_s / CONTROL_PERIOD_S))


def walk_start_tick(init_duration_s: float) -> int:
    """The first controller tick of the walk state (t = tick · 5 ms ≥ the init duration)."""
    return math.ceil(init_duration_s / CONTROL_PERIOD_S - 1e-9)


def eq_4_2(outputs: Vector, target: Vector) -> Vector:
    """Eq. 4.2 per member: √Σ (X − X̄)² over all points of all signals; NaN outputs give ``inf``.

    ``outputs`` (B, n_points, n_signals); ``target`` (n_signals, n_points), normalized.
    """
    err = outputs - np.asarray(target).T[None]
    with np.errstate(invalid="ignore"):
        value = np.sqrt(np.sum(err ** 2, axis=(1, 2)))
    return np.where(np.isfinite(value), value, np.inf)


def aligned_eq_4_2(outputs: Vector, target: Vector, max_shift: int) -> tuple[Vector, NDArray[np.int64]]:
    """Eq. 4.2 at the best start delay: per member the minimum over shifts d = 0..``max_shift`` − 1 of eq. 4.2
    between ``outputs[:, d:d + n]`` and ``target`` (n its points), and that d.

    ``outputs`` (B, ≥ max_shift − 1 + n, n_signals); ``target`` (n_signals, n) normalized.
    """
    n = np.asarray(target).shape[1]
    if outputs.shape[1] < max_shift - 1 + n:
        raise ValueError(f"outputs have {outputs.shape[1]} points; the shifts need {max_shift - 1 + n}")
    values = np.stack([eq_4_2(outputs[:, d:d + n], target) for d in range(max_shift)], axis=1)
    best = np.argmin(values, axis=1)
    return values[np.arange(values.shape[0]), best], best


def hip_fitness(model: HipModel, params: ArrayLike, refs: References) -> tuple[Vector, NDArray[np.int64]]:
    """Eq. 4.2 of a batch of ``model`` networks against the hip references (lower is better), at each
    member's best start delay (``aligned_eq_4_2`` over one cycle of delays), and those delays [ticks].

    Why a delay: the networks are autonomous (Duffing's clock is its own state), so where their cycle
    sits in time is set by when they start, and the board starts them when it likes (``nao.cpg``
    starts the CPG ``settle_ticks`` + delay before the walk). Without it a network of the right shape
    and period scores by the accident of its phase after the settling cycle.
    """
    n_points = refs.values_rad.shape[1]
    out, _ = simulate(model, params, refs.settle_ticks + refs.cycle_ticks - 1 + n_points, refs.tick_tau)
    return aligned_eq_4_2(out[:, refs.settle_ticks:], refs.normalized, refs.cycle_ticks)


THESIS_MATSUOKA_EXAMPLE: dict[str, float] = {"tr": 1.0, "ta": 12.0, "b": 2.5, "a_pair": 1.5, "s": 5.0}
"""The thesis' two-neuron example (fig. 2.4: Tr = 1, Ta = 12, b = 2.5, a12 = a21 = 1.5, s = 5), in seconds."""


@functools.lru_cache(maxsize=1)
def matsuoka_example_cycle() -> tuple[float, float]:
    """The example's period [s] and the half peak-to-peak of its y_1 − y_2 [1], measured on its limit cycle
    (RK4 at 10 ms for 200 s, the last 100 s; the period from the upward zero crossings)."""
    net = MatsuokaNetwork(1)
    e = THESIS_MATSUOKA_EXAMPLE
    x = np.array([[e["tr"], e["ta"], e["b"], e["s"], 1.0, e["a_pair"], e["a_pair"]]])
    out, _ = simulate(net, x, 20000, 0.01, substeps=1)
    y = out[0, 10000:, 0]
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    frac = up + y[up] / (y[up] - y[up + 1])
    return float(np.mean(np.diff(frac)) * 0.01), float((y.max() - y.min()) / 2.0)


def matsuoka_example(net: MatsuokaNetwork) -> Vector:
    """A parameter vector of ``net`` where every oscillator is the thesis' example time-scaled to one cycle
    (tr = Tr/P, ta = Ta/P in cycles, P the example's period), its output gain scaling its swing to ±1, and no
    weight between oscillators: the entrainment's neutral start."""
    period, half = matsuoka_example_cycle()
    e = THESIS_MATSUOKA_EXAMPLE
    values = {"tr": e["tr"] / period, "ta": e["ta"] / period, "b": e["b"], "s": e["s"], "g": 1.0 / half,
              "a_pair": e["a_pair"], "a_cross": 0.0, "o": 0.0}
    return np.concatenate([np.full(p.size, values[p.name]) for p in net.layout])
