"""The lab core's ROS side: message conversions, the graph's QoS profiles, and the nodes' main loop.

The one module of lab_core that imports ROS: where gait messages meet
:class:`lab_core.gait.GaitParams`, setpoint batches meet
:class:`lab_core.lockstep.Batch`, and stamps meet integer nanoseconds of sim
time. Only the nodes' ``node.py`` files (and the entry script) import it.
"""

from __future__ import annotations

import importlib
import math
import os
import re
import signal
import sys
from collections.abc import Callable

import numpy as np
import rclpy
from amphibot_msgs.msg import GaitParameters, SetpointBatch
from builtin_interfaces.msg import Time
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from lab_core.gait import GaitParams
from lab_core.lockstep import Batch, report_key
from lab_core.robot import JOINT_NAMES, N_JOINTS, NS_PER_S, TICK_NS

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
"""Every lockstep topic and the graph's data topics: nothing may be dropped between ticks."""
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""Last value kept for late joiners: /cpg/gait, /sim/description."""
SERVICE_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
"""A service that must answer a burst (/sim/reposition, /operator/reoptimize): up to 1000 calls are queued
and each answered (with the default depth of 10, 13 of 40 concurrent callers got an answer). Every client's
reader sees every response and keeps its own, so a caller among many sizes its response queue too
(``create_client(..., qos_profile=SERVICE_QOS)``)."""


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


def report_key_of(msg: GaitParameters) -> int:
    """:func:`lab_core.lockstep.report_key` of a ``/cpg/gait`` report message (its stamp, gait, restart flag)."""
    return report_key(ns_from_time(msg.header.stamp), msg, msg.restart)


def gait_to_msg(gait: GaitParams, stamp_ns: int = 0, restart: bool = False) -> GaitParameters:
    """The message of ``gait``, applied from sim time ``stamp_ns``; ``restart``: with an MCU reset."""
    msg = GaitParameters(
        restart=restart,
        frequency_hz=gait.frequency_hz,
        amplitude_left_rad=gait.amplitude_left_rad,
        amplitude_right_rad=gait.amplitude_right_rad,
        phase_lag_cycles=gait.phase_lag_cycles,
        amplitude_gain=gait.amplitude_gain,
    )
    msg.header.stamp = time_from_ns(stamp_ns)
    return msg


SETPOINT_LIMIT_RAD = float(np.pi)
"""Largest |setpoint| a node accepts from another [rad]: a yaw joint means nothing beyond a half turn.
Between the joint's mechanical stop (the bridge's joint_limit_rad, at most pi) and this, the servo
clamps the setpoint to the stop, as the MCU's largest gaits (up to 2.1 rad) need."""


def batch_to_msg(batch: Batch) -> SetpointBatch:
    return SetpointBatch(first_tick=batch.first_tick, name=list(JOINT_NAMES),
                         positions=np.ascontiguousarray(batch.rows, dtype=np.float64).reshape(-1).tolist())


def batch_from_msg(msg: SetpointBatch) -> Batch:
    """The batch of a message; raises ValueError naming the bad field."""
    if list(msg.name) != list(JOINT_NAMES):
        raise ValueError(f"name = {list(msg.name)}, expected {list(JOINT_NAMES)}")
    rows = np.asarray(msg.positions, dtype=np.float64)
    if rows.size % N_JOINTS:
        raise ValueError(f"positions has {rows.size} values, not a multiple of {N_JOINTS} joints")
    rows = rows.reshape(-1, N_JOINTS)
    if not np.all(np.isfinite(rows)):
        raise ValueError("positions holds non-finite values")
    if rows.size and np.abs(rows).max() > SETPOINT_LIMIT_RAD:
        raise ValueError(f"positions holds {np.abs(rows).max():.4g} rad, allowed within +/-{SETPOINT_LIMIT_RAD:.4g} rad")
    return Batch(int(msg.first_tick), rows)


EXECUTORS = ("events", "single")


def executor_kind() -> str:
    """``AMPHIBOT_EXECUTOR``: ``events`` (default) or ``single`` (rclpy's SingleThreadedExecutor)."""
    kind = os.environ.get("AMPHIBOT_EXECUTOR", "events")
    if kind not in EXECUTORS:
        raise ValueError(f"AMPHIBOT_EXECUTOR = {kind!r}, allowed: {', '.join(EXECUTORS)}")
    return kind


CONFIGURATION_ERRORS = (ValueError, KeyError, OSError, ParameterException)
"""What a node's constructor raises for a bad parameter or environment (OSError: e.g. a TCP port in use;
ParameterException: rclpy's wrong type, out of a descriptor's range, undeclared, uninitialized):
the node stops with one line."""

EXIT_CONFIGURATION = 2
"""Exit status of a node that refused its configuration (a parameter's value); 0 after SIGINT/SIGTERM."""

