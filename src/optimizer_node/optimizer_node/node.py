"""ROS 2 node of the offboard PC's optimizer (thin wrapper of :class:`EvaluationDriver`).

The driver is a pure state machine; this node feeds it tracker observations, the
CPG's reports of the gait that runs, the sim's reports of repositions and the
disturbances it sees itself (sim time going backwards: a restarted bridge), and
carries out its commands (reposition service, gait over /gait, records on
/optimizer/evaluations, action feedback and result) one after the other, never
blocking the executor.

No wait is unbounded: the reposition service, the CPG's acknowledgement of a gait
and the observations each have a wall-time bound (parameters); past it the run
ends FAILED with a message naming the silent node and topic, and stays unfinished
in the store, so the same goal resumes it. A cancel stops the run at the next
evaluation boundary (CANCELED, resumable).
"""

from __future__ import annotations

import math
import os
import sqlite3
import time
from collections import deque
from pathlib import Path

from amphibot_msgs.action import Optimize
from amphibot_msgs.msg import EvaluationRecord as EvaluationMsg
from amphibot_msgs.msg import GaitParameters, LockstepAck, TrackerObservation
from amphibot_msgs.srv import Reposition as RepositionSrv
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future
from std_msgs.msg import Header

from lab_core.lockstep import MAX_FRAME_GAP_TICKS, OPTIMIZER, Ack, Participant
from lab_core.robot import BODY_LENGTH_M, NS_PER_S, TICK_NS
from lab_core.ros import (
    LATCHED,
    RELIABLE,
    gait_from_msg,
    gait_to_msg,
    ns_from_time,
    report_key_of,
    spin_node,
    time_from_ns,
)
from optimizer_node.ask_tell import Status
from optimizer_node.campaign import Request, gait_of, in_arena, open_driver, parse_protocol_overrides, point_of
from optimizer_node.driver import EvaluationDriver, Finished, Report, Reposition, SendGait
from optimizer_node.store import EvaluationRecord, RunStore

REPOSITION_RETRY_S = 2.0
"""Wall time [s] after which an unanswered /sim/reposition call is made again (within reposition_timeout_s)."""


def record_to_msg(run_id: str, record: EvaluationRecord, frequency_hz: float) -> EvaluationMsg:
    msg = EvaluationMsg(run_id=run_id, index=record.index, attempt=record.attempt, voided=record.voided,
                        reason=record.reason)
    # stamped with the time the gait went out: a reader can tell how long the run took in sim time
    msg.parameters = gait_to_msg(gait_of(record.x, frequency_hz), round(record.sim_time_sent_s * NS_PER_S))
    msg.distance_m = record.distance_m if record.distance_m is not None else math.nan
    msg.duration_s = record.duration_s if record.duration_s is not None else math.nan
    msg.speed_mps = record.speed_mps if record.speed_mps is not None else math.nan
    msg.speed_blps = record.speed_blps if record.speed_blps is not None else math.nan
    # A voided attempt that ended before its window opened has no window start: use the send time.
    start = record.sim_time_start_s if record.sim_time_start_s is not None else record.sim_time_sent_s
    msg.sim_time_start = time_from_ns(round(start * NS_PER_S))
    msg.sim_time_end = time_from_ns(round(record.sim_time_end_s * NS_PER_S))
    return msg


