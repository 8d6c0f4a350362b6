"""Gait (control) parameters of the head CPG and their documented bounds.

The five control parameters of seed eq. 3-5 (Crespi & Ijspeert 2008, sec. IV):

- ``frequency_hz``: ν, the common intrinsic frequency of all oscillators [Hz].
- ``amplitude_left_rad`` / ``amplitude_right_rad``: A_L, A_R [rad]. The target
  amplitude of left oscillator i is R_i = α_i·A_L, of right oscillator N+i
  R_{N+i} = α_i·A_R. Joint i then oscillates with amplitude α_i·(A_L + A_R)
  around the offset α_i·(A_L − A_R) (seed eq. 5, see cpg_node.model).
  A, "the amplitude" of a gait, is the peak angle of the tail joint (α_N = 1),
  so a straight gait has A_L = A_R = A/2 (:meth:`GaitParams.straight`);
  A_L ≠ A_R bends the body to one side (turning).
- ``phase_lag_cycles``: Φ = N·Δφ, the total phase lag from head to tail
  [cycles, i.e. waves per body]. Δφ [rad] = 2π·Φ/N. Φ > 0 gives a head-to-tail
  travelling wave (joint i+1 lags joint i by Φ/N cycles), which drives the robot
  head first; Φ < 0 reverses the wave.
- ``amplitude_gain``: α_1, the amplitude gain of the head joint [1]; α_i is
  linear from α_1 (head, i = 1) to α_N = 1.0 (tail).

Bounds (module constants, all inclusive except ν > 0):

- 0 < ν ≤ ``FREQUENCY_MAX_HZ`` = 3 Hz: the 10 ms Euler step then still samples
  a cycle 33 times, and it is well above the 0.2-1.4 Hz the seed explores.
- 0 ≤ A_L, A_R ≤ ``AMPLITUDE_SIDE_MAX_RAD`` = 0.70 rad, so a straight gait has
  A ≤ 1.40 rad (80.2°) at the tail, above the seed's best gaits (A ≈ 40-57°).
- |Φ| ≤ ``PHASE_LAG_MAX_CYCLES`` = 2 cycles: |Δφ| ≤ 4π/7 < π, so the neighbour
  lag, hence the direction of the wave, is unambiguous.
- 0 ≤ α_1 ≤ ``AMPLITUDE_GAIN_MAX`` = 1.5 (the seed's optima lie in 0.18-0.90).
"""

from __future__ import annotations

import dataclasses
import math
from numbers import Real

import numpy as np

from lab_core.robot import N_JOINTS

FREQUENCY_MAX_HZ: float = 3.0
AMPLITUDE_SIDE_MAX_RAD: float = 0.70
PHASE_LAG_MAX_CYCLES: float = 2.0
AMPLITUDE_GAIN_MAX: float = 1.5


def _check(name: str, value: object, low: float, high: float, unit: str, *, low_open: bool = False) -> None:
    """Raise ValueError naming ``name`` unless ``value`` is a finite real in range."""
    low_text = f"{low} < {name}" if low_open else f"{low} <= {name}"
    allowed = f"{low_text} <= {high}{unit}"
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} must be a finite number, {allowed}")
    if value < low or value > high or (low_open and value == low):
        raise ValueError(f"{name} = {value!r} is out of range, allowed {allowed}")


@dataclasses.dataclass(frozen=True)
class GaitParams:
    """Validated CPG control parameters (see the module docstring for conventions).

    Attributes:
        frequency_hz: ν [Hz], 0 < ν ≤ 3.
        amplitude_left_rad: A_L [rad], 0..0.70.
        amplitude_right_rad: A_R [rad], 0..0.70.
        phase_lag_cycles: Φ = N·Δφ [cycles], −2..2; > 0 is a head-to-tail wave.
        amplitude_gain: α_1 [1], 0..1.5.
    """

    frequency_hz: float
    amplitude_left_rad: float
    amplitude_right_rad: float
    phase_lag_cycles: float
    amplitude_gain: float

    def __post_init__(self) -> None:
        _check("frequency_hz", self.frequency_hz, 0.0, FREQUENCY_MAX_HZ, " Hz", low_open=True)
        _check("amplitude_left_rad", self.amplitude_left_rad, 0.0, AMPLITUDE_SIDE_MAX_RAD, " rad")
        _check("amplitude_right_rad", self.amplitude_right_rad, 0.0, AMPLITUDE_SIDE_MAX_RAD, " rad")
        _check("phase_lag_cycles", self.phase_lag_cycles, -PHASE_LAG_MAX_CYCLES, PHASE_LAG_MAX_CYCLES, " cycles")
        _check("amplitude_gain", self.amplitude_gain, 0.0, AMPLITUDE_GAIN_MAX, "")

    @classmethod
    def straight(
        cls, frequency_hz: float, amplitude_rad: float, phase_lag_cycles: float, amplitude_gain: float
    ) -> GaitParams:
        """A straight gait whose tail joint peaks at ``amplitude_rad`` = A: A_L = A_R = A/2."""
        half = amplitude_rad / 2.0
        return cls(frequency_hz, half, half, phase_lag_cycles, amplitude_gain)

    def with_changes(self, **changes: float) -> GaitParams:
        """A validated copy with the named fields replaced."""
        return dataclasses.replace(self, **changes)

    @property
    def amplitude_rad(self) -> float:
        """A = A_L + A_R, the peak angle of the tail joint about its offset [rad]."""
        return self.amplitude_left_rad + self.amplitude_right_rad

    def alphas(self, n_joints: int = N_JOINTS) -> np.ndarray:
        """α_1..α_n, linear from α_1 (head) to 1.0 (tail), shape (n,)."""
        if n_joints < 2:
            raise ValueError(f"n_joints = {n_joints} must be >= 2")
        # Written out rather than np.linspace so that every platform gets the same bits.
        # Weights (1 - t, t) make the ends exactly α_1 and 1.0.
        t = np.arange(n_joints, dtype=np.float64) / (n_joints - 1)
        return self.amplitude_gain * (1.0 - t) + t


OPERATOR_GAIT: GaitParams = GaitParams.straight(1.0, math.radians(40.0), 0.75, 1.0)
"""The gait the CPG node starts with: ν = 1 Hz, A = 40°, Φ = 0.75, α_1 = 1 (a good crawl)."""