_TYPE_NAMES = {"BOOL": "a bool", "INTEGER": "an integer", "DOUBLE": "a number", "STRING": "a string",
               "BYTE_ARRAY": "a byte array", "BOOL_ARRAY": "a bool array", "INTEGER_ARRAY": "an integer array",
               "DOUBLE_ARRAY": "a number array", "STRING_ARRAY": "a string array", "NOT_SET": "no value"}
# rclpy's parameter exceptions carry their facts in the text only; these read them back
# (anything else is printed as rclpy wrote it).
_WRONG_TYPE = re.compile(r"Trying to set parameter '(?P<name>.+?)' to '(?P<value>.*)' of type '(?P<got>\w+)', "
                         r"expecting type '(?:Type\.)?(?P<want>\w+)': .*", re.S)
_BAD_VALUE = re.compile(r"Invalid parameter value \((?P<value>.*)\) for parameter\. Reason: (?P<reason>.*): "
                        r"(?P<name>[^:]+)", re.S)
_OUT_OF_RANGE = re.compile(r"Parameter \S+ out of range\.? Min: (?P<lo>\S+), Max: (?P<hi>\S+), value: .*", re.S)


def _number(value: float | str) -> str:
    """A range's edge as typed: ``2``, ``1000000``, ``80.2141``."""
    value = float(value)
    return f"{value:.0f}" if value.is_integer() else f"{value:g}"


def _parameter_text(exc: ParameterException) -> str:
    """rclpy's text of a refused parameter as ``name = value: the rule``."""
    text = str(exc)
    if m := _WRONG_TYPE.fullmatch(text):
        got, want = (_TYPE_NAMES.get(m[k], m[k]) for k in ("got", "want"))
        return f"{m['name']} = {m['value']} is {got}, expected {want}"
    if m := _BAD_VALUE.fullmatch(text):
        if r := _OUT_OF_RANGE.fullmatch(m["reason"]):
            return f"{m['name']} = {m['value']} is out of range, allowed {_number(r['lo'])}..{_number(r['hi'])}"
        return f"{m['name']} = {m['value']}: {m['reason']}"
    return text


def range_violation(node: Node) -> str | None:
    """The first declared parameter whose value its descriptor's range refuses, as ``name = value: rule``.

    rclpy checks a descriptor's ``floating_point_range`` / ``integer_range`` only against a value of
    the range's type, so a dynamically typed parameter (one that takes ``40`` as well as ``40.0``) is
    declared with a string, a bool or an integer out of its range unchecked. None: every ranged
    parameter holds a number inside its range (the edges with rclpy's tolerance).
    """
    try:
        parameters = node.get_parameters_by_prefix("")
    except AttributeError:  # a node whose Node.__init__ itself failed has none
        return None
    for name, parameter in parameters.items():
        descriptor = node.describe_parameter(name)
        ranges = descriptor.floating_point_range or descriptor.integer_range
        if not ranges:
            continue
        integer = not descriptor.floating_point_range
        lo, hi = sorted((ranges[0].from_value, ranges[0].to_value))
        value = parameter.value
        number = not isinstance(value, bool) and isinstance(value, int if integer else (int, float))
        if number and math.isfinite(value) and (lo <= value <= hi or math.isclose(value, lo, rel_tol=Node.PARAM_REL_TOL)
                                                 or math.isclose(value, hi, rel_tol=Node.PARAM_REL_TOL)):
            continue
        what = "an integer" if integer else "a number"
        span = f"{_number(lo)}..{_number(hi)}"
        about = descriptor.description.removesuffix(f", {lo:g}..{hi:g}").removesuffix(f", {span}")  # its units
        about = f" ({about})" if about else ""
        return f"{name} = {value!r}, allowed {what} {span}{about}"
    return None


def configuration_message(program: str, exc: BaseException | str) -> str:
    """The one line a node prints when its configuration is refused: the program, the parameter, the rule."""
    if isinstance(exc, ParameterException):
        text = _parameter_text(exc)
    else:
        text = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
    return f"[{program}] error: {text} -- not started"


def _build(make_node: Callable[[], Node]) -> tuple[Node | None, Exception | None]:
    """``(node, None)``, or ``(the node as far as it got, the exception)`` when building it raised.

    A Node subclass is built in two steps (``__new__``, then ``__init__``) so that the parameters it
    declared before it raised can still be read: the cause may be a value its descriptor refuses.
    """
    if isinstance(make_node, type) and issubclass(make_node, Node):
        node = make_node.__new__(make_node)
        try:
            node.__init__()
        except Exception as exc:  # noqa: BLE001 - judged by the caller
            return node, exc
        return node, None
    try:
        return make_node(), None
    except Exception as exc:  # noqa: BLE001 - judged by the caller
        return None, exc


