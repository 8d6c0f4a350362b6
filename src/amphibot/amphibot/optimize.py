"""`amphibot optimize`: one whole optimization, through the graph or in process."""

from __future__ import annotations

import json
import math
import sys
import time
import uuid
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from amphibot.graph.launch import GraphFailure
from amphibot.report import rows_from_msgs, rows_from_store, summary, write_run_folder
from lab_core.link import RadioLink
from optimizer_node.campaign import Request
from sim_bridge.presets import load_preset


def _progress(console: Console, total: int) -> Progress:
    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TextColumn("{task.fields[status]}"), TimeElapsedColumn(), console=console, transient=False)


def _status(speed, best) -> str:
    now = "voided" if speed is None else f"{speed:.3f} m/s"
    return f"last {now} | best {best or 0.0:.3f} m/s"


@dataclass(frozen=True)
class OptimizeOptions:
    """What ``amphibot optimize`` is asked to do (its flags, checked by the CLI's argparse types).

    Attributes:
        request: the optimization; its ``run_id`` None for a new name from the time, world and optimizer.
        mode: ``lockstep``, ``realtime`` or ``inprocess``.
        tracker: the tracker node's source (``head`` or ``camera``).
        noise_std_m, seed: the tracker's measurement noise per axis [m] and its seed.
        attach: drive a graph started by ``amphibot launch`` instead of launching one.
        out: the folder of run folders.
        json: print the summary as one JSON object.
        record: None (no bag), '' (the run folder's bag) or the bag folder.
        video: render the best gait's clip and snapshot strip.
        link: the CPG node's radio link parameters (empty: a perfect link).
        preset: the robot preset the sim runs (sim_bridge.presets: ``sim``, ``real`` or a preset file).
    """

    request: Request
    mode: str = "lockstep"
    tracker: str = "head"
    noise_std_m: float = 0.0
    seed: int = 0
    attach: bool = False
    out: Path = Path("runs")
    json: bool = False
    record: str | None = None
    video: bool = True
    link: dict[str, object] = field(default_factory=dict)
    preset: str = "sim"


SERVER_TIMEOUT_S = 60.0
"""Wall time [s] the client waits for the optimizer node's action server (to appear, answer, come back)."""

ACCEPTANCE_GRACE_S = 5.0
"""Wall time [s] after sending a goal whose feedback already arrives that the client still waits for the goal's
acceptance before it takes the goal as accepted (:func:`accepted_handle`)."""


def accepted_handle(send, goal_id, fed_back, client, response_type, spin, check, clock=time.monotonic):
    """The goal handle of a sent goal: ``send``'s result, or, when the server's feedback for ``goal_id`` arrives
    (``fed_back()``) but its acceptance has not come ``ACCEPTANCE_GRACE_S`` after the send, a handle built from
    the goal's id, accepted.

    The server answers a goal request once; under load (a busy 2-core machine, a new client) that one response
    can be lost, as a service response sent before the server has matched the client's response reader is
    (DDS discovery), while the goal runs and its feedback, a topic, arrives. Its result is then asked for by the
    goal's id (the result requests are repeated every few seconds anyway). ``spin()`` runs the client's callbacks
    once, ``check()`` raises when the graph died; ``GraphFailure`` after ``SERVER_TIMEOUT_S`` with neither.
    """
    from rclpy.action.client import ClientGoalHandle

    sent = clock()
    while not send.done():
        spin()
        check()
        waited = clock() - sent
        if fed_back() and waited > ACCEPTANCE_GRACE_S:
            print(f"amphibot: the optimizer node runs the goal (its feedback arrives) but its acceptance did not "
                  f"come within {ACCEPTANCE_GRACE_S:g} s (a lost service response); asking for its result by "
                  "the goal's id", file=sys.stderr)
            return ClientGoalHandle(client, goal_id, response_type(accepted=True))
        if waited > SERVER_TIMEOUT_S:
            raise GraphFailure(f"the optimizer node did not answer the goal within {SERVER_TIMEOUT_S:g} s")
    return send.result()


def check_resume(folder: Path, store_path: Path, run_id: str) -> bool:
    """Whether ``run_id`` resumes from ``folder`` (it exists with content); raises ``StoreError`` if its store
    cannot be resumed from (missing, empty, damaged, without the run): never a fresh start under an old id."""
    from optimizer_node.store import RunStore, StoreError

    if not store_path.exists() and not (folder.is_dir() and any(folder.iterdir())):
        return False  # a new run
    hint = f"cannot resume run {run_id!r} (move {folder} away to start a new run under this id)"
    try:
        with RunStore(store_path, create=False) as store:
            ids = {run.run_id for run in store.runs()}
    except StoreError as exc:
        raise StoreError(f"{exc}; {hint}") from None
    if run_id not in ids:
        raise StoreError(f"{store_path}: the run store has no run {run_id!r}; {hint}")
    return True


