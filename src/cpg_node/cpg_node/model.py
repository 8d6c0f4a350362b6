"""The CPG of seed eq. 3-4 (double chain of amplitude-controlled phase oscillators)
and its float64 reference integrator.

Equations (2N oscillators; left chain i = 1..N, right chain N+1..2N, head to tail)::

    dθ_i/dt   = 2πν + Σ_{j ∈ in(i)} w_ij sin(θ_j − θ_i − φ_ij)        (3)
    d²r_i/dt² = a (a/4 (R_i − r_i) − dr_i/dt)
    x_i       = r_i (1 + cos θ_i)
    φ_i       = x_i − x_{N+i}        setpoint of joint i [rad]        (4)

θ [rad] phase, r [rad] amplitude, w_ij = ``COUPLING_WEIGHT`` = 4 /s on every
connection, a = ``AMPLITUDE_RATE`` = 100 /s. Oscillator i receives from its chain
neighbours i−1 and i+1 and from its partner in the other chain (seed fig. 5:
oscillator 2 receives from 1, 3 and 9). The phase biases are φ_{i,i−1} = +Δφ
(descending: from the head side), φ_{i,i+1} = −Δφ (ascending) and π across the
chain. The coupling is the seed's (eq. 3 and its appendix eq. 7): the weights are
not multiplied by the sender's amplitude r_j, so the phases lock at any amplitude,
zero included.

Limit cycle (seed eq. 5; its OCR lost the signs, derived here). All oscillators
share ν, so the phase equations are solved by θ_j − θ_i = φ_ij on every
connection: the biases are consistent (around each square of the ladder the
±Δφ cancel and the two π add to 2π), every sine is sin 0 = 0 and θ̇_i = 2πν.
This locked state is stable: linearized, δθ̇ = −w L δθ with L the Laplacian of
the ladder graph, positive semi-definite with the common phase as its only null
direction. φ_{i+1,i} = +Δφ means θ_i − θ_{i+1} = Δφ, so with θ_1 = 2πνt + φ0::

    θ_i = 2πνt − (i−1)Δφ + φ0,     θ_{N+i} = θ_i + π.

The amplitude equation is linear, r̈ = −a ṙ − a²/4 (r − R), with the double root
−a/2: r → R critically damped, without overshoot. With R_i = α_i A_L,
R_{N+i} = α_i A_R and cos(θ + π) = −cos θ::

    φ_i(t) = α_i A_L (1 + cos θ_i) − α_i A_R (1 − cos θ_i)
           = α_i (A_L − A_R) + α_i (A_L + A_R) cos(2πνt − (i−1)Δφ + φ0).     (5)

So joint i+1 lags joint i by Δφ = 2πΦ/N: a head-to-tail wave for Φ > 0. Writing
(i−1) instead of the seed's i only moves φ0 to joint 1's phase.

Explicit Euler keeps this limit cycle exactly: at the locked state every phase
advances by 2πν·dt per step and (r, ṙ) = (R, 0) is a fixed point. The Euler
amplitude map has the double eigenvalue 1 − a·dt/2, so it converges without
overshoot for a·dt < 2 (0.5 at the MCU's a·dt = 1).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from lab_core.gait import GaitParams
from lab_core.robot import CONTROL_PERIOD_S, N_JOINTS

COUPLING_WEIGHT: float = 4.0
"""w_ij on every connection [1/s]."""

AMPLITUDE_RATE: float = 100.0
"""a, the amplitude convergence rate [1/s] (double pole at −a/2)."""

TWO_PI = 2.0 * math.pi

MAX_INPUTS = 3
"""Inbound connections per oscillator: two chain neighbours and the partner."""


@dataclasses.dataclass(frozen=True, eq=False)
class Topology:
    """Inbound connections of the double chain, padded to ``MAX_INPUTS`` per oscillator.

    Row k lists oscillator k's senders (0-based: left chain 0..N−1, right N..2N−1).
    Padding entries point at k itself with weight 0, so vectorized sums ignore them.

    Attributes:
        n_joints: N.
        senders: (2N, 3) int, sender index j of each input.
        weights: (2N, 3) float, w_ij [1/s] (0 for padding).
        lag_sign: (2N, 3) int, +1 descending (φ_ij = +Δφ), −1 ascending (−Δφ), 0 otherwise.
        cross: (2N, 3) int, 1 for the left/right connection (φ_ij = π), 0 otherwise.
    """

    n_joints: int
    senders: np.ndarray
    weights: np.ndarray
    lag_sign: np.ndarray
    cross: np.ndarray

    def biases_rad(self, params: GaitParams) -> np.ndarray:
        """φ_ij [rad] of each input, shape (2N, 3)."""
        dphi = TWO_PI * params.phase_lag_cycles / self.n_joints
        return self.lag_sign * dphi + self.cross * math.pi


def build_topology(n_joints: int = N_JOINTS, weight: float = COUPLING_WEIGHT) -> Topology:
    """The double chain of seed fig. 5 with N = ``n_joints`` joints and w = ``weight`` [1/s]."""
    n_osc = 2 * n_joints
    senders = np.tile(np.arange(n_osc)[:, None], (1, MAX_INPUTS))
    weights = np.zeros((n_osc, MAX_INPUTS))
    lag_sign = np.zeros((n_osc, MAX_INPUTS), dtype=np.int64)
    cross = np.zeros((n_osc, MAX_INPUTS), dtype=np.int64)
    for side in (0, n_joints):
        for k in range(n_joints):
            i = side + k
            inputs = [(side + k - 1, 1, 0)] if k > 0 else []
            inputs += [(side + k + 1, -1, 0)] if k < n_joints - 1 else []
            inputs.append(((i + n_joints) % n_osc, 0, 1))
            for slot, (j, sign, is_cross) in enumerate(inputs):
                senders[i, slot], weights[i, slot] = j, weight
                lag_sign[i, slot], cross[i, slot] = sign, is_cross
    for array in (senders, weights, lag_sign, cross):
        array.flags.writeable = False
    return Topology(n_joints, senders, weights, lag_sign, cross)


TOPOLOGY: Topology = build_topology()


@dataclasses.dataclass(frozen=True)
class CpgState:
    """State of the 2N oscillators (arrays of shape (2N,), made read-only on construction).

    Attributes:
        theta: θ [rad], kept in [0, 2π) by the integrator.
        r: amplitude r [rad].
        dr: dr/dt [rad/s].
    """

    theta: np.ndarray
    r: np.ndarray
    dr: np.ndarray

    def __post_init__(self) -> None:
        for array in (self.theta, self.r, self.dr):
            array.flags.writeable = False


def initial_state(n_joints: int = N_JOINTS, params: GaitParams | None = None) -> CpgState:
    """Deterministic start: phases on the travelling wave of ``params``, r = dr/dt = 0.

    Left phases θ_i = −(i−1)·Δφ (0 for all without ``params``), right phases
    θ_{N+i} = θ_i + π: the phase pattern of the limit cycle (eq. 5), so the MCU
    boots straight into a travelling wave instead of a standing-wave transient of
    several seconds, which on the 15° slope lets the robot slide back faster than
    its wheels can recover. Anti-phase chains also avoid the unstable left/right
    equilibrium θ_{N+i} = θ_i. r = 0 makes the setpoints start at 0 rad and grow smoothly.
    """
    dphi = 0.0 if params is None else 2.0 * math.pi * params.phase_lag_cycles / n_joints
    left = np.mod(-dphi * np.arange(n_joints), 2.0 * math.pi)
    theta = np.concatenate([left, np.mod(left + math.pi, 2.0 * math.pi)])
    return CpgState(theta, np.zeros(2 * n_joints), np.zeros(2 * n_joints))


def target_amplitudes(params: GaitParams, n_joints: int = N_JOINTS) -> np.ndarray:
    """R_i = α_i A_L (left) and R_{N+i} = α_i A_R (right) [rad], shape (2N,)."""
    alphas = params.alphas(n_joints)
    return np.concatenate([alphas * params.amplitude_left_rad, alphas * params.amplitude_right_rad])


@functools.lru_cache(maxsize=16)
def _gait_terms(params: GaitParams, topology: Topology) -> tuple[float, np.ndarray, np.ndarray]:
    """(2πν [rad/s], φ_ij [rad], R [rad]) of a gait, computed once per gait and topology."""
    biases, targets = topology.biases_rad(params), target_amplitudes(params, topology.n_joints)
    # Shared by every caller through the cache, so nobody may write to them.
    biases.flags.writeable = targets.flags.writeable = False
    return TWO_PI * params.frequency_hz, biases, targets


def derivatives(
    state: CpgState, params: GaitParams, topology: Topology = TOPOLOGY
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Right-hand side of eq. 3: (dθ/dt [rad/s], dr/dt [rad/s], d²r/dt² [rad/s²])."""
    omega, biases, targets = _gait_terms(params, topology)
    theta = state.theta
    phase_error = theta[topology.senders] - theta[:, None] - biases
    dtheta = omega + (topology.weights * np.sin(phase_error)).sum(axis=1)
    ddr = AMPLITUDE_RATE * (AMPLITUDE_RATE / 4.0 * (targets - state.r) - state.dr)
    return dtheta, state.dr, ddr


