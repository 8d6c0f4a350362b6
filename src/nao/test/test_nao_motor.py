"""The DC motor + gearbox model against its closed forms (table 4.2, appendix A)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao.motor import M1, M2, DcMotor


def test_stall_torque_is_the_current_limits_torque_at_the_joint() -> None:
    # M1 at 130.85: 18 V / 6.44 Ω = 2.8 A is clipped to 0.598 A; 130.85 · 21.3e-3 · 0.598 = 1.667 N·m.
    assert M1.stall_torque_nm == pytest.approx(130.85 * 21.3e-3 * 0.598)
    assert float(M1.joint_torque_nm(18.0, 0.0)) == pytest.approx(1.6667, abs=1e-4)
    assert float(M1.joint_torque_nm(-100.0, 0.0)) == pytest.approx(-M1.stall_torque_nm)  # V clipped too
    # Without the current limit the stall torque is G·Kt·V/R.
    loose = DcMotor(6.44, 21.3e-3, 18.0, 100.0, 130.85, 4.17e-7)
    assert float(loose.joint_torque_nm(18.0, 0.0)) == pytest.approx(130.85 * 21.3e-3 * 18.0 / 6.44)
    assert M2.stall_torque_nm == pytest.approx(150.85 * 16.6e-3 * 0.248)


def test_no_load_speed_is_v_max_over_ke_g_and_the_torque_falls_linearly_to_it() -> None:
    w0 = 18.0 / (21.3e-3 * 130.85)
    assert M1.no_load_speed_rad_s == pytest.approx(w0)
    assert M1.no_load_speed_rad_s == pytest.approx(6.458, abs=1e-3)
    assert float(M1.joint_torque_nm(18.0, w0)) == pytest.approx(0.0, abs=1e-12)
    assert float(M1.joint_torque_nm(50.0, w0)) == pytest.approx(0.0, abs=1e-12)  # 50 V is 18 V
    # Between: tau = G·Kt·(V - Ke·G·w)/R while the current is inside the limit.
    w = 0.9 * w0
    expected = 130.85 * 21.3e-3 * (18.0 - 21.3e-3 * 130.85 * w) / 6.44
    assert expected < M1.max_torque_nm
    assert float(M1.joint_torque_nm(18.0, w)) == pytest.approx(expected)
    assert M1.voltage_gain_nm_per_v * 18.0 - M1.back_emf_damping_nm_s_per_rad * w == pytest.approx(expected)
    # Driven backwards faster than no-load, the motor brakes at the current limit.
    assert float(M1.joint_torque_nm(0.0, 2 * w0)) == pytest.approx(-M1.max_torque_nm)


def test_vectorised_and_validated() -> None:
    tau = M1.with_gear(201.3).joint_torque_nm(np.array([0.0, 18.0]), np.array([0.0, 0.0]))
    assert tau.tolist() == pytest.approx([0.0, 201.3 * 21.3e-3 * 0.598])
    with pytest.raises(ValueError, match="resistance_ohm"):
        DcMotor(0.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="gear_ratio"):
        DcMotor(1.0, 1.0, 1.0, 1.0, math.nan, 1.0)