def _radio_link(link: dict[str, object] | None) -> RadioLink | None:
    """The in-process radio from the CPG node's link parameters (the same link the graph's CPG would run)."""
    if not link:
        return None
    return RadioLink.from_ms(float(link["link_loss"]), float(link["link_latency_ms"]), float(link["link_jitter_ms"]),
                             int(link["link_seed"]))


def run_optimize(options: OptimizeOptions) -> int:
    """One whole optimization as ``options`` say; 0 when it found a valid gait, 1 when not or a node died."""
    try:
        return _run_optimize(options)
    except GraphFailure as exc:
        print(f"amphibot: error: {exc}", file=sys.stderr)
        return 1


def _run_optimize(o: OptimizeOptions) -> int:
    from amphibot.graph.record import run_bag_dir
    from optimizer_node.store import RunStore

    request = o.request
    run_id = request.run_id or datetime.now(timezone.utc).strftime(f"%Y%m%d-%H%M%S-{request.world}-{request.optimizer}")
    request = replace(request, run_id=run_id)
    folder = Path(o.out) / run_id
    store_path = folder / "store.sqlite"
    if not o.attach:
        check_resume(folder, store_path, run_id)
    folder.mkdir(parents=True, exist_ok=True)
    bag_dir = run_bag_dir(o.record, o.mode, folder)
    console = Console(stderr=True)
    total = request.budget or (36 if request.optimizer == "grid" else 40)
    # --attach: the mode of the graph it drives, not the flag's default
    mode = attached_graph_mode() if o.attach else o.mode
    info = {"run_id": run_id, "world": request.world, "frequency_hz": request.frequency_hz,
            "optimizer": request.optimizer, "protocol": request.protocol_name, "mode": mode,
            **({"attached": True} if o.attach else {}), "run_dir": str(folder.resolve())}
    if bag_dir is not None:
        info["bag"] = str(bag_dir.resolve())
    t0 = time.monotonic()
    with _progress(console, total) as bar:
        task = bar.add_task(f"{request.optimizer} on {request.world}", total=total, status="starting")

        def on_progress(p) -> None:
            bar.update(task, completed=p.evaluations, status=_status(p.speed_mps, p.best_speed_mps))

        if o.mode == "inprocess":
            from amphibot.inprocess import optimize_inprocess

            with RunStore(store_path) as store:
                outcome = optimize_inprocess(store, request, noise_std_m=o.noise_std_m, seed=o.seed,
                                             on_progress=on_progress, link=_radio_link(o.link),
                                             spec=load_preset(o.preset).spec)
                rows = rows_from_store(store, run_id)
            result = outcome.finished.result
            info.update(status=result.status.name, message=result.message, sim_s=outcome.sim_s,
                        store=str(store_path.resolve()))
        else:
            result_msg = _optimize_graph(o, request, store_path, folder, bar, task, bag_dir)
            rows = rows_from_msgs(result_msg.evaluations)
            info.update(status="SUCCEEDED" if result_msg.success else "FAILED", message=result_msg.message)
            if not o.attach:
                info["store"] = str(store_path.resolve())
    info["wall_s"] = time.monotonic() - t0
    out = summary(rows, **info)
    write_run_folder(folder, rows, out)
    if out["best"] is not None and o.video:
        from amphibot.media.video import best_gait_media

        media = best_gait_media(folder, request.world, request.frequency_hz, out["best"], console=console,
                                spec=load_preset(o.preset).spec)
    if o.json:
        print(json.dumps(out))
    else:
        b = out["best"]
        if b is None:
            print(f"no valid evaluation ({out['message']})")
        else:
            print(f"best gait: A = {b['amplitude_deg']:.1f} deg, Phi = {b['phase_lag']:.3f}, "
                  f"alpha_1 = {b['amplitude_gain']:.3f}: {b['speed_mps']:.3f} m/s ({b['speed_blps']:.3f} BL/s)")
        print(f"{out['evaluations']} evaluations ({out['voided']} voided), {out['sim_s']:.0f} s sim, "
              f"{out['wall_s']:.0f} s wall; run folder {folder}")
        if out["best"] is not None and o.video:
            print(f"best gait rendered: {', '.join(m.name for m in media)}")
    return 0 if out["best"] is not None else 1


