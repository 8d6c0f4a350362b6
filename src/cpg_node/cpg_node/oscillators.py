"""Seed 001's oscillator models (Van der Pol, Rayleigh, Duffing, Matsuoka) as the head MCU's CPG.

Each model is a double chain of 2N = 14 oscillators with seed 000's topology (fig. 5:
oscillator i receives from its chain neighbours i−1, i+1 and from its partner N+i in
the other chain), behind the same contract as :class:`cpg_node.model.FloatCpg`
(``set_params(GaitParams)``, ``step()``, ``setpoints_rad``, ``params``), so
:class:`cpg_node.mcu.HeadMcu` runs any of them. ``phase`` (seed 000's own
amplitude-controlled phase oscillator, :mod:`cpg_node.model` and its fixed-point
twin) stays the default; the integer MCU arithmetic exists for it only: the models
here run explicit Euler in float64 on the MCU (with the substeps below).

Equations (seed 001, eqs. 2.1-2.7), in *fit time* τ: every model is written for a
1 Hz gait (``NOMINAL_FREQUENCY_HZ``) and run at ν by time scaling (below). For the
2-D models the state of oscillator i is (x_i, v_i = dx_i/dτ)::

    Van der Pol (2.1)   dv/dτ = −a (x² − p²) v − w² x                       + C_i
    Rayleigh    (2.3)   dv/dτ = −a (v² − p²) v − w² x                       + C_i
    Duffing     (2.4)   dv/dτ = −p v − q x − β x² − r x³ + s cos(ψ + ψ0_i)  + C_i

and for Matsuoka (2.5-2.7) the 2N oscillators are neurons (membrane x_i, fatigue
f_i, firing rate y_i = max(0, x_i)); left neuron i and right neuron N+i are the
thesis' two-neuron oscillator (fig. 2.3: mutual inhibition a = a12 = a21) of joint i::

    Tr dx_i/dτ = −x_i − a y_partner(i) + s − b f_i     (+ Tr G_i)
    Ta df_i/dτ = −f_i + y_i

Joint setpoints [rad], left minus right as seed 000's eq. 4, with the smoothed side
amplitudes ρ (below) and an output gain g::

    2-D models   φ_i = ρ_i (1 + g x_i) − ρ_{N+i} (1 + g x_{N+i})
    Matsuoka     φ_i = g (ρ_i y_i − ρ_{N+i} y_{N+i})

On a straight gait with anti-phase chains this is ρ_i g (x_i − x_{N+i}): the "1 +"
only gives the turning offset α_i (A_L − A_R) of seed eq. 5, as r(1 + cos θ) does in
the phase model; Matsuoka's y ≥ 0 are positive signals already, like r(1 + cos θ).

How the gait interface (ν, A_L/A_R, Φ, α_1) maps onto each model:

- ν, *frequency by time scaling*: the MCU integrates dz/dt = c·F(z) with c = ν/1 Hz.
  Every rate of the model (a, w, p, q, 1/Tr, 1/Ta, the couplings, the Duffing clock)
  is multiplied by c, so the waveform fitted at 1 Hz is kept exactly at every ν
  (an autonomous ODE under t → c t). All four models honour ν this way, also where
  their own frequency depends on every parameter (Matsuoka, a relaxed Van der Pol).
  The Duffing forcing frequency ω is the gait's 2πν itself: its clock ψ advances by
  2πν dt (a state, so a jump in ν never jumps the forcing's phase).
- A_L, A_R and α_1, *amplitude by output gain*: R_i = α_i A_L, R_{N+i} = α_i A_R
  as in seed 000, smoothed by seed eq. 3's critically damped amplitude equation
  (ρ̈ = a_ρ (a_ρ/4 (R − ρ) − ρ̇), a_ρ = 100 /s, Euler at 10 ms like the phase model),
  so a jump in A or α_1 moves ρ by at most |ΔR|/4 per tick. The models'
  own amplitude parameters (p, s, ...) are shape parameters fitted once; for
  Matsuoka the equations are positively homogeneous in (x, f, s), so its s and g
  are interchangeable and the thesis' s = 5 can stay. All four honour A_L, A_R, α_1.
- Φ, *phase lag via coupling*: C_i couples oscillator i to the phase-rotated state of
  each sender j (the seed's biases φ_ij = ±Δφ along the chains, π across)::

      C_i = Σ_j k_ij (ṽ_j − v_i),   ṽ_j = v_j cos φ_ij + Ω0 x_j sin φ_ij,   Ω0 = 2π rad/τ

  On a sinusoidal travelling wave x_j(τ) = X cos(Ω0 τ + θ_j), ṽ_j is the velocity
  that j had φ_ij earlier, so C_i = 0 when θ_j − θ_i = φ_ij: the wave of Φ is a
  solution of the coupled chain, and averaging (x = X cos(Ω0 τ + θ)) gives
  dθ_i/dτ = Σ_j (k_ij/2) sin(θ_j − θ_i − φ_ij): seed eq. 3's phase coupling with
  w = k/2 (the defaults k = 8 are the seed's w = 4). The weights are k_chain on
  the chain links and k_contra across. For Matsuoka the pair of a joint is one
  oscillator already, so only the chain links couple, through the joint's membrane
  difference m_k = x_k − x_{N+k} and its rate ṁ_k (the uncoupled right-hand side):
  G_k = ±(κ/2) Σ_j (m̃_j − m_k) with m̃_j = m_j cos φ_kj − (ṁ_j/Ω0) sin φ_kj, + on
  the left neuron and − on the right one. Where the limit cycle is far from a
  sine (a relaxation Van der Pol, Matsuoka) the rotation is only approximately a
  time shift and the locked lag departs from Φ (most for the thesis' Matsuoka
  example; a Matsuoka fitted to a sine comes closer).
  All four honour Φ and its sign at steady state. In a large jump of Φ the mismatched dissipative coupling
  damps every oscillator (≈ (k/2)(1 − cos δ) per link for a lag error δ) while the
  phases re-lock: the forced Duffing and the strongly self-exciting Matsuoka keep
  their amplitude, but a sine-like Van der Pol or Rayleigh (small a p², whose
  amplitude regrows at only a p²/2 per unit τ) loses its wave for seconds (the
  oscillators study measures both; the phase model keeps amplitude and phase apart).
  The Duffing forcing carries the wave too: ψ0_i is the phase model's start pattern
  (−(i−1)Δφ on the left, +π on the right), so a jump of Φ jumps the forcing's phase
  offsets; x is a second-order state, so the setpoints stay continuous.

What the OCR of seed 001 left to reasoning (and what was concluded):

- Coupling, eq. 2.2 versus Appendix B's code. Eq. 2.2 adds the connected
  oscillators' outputs times a gain to the equation (ẍ + a(x² − p²)ẋ + Σ w_i² x_i
  + Σ w_i² f_i = 0, i = 0 being the oscillator's own w²x). The code instead feeds
  ``neuronInter = k*neuronOut`` into the damping, a(p² − (k x)_i²) ẋ_i, a different
  model (with k = I it is eq. 2.1). Neither form sets a phase lag: averaging the
  additive position term k x_j gives dθ_i/dτ ∝ cos(θ_j − θ_i), the same on both
  oscillators, so their phase difference does not move at first order; the damping
  form acts on amplitudes only. We keep eq. 2.2's place (an additive term in ẍ) and
  its text ("including the outputs of the connected oscillator ... affected by a
  gain factor"), and make the term dissipative and phase-rotated (C_i above) so
  that Φ maps onto it. The Duffing code's product coupling −(k x)_i x_j is replaced
  by the same C_i. Eq. 2.5's sum "j = 1 .. j = i" reads as the sum over the other
  neurons j ≠ i (the code's a·y uses a full matrix); here only the partner inhibits.
- Appendix B's Rayleigh code feeds the velocities (y(2), y(4), ...) to the coupling,
  consistent with Rayleigh's damping on ẋ; its printed dy(2) line is Van der Pol's
  (a copy in the OCR) and eq. 2.3 is used.
- Rayleigh/Van der Pol parameter names: w is the "input gain" of the text, i.e. the
  linear frequency (rad/τ); a > 0 and p as printed.
- Duffing: eq. 2.4 is a *forced* oscillator (s cos ωt): its periodic response is
  entrained to ω, which is why ν maps onto ω. β x² breaks x → −x symmetry; the
  left-minus-right output cancels its even harmonics.
- Matsuoka's example (fig. 2.4: Tr = 1, Ta = 12, b = 2.5, a12 = a21 = 1.5, s = 5)
  is in seconds; its period is ``MATSUOKA_EXAMPLE_PERIOD_S``, so the default
  here is that example time-scaled to 1 Hz: Tr = 1/T, Ta = 12/T, the rest as printed.
- Table 4.4's parameter counts (28, 28, 44, 76) belong to the thesis' humanoid hip
  network of Appendix B (4 oscillators): 28 = 4 × (a, p, w) + a 4 × 4 coupling matrix k
  for Van der Pol and Rayleigh. Duffing's 44 would need 7 parameters per oscillator
  beside k (the code shows 6: p, q, b, r, s, w) and Matsuoka's 76 fits neither 8 neurons
  × (Tr, Ta, b, s) + an 8 × 8 matrix (96) nor any other split of the code's arrays: we
  do not reconcile them. Our 7 joints all carry one waveform (α_i scales it, Φ shifts
  it), so the shape parameters are shared along the chain and counted per model
  (6, 6, 8, 7).

Integration on the MCU: explicit Euler of dz/dt = c F(z) with ``Model.substeps`` equal
steps per 10 ms tick (float64; the integer arithmetic of :mod:`cpg_node.fixed_point`
exists for ``phase`` only). One step per tick is too inaccurate for every model here:
Euler adds a negative damping ≈ Ω²h/2 to an oscillation of Ω rad/s (harmonic
oscillator: |1 + iΩh| > 1 per step), 0.2 /s at 1 Hz and 1.8 /s at 3 Hz with h = 10 ms,
which inflates a weakly damped cycle (Van der Pol at small a p²) and shifts its
frequency; a Duffing with p below it would grow without bound; and
Matsuoka's neurons are stiff, stable only for c h / Tr < 2 (the box's Tr = 0.02 τ at
3 Hz: h < 13 ms, accurate only well below). Each model's substeps bring the Euler
error (max |Euler − RK45| over two cycles from the same state on the cycle, over the
largest setpoint) to a few percent, several times below one step per tick; the tests
bound it at 1 and 3 Hz. The remaining error is first order in h and mostly a phase drift.
:func:`reference_trajectory` is the float64 reference (scipy's RK45, rtol 1e-10).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping

import numpy as np

from cpg_node.model import AMPLITUDE_RATE, TOPOLOGY, CpgContract, target_amplitudes
from lab_core.gait import GaitParams
from lab_core.robot import CONTROL_PERIOD_S, N_JOINTS

OSCILLATOR_NAMES: tuple[str, ...] = ("phase", "van_der_pol", "rayleigh", "duffing", "matsuoka")
"""Values of the MCU's ``oscillator`` setting; ``phase`` is seed 000's model (the default)."""

NOMINAL_FREQUENCY_HZ: float = 1.0
"""The gait frequency that the models' parameters are written for: time scale c = ν / this."""

