"""NAO's joint actuators: a DC motor behind a gearbox (seed 001, table 4.2, table 4.3, appendix A).

The motor, at the joint. A voltage V (the position controller's output, clipped to the
motor's V_max) drives the current i = (V - Ke·G·omega) / R through the winding, against the
back-EMF of the rotor turning at G·omega (omega the joint speed, G the gear ratio); the
current is clipped to I_max; the joint torque is tau = G·Kt·i. Ke = Kt in SI units
(V·s/rad = N·m/A). The inductance L is neglected: its electrical time constant L/R is
0.3 mH / 6.44 Ω = 0.05 ms, twenty times shorter than the 1 ms physics step, so the current
settles within every step. Gearbox losses other than appendix A's joint friction (``nao.model``)
are not modelled.

Closed forms (used by the tests): stall torque G·Kt·min(V_max/R, I_max) (the current limit
binds for both motors: V_max/R = 2.8 A > 0.598 A); no-load joint speed V_max / (Ke·G).

What the OCR said and what we follow:

- Table 4.2 prints the same numbers in its M1 and M2 columns (6.44 Ω, 21.3 mNm/A, 18 V,
  0.598 A). Appendix A (the SimTwo XML that ran) gives the legs' default motor exactly these
  (``ri="6.44" ki="21.3e-3" vmax="18" imax="0.598"``), and every arm and neck joint its own
  ``ri="23.1" ki="16.6e-3" vmax="21" imax="0.248"``. The Maxon data sheets of the appendix
  agree with both: 6.44 Ω / 21.3 mNm/A / 18 V nominal / 0.598 A max. continuous current is
  one column (59.5 mNm stall), 23.1 Ω / 16.6 mNm/A is another (0.909 A starting current at
  21 V). So M2 is appendix A's arm motor; table 4.2's M2 column is a copy error.
- Table 4.2's inductance "0.3e-3 mH" is 0.3 mH (the data sheet's 0.309 mH): it is neglected.
- Gear ratios (table 4.3 and appendix A): 130.85 for the leg pitch joints, 201.3 for the leg
  roll joints (the universal joints' second axis, ``gear2``), 150.85 for the arm joints.
- Rotor inertia from the data sheets (4.17 g·cm² for M1, 0.844 g·cm² for M2) reflected
  through the gear as the joint's armature G²·J: 7.1e-3 kg·m² (leg pitch), 16.9e-3 (leg
  roll), 1.9e-3 (arms). Appendix A does not state it; SimTwo may ignore it; we keep it,
  because a real NAO's joints carry it and a 1 ms step needs it for the light feet.

Units: V, A, Ω, N·m/A, rad/s, N·m.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vector = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class DcMotor:
    """One DC motor with its gearbox, as the joint sees it.

    Every field is a positive finite number.

    Attributes:
        resistance_ohm: terminal resistance R.
        torque_constant_nm_per_a: Kt (= the back-EMF constant Ke in V·s/rad).
        max_voltage_v: V_max, the clip of the controller's output.
        max_current_a: I_max, the clip of the current.
        gear_ratio: G, motor turns per joint turn.
        rotor_inertia_kg_m2: the rotor's inertia J at the motor shaft.
    """

    resistance_ohm: float
    torque_constant_nm_per_a: float
    max_voltage_v: float
    max_current_a: float
    gear_ratio: float
    rotor_inertia_kg_m2: float

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, float | int) or not (math.isfinite(value) and value > 0):
                raise ValueError(f"{field.name} = {value!r} must be a positive finite number (0, inf)")

    def with_gear(self, gear_ratio: float) -> DcMotor:
        """The same motor behind another gearbox."""
        return dataclasses.replace(self, gear_ratio=gear_ratio)

    @property
    def stall_torque_nm(self) -> float:
        """Joint torque at zero speed and full voltage [N·m]: G·Kt·min(V_max/R, I_max)."""
        return self.gear_ratio * self.torque_constant_nm_per_a * min(self.max_voltage_v / self.resistance_ohm,
                                                                   self.max_current_a)

    @property
    def no_load_speed_rad_s(self) -> float:
        """Joint speed at full voltage and zero torque [rad/s]: V_max / (Ke·G)."""
        return self.max_voltage_v / (self.torque_constant_nm_per_a * self.gear_ratio)

    @property
    def voltage_gain_nm_per_v(self) -> float:
        """dtau/dV while the current is not clipped [N·m/V]: G·Kt/R."""
        return self.gear_ratio * self.torque_constant_nm_per_a / self.resistance_ohm

    @property
    def back_emf_damping_nm_s_per_rad(self) -> float:
        """-dtau/domega while the current is not clipped [N·m·s/rad]: G²·Kt·Ke/R."""
        return self.gear_ratio**2 * self.torque_constant_nm_per_a**2 / self.resistance_ohm

    @property
    def max_torque_nm(self) -> float:
        """The current limit's torque [N·m]: G·Kt·I_max."""
        return self.gear_ratio * self.torque_constant_nm_per_a * self.max_current_a

    @property
    def armature_kg_m2(self) -> float:
        """The rotor's inertia at the joint [kg·m²]: G²·J."""
        return self.gear_ratio**2 * self.rotor_inertia_kg_m2

    def current_a(self, voltage_v: ArrayLike, joint_speed_rad_s: ArrayLike) -> Vector:
        """Winding current [A]: clip((clip(V, ±V_max) - Ke·G·omega) / R, ±I_max)."""
        v = np.clip(np.asarray(voltage_v, dtype=np.float64), -self.max_voltage_v, self.max_voltage_v)
        back_emf = self.torque_constant_nm_per_a * self.gear_ratio * np.asarray(joint_speed_rad_s, dtype=np.float64)
        return np.clip((v - back_emf) / self.resistance_ohm, -self.max_current_a, self.max_current_a)

    def joint_torque_nm(self, voltage_v: ArrayLike, joint_speed_rad_s: ArrayLike) -> Vector:
        """Torque at the joint [N·m]: G·Kt·i (see :meth:`current_a`)."""
        return self.gear_ratio * self.torque_constant_nm_per_a * self.current_a(voltage_v, joint_speed_rad_s)


M1: DcMotor = DcMotor(6.44, 21.3e-3, 18.0, 0.598, 130.85, 4.17e-7)
"""The legs' motor (table 4.2 M1, appendix A's default), behind the pitch joints' 130.85 gear."""
M2: DcMotor = DcMotor(23.1, 16.6e-3, 21.0, 0.248, 150.85, 0.844e-7)
"""The arms' motor (appendix A; table 4.2's M2 column repeats M1), behind the 150.85 gear."""
PITCH_GEAR: float = 130.85
ROLL_GEAR: float = 201.3
ARM_GEAR: float = 150.85
