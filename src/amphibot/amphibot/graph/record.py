"""`--record` of `amphibot launch` and `amphibot optimize`: every topic of the run into a rosbag2 bag.

The recorder is `ros2 bag record -a -o DIR` (the workspace's `ros2`, or ros2bag where a
system ROS 2 is sourced), a supervised child like the graph's nodes: its own process
group (a terminal's Ctrl-C reaches only the supervisor), SIGTERM if the supervisor dies,
and SIGINT once the graph has stopped, so that it takes the last messages still queued
and closes the bag (metadata.yaml, the MCAP summary); SIGKILL only after ``grace_s``.

`launch --record DIR` starts the graph once the recorder listens, so that the bag starts
with the graph. `optimize --record [DIR]` (default ``<run folder>/bag``) sends the goal
only once the recorder has subscribed to every topic the graph publishes (all its nodes
up, nothing changed for SETTLE_S), so the whole run is in the bag. Two lockstep runs of
the same request then give the same messages in the same order on every topic, except
what carries wall-clock time (the bag's timestamps, /rosout and /parameter_events) and
how often the sim bridge re-announced a tick at which it waited longer than its
`lockstep_resend_s` (1 s: while the graph starts and holds for the goal, and after the
run): those repeats are byte-identical copies of the tick's state, acknowledgements and
/clock.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import IO, Any

from amphibot.children import die_with_parent
from amphibot.graph.launch import Graph, open_log, supervise

RECORDER_NAME = "rosbag2_recorder"
SETTLE_S = 1.0
"""The graph and the recorder's subscriptions must stay unchanged this long (wall s) before the goal goes out."""
SUBSCRIBED = re.compile(r"Subscribed to topic '([^']+)'")
LISTENING = "Recording..."


def run_bag_dir(record: str | None, mode: str, run_folder: Path) -> Path | None:
    """The bag folder of `amphibot optimize --record [DIR]`: None without --record, DIR, or <run folder>/bag.

    :raises ValueError: in process (no topics to record) or if the folder exists (a bag is never overwritten).
    """
    if record is None:
        return None
    if mode == "inprocess":
        raise ValueError("--record records the graph's topics: use --mode lockstep or realtime")
    bag = Path(record) if record else run_folder / "bag"
    if bag.exists():
        raise ValueError(f"--record: {bag} exists already (a bag is never overwritten)")
    return bag


def _is_hidden(name: str) -> bool:
    return any(token.startswith("_") for token in name.split("/"))


def published_topics(node: Any) -> set[str]:
    """The non-hidden topics with at least one publisher, as an rclpy node's graph cache knows them."""
    return {name for name, _ in node.get_topic_names_and_types() if not _is_hidden(name) and node.count_publishers(name)}