def setpoints(state: CpgState) -> np.ndarray:
    """Joint setpoints φ_i = x_i − x_{N+i} of eq. 4 [rad], shape (N,), head to tail."""
    x = state.r * (1.0 + np.cos(state.theta))
    n_joints = x.size // 2
    return x[:n_joints] - x[n_joints:]


class CpgContract:
    """The one CPG contract the head MCU drives (seed 000's phase oscillators and seed 001's models).

    A subclass keeps ``_dt_s`` (its tick period), ``_params`` (the gait of the next
    step) and ``_tick``, and provides ``step()``, ``setpoints_rad`` and ``reset()``.
    """

    _dt_s: float
    _params: GaitParams
    _tick: int

    @property
    def dt_s(self) -> float:
        """Tick (integration) period [s]."""
        return self._dt_s

    @property
    def params(self) -> GaitParams:
        """The gait that the next step uses."""
        return self._params

    def set_params(self, params: GaitParams) -> None:
        """Use ``params`` from the next step on (the state is kept)."""
        self._params = params

    @property
    def tick(self) -> int:
        """Number of steps since construction or :meth:`reset`."""
        return self._tick


class FloatCpg(CpgContract):
    """float64 reference integrator: explicit Euler of eq. 3 at a fixed period.

    Same API as :class:`cpg_node.fixed_point.FixedPointCpg`: ``set_params(p)``
    stores a gait that the next ``step()`` uses; ``step()`` advances one period;
    ``setpoints_rad`` are the outputs of the current state (tick k after k steps).
    Parameter changes never reset the state, so the outputs stay continuous.
    """

    def __init__(self, params: GaitParams, dt_s: float = CONTROL_PERIOD_S, topology: Topology = TOPOLOGY) -> None:
        """Start at :func:`initial_state` with gait ``params``.

        Raises:
            ValueError: unless 0 < dt_s < 2/a (= 20 ms), where Euler converges
                to the amplitudes without overshoot.
        """
        if not (math.isfinite(dt_s) and 0.0 < dt_s < 2.0 / AMPLITUDE_RATE):
            raise ValueError(f"dt_s = {dt_s!r} must satisfy 0 < dt_s < {2.0 / AMPLITUDE_RATE} s")
        self._dt_s = float(dt_s)
        self._topology = topology
        self._params = params
        self.reset()

    @property
    def state(self) -> CpgState:
        """The current oscillator state (read-only)."""
        return self._state

    @property
    def setpoints_rad(self) -> np.ndarray:
        """Joint setpoints of the current state [rad], shape (N,), head to tail."""
        return setpoints(self._state)

    def reset(self) -> None:
        """Back to :func:`initial_state` of the current gait and tick 0; the gait is kept."""
        self._state = initial_state(self._topology.n_joints, self._params)
        self._tick = 0

    def step(self) -> None:
        """Advance one period dt_s with explicit Euler."""
        dt = self._dt_s
        dtheta, dr, ddr = derivatives(self._state, self._params, self._topology)
        s = self._state
        self._state = CpgState(np.mod(s.theta + dt * dtheta, TWO_PI), s.r + dt * dr, s.dr + dt * ddr)
        self._tick += 1
