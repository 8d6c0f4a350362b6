"""ROS 2 node of the head microcontroller (thin wrapper of :class:`cpg_node.mcu.HeadMcu`)."""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from collections import deque

import numpy as np
from amphibot_msgs.msg import GaitParameters, LockstepAck, SetpointBatch, SimTick
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from cpg_node.lockstep_mcu import GaitReport, LockstepMcu
from cpg_node.mcu import INTEGRATORS, HeadMcu, check_apply_time
from cpg_node.oscillators import OSCILLATOR_NAMES, validate_oscillator
from lab_core.gait import (
    AMPLITUDE_GAIN_MAX,
    AMPLITUDE_SIDE_MAX_RAD,
    FREQUENCY_MAX_HZ,
    OPERATOR_GAIT,
    PHASE_LAG_MAX_CYCLES,
    GaitParams,
)
from lab_core.link import LATENCY_MAX_S, DelayQueue, RadioInbox, RadioLink, apply_time_ns, gait_key
from lab_core.lockstep import FRAMES_AHEAD, MAX_FRAMES_AHEAD, TRACKER, CpgGate
from lab_core.robot import JOINT_NAMES, NS_PER_S, RUN_MODES, TICK_NS
from lab_core.ros import (
    LATCHED,
    RELIABLE,
    batch_to_msg,
    gait_from_msg,
    gait_to_msg,
    ns_from_time,
    robot_node,
    spin_node,
    time_from_ns,
)

REPORT_TICKS = 1000
GAIT_PARAMS = ("frequency_hz", "amplitude_deg", "turn", "phase_lag_cycles", "amplitude_gain")
MAX_GAIT_LEAD_S = 60.0
"""Default bound on how far ahead of the MCU's clock a /gait may ask to apply [s of sim time]."""
STALL_REPORT_S = 5.0
"""Lockstep: say who is silent after this much wall time without a released tick [s]."""
REJECT_LOG_S = 2.0
"""At most one log line per this many seconds [s] for rejected /gait messages."""
LINK_TIMER_S = 0.005
"""Realtime link: the granularity of the wall-clock delays [s]."""
REALTIME_PRIORITY = 10
"""Realtime: the 10 ms loop's SCHED_FIFO priority (the ``realtime_priority`` parameter's default)."""
CRYSTAL_QUEUE_TICKS = 1000
"""Realtime: the crystal keeps this many ticks (10 s) for the publishing thread before it drops the oldest."""


def gait_from_values(v: dict[str, float]) -> GaitParams:
    """Gait from the operator parameters; turn = (A_L - A_R) / (A_L + A_R) in [-1, 1].

    The parameters are checked in their own units (degrees, as the operator typed them) before
    the gait's sides are: a side A/2 (1 + |turn|) beyond its bound is named in degrees too.
    """
    turn = v["turn"]
    if not (math.isfinite(turn) and -1.0 <= turn <= 1.0):
        raise ValueError(f"turn = {turn!r} is out of range, allowed -1 <= turn <= 1")
    a_deg = v["amplitude_deg"]
    side_max_deg = math.degrees(AMPLITUDE_SIDE_MAX_RAD)
    if not (math.isfinite(a_deg) and 0.0 <= a_deg <= 2 * side_max_deg):
        raise ValueError(f"amplitude_deg = {a_deg!r} is out of range, allowed 0 <= amplitude_deg <= "
                         f"{2 * side_max_deg:g} deg")
    if a_deg / 2 * (1 + abs(turn)) > side_max_deg:
        raise ValueError(f"amplitude_deg = {a_deg:g} with turn = {turn:g} puts one side at "
                         f"{a_deg / 2 * (1 + abs(turn)):g} deg, allowed at most {side_max_deg:g} deg a side: "
                         f"amplitude_deg <= {2 * side_max_deg / (1 + abs(turn)):g} deg at this turn")
    a = math.radians(a_deg)
    return GaitParams(
        v["frequency_hz"], a / 2 * (1 + turn), a / 2 * (1 - turn), v["phase_lag_cycles"], v["amplitude_gain"]
    )


