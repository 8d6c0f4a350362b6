"""The passive wheels' friction: the seed's anisotropic Coulomb law (eq. 6), run inside MuJoCo.

Seed eq. 6, per element, in the element's frame, with v the velocity of the
element's centre and N its normal force::

    F_par  = -mu_par  N v_par  / |v|
    F_perp = -mu_perp N v_perp / |v|

Written as ``F_axis = -c v_axis`` with ``c = mu N / |v|``, the law is a
linear damper along each element axis whose coefficient depends only on the
speed. ``sim_bridge.robot`` gives every element two MuJoCo ``damper``
actuators (force ``-kv v_axis ctrl``, kv = mu N / v_reg) on a site at its
centre; ``WheelFriction.update`` sets their ``ctrl = v_reg / max(|v|, v_reg)``
once per control tick. The direction of the force then follows the velocity
at every physics step, in C, and only the speed normalisation |v| is held for
the tick; below the regularisation speed v_reg
(``sim_bridge.mjcf.wheel_regularization_m_s``) the law becomes the viscous
``-mu N v / v_reg``, which stands in for static friction.

|v| comes from the dampers' own ``actuator_velocity``, i.e. from the state at
the start of the last physics step: one step (1 ms) old, no extra MuJoCo call.
Holding |v| for a tick was checked against eq. 6 applied exactly at every
physics step (forces in Python): the test gait's speed differed by 0.2 % on
flat ground and 1.3 % on the +15 degree slope, at about an eighth of the cost.
"""

from __future__ import annotations

from array import array as _array

import mujoco
import numpy as np
from numpy.typing import NDArray

from sim_bridge.robot import wheel_actuator_names

_hypot = np.hypot


def eq6_friction(
    v_par_m_s: NDArray[np.float64] | float,
    v_perp_m_s: NDArray[np.float64] | float,
    mu_par: float,
    mu_perp: float,
    normal_force_n: NDArray[np.float64] | float,
    regularization_m_s: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Seed eq. 6 friction (F_par, F_perp), N, for element-frame velocity components, m/s.

    The reference the MuJoCo implementation is tested against: speeds below
    ``regularization_m_s`` are normalised by it instead of |v| (see module docstring).
    """
    v_par = np.asarray(v_par_m_s, dtype=float)
    v_perp = np.asarray(v_perp_m_s, dtype=float)
    scale = np.asarray(normal_force_n, dtype=float) / np.maximum(np.hypot(v_par, v_perp), regularization_m_s)
    return -mu_par * scale * v_par, -mu_perp * scale * v_perp


class WheelFriction:
    """Per-tick driver of the wheel dampers of a set of elements in one MjData (see module docstring).

    Args:
        model: compiled model holding ``wheel_actuator_names(e)`` for every
            element ``e``, as one block of consecutive actuators, (along, across) per element.
        data: the state to drive; views into its buffers are kept (an MjData never reallocates them).
        elements: element body names, in the order of the ``dry_fraction`` argument.
        regularization_m_s: v_reg the dampers' kv was built with, m/s.

    Raises:
        ValueError: the dampers are missing or not one consecutive block.
    """

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, elements: tuple[str, ...], regularization_m_s: float
    ) -> None:
        ids = [model.actuator(name).id for e in elements for name in wheel_actuator_names(e)]
        if ids != list(range(ids[0], ids[0] + len(ids))):
            raise ValueError("the wheel dampers must be consecutive actuators, (along, across) per element")
        block = slice(ids[0], ids[0] + len(ids))
        n = len(elements)
        # Cached views and buffers. The update runs right after mj_step, when numpy's code
        # is out of the CPU caches and each numpy call costs microseconds: only |v| is a
        # ufunc (np.hypot, the libm hypot that defines the law's bits); max, divide and
        # the weight share are the same IEEE operations on Python floats, written into the
        # dampers' ctrl through memoryviews (no numpy call).
        velocity = data.actuator_velocity[block].reshape(n, 2)
        self._v_along, self._v_across = velocity[:, 0], velocity[:, 1]
        ctrl = memoryview(data.ctrl[block])  # float64, (along, across) per element
        self._ctrl_along, self._ctrl_across = ctrl[0::2], ctrl[1::2]
        self._speed = np.empty(n)
        self._speeds = memoryview(self._speed)  # its tolist() needs no numpy call
        self._shape = (n,)
        self._regularization = float(regularization_m_s)
        self.first_actuator = ids[0]
        """The along damper of the first element; (along, across) per element follow (sim_bridge._step_c)."""
        self.n_elements = n
        self.regularization_m_s = self._regularization

    def update(self, dry_fraction: NDArray[np.float64] | list[float] | None = None) -> None:
        """Set the dampers' scale from the current element speeds; call once per control tick.

        Args:
            dry_fraction: per element, the share of its weight on the wheels
                (1 on dry ground, 0 afloat); None for all dry.
        """
        _hypot(self._v_along, self._v_across, self._speed)
        reg = self._regularization
        # reg / np.maximum(|v|, reg), element by element (a NaN speed stays NaN, as in np.maximum)
        if dry_fraction is None:
            scale = _array("d", [reg / (reg if h <= reg else h) for h in self._speeds.tolist()])
        else:
            if type(dry_fraction) is list and len(dry_fraction) == self._shape[0]:
                dry = dry_fraction  # the per-tick call from Simulation: floats already
            else:
                dry = np.asarray(dry_fraction, dtype=np.float64)
                dry = (dry if dry.shape == self._shape else np.broadcast_to(dry, self._shape)).tolist()
            scale = _array("d", [reg / (reg if h <= reg else h) * f for h, f in zip(self._speeds.tolist(), dry, strict=True)])
        self._ctrl_along[:] = scale
        self._ctrl_across[:] = scale

    def update_scaled(self, along: float, across: float) -> None:
        """``update()`` with eq. 6's coefficients multiplied by ``along`` (mu_par) and ``across`` (mu_perp)."""
        _hypot(self._v_along, self._v_across, self._speed)
        reg = self._regularization
        base = [reg / (reg if h <= reg else h) for h in self._speeds.tolist()]
        self._ctrl_along[:] = _array("d", [b * along for b in base])
        self._ctrl_across[:] = _array("d", [b * across for b in base])
