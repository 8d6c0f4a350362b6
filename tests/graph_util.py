"""Starting and cleaning up real processes in tests (nodes, the ros2 CLI, amphibot).

Every process is started in its own session (process group) so that it and all
its children are killed at cleanup, even when a test fails.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


class Processes:
    """A set of started processes; `close()` stops them all (SIGINT, then SIGKILL)."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.procs: list[tuple[str, subprocess.Popen]] = []

    def start(self, name: str, cmd: list[str], env: dict[str, str] | None = None) -> subprocess.Popen:
        log = open(self.log_dir / f"{name}.log", "wb")  # noqa: SIM115 - closed with the process
        proc = subprocess.Popen(
            cmd, stdout=log, stderr=subprocess.STDOUT, env=env or os.environ.copy(), start_new_session=True
        )
        log.close()
        self.procs.append((name, proc))
        return proc

    def alive(self, name: str) -> bool:
        return all(proc.poll() is None for n, proc in self.procs if n == name)

    def log(self, name: str) -> str:
        return (self.log_dir / f"{name}.log").read_text(errors="replace")

    def close(self) -> None:
        for _, proc in self.procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
        deadline = time.monotonic() + 5.0
        for _, proc in self.procs:
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        self.procs.clear()


@contextmanager
def processes(log_dir: Path) -> Iterator[Processes]:
    procs = Processes(log_dir)
    try:
        yield procs
    finally:
        procs.close()


def private_domain_env(k: int) -> dict[str, str]:
    """The environment with DDS domain number ``k`` of this test session's own (k = 0..98, none equal to
    the session's ROS_DOMAIN_ID): for a process that must not see the session's other graphs. Only in a test marked
    serial: on a pytest-xdist worker another worker's session may be on that domain."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        raise RuntimeError("private_domain_env on a pytest-xdist worker: mark the test @pytest.mark.serial")
    base = int(os.environ["ROS_DOMAIN_ID"])
    return {**os.environ, "ROS_DOMAIN_ID": str((base + k) % 101 + 1)}


def run_cli(args: list[str], timeout: float = 30.0, check: bool = False) -> subprocess.CompletedProcess:
    """Run a workspace command (ros2, amphibot, ...) and capture its output as text."""
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout, check=check)


def wait_for(predicate, timeout: float, interval: float = 0.1, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


PYTHON = sys.executable


def descendants(pid: int) -> list[int]:
    """All descendants of process ``pid`` (from /proc)."""
    kids: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
            kids.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        for child in kids.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def spin_until(node, predicate, timeout: float, what: str, procs: Processes | None = None) -> None:
    """Spin the rclpy ``node`` until ``predicate()``; on timeout fail with the processes' last log lines."""
    import pytest
    import rclpy

    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            logs = "" if procs is None else "\n".join(f"--- {n}\n{procs.log(n)[-1500:]}" for n, _ in procs.procs)
            pytest.fail(f"timed out after {timeout} s waiting for {what}\n{logs}")
        rclpy.spin_once(node, timeout_sec=0.02)