OMEGA0: float = 2.0 * math.pi * NOMINAL_FREQUENCY_HZ
"""Ω0, the nominal angular frequency in fit time [rad/τ]."""

MATSUOKA_EXAMPLE_PERIOD_S: float = 17.5765
"""Period of the thesis' two-neuron Matsuoka example (Tr = 1 s, Ta = 12 s, b = 2.5, a = 1.5,
s = 5) [s], measured with RK45 (rtol 1e-10) from the zero-crossings of y1 − y2 (a test checks it)."""

N_OSC = 2 * N_JOINTS
_PARTNER = (np.arange(N_OSC) + N_JOINTS) % N_OSC
_INPUTS = [
    [(int(TOPOLOGY.senders[i, s]), int(TOPOLOGY.cross[i, s])) for s in range(TOPOLOGY.senders.shape[1])
     if TOPOLOGY.weights[i, s] > 0]
    for i in range(N_OSC)
]
"""Per oscillator, its (sender, is_cross) inputs in the slot order of the topology."""


def validate_oscillator(name: object) -> str:
    """``name`` if it is one of :data:`OSCILLATOR_NAMES`.

    Raises:
        ValueError: naming the value and the allowed ones.
    """
    if not isinstance(name, str) or name not in OSCILLATOR_NAMES:
        raise ValueError(f"oscillator = {name!r} is not a known oscillator model, allowed: {', '.join(OSCILLATOR_NAMES)}")
    return name


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One parameter of a model, in fit time (1 Hz gait).

    Attributes:
        name: as in seed 001's equations.
        default: the value a model runs with unless fitted.
        lower, upper: the box the genetic algorithm searches (inclusive).
        log: search on a log scale (positive rates and gains).
        text: meaning and unit.
    """

    name: str
    default: float
    lower: float
    upper: float
    log: bool
    text: str

    def __post_init__(self) -> None:
        if not (self.lower <= self.default <= self.upper) or (self.log and self.lower <= 0.0):
            raise ValueError(f"parameter {self.name}: need lower <= default <= upper (and lower > 0 on a log "
                             f"scale), got {self.lower}, {self.default}, {self.upper}")


@dataclasses.dataclass(frozen=True)
class GaitTerms:
    """What a gait sets in every model (arrays read-only, shared through a cache).

    Attributes:
        time_scale: c = ν / 1 Hz [1].
        targets: R [rad], shape (2N,).
        phase0: the wave's phase pattern [rad], shape (2N,): −(i−1)Δφ left, +π right.
        coupling: (4N, 4N) matrix M with [C_chain | C_contra] = [x | v] @ M, the rotated
            coupling C_i of the module doc split by link type (weights 1).
        joint_x, joint_rate: (2N, 2N) matrices of Matsuoka's chain drive: the neurons' rates
            get (κ/2)(x @ joint_x + ẋ @ joint_rate).
    """

    time_scale: float
    targets: np.ndarray
    phase0: np.ndarray
    coupling: np.ndarray
    joint_x: np.ndarray
    joint_rate: np.ndarray


@functools.lru_cache(maxsize=32)
def gait_terms(params: GaitParams) -> GaitTerms:
    """The :class:`GaitTerms` of a gait (cached; gaits are frozen and hashable)."""
    n = N_OSC
    biases = TOPOLOGY.biases_rad(params)
    coupling = np.zeros((2 * n, 2 * n))
    for i, inputs in enumerate(_INPUTS):
        for slot, (j, cross) in enumerate(inputs):
            col = i + n * cross
            phi = float(biases[i, slot])
            coupling[j, col] += OMEGA0 * math.sin(phi)  # x_j
            coupling[n + j, col] += math.cos(phi)  # v_j
            coupling[n + i, col] -= 1.0  # − v_i
    drive_x, drive_rate = np.zeros((n, N_JOINTS)), np.zeros((n, N_JOINTS))
    for k in range(N_JOINTS):  # the left rows: chain inputs j = k ± 1 with their biases
        for slot, (j, cross) in enumerate(_INPUTS[k]):
            if cross:
                continue
            phi = float(biases[k, slot])
            for neuron, sign in ((j, 1.0), (j + N_JOINTS, -1.0)):  # m_j = x_j − x_{N+j}
                drive_x[neuron, k] += sign * math.cos(phi)
                drive_rate[neuron, k] -= sign * math.sin(phi) / OMEGA0
            drive_x[k, k] -= 1.0  # − m_k
            drive_x[k + N_JOINTS, k] += 1.0
    to_neurons = np.hstack([np.eye(N_JOINTS), -np.eye(N_JOINTS)])  # + left, − right
    dphi = 2.0 * math.pi * params.phase_lag_cycles / N_JOINTS
    left = -dphi * np.arange(N_JOINTS)
    arrays = (target_amplitudes(params), np.concatenate([left, left + math.pi]), coupling,
              drive_x @ to_neurons, drive_rate @ to_neurons)
    for a in arrays:
        a.flags.writeable = False
    return GaitTerms(params.frequency_hz / NOMINAL_FREQUENCY_HZ, *arrays)


Params = Mapping[str, np.ndarray]


class Model(ABC):
    """A model's equations, vectorized over a leading batch axis (a GA population, or 1 on the MCU).

    ``values`` arrays have shape (B, n_parameters) in the order of ``parameters``;
    :meth:`prepare` turns them into the columns (B, 1) the equations use. The state
    of every model is two arrays (B, 2N) (x, v = dx/dτ; Matsuoka: x, f) and the
    Duffing clock ψ (B,), carried by every model.
    """

    name: str = ""
    parameters: tuple[Parameter, ...] = ()
    substeps: int = 1

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def prepare(self, values: np.ndarray) -> dict[str, np.ndarray]:
        """Parameter name -> column (B, 1) of ``values`` (B, n), plus derived constants."""
        values = np.atleast_2d(np.asarray(values, dtype=float))
        return {p.name: values[:, k, None] for k, p in enumerate(self.parameters)}

    @abstractmethod
    def derivative(self, x: np.ndarray, v: np.ndarray, psi: np.ndarray, par: Params,
                   terms: GaitTerms) -> tuple[np.ndarray, np.ndarray]:
        """(dx/dτ, dv/dτ) in fit time, each (B, 2N)."""

    @abstractmethod
    def initial(self, par: Params, terms: GaitTerms) -> tuple[np.ndarray, np.ndarray]:
        """A start state near the limit cycle with the wave's phase pattern, each (B, 2N)."""

    def output(self, x: np.ndarray, v: np.ndarray, par: Params, rho: np.ndarray) -> np.ndarray:
        """Joint setpoints [rad] (B, N) from the state and the smoothed side amplitudes ρ (B, 2N)."""
        side = rho * (1.0 + par["gain"] * x)
        return side[:, :N_JOINTS] - side[:, N_JOINTS:]


