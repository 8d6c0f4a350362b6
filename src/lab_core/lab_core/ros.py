"""Conversions between amphibot_msgs / builtin_interfaces messages and the lab core.

The one module of lab_core that imports message types (no rclpy): where gait
messages meet :class:`lab_core.gait.GaitParams` and stamps meet integer
nanoseconds of sim time. Only the nodes' ``node.py`` files import it.
"""

from __future__ import annotations

from amphibot_msgs.msg import GaitParameters
from builtin_interfaces.msg import Time

from lab_core.gait import GaitParams
from lab_core.robot import NS_PER_S, TICK_NS


def time_from_ns(ns: int) -> Time:
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def ns_from_time(t: Time) -> int:
    return t.sec * NS_PER_S + t.nanosec


def tick_time(tick: int) -> Time:
    """Sim time stamp of control tick ``tick``."""
    return time_from_ns(tick * TICK_NS)


def gait_from_msg(msg: GaitParameters) -> GaitParams:
    """Validated core gait from a message; raises ValueError naming the bad field."""
    return GaitParams(
        frequency_hz=msg.frequency_hz,
        amplitude_left_rad=msg.amplitude_left_rad,
        amplitude_right_rad=msg.amplitude_right_rad,
        phase_lag_cycles=msg.phase_lag_cycles,
        amplitude_gain=msg.amplitude_gain,
    )


def gait_to_msg(gait: GaitParams, stamp_ns: int = 0) -> GaitParameters:
    msg = GaitParameters(
        frequency_hz=gait.frequency_hz,
        amplitude_left_rad=gait.amplitude_left_rad,
        amplitude_right_rad=gait.amplitude_right_rad,
        phase_lag_cycles=gait.phase_lag_cycles,
        amplitude_gain=gait.amplitude_gain,
    )
    msg.header.stamp = time_from_ns(stamp_ns)
    return msg