class OptimizerNode(Node):
    """Online gait optimization while the robot keeps moving (seed sec. VI-VII).

    Action server:
        /optimize (amphibot_msgs/action/Optimize): one run at a time; feedback per evaluation;
            a goal naming an unfinished run_id resumes it from the store.
    Publishes:
        /gait (amphibot_msgs/GaitParameters): the radio link to the CPG, stamped with the tick
            it applies from; /optimizer/evaluations (amphibot_msgs/EvaluationRecord): every
            evaluation, voided ones included, after it is in the store;
        /lockstep/ack (amphibot_msgs/LockstepAck): lockstep only, after each observation is handled, and
            after each /cpg/gait report is handled (naming it in gait_report: the CPG computes no tick
            of a gait change before that, so no frame after it is measured before the report is here).
    Subscribes:
        /tracker/observation (amphibot_msgs/TrackerObservation), /cpg/gait_ack (the CPG's radio acknowledgement),
        /cpg/gait (GaitParameters, latched: the gait that runs, from when; integrity of the evaluations),
        /sim/repositioned (std_msgs/Header: every reposition; one the run did not ask for voids its evaluation).
    Clients:
        /sim/reposition (amphibot_msgs/srv/Reposition).
    Parameters:
        store_path (runs/optimizer.sqlite), lockstep (false), hold_when_idle (false: in lockstep, hold
        the sim at its current frame while no run is active, so a run in a fresh graph starts at tick 0),
        reposition_timeout_s (10 s wall: sim_bridge's answer on /sim/reposition), gait_ack_timeout_s
        (10 s wall: cpg_node's acknowledgement on /cpg/gait_ack, lockstep), observation_timeout_s (30 s
        wall without an observation on /tracker/observation during a run), protocol_settings ("": the
        protocol's settings over the world's defaults for new runs, e.g. "settle_s=2,measure_s=4").
        Each timeout ends the run FAILED (unfinished in the store, resumable); all three are 0.1..3600 s.
    """

    def __init__(self) -> None:
        super().__init__("optimizer_node")

        def d(name, default, text):
            return self.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value

        store_path = Path(d("store_path", "runs/optimizer.sqlite", "SQLite run store (WAL) [path]"))
        self._lockstep = d("lockstep", False, "acknowledge every observation on /lockstep/ack once handled")
        self._hold = d("hold_when_idle", False, "lockstep: hold the sim at its current frame while no run is active")

        def bound(name, default, text):
            descriptor = ParameterDescriptor(description=text, read_only=True, floating_point_range=[
                FloatingPointRange(from_value=0.1, to_value=3600.0)])
            return float(self.declare_parameter(name, default, descriptor).value)

        self._bounds = {
            "reposition": bound("reposition_timeout_s", 10.0, "wall time for sim_bridge to answer /sim/reposition [s]"),
            "gait": bound("gait_ack_timeout_s", 10.0, "wall time for cpg_node to acknowledge a gait [s]"),
            "observation": bound("observation_timeout_s", 30.0, "wall time without an observation in a run [s]"),
        }
        self._protocol_overrides = parse_protocol_overrides(
            d("protocol_settings", "", "protocol settings over the world's defaults for new runs: NAME=NUMBER,..."))
        store_path.parent.mkdir(parents=True, exist_ok=True)
        self._store_path = store_path
        self._store = RunStore(store_path)
        self._driver: EvaluationDriver | None = None
        self._request: Request | None = None
        self._goal_handle = None
        self._done: Future | None = None
        self._result: Optimize.Result | None = None
        self._queue: deque = deque()
        self._blocked: str | None = None
        self._awaited_gait: GaitParameters | None = None
        self._participant = Participant(OPTIMIZER)  # lockstep: frames and reports to acknowledge, when
        self._last_obs: TrackerObservation | None = None
        self._records: list[EvaluationMsg] = []
        self._start_pending = False
        self._blocked_since = 0.0  # wall (monotonic) time [s] the current wait began
        self._obs_wall = 0.0  # wall (monotonic) time [s] of the last observation (or the run's start)
        self._obs_arrival_ns = 0  # the node's clock (sim time in realtime) when the last observation arrived
        self._own_repositions: set[int] = set()
        self._reposition_seq = 0
        self._reposition_called = 0.0

        self._gait_pub = self.create_publisher(GaitParameters, "/gait", RELIABLE)
        self._eval_pub = self.create_publisher(EvaluationMsg, "/optimizer/evaluations", RELIABLE)
        self._ack_pub = self.create_publisher(LockstepAck, "/lockstep/ack", RELIABLE)
        self.create_subscription(TrackerObservation, "/tracker/observation", self._on_observation, RELIABLE)
        self.create_subscription(GaitParameters, "/cpg/gait_ack", self._on_cpg_gait_ack, RELIABLE)
        self.create_subscription(GaitParameters, "/cpg/gait", self._on_cpg_gait, LATCHED)
        self.create_subscription(Header, "/sim/repositioned", self._on_sim_repositioned, RELIABLE)
        self._reposition = self.create_client(RepositionSrv, "/sim/reposition")
        # Radio retries: a gait the CPG has not acknowledged goes out again (it may have been sent
        # before discovery matched the CPG's subscription).
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.5, self._resend_gait, clock=steady)
        # Bounds on every wait, cancel between evaluations, and (realtime) the sim-clock check that
        # voids an evaluation whose tracker fell silent: no observation would report it.
        self.create_timer(0.25, self._watchdog, clock=steady)
        self._action = ActionServer(self, Optimize, "/optimize", execute_callback=self._execute,
                                    goal_callback=self._on_goal, cancel_callback=lambda _g: CancelResponse.ACCEPT)
        self.get_logger().info(f"optimizer ready: store={store_path.resolve()}, lockstep={self._lockstep}, pid={os.getpid()}")

    # --- the action ----------------------------------------------------------------
    def _on_goal(self, goal: Optimize.Goal) -> GoalResponse:
        if self._driver is not None:
            self.get_logger().warning("rejected goal: a run is in progress")
            return GoalResponse.REJECT
        try:
            self._request = self._request_of(goal)
        except ValueError as exc:
            self.get_logger().error(f"rejected goal: {exc}")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _request_of(self, goal: Optimize.Goal) -> Request:
        start = None
        if goal.start.frequency_hz != 0.0:
            start = (goal.start.amplitude_left_rad + goal.start.amplitude_right_rad, goal.start.phase_lag_cycles,
                     goal.start.amplitude_gain)
        return Request(world=goal.world, frequency_hz=goal.frequency_hz, optimizer=goal.optimizer,
                       protocol=goal.protocol or None, budget=int(goal.budget), start=start, run_id=goal.run_id or None,
                       protocol_overrides=self._protocol_overrides)

    async def _execute(self, goal_handle) -> Optimize.Result:
        request, self._request = self._request, None
        try:
            self._driver = open_driver(self._store, request)
        except (ValueError, sqlite3.Error) as exc:
            message = f"{exc} (store {self._store_path.resolve()})"
            self.get_logger().error(f"goal aborted: {message}")
            goal_handle.abort()
            return Optimize.Result(success=False, message=message, run_id=goal_handle.request.run_id)
        self._frequency = request.frequency_hz
        self._world = request.world
        self._records = [record_to_msg(self._driver.run_id, r, self._frequency)
                         for r in self._store.evaluations(self._driver.run_id)]
        self._goal_handle = goal_handle
        self._done = Future()
        self._obs_wall = time.monotonic()
        self.get_logger().info(f"run {self._driver.run_id}: {request} ({len(self._records)} evaluations in the store)")
        if self._last_obs is not None:
            self._start(self._last_obs)
        else:
            self._start_pending = True  # start on the first frame, as a run in a held graph does
        await self._done
        return self._result

    def _start(self, obs: TrackerObservation) -> None:
        self._start_pending = False
        self._queue.extend(self._driver.start(ns_from_time(obs.header.stamp) / NS_PER_S))
        self._pump()

    def _finish(self, command: Finished) -> None:
        result = command.result
        ok = result.status.name in ("CONVERGED", "COMPLETED", "BUDGET_EXHAUSTED")
        self._end(result.status, result.message, ok)

    def _end(self, status: Status, message: str, ok: bool) -> None:
        """Answer the goal with the run's best so far and end it; the store says whether it is finished."""
        driver, handle = self._driver, self._goal_handle
        result = driver.result()
        out = Optimize.Result(success=ok, message=f"{status.name}: {message}", run_id=driver.run_id)
        if result.best_x is not None:
            out.best = gait_to_msg(gait_of(tuple(result.best_x), self._frequency))
            out.best_speed_mps = float(result.best_value)
            out.best_speed_blps = float(result.best_value) / BODY_LENGTH_M
        out.evaluations = list(self._records)
        self._result = out
        if status is Status.CANCELED:
            handle.canceled()
        elif ok:
            handle.succeed()
        else:
            handle.abort()
        if ok or status is Status.CANCELED:
            self.get_logger().info(f"run {driver.run_id} ended: {out.message}")
        else:
            self.get_logger().error(f"run {driver.run_id} ended: {out.message}")
        self._driver = self._goal_handle = None
        self._queue.clear()
        self._blocked = self._awaited_gait = None
        self._start_pending = False
        self._done.set_result(True)

    def _stop_unfinished(self, status: Status, why: str) -> None:
        """End the run here without closing it in the store (FAILED on a bound, or CANCELED): resumable."""
        run_id = self._driver.run_id
        self._end(status, f"{why}; run {run_id} stays unfinished in {self._store_path.resolve()}: "
                          f"send the goal again with run_id {run_id} to resume it", False)
        self._pump()

    def _watchdog(self) -> None:
        """Every 0.25 s of wall time: bounds on the waits, cancel between evaluations, realtime sim-clock check."""
        if self._driver is None:
            return
        now = time.monotonic()
        if self._blocked == "reposition" and now - self._reposition_called > REPOSITION_RETRY_S:
            self._call_reposition()
        if self._blocked is not None and now - self._blocked_since > self._bounds[self._blocked]:
            silent = {"reposition": "sim_bridge did not answer the /sim/reposition service",
                      "gait": "cpg_node did not acknowledge the gait on /cpg/gait_ack"}[self._blocked]
            self._stop_unfinished(Status.FAILED, f"{silent} within {self._bounds[self._blocked]:g} s "
                                                 f"({'reposition' if self._blocked == 'reposition' else 'gait_ack'}"
                                                 f"_timeout_s)")
            return
        if self._blocked is None and now - self._obs_wall > self._bounds["observation"]:
            nodes = "tracker_node" + (" (or sim_bridge / cpg_node: the lockstep sim did not reach the next frame)"
                                      if self._lockstep else "")
            self._stop_unfinished(Status.FAILED, f"no observation on /tracker/observation for "
                                                 f"{now - self._obs_wall:.1f} s of wall time from {nodes} "
                                                 f"(observation_timeout_s = {self._bounds['observation']:g} s)")
            return
        if self._goal_handle.is_cancel_requested and not self._driver.evaluating and self._blocked is None:
            self._stop_unfinished(Status.CANCELED, "canceled between evaluations")
            return
        if not self._lockstep and self._blocked is None and self._last_obs is not None:
            # Sim time since the last observation arrived, counted from its stamp: the tracker's own
            # latency (a camera frame is rendered first) is not a gap, a silent tracker is.
            since_ns = self.get_clock().now().nanoseconds - self._obs_arrival_ns
            if since_ns > 0:
                t_s = (ns_from_time(self._last_obs.header.stamp) + since_ns) / NS_PER_S
                self._queue.extend(self._driver.on_time(t_s))
                self._pump()

    # --- carrying out the driver's commands ------------------------------------------
    def _pump(self) -> None:
        while self._queue and self._blocked is None:
            command = self._queue.popleft()
            if isinstance(command, Reposition):
                self._blocked, self._blocked_since = "reposition", time.monotonic()
                self._reposition_seq += 1
                self._call_reposition()
            elif isinstance(command, SendGait):
                if command.apply_at_s is None:
                    stamp_ns = self._apply_tick() * TICK_NS
                else:  # a full reset: from the reposition's tick, which the CPG has not computed yet
                    stamp_ns = round(command.apply_at_s * NS_PER_S)
                msg = gait_to_msg(gait_of(command.x, self._frequency), stamp_ns, command.restart)
                self._gait_pub.publish(msg)
                self._awaited_gait = msg  # resent every 0.5 s until the CPG acknowledges it (a lossy radio)
                if self._lockstep:  # the sim must not pass the apply tick before the CPG has the gait
                    self._blocked, self._blocked_since = "gait", time.monotonic()
            elif isinstance(command, Report):
                self._report(command)
                if self._goal_handle.is_cancel_requested and not (self._queue and isinstance(self._queue[0], Finished)):
                    self._stop_unfinished(Status.CANCELED, f"canceled after evaluation {command.record.index}."
                                                           f"{command.record.attempt}")
                    return
            elif isinstance(command, Finished):
                self._finish(command)
        if self._lockstep and not self._queue and self._blocked is None:
            self._ack(self._participant.done())

    def _apply_tick(self) -> int:
        """The gait goes out with the next tick after the observation being handled."""
        if self._last_obs is None:
            return 0
        return ns_from_time(self._last_obs.header.stamp) // TICK_NS + 1

    def _report(self, command: Report) -> None:
        msg = record_to_msg(self._driver.run_id, command.record, self._frequency)
        self._records.append(msg)
        self._eval_pub.publish(msg)
        p = command.progress
        fb = Optimize.Feedback(evaluation=msg, evaluations_used=p.evaluations)
        if p.best_x is not None:
            fb.best = gait_to_msg(gait_of(tuple(p.best_x), self._frequency))
            fb.best_speed_mps = float(p.best_speed_mps)
        self._goal_handle.publish_feedback(fb)
        state = f"voided ({p.reason})" if p.voided else f"{p.speed_mps:.3f} m/s"
        self.get_logger().info(f"evaluation {p.index}.{p.attempt}: {state}; best {p.best_speed_mps or 0.0:.3f} m/s")

    def _call_reposition(self) -> None:
        """(Re)issue the pending reposition once the service is matched: a request or its answer sent
        before discovery completed is lost, and repositioning twice at one frame does nothing more."""
        self._reposition_called = time.monotonic()
        if self._reposition.service_is_ready():
            seq = self._reposition_seq
            future = self._reposition.call_async(RepositionSrv.Request())
            future.add_done_callback(lambda f: self._on_repositioned(f, seq))

    def _on_repositioned(self, future, seq: int) -> None:
        if self._driver is None or self._blocked != "reposition" or seq != self._reposition_seq:
            return  # the run ended while the call was out (a bound, a cancel), or a retry's second answer
        self._blocked = None
        response = future.result()
        if response is None or not response.success:
            self.get_logger().error(f"reposition failed: {getattr(response, 'message', 'no response')}; retrying")
            self._queue.appendleft(Reposition(-1, -1))
        else:
            self._own_repositions.add(ns_from_time(response.stamp))
            self._queue.extend(self._driver.on_repositioned(ns_from_time(response.stamp) / NS_PER_S))
        self._pump()

    def _ack(self, ack: Ack | None) -> None:
        if ack is not None:
            self._ack_pub.publish(LockstepAck(tick=ack.tick, participant=ack.participant, next_tick=ack.next_tick,
                                              gait_report=ack.gait_report, horizon_tick=self._horizon_tick(ack.tick)))

    def _horizon_tick(self, tick: int) -> int:
        """The first tick whose frame may make the driver act (0: the next frame may): the CPG need not wait
        for this node's acknowledgement of the frames before it (lab_core.lockstep, ``horizon_tick``)."""
        if self._driver is None or self._queue or self._blocked is not None:
            return 0
        quiet_s = self._driver.quiet_until_s()
        if quiet_s is None:
            return 0
        horizon = math.floor(quiet_s * NS_PER_S) // TICK_NS  # every frame before it is at a time < quiet_s
        return min(horizon, tick + MAX_FRAME_GAP_TICKS) if horizon > tick + 1 else 0

    def _on_cpg_gait(self, msg: GaitParameters) -> None:
        """The CPG reports the gait that runs: integrity of the evaluation under way.

        Lockstep: the report is acknowledged like a frame, once what the driver made of it is carried
        out (a void's reposition and the reset gait included), so the CPG computes the change only
        then, with the reset gait in its inbox if one came. The acknowledgement names the report's
        own tick, which the CPG's gate has released already (no frame is acknowledged by it).
        """
        self._participant.report_handled(ns_from_time(msg.header.stamp) // TICK_NS, report_key_of(msg))
        if self._lockstep and self._driver is None and self._hold:
            self._ack(self._participant.report_only())  # the held frame stays unacknowledged
            return
        if self._driver is not None:
            try:
                x = point_of(gait_from_msg(msg), self._frequency)
            except ValueError:
                x = None
            self._queue.extend(self._driver.on_cpg_gait(ns_from_time(msg.header.stamp) / NS_PER_S, x, msg.restart))
        self._pump()

    def _on_sim_repositioned(self, msg: Header) -> None:
        """The sim placed the robot (anyone's call): one this run did not ask for voids its evaluation."""
        stamp_ns = ns_from_time(msg.stamp)
        if self._driver is None or stamp_ns in self._own_repositions or self._blocked == "reposition":
            return  # ours (the service's answer may come before or after this report)
        self._queue.extend(self._driver.on_sim_repositioned(stamp_ns / NS_PER_S))
        self._pump()

    def _resend_gait(self) -> None:
        """Radio retries, in both modes: in realtime a lost gait would otherwise never run (the
        evaluation would be voided for it); in lockstep the sim holds until the acknowledgement."""
        if self._awaited_gait is not None:
            self._gait_pub.publish(self._awaited_gait)

    def _on_cpg_gait_ack(self, msg: GaitParameters) -> None:
        if self._awaited_gait is None or msg != self._awaited_gait:
            return
        self._awaited_gait = None
        if self._blocked == "gait":
            self._blocked = None
            self._pump()

    # --- observations ----------------------------------------------------------------
    def _on_observation(self, msg: TrackerObservation) -> None:
        tick = ns_from_time(msg.header.stamp) // TICK_NS
        if self._last_obs is not None and msg.header.stamp == self._last_obs.header.stamp:
            if self._lockstep:  # the sim re-announced the frame: acknowledged again if it was
                self._ack(self._participant.seen(tick))
            return
        previous, self._last_obs = self._last_obs, msg
        self._obs_wall = time.monotonic()
        self._obs_arrival_ns = self.get_clock().now().nanoseconds
        back = previous is not None and ns_from_time(msg.header.stamp) < ns_from_time(previous.header.stamp)
        if back:
            self._own_repositions.clear()  # stamps of the old sim's clock
        if back and self._driver is not None:
            t_old, t_new = (ns_from_time(m.header.stamp) / NS_PER_S for m in (previous, msg))
            self._queue.extend(self._driver.on_disturbance(
                t_new, f"sim time went back from t = {t_old:.3f} s to {t_new:.3f} s: sim_bridge restarted"))
        if self._lockstep:
            self._participant.begin(tick)
        if self._driver is None:
            if not (self._hold and self._lockstep):
                self._pump()
            return  # holding: the sim stays at this frame until a run starts
        if self._start_pending:
            self._start(msg)
            return
        if self._blocked is None:
            t_s = ns_from_time(msg.header.stamp) / NS_PER_S
            x, y = msg.position.x, msg.position.y
            self._queue.extend(self._driver.on_observation(t_s, x, y, msg.visible,
                                                           in_arena(self._world, msg.visible, x, y)))
        self._pump()

    def destroy_node(self) -> None:
        self._store.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    spin_node(OptimizerNode, args)
