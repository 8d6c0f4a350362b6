"""The head microcontroller's CPG integrator: explicit Euler at 10 ms in integers.

The same equations as :mod:`cpg_node.model`, integrated the way a 32-bit MCU
would: the state and every step are integers, so runs are bit-identical on every
machine. Floats appear only where the MCU would talk to the outside: converting
a gait once in :meth:`FixedPointCpg.set_params`, and the rad outputs.

The integer program exists twice, bit for bit the same: as the MCU firmware is
written, in C with 32-bit registers and 64-bit products (:mod:`cpg_node._mcu_c`,
built with the package; the default, as one numpy step costs as much as the
physics of a tick, and one C call also integrates a whole run of ticks:
:meth:`FixedPointCpg.step_rows`), and as :class:`NumpyFirmware`, numpy int64 arrays used as
32-bit registers: the readable reference that the tests hold the C against.

Number formats (every value fits a 32-bit register: θ as uint32, the rest int32):

- Phase θ: unsigned 32-bit turn fraction, 2^32 = one turn (2π rad). It wraps by
  masking with 2^32 − 1 after each step, the natural modulo of a uint32
  register; phase differences are wrapped the same way before the table look-up.
- Amplitude r, target R and setpoints: signed Q8.24 rad, 1 LSB = 2^-24 rad
  (6.0e-8 rad). The amplitude velocity is stored per tick, v = dt·dr/dt in
  Q8.24 rad/tick, which turns r's Euler update into an addition.
- Sine and cosine: Q2.30 (1.0 = 2^30) from a 4096-entry table over one turn
  (plus a guard entry equal to entry 0), indexed by the top 12 bits of the
  phase and linearly interpolated on the low 20 bits; cos θ = sin(θ + 2^30).
  Interpolation error ≤ (2π/4096)²/8 = 2.9e-7. The table is built with Python
  integers (Machin's formula for π, a Taylor series for the sine), not with
  libm, whose last bit may differ between platforms.
- Gait constants, converted once per gait: frequency increment
  f = round(ν·dt·2^32) turn/tick; coupling gain g_ij = round(w_ij·dt/(2π)·2^32)
  turn/tick per unit sine; biases round(Φ/N·2^32) turn and π = 2^31;
  R_i = round(α_i·A·2^24). Amplitude gains K_A = a·dt and K_B = (a·dt)²/4 in
  Q16.16 are exactly 1 and 1/4 at a = 100 /s, dt = 10 ms.

One step, all right-hand sides from the old state::

    θ_i ← (θ_i + f + ((Σ_j g_ij sin(θ_j − θ_i − φ_ij) + 2^29) >> 30)) mod 2^32
    r_i ← r_i + v_i
    v_i ← v_i + ((K_B (R_i − r_i) − K_A v_i + 2^15) >> 16)

Rounding: each rescaling right shift first adds half an LSB, i.e. rounds half
up (toward +∞); >> on two's complement floors, so this is exact integer
rounding for negative values too. Parameter conversion rounds half to even
(np.rint) after IEEE-754 multiplications only, which are identical everywhere.
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import numpy as np

from cpg_node.model import AMPLITUDE_RATE, TOPOLOGY, CpgState, Topology, target_amplitudes
from lab_core.gait import GaitParams
from lab_core.robot import CONTROL_PERIOD_S

PHASE_BITS = 32
PHASE_MASK = (1 << PHASE_BITS) - 1
HALF_TURN = 1 << (PHASE_BITS - 1)
QUARTER_TURN = 1 << (PHASE_BITS - 2)

AMPLITUDE_FRACTION_BITS = 24
SETPOINT_SCALE = 1 << AMPLITUDE_FRACTION_BITS
"""Raw setpoint (and amplitude) units per rad: Q8.24."""

SINE_FRACTION_BITS = 30
SINE_ONE = 1 << SINE_FRACTION_BITS
_SINE_HALF = SINE_ONE >> 1

TABLE_BITS = 12
TABLE_SIZE = 1 << TABLE_BITS
_INTERP_BITS = PHASE_BITS - TABLE_BITS
_INTERP_MASK = (1 << _INTERP_BITS) - 1

GAIN_FRACTION_BITS = 16
_GAIN_HALF = 1 << (GAIN_FRACTION_BITS - 1)

Backend = Literal["c", "numpy"]
BACKENDS: tuple[str, ...] = ("c", "numpy")


def _pi_scaled(bits: int) -> int:
    """π·2^bits to within a few units, from Machin's formula in integers."""
    guard = 16
    one = 1 << (bits + guard)

    def arctan_inverse(x: int) -> int:
        total, power, n, sign = 0, one // x, 1, 1
        while power:
            total += sign * (power // n)
            power //= x * x
            n, sign = n + 2, -sign
        return total

    return (16 * arctan_inverse(5) - 4 * arctan_inverse(239)) >> guard


def _sine_table() -> np.ndarray:
    """sin(2πk/TABLE_SIZE) in Q2.30 for k = 0..TABLE_SIZE (guard entry = entry 0)."""
    bits = 96
    half_pi = _pi_scaled(bits) >> 1
    quarter = TABLE_SIZE // 4
    first_quadrant = []
    for k in range(quarter + 1):
        x = half_pi * k // quarter
        total, term, n, sign = 0, x, 1, 1
        while term:
            total += sign * term
            term = term * x * x // ((n + 1) * (n + 2) << (2 * bits))
            n, sign = n + 2, -sign
        first_quadrant.append((total * SINE_ONE + (1 << (bits - 1))) >> bits)
    q = first_quadrant
    turn = q + q[-2::-1] + [-v for v in q[1:]] + [-v for v in q[-2:0:-1]]
    return np.array(turn + [turn[0]], dtype=np.int64)


SINE_TABLE: np.ndarray = _sine_table()
SINE_TABLE.flags.writeable = False


def sin_q30(phase: np.ndarray) -> np.ndarray:
    """sin of a phase in turn fractions (int64, 0 ≤ phase < 2^32), in Q2.30."""
    index = phase >> _INTERP_BITS
    low = SINE_TABLE[index]
    slope = SINE_TABLE[index + 1] - low
    return low + ((slope * (phase & _INTERP_MASK) + (1 << (_INTERP_BITS - 1))) >> _INTERP_BITS)


@dataclasses.dataclass(frozen=True)
class FixedPointState:
    """Raw integer state of the 2N oscillators (int64 arrays, shape (2N,)).

    Attributes:
        theta: θ as a turn fraction, 0..2^32 − 1.
        r: amplitude r in Q8.24 rad.
        v: dt·dr/dt in Q8.24 rad per tick.
    """

    theta: np.ndarray
    r: np.ndarray
    v: np.ndarray

    def to_float(self) -> CpgState:
        """The same state in the float units of :class:`cpg_node.model.CpgState` (rad, rad, rad/s)."""
        return CpgState(
            self.theta * (2.0 * np.pi / 2.0**PHASE_BITS),
            self.r / SETPOINT_SCALE,
            self.v / (SETPOINT_SCALE * CONTROL_PERIOD_S),
        )


class NumpyFirmware:
    """The MCU's integer program in numpy int64 arrays: the reference of the C firmware.

    :class:`cpg_node._mcu_c.Firmware` is the same program with 32-bit registers
    and has the same methods; :class:`FixedPointCpg` drives either. All
    arguments are int64 arrays (shape (2N, 3) for topology and bias, (2N,) for
    state and target, (N,) for setpoints) and are copied, never kept.
    """

    def __init__(self, n_joints: int, senders: np.ndarray, gains: np.ndarray, k_a: int, k_b: int) -> None:
        """Topology ``senders``, coupling ``gains`` [turn/tick per unit sine] and the Q16.16 amplitude gains."""
        self._n_joints = n_joints
        self._senders = senders.copy()
        self._coupling_gain = gains.copy()
        self._k_a = k_a
        self._k_b = k_b
        # gait and state start at 0, as the C firmware's zeroed registers
        zeros = np.zeros(2 * n_joints, dtype=np.int64)
        self.set_gait(0, np.zeros_like(gains), zeros)
        self.load(zeros, zeros, zeros)

    def set_gait(self, frequency_increment: int, bias: np.ndarray, target: np.ndarray) -> None:
        """The gait of the next steps: f [turn/tick], φ_ij [turn], R_i [Q8.24 rad]."""
        self._frequency_increment = frequency_increment
        self._bias = bias.copy()
        self._target = target.copy()

    def load(self, theta: np.ndarray, r: np.ndarray, v: np.ndarray) -> None:
        """Set the state."""
        self._theta, self._r, self._v = theta.copy(), r.copy(), v.copy()

    def read_state(self, theta: np.ndarray, r: np.ndarray, v: np.ndarray) -> None:
        """Copy the state into ``theta``, ``r``, ``v``."""
        theta[:], r[:], v[:] = self._theta, self._r, self._v

    def read_setpoints(self, raw: np.ndarray) -> None:
        """Write the setpoints of the current state [Q8.24 rad] into ``raw``."""
        raw[:] = self.setpoints_raw()

    def step(self, setpoints_rad: np.ndarray) -> None:
        """One Euler step, then write the setpoints of the new state [rad] into ``setpoints_rad``."""
        self.euler_step()
        setpoints_rad[:] = self.setpoints_raw() / SETPOINT_SCALE

    def step_rows(self, rows: np.ndarray) -> None:
        """``step`` once per row of ``rows`` (float64, shape (n, N)): row k gets the setpoints after k + 1 steps."""
        if not (rows.dtype == np.float64 and rows.ndim == 2 and rows.shape[1] == self._n_joints
                and rows.flags.c_contiguous and rows.flags.writeable):
            raise ValueError(f"rows must be a writable C-contiguous float64 array of shape (n, {self._n_joints})")
        for row in rows:
            self.step(row)

    def setpoints_raw(self) -> np.ndarray:
        """φ_i = x_i − x_{N+i} of the current state in Q8.24 rad, shape (N,)."""
        cos = sin_q30((self._theta + QUARTER_TURN) & PHASE_MASK)
        x = self._r + ((self._r * cos + _SINE_HALF) >> SINE_FRACTION_BITS)
        return x[: self._n_joints] - x[self._n_joints :]

    def euler_step(self) -> None:
        """Advance 10 ms: one explicit Euler step in integer arithmetic only."""
        theta, r, v = self._theta, self._r, self._v
        phase_error = (theta[self._senders] - theta[:, None] - self._bias) & PHASE_MASK
        coupling = (self._coupling_gain * sin_q30(phase_error)).sum(axis=1)
        increment = self._frequency_increment + ((coupling + _SINE_HALF) >> SINE_FRACTION_BITS)
        self._theta = (theta + increment) & PHASE_MASK
        self._r = r + v
        self._v = v + ((self._k_b * (self._target - r) - self._k_a * v + _GAIN_HALF) >> GAIN_FRACTION_BITS)


def _c_firmware() -> type:
    """The C firmware's class; the workspace build always compiles it, so its absence is an error."""
    try:
        from cpg_node import _mcu_c
    except ImportError as error:
        raise ImportError(
            "cpg_node._mcu_c, the C build of the MCU firmware, is missing: build the workspace "
            "(bash ros_ws/bootstrap.sh) or use FixedPointCpg(..., backend='numpy')"
        ) from error
    return _mcu_c.Firmware


class FixedPointCpg:
    """The MCU integrator: explicit Euler at exactly 10 ms in integer arithmetic.

    Same API as :class:`cpg_node.model.FloatCpg`: ``set_params(p)`` converts a
    gait to fixed point once and the next ``step()`` uses it; ``step()`` advances
    10 ms; ``setpoints_rad`` / ``setpoints_raw`` are the outputs of the current
    state (tick k after k steps). Parameter changes never reset the state, so
    the outputs stay continuous. The start state is that of
    :func:`cpg_node.model.initial_state` for the current gait: phases on its travelling
    wave (left −(i−1)·Δφ, right +π), r = v = 0.

    ``backend`` picks the implementation of the integer program, bit-identical
    either way: ``"c"`` (default) the firmware in C, :mod:`cpg_node._mcu_c`, about
    1 µs per step; ``"numpy"`` :class:`NumpyFirmware`, the reference, about 80 µs.
    """

    def __init__(
        self,
        params: GaitParams,
        dt_s: float = CONTROL_PERIOD_S,
        topology: Topology = TOPOLOGY,
        backend: Backend = "c",
    ) -> None:
        """Start at tick 0 with gait ``params``.

        Raises:
            ValueError: if dt_s is not the MCU's period, 0.01 s, or backend is unknown.
            ImportError: for backend "c" if the extension was not built.
        """
        if dt_s != CONTROL_PERIOD_S:
            raise ValueError(f"dt_s = {dt_s!r}: the fixed-point MCU integrator runs at exactly {CONTROL_PERIOD_S} s")
        if backend not in BACKENDS:
            raise ValueError(f"backend = {backend!r}, allowed: {', '.join(BACKENDS)}")
        self._topology = topology
        coupling_gain = np.rint(topology.weights * (dt_s / (2.0 * np.pi) * 2.0**PHASE_BITS)).astype(np.int64)
        gain_one = 1 << GAIN_FRACTION_BITS
        k_a = round(AMPLITUDE_RATE * dt_s * gain_one)
        k_b = round((AMPLITUDE_RATE * dt_s) ** 2 / 4.0 * gain_one)
        senders = topology.senders.astype(np.int64)
        if backend == "c":
            self._firmware = _c_firmware()(topology.n_joints, senders, coupling_gain, k_a, k_b, SINE_TABLE)
        else:
            self._firmware = NumpyFirmware(topology.n_joints, senders, coupling_gain, k_a, k_b)
        self.set_params(params)
        self.reset()

    @property
    def firmware(self):
        """The registers and program: the C extension's ``Firmware`` (backend ``c``: it also has the crystal,
        ``start_clock``) or :class:`NumpyFirmware`."""
        return self._firmware

    @property
    def dt_s(self) -> float:
        """Integration period [s], always 0.01."""
        return CONTROL_PERIOD_S

    @property
    def params(self) -> GaitParams:
        """The gait that the next step uses."""
        return self._params

    def set_params(self, params: GaitParams) -> None:
        """Convert ``params`` to fixed point; used from the next step on (the state is kept)."""
        topology = self._topology
        lag = round(params.phase_lag_cycles / topology.n_joints * 2.0**PHASE_BITS)
        self._params = params
        self._lag = lag
        frequency_increment = round(params.frequency_hz * CONTROL_PERIOD_S * 2.0**PHASE_BITS)
        bias = (topology.lag_sign * lag + topology.cross * HALF_TURN).astype(np.int64) & PHASE_MASK
        target = np.rint(target_amplitudes(params, topology.n_joints) * SETPOINT_SCALE).astype(np.int64)
        self._firmware.set_gait(frequency_increment, bias, target)

    @property
    def tick(self) -> int:
        """Number of steps since construction or :meth:`reset`."""
        return self._tick

    @property
    def state(self) -> FixedPointState:
        """A copy of the raw integer state."""
        theta, r, v = (np.empty(2 * self._topology.n_joints, dtype=np.int64) for _ in range(3))
        self._firmware.read_state(theta, r, v)
        return FixedPointState(theta, r, v)

    @property
    def setpoints_raw(self) -> np.ndarray:
        """Joint setpoints of the current state in Q8.24 rad (int64, shape (N,)); rad = raw / SETPOINT_SCALE."""
        raw = np.empty(self._topology.n_joints, dtype=np.int64)
        self._firmware.read_setpoints(raw)
        return raw

    @property
    def setpoints_rad(self) -> np.ndarray:
        """Joint setpoints of the current state [rad], shape (N,), head to tail (a fresh array)."""
        if self._setpoints_stale:  # after step_rows: the last row's bits, from the registers
            self._setpoints_rad = self.setpoints_raw / SETPOINT_SCALE
            self._setpoints_stale = False
        return self._setpoints_rad.copy()

    def reset(self) -> None:
        """Back to the start state of the current gait and tick 0; the gait is kept."""
        n_joints = self._topology.n_joints
        # the travelling wave of the current gait, as model.initial_state
        left = (-self._lag * np.arange(n_joints, dtype=np.int64)) & PHASE_MASK
        zeros = np.zeros(2 * n_joints, dtype=np.int64)
        self._firmware.load(np.concatenate([left, (left + HALF_TURN) & PHASE_MASK]), zeros, zeros)
        self._setpoints_rad = self.setpoints_raw / SETPOINT_SCALE
        self._setpoints_stale = False
        self._tick = 0

    def step(self) -> None:
        """Advance 10 ms: one explicit Euler step in integer arithmetic only."""
        self._firmware.step(self._setpoints_rad)
        self._setpoints_stale = False
        self._tick += 1

    def step_setpoints(self) -> np.ndarray:
        """``step()``, then return ``setpoints_rad`` (a fresh array): the MCU's tick in one call."""
        self._firmware.step(self._setpoints_rad)
        self._setpoints_stale = False
        self._tick += 1
        return self._setpoints_rad.copy()

    def step_rows(self, rows: np.ndarray) -> None:
        """Advance ``len(rows)`` steps; row k of ``rows`` gets the setpoints [rad] after k + 1 of them.

        ``rows`` is a C-contiguous float64 array of shape (n, N), n >= 0, e.g. a
        slice of rows of a bigger one. Bit for bit the same as n ``step()`` calls
        with ``setpoints_rad`` read after each, in one call of the firmware.

        Raises:
            ValueError: ``rows`` of another dtype, shape or layout.
        """
        self._firmware.step_rows(rows)  # checks rows before the first step
        n = len(rows)
        if n:
            self._setpoints_stale = True  # setpoints_rad reads them back only if asked
            self._tick += n
