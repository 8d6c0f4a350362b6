"""ROS 2 node of the operator: speed and direction through the gait library (thin wrapper of OperatorCore)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from amphibot_msgs.action import Optimize
from amphibot_msgs.msg import GaitParameters, LockstepAck, TrackerObservation
from amphibot_msgs.srv import Reposition
from geometry_msgs.msg import Twist, TwistStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.action import ActionClient
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String
from std_srvs.srv import Trigger

from lab_core.lockstep import OPERATOR, Ack, Participant
from lab_core.robot import NS_PER_S, TICK_NS
from lab_core.ros import RELIABLE, SERVICE_QOS, gait_from_msg, gait_to_msg, ns_from_time, spin_node
from optimizer_node.campaign import Request, gait_of
from optimizer_node.interface import InterfaceFunctions
from optimizer_node.library import GaitLibrary, LibraryError, LibraryGait, code_version
from optimizer_node.operator_core import (
    REOPTIMIZE_BUDGET_RANGE,
    SETTING_RANGES,
    OperatorCore,
    OperatorSettings,
    environment_functions,
)
from optimizer_node.optimizers import OPTIMIZER_NAMES
from optimizer_node.protocols import PROTOCOL_NAMES
from optimizer_node.space import SEED_START

REFUSAL_EVERY_S = 2.0
"""A refused message's error line: at most one per this many seconds per topic [s]."""


def optimize_goal(request: Request) -> Optimize.Goal:
    """The Optimize action's goal of ``request`` (the optimizer node reads it back into a Request).

    The start is a whole gait message at the request's frequency (the seed's centre point when
    ``request.start`` is None); ``run_id`` '' lets the optimizer node name a new run.
    """
    goal = Optimize.Goal(world=request.world, frequency_hz=request.frequency_hz, optimizer=request.optimizer,
                         protocol=request.protocol_name, budget=request.budget, run_id=request.run_id or "")
    goal.start = gait_to_msg(gait_of(request.start or SEED_START, request.frequency_hz))
    return goal


_CORE_PARAMS = tuple(SETTING_RANGES)
"""The parameters that are OperatorSettings' fields."""