def _same_gait(a: GaitParams, b: GaitParams) -> bool:
    """Equal to the float round-off of the degree and turn conversions of the parameters."""
    return all(math.isclose(getattr(a, f), getattr(b, f), rel_tol=1e-12, abs_tol=1e-12)
               for f in ("frequency_hz", "amplitude_left_rad", "amplitude_right_rad", "phase_lag_cycles",
                         "amplitude_gain"))


def timing_report(wake_error_ns, missed: int, span: str) -> str:
    """The realtime loop's period accuracy: wake-up error after each 10 ms deadline, and missed ticks."""
    err = np.abs(np.asarray(wake_error_ns, dtype=float)) / 1e6
    if err.size == 0:
        return f"realtime loop ({span}): no ticks"
    return (f"realtime loop ({span}): {err.size} ticks, wake error p50 {np.percentile(err, 50):.3f} ms, "
            f"p99 {np.percentile(err, 99):.3f} ms, max {err.max():.3f} ms, missed {missed}")


class CpgNode(Node):
    """The head MCU: 14 coupled oscillators, one 10 ms Euler step per control tick.

    Publishes:
        /cpg/setpoints (sensor_msgs/JointState): joint_1..joint_7 head to tail, position [rad],
            header.stamp = sim time of the control tick the setpoints are for.
            Lockstep: for each tick only while someone subscribes (a viewer).
        /lockstep/setpoints (amphibot_msgs/SetpointBatch): lockstep, the setpoints of each run of
            ticks the lockstep gate releases (lab_core.lockstep.CpgGate).
        /cpg/gait (amphibot_msgs/GaitParameters, latched): the gait that runs, published when it
            starts running, stamped with the sim time of its first tick; restart = true for the
            power-on gait (a started or restarted MCU) and for gaits sent with restart. Lockstep with
            the optimizer in the barrier: published before the change is computed, which happens only
            once the optimizer names the report on /lockstep/ack (gait_report; cpg_node.lockstep_mcu).
        /cpg/gait_ack (amphibot_msgs/GaitParameters): the radio acknowledgement, an echo of every
            gait accepted from /gait (stamp: the time it was asked to apply from); it may be queued.
    Subscribes:
        /gait (amphibot_msgs/GaitParameters): the radio link; invalid gaits are rejected (logged
            with the reason) and the last good gait is kept.
        /lockstep/ack (amphibot_msgs/LockstepAck): lockstep, the participants' acknowledgements
            (the tracker's also say where the bridge waits).
        /sim/tick (amphibot_msgs/SimTick): lockstep without the tracker as a participant: where
            the bridge waits.
    Parameters:
        hold_until_gait (true): power on held still, every setpoint 0 rad, until a gait arrives (a /gait
        or a gait parameter set), as the robot waits for its radio; /cpg/gait reports the held gait
        (the power-on gait with zero amplitudes). A gait received before the first tick (every
        study's) powers on as without the hold.
        mode (realtime|lockstep), integrator (fixed_point|float64), oscillator (phase|van_der_pol|
        rayleigh|duffing|matsuoka: the CPG model, seed 001's with their defaults; they run float64
        Euler whatever the integrator), lockstep_participants (node
        names that acknowledge every frame tick; the tracker first), lockstep_frames_ahead (8: with the
        tracker the only participant, ticks up to that many frames past its last acknowledged frame are released,
        a batch per frame, so the sim steps on while the tracker frames what it passed; 1..16),
        realtime_priority (10: the 10 ms loop's SCHED_FIFO priority where allowed; 0: normal scheduling), and the
        operator's gait:
        frequency_hz, amplitude_deg (A, tail peak angle), turn ((A_L-A_R)/(A_L+A_R)),
        phase_lag_cycles (Φ), amplitude_gain (α_1). Set them at any time
        (`ros2 param set /cpg_node amplitude_deg 40`); they apply at the next tick.
        max_gait_lead_s (60): a /gait stamped further ahead of the MCU's clock is rejected.
        The radio link (lab_core.link.RadioLink) on /gait and /cpg/gait_ack: link_loss (0..1, per
        copy and direction), link_latency_ms, link_jitter_ms (one way, 0..10000 ms), link_seed.
        Lockstep: drops decided by hashing (seed, stamp, copy, direction), the latency a later
        apply time in sim time; realtime: seeded random drops, the latency a wall-clock delay.
        A copy of the gait accepted last (a resend after a lost acknowledgement) is acknowledged
        again, never queued again.
    """

    def __init__(self) -> None:
        super().__init__("cpg_node")
        d = self.declare_parameter
        mode = d(
            "mode",
            "realtime",
            ParameterDescriptor(
                description="realtime: own 10 ms timer; lockstep: one step per /sim/tick", read_only=True
            ),
        ).value
        integrator = d(
            "integrator",
            "fixed_point",
            ParameterDescriptor(description="fixed_point (the MCU) or float64 (reference)", read_only=True),
        ).value
        oscillator = d(
            "oscillator",
            "phase",
            ParameterDescriptor(description=f"CPG model: {', '.join(OSCILLATOR_NAMES)} (phase: seed 000's; "
                                "the others seed 001's, float64 Euler)", read_only=True),
        ).value
        hold = d(
            "hold_until_gait", True,
            ParameterDescriptor(description="power on held still (every setpoint 0 rad) until the first gait "
                                "arrives, by radio or as a parameter, as the robot waits for its radio", read_only=True),
        ).value
        participants = d(
            "lockstep_participants", [""],
            ParameterDescriptor(description="lockstep: nodes that acknowledge every frame tick "
                                "(the tracker, which announces the frame ticks, and the optimizer)", read_only=True),
        ).value

        def number(name: str, default: float, text: str, lo: float, hi: float) -> float:
            # dynamic typing: `-p link_latency_ms:=50` is an integer; the range is checked here, for both
            value = d(name, default, ParameterDescriptor(description=f"{text}, {lo:g}..{hi:g}", read_only=True,
                                                         dynamic_typing=True)).value
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                raise ValueError(f"{name} = {value!r}, allowed a number {lo:g}..{hi:g}")
            return float(value)

        frames_ahead = d("lockstep_frames_ahead", FRAMES_AHEAD, ParameterDescriptor(
            description=f"lockstep: release ticks up to this many tracker frames past the last one the tracker "
            f"acknowledged, where no other participant acts on frames (1: a round of messages per frame), "
            f"1..{MAX_FRAMES_AHEAD}", read_only=True)).value
        if isinstance(frames_ahead, bool) or not isinstance(frames_ahead, int) or not 1 <= frames_ahead <= MAX_FRAMES_AHEAD:
            raise ValueError(f"lockstep_frames_ahead = {frames_ahead!r}, allowed an integer 1..{MAX_FRAMES_AHEAD}")
        priority = d("realtime_priority", REALTIME_PRIORITY, ParameterDescriptor(
            description="realtime: the 10 ms loop's SCHED_FIFO priority where the system allows it (root, "
            "CAP_SYS_NICE or an RLIMIT_RTPRIO); 0: normal scheduling, 0..99", read_only=True)).value
        if isinstance(priority, bool) or not isinstance(priority, int) or not 0 <= priority <= 99:
            raise ValueError(f"realtime_priority = {priority!r}, allowed an integer 0..99")
        self._priority = priority
        max_lead_s = number("max_gait_lead_s", MAX_GAIT_LEAD_S,
                            "reject a /gait stamped more than this far ahead of the MCU's clock [s]", 0.0, 3600.0)
        ms_max = LATENCY_MAX_S * 1e3
        seed = d("link_seed", 0, ParameterDescriptor(description="radio link: seed of the drop and jitter draws",
                                                     read_only=True)).value
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise ValueError(f"link_seed = {seed!r}, allowed an integer")
        link = RadioLink.from_ms(
            loss=number("link_loss", 0.0, "radio link: probability that one copy of a /gait or /cpg/gait_ack is "
                        "lost [1]", 0.0, 1.0),
            latency_ms=number("link_latency_ms", 0.0, "radio link: one-way latency [ms]", 0.0, ms_max),
            jitter_ms=number("link_jitter_ms", 0.0, "radio link: extra one-way delay, uniform in [0, jitter) [ms]",
                             0.0, ms_max),
            seed=seed,
        )
        g = OPERATOR_GAIT
        ranges = {
            "frequency_hz": (g.frequency_hz, "oscillation frequency ν [Hz]", 0.0, FREQUENCY_MAX_HZ),
            "amplitude_deg": (math.degrees(g.amplitude_rad), "A, peak angle of the tail joint [deg]", 0.0,
                              math.degrees(2 * AMPLITUDE_SIDE_MAX_RAD)),
            "turn": (0.0, "(A_L - A_R)/(A_L + A_R) [1]; > 0 bends left", -1.0, 1.0),
            "phase_lag_cycles": (g.phase_lag_cycles, "Φ, total head-to-tail phase lag [cycles]",
                                 -PHASE_LAG_MAX_CYCLES, PHASE_LAG_MAX_CYCLES),
            "amplitude_gain": (g.amplitude_gain, "α_1, head amplitude gain [1]", 0.0, AMPLITUDE_GAIN_MAX),
        }
        for name, (default, text, lo, hi) in ranges.items():
            # dynamic typing: `ros2 param set /cpg_node amplitude_deg 40` sends an integer
            d(name, default, ParameterDescriptor(
                description=f"{text}, {lo:g}..{hi:g}", dynamic_typing=True,
                floating_point_range=[FloatingPointRange(from_value=lo, to_value=hi)]))
        if mode not in RUN_MODES:
            raise ValueError(f"mode = {mode!r}, allowed: {', '.join(RUN_MODES)}")
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator = {integrator!r}, allowed: {', '.join(INTEGRATORS)}")
        oscillator = validate_oscillator(oscillator)
        self._mcu = HeadMcu(gait_from_values({n: self.get_parameter(n).value for n in GAIT_PARAMS}), integrator,
                            oscillator, hold_until_gait=bool(hold))
        self._lock = threading.Lock()  # the inbox is shared with the realtime thread
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._missed = 0
        self._reported_missed = 0
        self._wake_error_ns: deque[int] = deque(maxlen=360_000)  # an hour of ticks
        self._gate = CpgGate(participants, frames_ahead=frames_ahead)
        self._lockstep = mode == "lockstep"
        self._max_lead_ns = round(max_lead_s * NS_PER_S)
        self._link = link
        self._radio = RadioInbox(link, lockstep=self._lockstep)
        self._in_flight = DelayQueue()  # realtime: copies on their way (wall-clock delays)
        # the gait given to the MCU last (by radio or by the parameters); holding, none yet, so that
        # setting a parameter to its default starts the robot too
        self._commanded: GaitParams | None = None if hold else self._mcu.gait
        if mode == "realtime" and not link.perfect:
            self.create_timer(LINK_TIMER_S, self._on_link_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._pub = self.create_publisher(JointState, "/cpg/setpoints", RELIABLE)
        self._gait_pub = self.create_publisher(GaitParameters, "/cpg/gait", LATCHED)
        self._ack_pub = self.create_publisher(GaitParameters, "/cpg/gait_ack", RELIABLE)
        if mode == "lockstep":
            self._stepper = LockstepMcu(self._mcu, self._gate)  # owns the MCU's reports in lockstep
        else:
            self._mcu.on_apply = self._on_apply
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.create_subscription(GaitParameters, "/gait", self._on_gait, RELIABLE)
        if mode == "lockstep":
            self._batch_pub = self.create_publisher(SetpointBatch, "/lockstep/setpoints", RELIABLE)
            # The tracker acknowledges a frame only where the bridge waits, so its acknowledgements
            # say where the bridge waits; without it as a participant, listen to the bridge.
            self._tracker_paces = TRACKER in self._gate.participants
            if not self._tracker_paces:
                self.create_subscription(SimTick, "/sim/tick", lambda m: self._on_wait(m.tick), RELIABLE)
            self.create_subscription(LockstepAck, "/lockstep/ack", self._on_ack, RELIABLE)
            self._progress_at = time.monotonic()
            self.create_timer(1.0, self._on_stall_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        else:
            # The MCU's own crystal: a 10 ms loop on the monotonic clock, in its own thread with
            # absolute deadlines (no drift, and no executor latency in the period).
            # The GIL is handed over every 5 ms by default; the loop needs it within a fraction of its period.
            sys.setswitchinterval(0.0002)
            self._thread = threading.Thread(target=self._realtime_loop, name="cpg_10ms", daemon=True)
            self._thread.start()
        self.get_logger().info(f"CPG ready: mode={mode}, oscillator={oscillator}, "
                               f"integrator={self._mcu.integrator_name}, gait={self._mcu.gait}"
                               + (f", lockstep participants={sorted(self._gate.participants) or 'none'}"
                                  if mode == "lockstep" else "")
                               + ("" if link.perfect else f", radio link: {link.describe()}")
                               + (", holding still until the first gait (hold_until_gait)" if hold else ""))

    # --- gait updates -------------------------------------------------------------
    def _accept(self, gait: GaitParams, not_before_ns: int, restart: bool = False) -> None:
        self._commanded = gait
        with self._lock:
            self._mcu.receive(gait, not_before_ns, restart)

    def _on_apply(self, tick_ns: int, gait: GaitParams, restart: bool) -> None:
        """Realtime: the MCU started running ``gait`` at sim time ``tick_ns`` (called inside a step)."""
        self._gait_pub.publish(gait_to_msg(gait, tick_ns, restart))

    def _gait_of(self, params: list[Parameter]) -> GaitParams:
        """The operator's gait with ``params`` set over the current values (ValueError naming the bad one)."""
        values = {n: self.get_parameter(n).value for n in GAIT_PARAMS}
        for p in params:
            if p.name in GAIT_PARAMS:
                if p.type_ not in (Parameter.Type.DOUBLE, Parameter.Type.INTEGER):
                    raise ValueError(f"{p.name} must be a number")
                values[p.name] = float(p.value)
        return gait_from_values(values)

    def _validate_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """on-set: validate only (the ranges are in the descriptors; turn and the types here)."""
        if not any(p.name in GAIT_PARAMS for p in params):
            return SetParametersResult(successful=True)
        try:
            self._gait_of(params)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params: list[Parameter]) -> None:
        """post-set: the operator's gait goes to the MCU at the next tick, unless it is the gait the MCU
        was just given (the parameters mirroring a radio gait)."""
        if not any(p.name in GAIT_PARAMS for p in params):
            return
        gait = self._gait_of([])
        if self._commanded is not None and _same_gait(gait, self._commanded):
            return
        self._accept(gait, 0)
        self._radio.accepted(None)  # the operator changed the gait: the same /gait again is a new command

    def _clock_ns(self) -> int:
        """The MCU's sim time now [ns]: lockstep, the next tick it computes; realtime, the node's clock."""
        if self._lockstep:
            return self._stepper.clock_tick * TICK_NS
        return self.get_clock().now().nanoseconds

    def _on_gait(self, msg: GaitParameters) -> None:
        """The radio's uplink: one copy of a gait from the PC (the sender resends until acknowledged)."""
        stamp_ns = ns_from_time(msg.header.stamp)
        key = gait_key(stamp_ns, msg, msg.restart)
        arrived = self._radio.uplink(key, stamp_ns)
        if arrived.lost:
            self.get_logger().info(f"radio: copy {arrived.copy} of the gait stamped {stamp_ns / NS_PER_S:.3f} s lost "
                                   f"on the uplink ({self._radio.stats['uplink_lost']} lost so far)",
                                   throttle_duration_sec=5.0)
        elif self._lockstep or arrived.delay_ns == 0:
            self._deliver(msg, key, arrived.copy, arrived.delay_ns if self._lockstep else 0)
        else:
            self._in_flight.push(time.monotonic_ns() + arrived.delay_ns,
                                 lambda: self._deliver(msg, key, arrived.copy, 0))

    def _on_link_timer(self) -> None:
        # one periodic timer rather than a timer per copy: timers created and destroyed in their
        # own callbacks are not safe with rclpy's EventsExecutor
        self._in_flight.run_due(time.monotonic_ns())

    def _deliver(self, msg: GaitParameters, key: bytes, copy: int, delay_ns: int) -> None:
        """A copy reached the MCU: validate, queue (lockstep: ``delay_ns`` later in sim time), acknowledge."""
        stamp_ns = ns_from_time(msg.header.stamp)
        if self._radio.duplicate(key):  # a resend after a lost acknowledgement: the MCU has it already
            self._acknowledge(msg, key, copy)
            return
        try:
            gait = gait_from_msg(msg)
            check_apply_time(stamp_ns, msg.header.stamp.nanosec, self._clock_ns(), self._max_lead_ns)
        except ValueError as exc:
            self.get_logger().warning(f"rejected gait on /gait, not acknowledged, keeping the last good one: {exc}",
                                      throttle_duration_sec=REJECT_LOG_S)
            return
        self._accept(gait, apply_time_ns(stamp_ns, self._clock_ns(), delay_ns), msg.restart)
        self._radio.accepted(key)
        self._acknowledge(msg, key, copy)
        a = gait.amplitude_rad
        turn = (gait.amplitude_left_rad - gait.amplitude_right_rad) / a if a > 0 else 0.0
        self.set_parameters_atomically([  # mirrored for `ros2 param get`; _apply_parameters sees the gait it has
            Parameter("frequency_hz", value=gait.frequency_hz),
            Parameter("amplitude_deg", value=math.degrees(a)),
            Parameter("turn", value=turn),
            Parameter("phase_lag_cycles", value=gait.phase_lag_cycles),
            Parameter("amplitude_gain", value=gait.amplitude_gain),
        ])

    def _acknowledge(self, msg: GaitParameters, key: bytes, copy: int) -> None:
        """The radio's downlink: the echo of an accepted gait on /cpg/gait_ack, through the link."""
        stamp_ns = ns_from_time(msg.header.stamp)
        fate = self._radio.downlink(key, stamp_ns, copy)
        if fate.lost:
            self.get_logger().info(f"radio: the acknowledgement of copy {copy} of the gait stamped "
                                   f"{stamp_ns / NS_PER_S:.3f} s lost on the downlink "
                                   f"({self._radio.stats['downlink_lost']} lost so far)", throttle_duration_sec=5.0)
        elif self._lockstep or fate.delay_ns == 0:  # lockstep: sim time stands still until the sender has it
            self._ack_pub.publish(msg)
        else:
            self._in_flight.push(time.monotonic_ns() + fate.delay_ns, lambda: self._ack_pub.publish(msg))

    # --- control ticks ------------------------------------------------------------
    def _publish(self, stamp_ns: int, positions: list[float]) -> None:
        msg = JointState(name=list(JOINT_NAMES), position=positions)
        msg.header.stamp = time_from_ns(stamp_ns)
        self._pub.publish(msg)

    def _realtime_loop(self) -> None:
        crystal = self._mcu.crystal()
        if crystal is None:
            self._python_loop()
            return
        # The MCU's crystal: the C firmware's own timer thread steps the registers every 10 ms without Python's
        # lock (a Python thread waits on it whenever another holds the lock: a GC pass, a callback); this thread
        # publishes what it computed and applies the gaits that became due between two of its ticks.
        with self._lock:
            self._mcu.prepare(self.get_clock().now().nanoseconds)  # the power-on gait runs from the first tick
        how = crystal.start_clock(TICK_NS, self._priority, CRYSTAL_QUEUE_TICKS)
        self.get_logger().info(f"realtime loop: the MCU's crystal (a C thread without Python's lock) runs with {how}")
        try:
            while not self._stop.is_set():
                ticks, dropped = crystal.take_ticks(0.1)
                if not self.context.ok():  # SIGINT/SIGTERM shut the context down: the loop ends with it
                    return
                if dropped:
                    self.get_logger().warning(f"{dropped} ticks computed but not published (this thread fell "
                                              f"{CRYSTAL_QUEUE_TICKS} ticks behind the crystal)")
                if not ticks:
                    continue
                ros_ns, mono_ns = self.get_clock().now().nanoseconds, time.monotonic_ns()
                for wake_ns, error_ns, missed, setpoints in ticks:
                    self._record_tick(error_ns, missed)
                    try:  # stamped with the node's clock at its wake-up
                        self._publish(ros_ns - (mono_ns - wake_ns), list(setpoints))
                    except Exception:
                        if self.context.ok():
                            raise
                        return  # the context went away between the check and the publication
                with self._lock:
                    self._mcu.prepare(ros_ns)  # due gaits run from the crystal's next tick
        finally:
            crystal.stop_clock()

    def _python_loop(self) -> None:
        """The MCU's period in a Python thread (the float64 integrator, seed 001's models)."""
        try:  # like the MCU's timer interrupt: ask for real-time scheduling of this thread if allowed
            if not self._priority:
                raise OSError("realtime_priority = 0")
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self._priority))
            self.get_logger().info(f"realtime loop runs with SCHED_FIFO priority {self._priority}")
        except (AttributeError, OSError) as exc:
            self.get_logger().info(f"realtime loop runs with normal scheduling ({exc})")
        deadline = time.monotonic_ns()
        while not self._stop.is_set():
            deadline += TICK_NS
            delay = deadline - time.monotonic_ns()
            missed = 0
            if delay > 0:
                self._stop.wait(delay / 1e9)
            elif delay < -TICK_NS:  # a whole period lost (machine suspended, overloaded): resynchronize
                missed = -delay // TICK_NS
                deadline = time.monotonic_ns()
            self._record_tick(time.monotonic_ns() - deadline, missed)
            if not self.context.ok():  # SIGINT/SIGTERM shut the context down: the loop ends with it
                return
            now_ns = self.get_clock().now().nanoseconds
            with self._lock:
                setpoints = self._mcu.step(now_ns)
            try:
                self._publish(now_ns, setpoints.tolist())
            except Exception:
                if self.context.ok():
                    raise
                return  # the context went away between the check and the publication

    def _record_tick(self, wake_error_ns: int, missed: int) -> None:
        """One tick of the realtime loop: its wake-up error [ns] and the periods missed before it; a report per 10 s."""
        if missed:
            self._missed += missed
            self.get_logger().warning(f"realtime loop missed {self._missed} ticks so far", throttle_duration_sec=5.0)
        self._wake_error_ns.append(wake_error_ns)
        if len(self._wake_error_ns) % REPORT_TICKS == 0:  # a report per 10 s window, for benchmarks
            window = list(self._wake_error_ns)[-REPORT_TICKS:]
            self.get_logger().info(timing_report(window, self._missed - self._reported_missed, "last 10 s"))
            self._reported_missed = self._missed

    def destroy_node(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
            report = timing_report(self._wake_error_ns, self._missed, "since start")
            if self.context.ok():
                self.get_logger().info(report)
            else:  # stopped by a signal: /rosout is gone with the context, the console is not
                print(f"[cpg_node] {report}", file=sys.stderr, flush=True)
        super().destroy_node()

    # --- lockstep (lab_core.lockstep, step 4) ----------------------------------------
    def _on_wait(self, tick: int) -> None:
        expected = self._gate.computed_through + 1
        for batch in self._gate.on_wait(tick):  # the bridge lost a batch: the same rows again
            self._batch_pub.publish(batch_to_msg(batch))
        if self._gate.restarted:
            self.get_logger().warning(f"lockstep: the bridge waits at tick {tick}, the MCU expected tick "
                                      f"{expected} (sim restarted?); resuming there")
        self._release()

    def _on_ack(self, msg: LockstepAck) -> None:
        try:
            self._gate.check_ack(msg.participant, msg.tick, msg.next_tick, msg.ahead_ticks, msg.horizon_tick)
        except ValueError as exc:
            self.get_logger().warning(f"rejected /lockstep/ack: {exc}", throttle_duration_sec=5.0)
            return
        if self._tracker_paces and msg.participant == TRACKER:
            self._on_wait(msg.tick)
        self._gate.on_ack(msg.participant, msg.tick, msg.next_tick, msg.gait_report, msg.ahead_ticks,
                          msg.horizon_tick)
        self._release()

    def _on_stall_timer(self) -> None:
        """Lockstep: say, every STALL_REPORT_S of wall time without progress, who the MCU waits for."""
        silent_s = time.monotonic() - self._progress_at
        if silent_s < STALL_REPORT_S or not self._gate.participants:
            return
        waiting = self._gate.waiting_for()
        if waiting and self._gate.pending_report is not None:
            who = (f"{', '.join(waiting)} to acknowledge the /cpg/gait report of tick {self._gate.pending_report[0]} "
                   f"(gait_report on /lockstep/ack)")
        elif waiting:
            who = f"/lockstep/ack from {', '.join(waiting)}"
            if TRACKER in waiting:
                who += f" (is {TRACKER} running? it frames where the sim bridge waits, on /sim/tick)"
        else:
            who = f"/lockstep/ack from {TRACKER} naming the next frame tick"
        self.get_logger().warning(f"lockstep: no tick released for {silent_s:.0f} s; at frame tick {self._gate.frame_tick} "
                                  f"waiting for {who}", throttle_duration_sec=STALL_REPORT_S)

    def _release(self) -> None:
        """Compute and send every tick the gate releases (a gait change reported first: LockstepMcu)."""
        with self._lock:
            actions = self._stepper.release()
        for action in actions:
            if isinstance(action, GaitReport):
                self._gait_pub.publish(gait_to_msg(action.gait, action.tick * TICK_NS, action.restart))
                continue
            self._progress_at = time.monotonic()
            self._batch_pub.publish(batch_to_msg(action))
            if self._pub.get_subscription_count():  # someone watches /cpg/setpoints: one message per tick
                for tick, row in zip(action.ticks, action.rows, strict=True):
                    self._publish(tick * TICK_NS, row.tolist())


NODES = {"amphibot": "cpg_node.node:CpgNode", "hr18": "cpg_node.hr18_node:Hr18BoardNode",
         "nao": "cpg_node.nao_node:NaoBoardNode"}
"""Each robot's onboard controller (``lab_core.robots``): AmphiBot II's head MCU, HR18's SH7145 board, NAO's
gait program."""


def main(args: list[str] | None = None) -> None:
    spin_node(robot_node(NODES, args), args)