def spin_node(make_node: Callable[[], Node], args: list[str] | None = None) -> None:
    """A node's ``main``: init, build, spin until SIGINT/SIGTERM or shutdown, clean up.

    The executor is rclpy's EventsExecutor (about half the DDS round trip of the
    default executor) unless ``AMPHIBOT_EXECUTOR=single``. It is spun with a
    timeout: an EventsExecutor spun without one ignores SIGINT and busy-waits;
    with it, a signal ends the loop within 0.1 s.

    A parameter the node refuses while it is built (an unknown ``mode``, a value out of its
    range, a wrong type: :data:`CONFIGURATION_ERRORS`), or a declared value its descriptor's range
    refuses (:func:`range_violation`, checked whether or not building raised, and first: it is
    the cause of whatever the node's own code then did with it), stops it before it spins with
    one line on stderr that names the node, the parameter and what is allowed, and exit status
    :data:`EXIT_CONFIGURATION`; no traceback. Other errors while building it, and every error
    while spinning, are bugs and keep their traceback.
    """
    stop: list[int] = []

    def request_stop(signum: int, _frame) -> None:
        stop.append(signum)  # no exception: it would land inside whatever callback runs now

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, request_stop)
    node = None
    executor = None
    refused: BaseException | str | None = None
    try:
        built, failure = _build(make_node)
        if failure is None:
            node = built
        refused = range_violation(built) if built is not None else None
        if refused is None and isinstance(failure, CONFIGURATION_ERRORS):
            refused = failure
        if refused is not None:
            return
        if failure is not None:
            raise failure
        executor = EventsExecutor() if executor_kind() == "events" else SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop:
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        if refused is not None:
            print(configuration_message(os.path.basename(sys.argv[0]) or "node", refused), file=sys.stderr, flush=True)
            raise SystemExit(EXIT_CONFIGURATION)


def robot_argument(args: list[str] | None = None) -> str:
    """The ``robot`` parameter a node is started with (``--ros-args -p robot:=NAME``; default
    :data:`lab_core.robots.DEFAULT_ROBOT`), read before the node exists: an executable that serves
    several robots (``cpg_node``, ``sim_bridge``) builds the node of the robot it is given.
    Raises ValueError for a robot the lab does not hold."""
    from lab_core.robots import DEFAULT_ROBOT, ROBOT_NAMES

    argv = list(sys.argv if args is None else args)
    value, in_ros = DEFAULT_ROBOT, False
    for i, arg in enumerate(argv):
        if arg == "--ros-args":
            in_ros = True
        elif arg == "--":
            in_ros = False
        elif in_ros and arg in ("-p", "--param") and i + 1 < len(argv) and argv[i + 1].startswith("robot:="):
            value = argv[i + 1].split(":=", 1)[1]
    if value not in ROBOT_NAMES:
        raise ValueError(f"robot = {value!r}, allowed: {', '.join(ROBOT_NAMES)}")
    return value


def robot_node(nodes: dict[str, str], args: list[str] | None = None) -> type[Node]:
    """The node class of the robot the executable is started with, for :func:`spin_node`: ``nodes`` maps
    each robot the lab holds to its node class (``module:Class``, imported only for that robot). A robot
    the lab does not hold stops the executable with one line and :data:`EXIT_CONFIGURATION`."""
    try:
        robot = robot_argument(args)
    except ValueError as exc:
        print(configuration_message(os.path.basename(sys.argv[0]) or "node", exc), file=sys.stderr, flush=True)
        raise SystemExit(EXIT_CONFIGURATION) from None
    if robot not in nodes:
        print(configuration_message(os.path.basename(sys.argv[0]) or "node",
                                    ValueError(f"robot = {robot!r} has no such node yet (this one serves "
                                               f"{', '.join(nodes)})")), file=sys.stderr, flush=True)
        raise SystemExit(EXIT_CONFIGURATION)
    module, name = nodes[robot].split(":")
    return getattr(importlib.import_module(module), name)


class TickAnswers:
    """A board node's record of the ticks it answered (the HR18's and the NAO's boards, one answer per sample).

    A sample of a tick already answered (the bridge re-announces it when the answer was lost) gets the same
    answer again; a sample of an older tick (reordered) gets none: the board has stepped past it.
    """

    def __init__(self) -> None:
        self.last_tick = -1
        self.last = None

    def handled(self, tick: int, publish) -> bool:
        """True when ``tick`` needs no new step (re-announced: ``publish(last answer)`` is called; or older)."""
        if tick == self.last_tick and self.last is not None:
            publish(self.last)
            return True
        return tick < self.last_tick

    def answered(self, tick: int, msg) -> None:
        self.last_tick, self.last = tick, msg
