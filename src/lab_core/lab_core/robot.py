"""AmphiBot II's constants that every device shares (seed 000, sec. II and IV).

The head MCU, the servos, the sim, the tracker and the optimizer all speak in
these terms: seven yaw joints named ``joint_1`` (head) to ``joint_7`` (tail), a
0.77 m body, one control tick of 10 ms, and sim time as an integer count of
nanoseconds (tick k is at exactly k * TICK_NS). The model's naming contract
(the LED site, the overhead camera, the start keyframe) lives here too, so a
renderer built from ``/sim/description`` finds what the sim put there.
"""

from __future__ import annotations

N_ELEMENTS: int = 8
"""Rigid elements, the head first."""

N_JOINTS: int = N_ELEMENTS - 1
"""Actuated yaw joints of AmphiBot II, numbered 1..N from head to tail."""

JOINT_NAMES: tuple[str, ...] = tuple(f"joint_{i}" for i in range(1, N_JOINTS + 1))
"""Yaw joint names, head to tail: the names in every JointState of the graph."""

BODY_LENGTH_M: float = 0.77
"""Length of AmphiBot II, head tip to tail tip [m] (seed sec. II): the unit of speeds in BL/s."""

CONTROL_PERIOD_S: float = 0.01
"""Control (Euler) period of the head microcontroller [s]."""

NS_PER_S: int = 1_000_000_000
TICK_NS: int = round(CONTROL_PERIOD_S * NS_PER_S)
"""One control tick in integer nanoseconds; sim time of tick k is k * TICK_NS exactly."""

RUN_MODES: tuple[str, ...] = ("realtime", "lockstep")
"""How the graph runs (the sim bridge's and the CPG node's ``mode``): realtime, paced to the wall clock;
lockstep, one tick once every participant has answered the last (lab_core.lockstep)."""

TRACKER_RATE_HZ: float = 15.0
"""Frame rate of the lab's overhead camera tracking [Hz of sim time] (the seed's tracking system)."""

LED_SITE: str = "led"
"""MuJoCo site of the head LED the overhead camera tracks."""
CAMERA_NAME: str = "overhead"
"""MuJoCo camera of the lab's overhead tracking camera."""
START_KEY: str = "start"
"""MuJoCo keyframe of the world's start pose."""