def _optimize_graph(o: OptimizeOptions, request, store_path: Path, folder: Path, bar, task,
                    bag_dir: Path | None = None):
    """Drive the Optimize action with a progress bar; launch the graph first unless ``o.attach`` (its CPG with
    the radio ``o.link`` parameters); record into bag_dir."""
    from amphibot.graph.record import recording

    def on_status(completed: int, status: str) -> None:
        bar.update(task, status=status, **({"completed": completed} if completed >= 0 else {}))

    with recording(bag_dir, log_path=folder / "logs" / "rosbag2_recorder.log") as recorder:
        return optimize_graph(request, mode=o.mode, tracker=o.tracker, noise_std_m=o.noise_std_m, seed=o.seed,
                              store_path=store_path, log_dir=folder / "logs", attach=o.attach, on_status=on_status,
                              before_goal=None if recorder is None else recorder.wait_until_recording,
                              wait_for_hold=recorder is not None and o.mode == "lockstep" and not o.attach,
                              link=o.link, preset=o.preset)


def attached_graph_mode(timeout_s: float = 10.0) -> str:
    """The running graph's mode (``realtime`` or ``lockstep``), as its sim bridge's ``mode`` parameter says;
    ``unknown`` when no sim bridge answers within ``timeout_s`` (the run itself then says why)."""
    import rclpy
    from rcl_interfaces.srv import GetParameters
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("_amphibot_optimize_mode", context=context, start_parameter_services=False,
                             enable_rosout=False)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        client = node.create_client(GetParameters, "/sim_bridge/get_parameters")
        if not client.wait_for_service(timeout_sec=timeout_s):
            return "unknown"
        future = client.call_async(GetParameters.Request(names=["mode"]))
        executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        values = future.result().values if future.done() and future.result() is not None else []
        return values[0].string_value if values and values[0].string_value else "unknown"
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _last_line(path: Path) -> str:
    """The last non-empty line of a node's log (its error message), shortened; '' if none."""
    try:
        lines = [line.strip() for line in path.read_text(errors="replace").splitlines() if line.strip()]
    except OSError:
        return ""
    return lines[-1][-200:] if lines else ""


class _HoldWatch:
    """Lockstep: sees the sim bridge hold, i.e. announce the same frame twice on /sim/tick.

    The bridge re-announces a frame nobody answered after its lockstep_resend_s (1 s); after a
    run the optimizer node (hold_when_idle) leaves the frame after the last observation
    unanswered, so the graph stops there.
    """

    def __init__(self, node) -> None:
        from amphibot_msgs.msg import SimTick

        from lab_core.ros import RELIABLE

        self.node = node
        self.last: int | None = None
        self.repeated = False
        node.create_subscription(SimTick, "/sim/tick", self._on_tick, RELIABLE)

    def _on_tick(self, msg) -> None:
        self.repeated = msg.tick == self.last
        self.last = msg.tick

    def wait(self, check, timeout_s: float = 10.0) -> None:
        import rclpy

        self.repeated = False
        deadline = time.monotonic() + timeout_s
        while not self.repeated and time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.1)
            check()