class OperatorNode(Node):
    """Drives the robot by wanted speed and turning through the environment's interface functions.

    Subscribes:
        /operator/command (geometry_msgs/Twist): linear.x = wanted forward speed [m/s], clipped to
            0 .. the library's top speed in the environment; angular.z [rad/s] / turn_full_scale_rad_s
            = turning input u in [-1, 1] (> 0: left), turn = (A_L - A_R)/(A_L + A_R) = u. A non-finite
            field is refused with an error line, at most one per REFUSAL_EVERY_S.
        /tracker/observation (amphibot_msgs/TrackerObservation): the measured motion.
        /cpg/gait_ack: the CPG's radio acknowledgement (a gait not acknowledged goes out again).
    Publishes:
        /gait (amphibot_msgs/GaitParameters): the operator's gait, whenever it changes (not while a
            re-optimization runs: then the optimizer node sends the gaits);
        /operator/measured (geometry_msgs/TwistStamped, sim time): measured speed (linear.x, m/s,
            |displacement| over speed_window_s) and yaw rate (angular.z, rad/s) of the head;
        /lockstep/ack (amphibot_msgs/LockstepAck): with lockstep, after each frame.
        /operator/status (std_msgs/String, JSON): environment, command, gait, predicted and
            measured speed, heading, state (driving | speed_drop | reoptimizing), the last drop
            and the last re-optimization (before/after speeds).
    Services:
        /operator/reoptimize (std_srvs/Trigger): start the Optimize action from the library's gait
            (SERVICE_QOS: a burst of calls is each answered).
    Clients:
        /sim/reposition (amphibot_msgs/srv/Reposition): after a re-optimization (reposition_after).
    Action client:
        /optimize (amphibot_msgs/action/Optimize).
    Parameters (read-only): library_path (opened for reading at start and on an environment switch; a missing,
        foreign, damaged or newer file stops the node at start with one line naming it; a re-optimized
        gait is added to it), world (the world the sim runs, for the Optimize goal), lockstep
        (false; true: a lockstep participant named 'operator', acknowledging each frame once the CPG
        has the gait it sent for it, so that the graph waits for it).
    Parameters (settable, validated): environment (a library key with gaits), auto_reoptimize,
        reoptimize_budget, reoptimize_optimizer, reoptimize_protocol ('' = the world's default),
        new_environment ('' = '<environment>+reoptimized'), reposition_after (true), and OperatorSettings' fields
        (turn_full_scale_rad_s, accel_mps2, turn_rate_per_s, speed_window_s, drop_ratio,
        drop_window_s, settle_s).
    """

    def __init__(self) -> None:
        super().__init__(OPERATOR)

        def ro(name, default, text):
            return self.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value

        def rw(name, default, text, low=None, high=None):
            d = ParameterDescriptor(description=text)
            if isinstance(default, float) and low is not None:
                d.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
            elif isinstance(default, int) and not isinstance(default, bool) and low is not None:
                d.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
            return self.declare_parameter(name, default, d).value

        self._library_path = Path(ro("library_path", "runs/gait_library.sqlite", "gait library (SQLite) [path]"))
        self._world = ro("world", "flat", "the world the sim runs (the Optimize goal's world)")
        self._lockstep = ro("lockstep", False, "acknowledge every observation on /lockstep/ack as participant "
                            "'operator' (list it in the CPG's lockstep_participants)")
        environment = rw("environment", "flat", "library key whose interface functions drive the robot")
        rw("auto_reoptimize", False, "start the re-optimization on a speed drop without being asked")
        rw("reoptimize_budget", 12, "evaluations of a re-optimization", *REOPTIMIZE_BUDGET_RANGE)
        rw("reoptimize_optimizer", "powell", f"optimizer of a re-optimization: {', '.join(OPTIMIZER_NAMES)}")
        rw("reoptimize_protocol", "", f"protocol of a re-optimization: {', '.join(PROTOCOL_NAMES)} ('' = default)")
        rw("new_environment", "", "library key for a re-optimized gait ('' = <environment>+reoptimized)")
        rw("reposition_after", True, "after a re-optimization, put the robot back at the start pose, straight")
        defaults = OperatorSettings()
        texts = {"turn_full_scale_rad_s": "angular.z for a full turning input [rad/s]",
                 "accel_mps2": "rate limit of the wanted speed [m/s^2]", "turn_rate_per_s": "rate limit of the turn [1/s]",
                 "speed_window_s": "window of the measured speed [s]",
                 "drop_ratio": "speed drop: measured below this share of the prediction [1]",
                 "drop_window_s": "speed drop: for this long [s of sim time]",
                 "settle_s": "after a gait change, judge nothing for this long [s]"}
        values = {n: rw(n, float(getattr(defaults, n)), texts[n], *SETTING_RANGES[n]) for n in _CORE_PARAMS}
        self._core = OperatorCore(self._functions(environment), OperatorSettings(**values))
        self._environment = environment
        self._state = "driving"
        self._drop_info: dict | None = None
        self._reopt: dict | None = None
        self._goal_handle = None
        self._awaited: GaitParameters | None = None
        self._last_t = 0.0
        self._last_obs_t: float | None = None
        self._visible: bool | None = None  # the last frame's: the screen says why a speed is missing
        self._last_refusal: str | None = None
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)

        self._gait_pub = self.create_publisher(GaitParameters, "/gait", RELIABLE)
        self._measured_pub = self.create_publisher(TwistStamped, "/operator/measured", RELIABLE)
        self._ack_pub = self.create_publisher(LockstepAck, "/lockstep/ack", RELIABLE)
        self._participant = Participant(OPERATOR)  # lockstep: a frame acknowledged once the CPG has our gait
        self._status_pub = self.create_publisher(String, "/operator/status", RELIABLE)
        self.create_subscription(Twist, "/operator/command", self._on_command, RELIABLE)
        self.create_subscription(TrackerObservation, "/tracker/observation", self._on_observation, RELIABLE)
        self.create_subscription(GaitParameters, "/cpg/gait_ack", self._on_ack, RELIABLE)
        self.create_service(Trigger, "/operator/reoptimize", self._on_reoptimize, qos_profile=SERVICE_QOS)
        self._optimize = ActionClient(self, Optimize, "/optimize")
        self._reposition = self.create_client(Reposition, "/sim/reposition")
        self.create_timer(0.5, self._resend, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"operator ready: library={self._library_path.resolve()}, environment={environment}, "
                               f"top speed {self._core.functions.max_speed_mps:.3f} m/s")

    # --- parameters ------------------------------------------------------------------
    def _functions(self, environment: str) -> InterfaceFunctions:
        """The environment's interface functions from the library, read-only (raises ValueError naming the file
        or the environment: at start-up the node then stops with that one line)."""
        return environment_functions(self._library_path, environment)

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        values = {n: getattr(self._core.settings, n) for n in _CORE_PARAMS}
        for p in params:
            if p.name == "environment":
                try:
                    self._functions(p.value)
                except ValueError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
            elif p.name == "reoptimize_optimizer" and p.value not in OPTIMIZER_NAMES:
                return SetParametersResult(successful=False, reason=f"reoptimize_optimizer = {p.value!r}, "
                                           f"allowed: {', '.join(OPTIMIZER_NAMES)}")
            elif p.name == "reoptimize_protocol" and p.value not in ("", *PROTOCOL_NAMES):
                return SetParametersResult(successful=False, reason=f"reoptimize_protocol = {p.value!r}, "
                                           f"allowed: '', {', '.join(PROTOCOL_NAMES)}")
            elif p.name in values:
                values[p.name] = p.value
        try:
            OperatorSettings(**values)
        except (ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply(self, params: list[Parameter]) -> None:
        names = {p.name for p in params}
        if "environment" in names:
            self._environment = self.get_parameter("environment").value
            self._core.set_functions(self._functions(self._environment))
            self.get_logger().info(f"environment {self._environment}: top speed {self._core.functions.max_speed_mps:.3f} m/s")
        if names & set(_CORE_PARAMS):
            settings = OperatorSettings(**{n: self.get_parameter(n).value for n in _CORE_PARAMS})
            functions, target = self._core.functions, self._core.target
            self._core = OperatorCore(functions, settings)
            self._core.target = target

    # --- commands and frames -------------------------------------------------------------
    def _on_command(self, msg: Twist) -> None:
        try:
            notes = self._core.on_twist(msg.linear.x, msg.angular.z)
        except ValueError as exc:
            self.get_logger().error(f"/operator/command ignored: {exc}", throttle_duration_sec=REFUSAL_EVERY_S)
            return
        for note in notes:
            self.get_logger().warning(f"/operator/command: {note}", throttle_duration_sec=REFUSAL_EVERY_S)

    def _on_observation(self, msg: TrackerObservation) -> None:
        t = ns_from_time(msg.header.stamp) / NS_PER_S
        tick = ns_from_time(msg.header.stamp) // TICK_NS
        if self._last_obs_t is not None and t == self._last_obs_t:
            if self._lockstep:  # a frame the lockstep bridge announced again: acknowledged again if it was
                self._publish_ack(self._participant.seen(tick))
            return
        self._last_obs_t = t
        self._last_t = t
        self._visible = bool(msg.visible)
        result = self._core.on_frame(t, msg.position.x, msg.position.y, msg.visible)
        self._participant.begin(tick)
        if result.gait is not None:
            self._send(result.gait, (tick + 1) * TICK_NS)  # from the next tick, as the optimizer's gaits
        else:
            self._ack()
        info = self._reopt
        if (result.motion is not None and info is not None and "ended_s" in info and "after_mps" not in info
                and t >= info["ended_s"] + self._core.settings.settle_s + self._core.settings.speed_window_s):
            info["after_mps"] = result.motion.speed_mps  # the re-optimized gait, settled, as the operator drives it
            self.get_logger().info(f"after the re-optimization: {result.motion.speed_mps:.3f} m/s measured "
                                   f"(before: {info.get('before_mps') or float('nan'):.3f} m/s)")
        if result.motion is not None:
            out = TwistStamped()
            out.header.stamp = msg.header.stamp
            out.header.frame_id = "arena"
            out.twist.linear.x = result.motion.speed_mps
            out.twist.angular.z = result.motion.yaw_rate_rad_s
            self._measured_pub.publish(out)
        if result.drop is not None:
            d = result.drop
            self._state = "speed_drop"
            self._drop_info = {"since_s": d.since_s, "t_s": d.t_s, "measured_mps": d.measured_mps,
                               "predicted_mps": d.predicted_mps, "ratio": d.ratio,
                               "frequency_hz": self._core.sent.frequency_hz if self._core.sent else None}
            self.get_logger().warning(
                f"speed drop: {d.measured_mps:.3f} m/s measured against {d.predicted_mps:.3f} m/s predicted "
                f"({100 * d.ratio:.0f} %) since t = {d.since_s:.1f} s in environment {self._environment}")
        if self._state == "speed_drop" and self.get_parameter("auto_reoptimize").value:
            # Tried at every frame until it starts: the action server may not be discovered yet.
            ok, text = self._start_reoptimization()
            if ok:
                self.get_logger().info(text)
            elif text != self._last_refusal:
                self.get_logger().warning(f"re-optimization not started: {text}")
            self._last_refusal = None if ok else text
        self._publish_status(result)

    def _send(self, gait, stamp_ns: int) -> None:
        msg = gait_to_msg(gait, stamp_ns)
        self._gait_pub.publish(msg)
        self._awaited = msg
        if not self._lockstep:
            self._ack()

    def _ack(self) -> None:
        """Lockstep: frame done (its gait, if any, is in the CPG's inbox); the CPG may compute on."""
        if self._lockstep:
            self._publish_ack(self._participant.done())

    def _publish_ack(self, ack: Ack | None) -> None:
        if ack is not None:
            self._ack_pub.publish(LockstepAck(tick=ack.tick, participant=ack.participant, next_tick=ack.next_tick,
                                              gait_report=ack.gait_report))

    def _on_ack(self, msg: GaitParameters) -> None:
        if self._awaited is not None and msg == self._awaited:
            self._awaited = None
            self._ack()

    def _resend(self) -> None:
        if self._awaited is not None and not self._core.paused:
            self._gait_pub.publish(self._awaited)

    def _publish_status(self, result) -> None:
        g = self._core.sent
        m = result.motion
        status = {"t_s": self._last_t, "environment": self._environment, "world": self._world, "state": self._state,
                  "command": {"speed_mps": self._core.target.speed_mps, "turn": self._core.target.turn},
                  "ramped": {"speed_mps": self._core.command.speed_mps, "turn": self._core.command.turn},
                  "top_speed_mps": self._core.functions.max_speed_mps,
                  "gait": None if g is None else {"frequency_hz": g.frequency_hz,
                                                  "amplitude_deg": math.degrees(g.amplitude_rad),
                                                  "turn": (g.amplitude_left_rad - g.amplitude_right_rad) / g.amplitude_rad
                                                  if g.amplitude_rad > 0 else 0.0,
                                                  "phase_lag": g.phase_lag_cycles, "amplitude_gain": g.amplitude_gain},
                  "predicted_mps": result.predicted_mps,
                  "measured_mps": None if m is None else m.speed_mps,
                  "visible": self._visible,
                  "heading_deg": None if m is None else math.degrees(m.heading_rad),
                  "yaw_rate_rad_s": None if m is None else m.yaw_rate_rad_s,
                  "drop": self._drop_info, "reoptimization": self._reopt}
        self._status_pub.publish(String(data=json.dumps(status)))

    # --- re-optimization ---------------------------------------------------------------------
    def _on_reoptimize(self, _request, response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = self._start_reoptimization()
        return response

    def _start_reoptimization(self) -> tuple[bool, str]:
        if self._core.paused:
            return False, "a re-optimization is already running"
        gait = self._core.sent
        if gait is None or gait.amplitude_rad <= 0.0:
            return False, "the robot is not moving: command a speed first (the re-optimization runs at its frequency)"
        if not self._optimize.server_is_ready():
            return False, "the optimizer node's /optimize action is not available"
        frequency = gait.frequency_hz
        a, phi, gain = self._core.functions.shape(frequency)
        protocol = self.get_parameter("reoptimize_protocol").value
        request = Request(world=self._world, frequency_hz=frequency, optimizer=self.get_parameter("reoptimize_optimizer").value,
                          protocol=protocol or None, budget=int(self.get_parameter("reoptimize_budget").value),
                          start=(a, phi, gain))
        goal = optimize_goal(request)
        self._core.pause()
        self._state = "reoptimizing"
        measured = self._core.motion.speed_mps if self._core.motion is not None else None
        self._reopt = {"environment": self._environment, "world": self._world, "frequency_hz": frequency,
                       "protocol": request.protocol_name, "start": {"amplitude_deg": math.degrees(a), "phase_lag": phi,
                                                                     "amplitude_gain": gain},
                       "before_mps": measured, "predicted_mps": self._core.functions.predicted_speed(frequency),
                       "started_s": self._last_t, "evaluations": 0}
        self._optimize.send_goal_async(goal, feedback_callback=self._on_feedback).add_done_callback(self._on_goal_response)
        return True, (f"re-optimization started: {request.optimizer} at {frequency:.3f} Hz in world {self._world} "
                      f"({request.protocol_name}), budget {request.budget}, from A = {math.degrees(a):.1f} deg, "
                      f"Phi = {phi:.2f}, alpha_1 = {gain:.2f}")

    def _on_feedback(self, fb) -> None:
        if self._reopt is not None:
            self._reopt["evaluations"] = int(fb.feedback.evaluations_used)
            self._reopt["best_so_far_mps"] = float(fb.feedback.best_speed_mps)

    def _on_goal_response(self, future) -> None:
        handle = future.result()
        if handle is None or not handle.accepted:
            self.get_logger().error("the optimizer node rejected the re-optimization goal")
            self._reopt["error"] = "goal rejected"
            self._end_reoptimization()
            return
        self._goal_handle = handle
        handle.get_result_async().add_done_callback(self._on_result)

    def _on_result(self, future) -> None:
        result = future.result().result
        info = self._reopt
        valid = [e for e in result.evaluations if not e.voided]
        if result.best.frequency_hz > 0.0 and valid:
            best = gait_from_msg(result.best)
            new_env = self.get_parameter("new_environment").value or f"{info['environment']}+reoptimized"
            row = LibraryGait(environment=new_env, frequency_hz=info["frequency_hz"], amplitude_rad=best.amplitude_rad,
                              phase_lag_cycles=best.phase_lag_cycles, amplitude_gain=best.amplitude_gain,
                              speed_mps=float(result.best_speed_mps), world=self._world,
                              optimizer=self.get_parameter("reoptimize_optimizer").value, protocol=info["protocol"],
                              preset="operator", run_id=result.run_id, source="optimizer_node /optimize",
                              evaluations=len(valid), code_version=code_version())
            try:
                with GaitLibrary(self._library_path, mode="w") as lib:
                    lib.add(row)
            except LibraryError as exc:  # the file changed since start-up: keep driving, say why nothing was stored
                self.get_logger().error(f"re-optimization {result.run_id}: best gait not stored: {exc}")
                info.update(success=False, message=str(exc), ended_s=self._last_t)
                self._end_reoptimization()
                return
            # The first evaluation is the start point, the library's gait: the protocol's own before/after.
            info["first_evaluation_mps"] = float(valid[0].speed_mps)
            info.update(success=result.success, message=result.message, run_id=result.run_id, new_environment=new_env,
                        best={"amplitude_deg": math.degrees(best.amplitude_rad), "phase_lag": best.phase_lag_cycles,
                              "amplitude_gain": best.amplitude_gain}, best_speed_mps=float(result.best_speed_mps),
                        evaluations=len(valid), ended_s=self._last_t)
            self.get_logger().info(f"re-optimization {result.run_id}: {result.message}; best {result.best_speed_mps:.3f} m/s "
                                   f"stored as environment {new_env}")
            self._end_reoptimization()
            self.set_parameters([Parameter("environment", value=new_env)])
        else:
            info.update(success=False, message=result.message, ended_s=self._last_t)
            self.get_logger().error(f"re-optimization failed: {result.message}")
            self._end_reoptimization()

    def _end_reoptimization(self) -> None:
        """Back to driving; with reposition_after, first the robot back to the start pose (as the protocols'
        operator does): the last evaluations may have left it curled up or at the arena's edge."""
        self._goal_handle = None
        if self.get_parameter("reposition_after").value and self._reposition.service_is_ready():
            self._reposition.call_async(Reposition.Request()).add_done_callback(lambda _f: self._drive_again())
        else:
            self._drive_again()

    def _drive_again(self) -> None:
        self._state = "driving"
        if self._reopt is not None:
            self._reopt["ended_s"] = self._last_t
        self._core.resume()


def main(args: list[str] | None = None) -> None:
    spin_node(OperatorNode, args)
