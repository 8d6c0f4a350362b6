"""ROS 2 node of the offboard PC's optimizer (thin wrapper of :class:`EvaluationDriver`).

The driver is a pure state machine; this node feeds it tracker observations and
carries out its commands (reposition service, gait over /gait, records on
/optimizer/evaluations, action feedback and result) one after the other, never
blocking the executor.
"""

from __future__ import annotations

import math
import os
from collections import deque
from pathlib import Path

from amphibot_msgs.action import Optimize
from amphibot_msgs.msg import EvaluationRecord as EvaluationMsg
from amphibot_msgs.msg import GaitParameters, LockstepAck, TrackerObservation
from amphibot_msgs.srv import Reposition as RepositionSrv
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future

from lab_core.lockstep import OPTIMIZER
from lab_core.robot import BODY_LENGTH_M, NS_PER_S, TICK_NS
from lab_core.ros import RELIABLE, gait_to_msg, ns_from_time, spin_node, time_from_ns
from optimizer_node.campaign import Request, gait_of, in_arena, open_driver
from optimizer_node.driver import EvaluationDriver, Finished, Report, Reposition, SendGait
from optimizer_node.store import EvaluationRecord, RunStore


def record_to_msg(run_id: str, record: EvaluationRecord, frequency_hz: float) -> EvaluationMsg:
    msg = EvaluationMsg(run_id=run_id, index=record.index, attempt=record.attempt, voided=record.voided,
                        reason=record.reason)
    msg.parameters = gait_to_msg(gait_of(record.x, frequency_hz))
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
        /lockstep/ack (amphibot_msgs/LockstepAck): lockstep only, after each observation is handled.
    Subscribes:
        /tracker/observation (amphibot_msgs/TrackerObservation), /cpg/gait_ack (the CPG's radio acknowledgement).
    Clients:
        /sim/reposition (amphibot_msgs/srv/Reposition).
    Parameters:
        store_path (runs/optimizer.sqlite), lockstep (false), hold_when_idle (false: in lockstep, hold
        the sim at its current frame while no run is active, so a run in a fresh graph starts at tick 0).
    """

    def __init__(self) -> None:
        super().__init__("optimizer_node")

        def d(name, default, text):
            return self.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value

        store_path = Path(d("store_path", "runs/optimizer.sqlite", "SQLite run store (WAL) [path]"))
        self._lockstep = d("lockstep", False, "acknowledge every observation on /lockstep/ack once handled")
        self._hold = d("hold_when_idle", False, "lockstep: hold the sim at its current frame while no run is active")
        store_path.parent.mkdir(parents=True, exist_ok=True)
        self._store = RunStore(store_path)
        self._driver: EvaluationDriver | None = None
        self._request: Request | None = None
        self._goal_handle = None
        self._done: Future | None = None
        self._result: Optimize.Result | None = None
        self._queue: deque = deque()
        self._blocked: str | None = None
        self._awaited_gait: GaitParameters | None = None
        self._ack_tick: int | None = None  # observation tick to acknowledge once the queue is empty
        self._acked_tick: int | None = None
        self._last_obs: TrackerObservation | None = None
        self._records: list[EvaluationMsg] = []
        self._start_pending = False

        self._gait_pub = self.create_publisher(GaitParameters, "/gait", RELIABLE)
        self._eval_pub = self.create_publisher(EvaluationMsg, "/optimizer/evaluations", RELIABLE)
        self._ack_pub = self.create_publisher(LockstepAck, "/lockstep/ack", RELIABLE)
        self.create_subscription(TrackerObservation, "/tracker/observation", self._on_observation, RELIABLE)
        self.create_subscription(GaitParameters, "/cpg/gait_ack", self._on_cpg_gait_ack, RELIABLE)
        self._reposition = self.create_client(RepositionSrv, "/sim/reposition")
        # Radio retries: a gait the CPG has not acknowledged goes out again (it may have been sent
        # before discovery matched the CPG's subscription).
        self.create_timer(0.5, self._resend_gait, clock=Clock(clock_type=ClockType.STEADY_TIME))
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

    @staticmethod
    def _request_of(goal: Optimize.Goal) -> Request:
        start = None
        if goal.start.frequency_hz != 0.0:
            start = (goal.start.amplitude_left_rad + goal.start.amplitude_right_rad, goal.start.phase_lag_cycles,
                     goal.start.amplitude_gain)
        return Request(world=goal.world, frequency_hz=goal.frequency_hz, optimizer=goal.optimizer,
                       protocol=goal.protocol or None, budget=int(goal.budget), start=start, run_id=goal.run_id or None)

    async def _execute(self, goal_handle) -> Optimize.Result:
        request, self._request = self._request, None
        try:
            self._driver = open_driver(self._store, request)
        except ValueError as exc:
            goal_handle.abort()
            return Optimize.Result(success=False, message=str(exc), run_id=goal_handle.request.run_id)
        self._frequency = request.frequency_hz
        self._world = request.world
        self._records = [record_to_msg(self._driver.run_id, r, self._frequency)
                         for r in self._store.evaluations(self._driver.run_id)]
        self._goal_handle = goal_handle
        self._done = Future()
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
        driver, handle = self._driver, self._goal_handle
        result = command.result
        ok = result.status.name in ("CONVERGED", "COMPLETED", "BUDGET_EXHAUSTED")
        out = Optimize.Result(success=ok, message=f"{result.status.name}: {result.message}", run_id=driver.run_id)
        if result.best_x is not None:
            out.best = gait_to_msg(gait_of(tuple(result.best_x), self._frequency))
            out.best_speed_mps = float(result.best_value)
            out.best_speed_blps = float(result.best_value) / BODY_LENGTH_M
        out.evaluations = list(self._records)
        self._result = out
        if handle.is_cancel_requested:
            handle.canceled()
        elif ok:
            handle.succeed()
        else:
            handle.abort()
        self.get_logger().info(f"run {driver.run_id} finished: {out.message}")
        self._driver = self._goal_handle = None
        self._done.set_result(True)

    # --- carrying out the driver's commands ------------------------------------------
    def _pump(self) -> None:
        while self._queue and self._blocked is None:
            command = self._queue.popleft()
            if isinstance(command, Reposition):
                self._blocked = "reposition"
                self._reposition.call_async(RepositionSrv.Request()).add_done_callback(self._on_repositioned)
            elif isinstance(command, SendGait):
                stamp_ns = self._apply_tick() * TICK_NS
                msg = gait_to_msg(gait_of(command.x, self._frequency), stamp_ns)
                self._gait_pub.publish(msg)
                if self._lockstep:  # the sim must not pass the apply tick before the CPG has the gait
                    self._blocked, self._awaited_gait = "gait", msg
            elif isinstance(command, Report):
                self._report(command)
            elif isinstance(command, Finished):
                self._finish(command)
        if not self._queue and self._blocked is None and self._ack_tick is not None:
            self._ack_pub.publish(LockstepAck(tick=self._ack_tick, participant=OPTIMIZER))
            self._acked_tick, self._ack_tick = self._ack_tick, None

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

    def _on_repositioned(self, future) -> None:
        self._blocked = None
        response = future.result()
        if response is None or not response.success:
            self.get_logger().error(f"reposition failed: {getattr(response, 'message', 'no response')}; retrying")
            self._queue.appendleft(Reposition(-1, -1))
        else:
            self._queue.extend(self._driver.on_repositioned(ns_from_time(response.stamp) / NS_PER_S))
        self._pump()

    def _resend_gait(self) -> None:
        if self._blocked == "gait" and self._awaited_gait is not None:
            self._gait_pub.publish(self._awaited_gait)

    def _on_cpg_gait_ack(self, msg: GaitParameters) -> None:
        if self._blocked == "gait" and msg == self._awaited_gait:
            self._blocked, self._awaited_gait = None, None
            self._pump()

    # --- observations ----------------------------------------------------------------
    def _on_observation(self, msg: TrackerObservation) -> None:
        tick = ns_from_time(msg.header.stamp) // TICK_NS
        if self._last_obs is not None and msg.header.stamp == self._last_obs.header.stamp:
            if self._lockstep and self._acked_tick == tick:  # the sim re-announced a frame we finished
                self._ack_pub.publish(LockstepAck(tick=tick, participant=OPTIMIZER))
            return
        self._last_obs = msg
        if self._lockstep:
            self._ack_tick = tick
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