def optimize_graph(request, *, mode: str, tracker: str, noise_std_m: float, seed: int, store_path: Path,
                   log_dir: Path, attach: bool = False, on_status=lambda completed, status: None,
                   before_goal=None, wait_for_hold: bool = False, link: dict[str, object] | None = None,
                   preset: str = "sim"):
    """Run ``request`` through the Optimize action of a graph and return the action's result.

    Launches the four nodes in ``mode`` first (their logs in ``log_dir``) unless ``attach``; the
    optimizer node stores the run in ``store_path``. ``on_status(completed, status)`` gets the
    valid evaluations so far (-1: unchanged) and a one-line status. ``before_goal(node, nodes=...,
    check=...)``, if given, runs once before the first goal with this client's node, the names of
    the launched nodes and a check that raises when one died (the bag recorder waits there).
    With ``wait_for_hold`` (lockstep), the graph is stopped only once the bridge holds at the
    frame after the run, so that a recording of the run ends at the same frame every time.
    ``preset``: the sim bridge's robot preset (sim_bridge.presets).
    """
    import rclpy
    from action_msgs.msg import GoalStatus
    from amphibot_msgs.action import Optimize
    from rclpy.action import ActionClient
    from unique_identifier_msgs.msg import UUID

    from amphibot.graph.launch import Graph, graph_specs
    from optimizer_node.operator_node import optimize_goal

    graph = None
    if not attach:
        protocol_settings = ",".join(f"{k}={v!r}" for k, v in request.protocol_overrides)
        specs = graph_specs(mode, request.world, tracker, optimizer=True, optimizer_parameters={
            "store_path": str(store_path.resolve()), "hold_when_idle": mode == "lockstep",
            **({"protocol_settings": protocol_settings} if protocol_settings else {})},
            extra={"tracker_node": {"noise_std_m": noise_std_m, "seed": seed, "follow": request.tracker_follows},
                   **({"sim_bridge": {"preset": preset}} if preset != "sim" else {})},
            link=link)
        graph = Graph(specs, sink=lambda _line: None, log_dir=log_dir).start()
    rclpy.init()
    node = rclpy.create_node("amphibot_optimize")
    client = ActionClient(node, Optimize, "/optimize")
    goal = optimize_goal(request)
    hold = _HoldWatch(node) if wait_for_hold else None

    def check_graph() -> None:
        if graph is not None and (dead := graph.dead()) is not None:
            name, code = dead
            last = _last_line(log_dir / f"{name}.log")
            raise GraphFailure(f"node {name} exited with code {code}" + (f" ({last})" if last else "")
                               + f"; its log: {log_dir / (name + '.log')}")

    fed_back: set[bytes] = set()  # the goals whose feedback arrived (by id)

    def feedback(fb) -> None:
        fed_back.add(bytes(fb.goal_id.uuid))
        f = fb.feedback
        speed = None if f.evaluation.voided or math.isnan(f.evaluation.speed_mps) else f.evaluation.speed_mps
        on_status(f.evaluations_used, _status(speed, f.best_speed_mps))

    try:
        while True:  # (re)send the goal until a result arrives; a restarted optimizer resumes the run
            on_status(-1, "waiting for the optimizer node")
            waited = time.monotonic()
            while not client.wait_for_server(timeout_sec=0.5):
                check_graph()
                if time.monotonic() - waited > SERVER_TIMEOUT_S:
                    raise GraphFailure(f"no optimizer node answers the /optimize action after {SERVER_TIMEOUT_S:g} s"
                                       + (" (start the graph with `amphibot launch`)" if attach else
                                          f"; its log: {log_dir / 'optimizer_node.log'}"))
            if before_goal is not None:
                on_status(-1, "waiting for the bag recorder")
                before_goal(node, nodes=[spec.name for spec in graph.specs] if graph else [], check=check_graph)
                before_goal = None
            goal_id = UUID(uuid=list(uuid.uuid4().bytes))
            send = client.send_goal_async(goal, feedback_callback=feedback, goal_uuid=goal_id)
            handle = accepted_handle(send, goal_id, lambda key=bytes(goal_id.uuid): key in fed_back, client,
                                     Optimize.Impl.SendGoalService.Response,
                                     lambda: rclpy.spin_once(node, timeout_sec=0.1), check_graph)
            if not handle.accepted:
                raise GraphFailure(f"the optimizer node rejected the goal; its log: {log_dir / 'optimizer_node.log'}")
            # Ask for the result again every few seconds: a restarted optimizer node answers
            # STATUS_UNKNOWN for the lost goal at once, and the goal is sent again (resume).
            probes = [handle.get_result_async()]
            last_probe = time.monotonic()
            lost = False
            seen = time.monotonic()
            while not lost:
                rclpy.spin_once(node, timeout_sec=0.1)
                check_graph()
                if client.server_is_ready():
                    seen = time.monotonic()
                elif time.monotonic() - seen > SERVER_TIMEOUT_S:
                    raise GraphFailure(f"the optimizer node's /optimize action server has been gone for "
                                       f"{SERVER_TIMEOUT_S:g} s (the run stays resumable: same --run-id)")
                for probe in probes:
                    if probe.done():
                        response = probe.result()
                        if response.status == GoalStatus.STATUS_UNKNOWN:
                            lost = True
                        else:
                            if hold is not None:
                                hold.wait(check_graph)
                            return response.result
                if time.monotonic() - last_probe > 3.0:
                    probes = [p for p in probes if not p.done()] + [handle.get_result_async()]
                    last_probe = time.monotonic()
            print("amphibot: the optimizer node lost the goal (restarted?); sending it again to resume the run",
                  file=sys.stderr)
    finally:
        client.destroy()
        node.destroy_node()
        rclpy.try_shutdown()
        if graph is not None:
            graph.stop()