class BagRecorder:
    """`ros2 bag record -a -o bag_dir` as a child process; what it prints goes to ``sink`` and ``log_path``."""

    def __init__(self, bag_dir: Path, sink: Callable[[str], None] | None = None, log_path: Path | None = None,
                 grace_s: float = 30.0) -> None:
        self.bag_dir = Path(bag_dir)
        self.grace_s = grace_s
        self._sink = sink
        self._log_path = log_path
        self.proc: subprocess.Popen | None = None
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self._subscribed: set[str] = set()
        self._listening = threading.Event()

    @property
    def subscribed(self) -> set[str]:
        """The topics it said it subscribed to."""
        with self._lock:
            return set(self._subscribed)

    def start(self) -> BagRecorder:
        if self.bag_dir.exists():
            raise ValueError(f"--record: {self.bag_dir} exists already (a bag is never overwritten)")
        ros2 = shutil.which("ros2")
        if ros2 is None:
            raise ValueError("--record needs `ros2` on PATH (is ros_ws/install/setup.bash sourced?)")
        self.bag_dir.parent.mkdir(parents=True, exist_ok=True)
        cmd = [ros2, "bag", "record", "-a", "-o", str(self.bag_dir)]
        log = None
        if self._log_path is not None:
            self._log_path.parent.mkdir(parents=True, exist_ok=True)
            log = open_log(self._log_path, cmd)
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True,
                                     preexec_fn=die_with_parent)
        self._thread = threading.Thread(target=self._pump, args=(self.proc.stdout, log), daemon=True)
        self._thread.start()
        return self

    def _pump(self, stream: IO[bytes], log: IO[str] | None) -> None:
        for raw in iter(stream.readline, b""):
            line = raw.decode(errors="replace").rstrip()
            if (match := SUBSCRIBED.search(line)) is not None:
                with self._lock:
                    self._subscribed.add(match.group(1))
            elif LISTENING in line:
                self._listening.set()
            if log is not None:
                log.write(line + "\n")
                log.flush()
            if self._sink is not None:
                self._sink(f"[{RECORDER_NAME}] {line}")
        if log is not None:
            log.close()

    def _check_alive(self) -> None:
        assert self.proc is not None, "start() first"
        code = self.proc.poll()
        if code is not None:
            where = f" (log: {self._log_path})" if self._log_path is not None else ""
            raise RuntimeError(f"the bag recorder exited with code {code}{where}")

    def wait_until_listening(self, timeout_s: float = 30.0) -> None:
        """Return once the recorder runs its discovery (its node is up)."""
        deadline = time.monotonic() + timeout_s
        while not self._listening.wait(0.1):
            self._check_alive()
            if time.monotonic() > deadline:
                raise RuntimeError(f"the bag recorder did not start within {timeout_s:g} s")

    def wait_until_recording(self, node: Any, nodes: Iterable[str] = (), check: Callable[[], None] = lambda: None,
                             timeout_s: float = 60.0, poll_s: float = 0.1) -> None:
        """Return once the recorder subscribed to every topic published in the graph that ``node`` sees.

        Waits for the nodes named ``nodes`` to appear, then until the nodes, the published
        topics and the recorder's subscriptions have not changed for SETTLE_S. ``check`` is
        called at every poll (it raises when a node died).

        :raises RuntimeError: if the recorder exits or is not there within ``timeout_s``.
        """
        wanted = set(nodes)
        start = time.monotonic()
        last, changed_at = None, start
        while True:
            check()
            self._check_alive()
            now = time.monotonic()
            present = {name for name, _ in node.get_node_names_and_namespaces()}
            topics = published_topics(node)
            subscribed = self.subscribed
            state = (frozenset(present), frozenset(topics), frozenset(subscribed))
            if state != last:
                last, changed_at = state, now
            if wanted <= present and topics <= subscribed and now - changed_at >= SETTLE_S:
                return
            if now - start > timeout_s:
                missing = sorted(topics - subscribed) or sorted(wanted - present)
                raise RuntimeError(f"the bag recorder is not recording after {timeout_s:g} s (missing: {missing})")
            time.sleep(poll_s)

    def stop(self) -> int | None:
        """SIGINT, wait for the bag to be closed (SIGKILL after grace_s); the exit code (None if never started)."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
        try:
            code = self.proc.wait(timeout=self.grace_s)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            code = self.proc.wait()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        return code


@contextmanager
def recording(bag_dir: Path | None, log_path: Path | None = None) -> Iterator[BagRecorder | None]:
    """A started recorder for the block (None if ``bag_dir`` is None), stopped after it.

    :raises RuntimeError: after the block, if the recorder did not close the bag cleanly.
    """
    if bag_dir is None:
        yield None
        return
    recorder = BagRecorder(bag_dir, log_path=log_path).start()
    try:
        yield recorder
    finally:
        code = recorder.stop()
    if code != 0:
        raise RuntimeError(f"the bag recorder exited with code {code}; {bag_dir} may be incomplete (log: {log_path})")


def supervise_recorded(graph: Graph, bag_dir: Path) -> int:
    """`amphibot launch --record DIR`: the recorder first, then the graph until a signal or a dead node, then the recorder stops."""
    recorder = BagRecorder(bag_dir, sink=lambda line: print(line, flush=True))
    code = 0
    try:
        with suppress(KeyboardInterrupt):  # Ctrl-C before the graph started: close the (empty) bag
            recorder.start().wait_until_listening()
            code = supervise(graph)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        recorded = recorder.stop()
    if recorded != 0:
        print(f"amphibot: the bag recorder exited with code {recorded}; {bag_dir} may be incomplete",
              file=sys.stderr, flush=True)
        return code or 1
    print(f"amphibot: recorded {bag_dir}", file=sys.stderr, flush=True)
    return code