def _coupling(x: np.ndarray, v: np.ndarray, par: Params, terms: GaitTerms) -> np.ndarray:
    """C_i = Σ_j k_ij (ṽ_j − v_i), ṽ_j = v_j cos φ_ij + Ω0 x_j sin φ_ij, shape (B, 2N)."""
    both = np.concatenate([x, v], axis=1) @ terms.coupling
    return par["k_chain"] * both[:, :N_OSC] + par["k_contra"] * both[:, N_OSC:]


_COUPLING_PARAMETERS = (
    Parameter("k_chain", 8.0, 0.5, 40.0, True, "coupling weight along the chains [1/τ] (seed w = k/2)"),
    Parameter("k_contra", 8.0, 0.5, 40.0, True, "coupling weight between the chains [1/τ]"),
)


def _on_circle(amplitude: np.ndarray, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x = X cos θ, v = −Ω0 X sin θ for amplitudes (B, 1) and phases (2N,) or (B, 2N)."""
    return amplitude * np.cos(phase), -OMEGA0 * amplitude * np.sin(phase)


class VanDerPol(Model):
    """Eq. 2.1 with the coupling C_i: dv/dτ = −a (x² − p²) v − w² x + C_i.

    Defaults: a = 1, p = 1, w = 2π (ε = a p²/w = 0.16: nearly a sine of amplitude ≈ 2p),
    g = 1/2, so that g (x_i − x_{N+i}) peaks near 2.
    """

    name = "van_der_pol"
    parameters = (
        Parameter("a", 1.0, 0.05, 20.0, True, "damping coefficient [1/τ per unit x²]"),
        Parameter("p", 1.0, 0.2, 2.0, True, "amplitude of the resistance (limit cycle ≈ 2p for small a p²/w)"),
        Parameter("w", OMEGA0, 0.5 * OMEGA0, 2.0 * OMEGA0, True, "linear frequency [rad/τ]"),
        *_COUPLING_PARAMETERS,
        Parameter("gain", 0.5, 0.05, 5.0, True, "output gain g [1/unit x]"),
    )
    substeps = 10

    def prepare(self, values):
        par = super().prepare(values)
        par["p2"], par["w2"] = par["p"] ** 2, par["w"] ** 2
        return par

    def derivative(self, x, v, psi, par, terms):
        dv = -par["a"] * (x * x - par["p2"]) * v - par["w2"] * x + _coupling(x, v, par, terms)
        return v, dv

    def initial(self, par, terms):
        return _on_circle(2.0 * par["p"], terms.phase0)


class Rayleigh(Model):
    """Eq. 2.3 with the coupling C_i: dv/dτ = −a (v² − p²) v − w² x + C_i.

    Its velocity obeys a Van der Pol equation (differentiate, u = √3 v:
    ü + a(u² − p²) u̇ + w² u = 0), so for small a p²/w the velocity amplitude is
    2p/√3 and the position amplitude 2p/(√3 w). Defaults: a = 1, p = 1, w = 2π,
    g = √3 w/(2p) ≈ 5.44 (g x peaks near 1).
    """

    name = "rayleigh"
    parameters = (
        Parameter("a", 1.0, 0.05, 20.0, True, "damping coefficient [τ per unit v²]"),
        Parameter("p", 1.0, 0.2, 2.0, True, "velocity scale of the resistance (velocity cycle ≈ 2p/√3)"),
        Parameter("w", OMEGA0, 0.5 * OMEGA0, 2.0 * OMEGA0, True, "linear frequency [rad/τ]"),
        *_COUPLING_PARAMETERS,
        Parameter("gain", math.sqrt(3.0) * OMEGA0 / 2.0, 0.5, 100.0, True, "output gain g [1/unit x]"),
    )
    substeps = 10

    def prepare(self, values):
        par = super().prepare(values)
        par["p2"], par["w2"] = par["p"] ** 2, par["w"] ** 2
        return par

    def derivative(self, x, v, psi, par, terms):
        dv = -par["a"] * (v * v - par["p2"]) * v - par["w2"] * x + _coupling(x, v, par, terms)
        return v, dv

    def initial(self, par, terms):
        return _on_circle(2.0 * par["p"] / (math.sqrt(3.0) * par["w"]), terms.phase0)


class Duffing(Model):
    """Eq. 2.4 with the coupling C_i: dv/dτ = −p v − q x − β x² − r x³ + s cos(ψ + ψ0_i) + C_i.

    ψ advances by Ω0 per unit τ (2πν in real time): the forcing is the gait's clock.
    Defaults: p = 4, q = 80 (natural frequency 1.42 Hz, above the forcing, where a
    hardening spring keeps the response single-valued), β = 0, r = 10, s = 48 (the
    linear response amplitude s/√((q − Ω0²)² + (pΩ0)²) ≈ 1), g = 1.
    """

    name = "duffing"
    parameters = (
        Parameter("p", 4.0, 0.2, 40.0, True, "damping [1/τ]"),
        Parameter("q", 80.0, 4.0, 400.0, True, "stiffness, natural frequency² [rad²/τ²]"),
        Parameter("beta", 0.0, -40.0, 40.0, False, "quadratic nonlinearity β [1/τ² per unit x]"),
        Parameter("r", 10.0, 0.0, 400.0, False, "cubic nonlinearity [1/τ² per unit x²] (hardening)"),
        Parameter("s", 48.0, 2.0, 400.0, True, "forcing amplitude [1/τ²]"),
        *_COUPLING_PARAMETERS,
        Parameter("gain", 1.0, 0.01, 10.0, True, "output gain g [1/unit x]"),
    )
    substeps = 5

    def derivative(self, x, v, psi, par, terms):
        forcing = par["s"] * np.cos(psi[:, None] + terms.phase0)
        dv = forcing - par["p"] * v - (par["q"] + (par["beta"] + par["r"] * x) * x) * x
        return v, dv + _coupling(x, v, par, terms)

    def initial(self, par, terms):
        # the linear steady response x = X cos(ψ0 − δ), entrained to the forcing
        detune = par["q"] - OMEGA0**2
        amplitude = par["s"] / np.hypot(detune, par["p"] * OMEGA0)
        return _on_circle(amplitude, terms.phase0 - np.arctan2(par["p"] * OMEGA0, detune))


class Matsuoka(Model):
    """Eqs. 2.5-2.7: neurons i and N+i form the two-neuron oscillator of joint i (see the module doc).

    Defaults: the thesis' fig. 2.4 example (Tr = 1, Ta = 12, b = 2.5, a = 1.5, s = 5)
    time-scaled to a 1 Hz period (Tr = 1/T, Ta = 12/T with T = ``MATSUOKA_EXAMPLE_PERIOD_S``),
    κ = 8, g = 2 / max|y_1 − y_2| of that cycle (2/2.567).
    """

    name = "matsuoka"
    parameters = (
        Parameter("Tr", 1.0 / MATSUOKA_EXAMPLE_PERIOD_S, 0.02, 1.0, True, "rise time constant [τ]"),
        Parameter("Ta", 12.0 / MATSUOKA_EXAMPLE_PERIOD_S, 0.04, 5.0, True, "adaptation time constant [τ]"),
        Parameter("b", 2.5, 0.0, 10.0, False, "fatigue (adaptation) weight [1]"),
        Parameter("a", 1.5, 0.1, 6.0, False, "mutual inhibition a12 = a21 [1]"),
        Parameter("s", 5.0, 0.5, 20.0, True, "tonic input [1]"),
        Parameter("kappa", 8.0, 0.5, 40.0, True, "chain coupling weight κ [1/τ]"),
        Parameter("gain", 2.0 / 2.567, 0.01, 10.0, True, "output gain g [1/unit y]"),
    )
    substeps = 5

    def prepare(self, values):
        par = super().prepare(values)
        par["inv_tr"], par["inv_ta"], par["half_kappa"] = 1.0 / par["Tr"], 1.0 / par["Ta"], 0.5 * par["kappa"]
        return par

    def derivative(self, x, v, psi, par, terms):
        y = np.maximum(x, 0.0)
        dx = (par["s"] - x - par["a"] * y[:, _PARTNER] - par["b"] * v) * par["inv_tr"]
        dx = dx + par["half_kappa"] * (x @ terms.joint_x + dx @ terms.joint_rate)
        return dx, (y - v) * par["inv_ta"]

    def initial(self, par, terms):
        # around the symmetric equilibrium x* = f* = s / (1 + a + b), pushed along the wave
        rest = par["s"] / (1.0 + par["a"] + par["b"])
        x = rest * (1.0 + np.cos(terms.phase0))
        return x, np.broadcast_to(rest, x.shape).copy()

    def output(self, x, v, par, rho):
        y = np.maximum(x, 0.0) * rho
        return par["gain"] * (y[:, :N_JOINTS] - y[:, N_JOINTS:])


MODELS: dict[str, Model] = {m.name: m for m in (VanDerPol(), Rayleigh(), Duffing(), Matsuoka())}
"""The four models of seed 001 by their ``oscillator`` name, in the order of table 4.4."""
MODELS = {name: MODELS[name] for name in ("van_der_pol", "rayleigh", "matsuoka", "duffing")}


def get_model(name: str) -> Model:
    """The model called ``name`` (any of :data:`OSCILLATOR_NAMES` but ``phase``)."""
    if validate_oscillator(name) == "phase":
        raise ValueError("oscillator = 'phase' is seed 000's model (cpg_node.model), not one of seed 001's")
    return MODELS[name]


@dataclasses.dataclass(frozen=True)
class OscillatorConfig:
    """A model and its parameter values (fit time, see the module doc).

    Attributes:
        model: one of the seed 001 models' names.
        values: the parameters in the model's order.
    """

    model: str
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        m = get_model(self.model)
        values = tuple(float(v) for v in self.values)
        if len(values) != len(m.parameters):
            raise ValueError(f"{self.model}: {len(values)} values for the parameters {', '.join(m.parameter_names)}")
        for p, v in zip(m.parameters, values, strict=True):
            if not math.isfinite(v) or (p.log and v <= 0.0):
                raise ValueError(f"{self.model}: {p.name} = {v!r} must be finite" + (" and > 0" if p.log else ""))
        object.__setattr__(self, "values", values)

    @classmethod
    def default(cls, model: str) -> OscillatorConfig:
        """The model's default parameters."""
        return cls(model, tuple(p.default for p in get_model(model).parameters))

    @classmethod
    def from_dict(cls, model: str, values: Mapping[str, float]) -> OscillatorConfig:
        """From {parameter name: value}; every parameter must be given."""
        names = get_model(model).parameter_names
        missing, extra = set(names) - set(values), set(values) - set(names)
        if missing or extra:
            raise ValueError(f"{model}: parameters missing {sorted(missing)}, unknown {sorted(extra)}")
        return cls(model, tuple(values[n] for n in names))

    def as_dict(self) -> dict[str, float]:
        """{parameter name: value}."""
        return dict(zip(get_model(self.model).parameter_names, self.values, strict=True))

    @property
    def spec(self) -> Model:
        """The model's equations."""
        return get_model(self.model)


@dataclasses.dataclass
class BatchState:
    """The MCU's state for a batch of B configurations (advanced in place by :func:`euler_tick`).

    Attributes:
        x, v: the oscillator states (B, 2N) (Matsuoka: membrane x, fatigue f).
        psi: the Duffing clock [rad] (B,), kept in [0, 2π).
        rho, drho: smoothed side amplitudes [rad] and their rates [rad/s] (B, 2N).
    """

    x: np.ndarray
    v: np.ndarray
    psi: np.ndarray
    rho: np.ndarray
    drho: np.ndarray

    def copy(self) -> BatchState:
        return BatchState(*(a.copy() for a in dataclasses.astuple(self)))


def initial_batch(model: Model, par: Params, gait: GaitParams, *, converged: bool = False) -> BatchState:
    """Start state: near the limit cycle with the gait's wave, ψ = 0; ρ = 0 (boot: the setpoints
    grow smoothly from 0 like the phase model's) or ρ = R (``converged``)."""
    terms = gait_terms(gait)
    x, v = (np.array(np.broadcast_to(a, np.broadcast_shapes(*(b.shape for b in par.values()), (1, N_OSC))),
                     dtype=float) for a in model.initial(par, terms))
    b = x.shape[0]
    rho = np.tile(terms.targets, (b, 1)) if converged else np.zeros((b, N_OSC))
    return BatchState(x, v, np.zeros(b), rho, np.zeros((b, N_OSC)))


def euler_tick(model: Model, state: BatchState, par: Params, gait: GaitParams,
               dt_s: float = CONTROL_PERIOD_S, substeps: int | None = None) -> None:
    """One MCU tick in place: ``substeps`` explicit Euler steps of dz/dt = c F(z), then one of the amplitudes."""
    terms = gait_terms(gait)
    n = model.substeps if substeps is None else substeps
    h = terms.time_scale * dt_s / n  # in fit time
    x, v, psi = state.x, state.v, state.psi
    for _ in range(n):
        dx, dv = model.derivative(x, v, psi, par, terms)
        x = x + h * dx
        v = v + h * dv
        psi = psi + h * OMEGA0
    state.x, state.v, state.psi = x, v, psi % (2.0 * math.pi)
    rho, drho = state.rho, state.drho
    ddrho = AMPLITUDE_RATE * (AMPLITUDE_RATE / 4.0 * (terms.targets - rho) - drho)
    state.rho = rho + dt_s * drho
    state.drho = drho + dt_s * ddrho


def euler_setpoints(model: Model, state: BatchState, par: Params, gait: GaitParams, n_ticks: int,
                    dt_s: float = CONTROL_PERIOD_S, substeps: int | None = None) -> np.ndarray:
    """Setpoints after each of ``n_ticks`` ticks [rad], shape (B, n_ticks, N); advances ``state``."""
    out = np.empty((state.x.shape[0], n_ticks, N_JOINTS))
    for k in range(n_ticks):
        euler_tick(model, state, par, gait, dt_s, substeps)
        out[:, k] = model.output(state.x, state.v, par, state.rho)
    return out


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """A float64 reference run sampled at the ticks k·dt, k = 1..T.

    Attributes:
        x, v: oscillator states (T, 2N) (Matsuoka: membrane x, fatigue f).
        rho: smoothed side amplitudes [rad] (T, 2N).
        setpoints: joint setpoints [rad] (T, N).
    """

    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    setpoints: np.ndarray


def reference_trajectory(config: OscillatorConfig, gait: GaitParams, state: BatchState, n_ticks: int,
                         dt_s: float = CONTROL_PERIOD_S, rtol: float = 1e-10, atol: float = 1e-12) -> Trajectory:
    """The float64 reference: the same equations (oscillators, clock and amplitudes) by scipy's RK45
    from ``state`` (B = 1), sampled at the ticks k·dt_s, k = 1..n_ticks. ``state`` is not changed."""
    from scipy.integrate import solve_ivp

    model = config.spec
    par = model.prepare(np.array([config.values]))
    terms = gait_terms(gait)
    c, n = terms.time_scale, N_OSC

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        dx, dv = model.derivative(y[None, :n], y[None, n: 2 * n], y[2 * n: 2 * n + 1], par, terms)
        rho, drho = y[2 * n + 1: 3 * n + 1], y[3 * n + 1:]
        ddrho = AMPLITUDE_RATE * (AMPLITUDE_RATE / 4.0 * (terms.targets - rho) - drho)
        return np.concatenate([c * dx[0], c * dv[0], [c * OMEGA0], drho, ddrho])

    y0 = np.concatenate([state.x[0], state.v[0], state.psi[:1], state.rho[0], state.drho[0]])
    times = dt_s * np.arange(1, n_ticks + 1)
    sol = solve_ivp(rhs, (0.0, times[-1]), y0, method="RK45", t_eval=times, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"RK45 failed: {sol.message}")
    y = sol.y.T
    x, v, rho = y[:, :n], y[:, n: 2 * n], y[:, 2 * n + 1: 3 * n + 1]
    return Trajectory(x, v, rho, model.output(x, v, {k: a[:1] for k, a in par.items()}, rho))


def reference_setpoints(config: OscillatorConfig, gait: GaitParams, state: BatchState, n_ticks: int,
                        dt_s: float = CONTROL_PERIOD_S) -> np.ndarray:
    """The float64 reference's setpoints [rad] (n_ticks, N) (see :func:`reference_trajectory`)."""
    return reference_trajectory(config, gait, state, n_ticks, dt_s).setpoints


class OscillatorCpg(CpgContract):
    """One of seed 001's models as the head MCU's CPG: the contract of :class:`cpg_node.model.FloatCpg`.

    ``set_params(p)`` stores a gait that the next ``step()`` uses; ``step()`` advances
    one 10 ms tick (float64 explicit Euler, the model's ``substeps`` steps); ``setpoints_rad``
    are the outputs of the current state. Parameter changes never reset the state.
    """

    def __init__(self, params: GaitParams, config: OscillatorConfig | str, dt_s: float = CONTROL_PERIOD_S) -> None:
        """Start at the boot state of ``params`` with the model ``config`` (a name: its defaults).

        Raises:
            ValueError: for an unknown model, or unless 0 < dt_s < 20 ms (the amplitude equation's Euler bound).
        """
        if isinstance(config, str):
            config = OscillatorConfig.default(config)
        if not (math.isfinite(dt_s) and 0.0 < dt_s < 2.0 / AMPLITUDE_RATE):
            raise ValueError(f"dt_s = {dt_s!r} must satisfy 0 < dt_s < {2.0 / AMPLITUDE_RATE} s")
        self._config = config
        self._model = config.spec
        self._par = self._model.prepare(np.array([config.values]))
        self._dt_s = float(dt_s)
        self._params = params
        self.reset()

    @property
    def config(self) -> OscillatorConfig:
        """The model and its parameters."""
        return self._config

    @property
    def state(self) -> BatchState:
        """A copy of the current state (B = 1)."""
        return self._state.copy()

    @property
    def setpoints_rad(self) -> np.ndarray:
        """Joint setpoints of the current state [rad], shape (N,), head to tail."""
        s = self._state
        return self._model.output(s.x, s.v, self._par, s.rho)[0]

    def reset(self) -> None:
        """Back to the boot state of the current gait (ρ = 0) and tick 0; the gait is kept."""
        self._state = initial_batch(self._model, self._par, self._params)
        self._tick = 0

    def step(self) -> None:
        """Advance one tick."""
        euler_tick(self._model, self._state, self._par, self._params, self._dt_s)
        self._tick += 1
