"""Where a study's units run, and the study folder they fill: ``Workers`` (a local process pool or a Dask
cluster), ``open_workers_and_study`` and ``measure_study`` (``amphibot reproduce``, ``compare``, ``tune``,
``calibrate`` and the humanoids' studies), and the worker flags.
"""

from __future__ import annotations

import argparse
import os
import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

from amphibot.argtypes import bounded, jobs
from amphibot.children import die_with_parent
from amphibot.studies.study_folder import Study, open_study

if TYPE_CHECKING:
    from amphibot.studies.reproduce import Unit

SCHEDULER_TIMEOUT_S = 10.0
"""Default wait for a Dask scheduler to answer [s]."""

PROJECT_PACKAGES = ("amphibot", "optimizer_node", "lab_core", "sim_bridge", "tracker_node", "cpg_node")
"""The workspace's packages a Dask scheduler and its workers must import to run a unit."""


def environment_error(exc: BaseException, scheduler: str) -> ValueError | None:
    """The one-line error for a Dask scheduler or worker that cannot load the project's code, else None."""
    missing = isinstance(exc, ImportError) and (exc.name or "").split(".")[0] in PROJECT_PACKAGES
    if missing or (isinstance(exc, RuntimeError) and "Error during deserialization" in str(exc)):
        first = next((line.strip() for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
        return ValueError(f"the Dask scheduler at {scheduler} or its workers cannot load the study's code ({first}): "
                          "start `dask scheduler` and `dask worker` with the workspace sourced "
                          "(`source ros_ws/install/setup.bash`)")
    return None


T = TypeVar("T")
R = TypeVar("R")


class Workers:
    """Where units run: a local process pool of ``jobs`` workers (``scheduler`` None), a Dask
    LocalCluster of ``jobs`` single-threaded worker processes (``local``), or an existing Dask
    scheduler (``tcp://HOST:PORT``), reached on entry within ``timeout_s`` [s].

    Entering raises ``ValueError`` (one line) when the scheduler does not answer, so a
    command can reach it before it writes anything.
    """

    def __init__(self, jobs: int, scheduler: str | None, timeout_s: float = SCHEDULER_TIMEOUT_S) -> None:
        self.jobs, self.scheduler, self.timeout_s = jobs, scheduler, timeout_s
        self._client = self._cluster = None

    def __enter__(self) -> Workers:
        if self.scheduler is None:
            return self
        from dask.distributed import Client, LocalCluster

        if self.scheduler == "local":
            self._cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                         dashboard_address=None)
            self._client = Client(self._cluster)
            return self
        try:
            self._client = Client(self.scheduler, timeout=self.timeout_s)
        except OSError as exc:
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise ValueError(f"cannot reach the Dask scheduler at {self.scheduler}: {reason} "
                             "(is `dask scheduler` running with the workspace sourced?)") from None
        return self

    def __exit__(self, *exc) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    def run(self, units: list[Unit]) -> Iterator[dict]:
        """Run ``units`` in parallel and yield their results as they complete."""
        from amphibot.studies.reproduce import run_unit  # (reproduce plans the units and runs them on these workers)

        yield from self._completed(run_unit, units, ordered=False)

    def map(self, fn: Callable[[T], R], items: list[T]) -> list[R]:
        """``[fn(x) for x in items]``, computed in parallel (``fn`` a module-level function the workers import)."""
        return list(self._completed(fn, items, ordered=True))

    def as_completed(self, fn: Callable[[T], R], items: list[T]) -> Iterator[R]:
        """``fn(x)`` for each of ``items``, computed in parallel, yielded as each completes."""
        yield from self._completed(fn, items, ordered=False)

    def _completed(self, fn: Callable[[T], R], items: list[T], ordered: bool) -> Iterator[R]:
        if not items:
            return
        if self._client is None:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor, as_completed

            # fork from this (main) thread: the workers' parent is this process, which die_with_parent checks;
            # SIGKILL: a worker holds nothing to clean up.
            with ProcessPoolExecutor(self.jobs or None, mp_context=multiprocessing.get_context("fork"),
                                     initializer=die_with_parent, initargs=(signal.SIGKILL, os.getpid())) as pool:
                futures = [pool.submit(fn, x) for x in items]
                for future in futures if ordered else as_completed(futures):
                    yield future.result()
            return
        from dask.distributed import as_completed

        # pure=False: two equal units (never planned, but cheap to allow) must both run.
        futures = [self._client.submit(fn, x, pure=False) for x in items]
        for future in futures if ordered else as_completed(futures):
            try:
                result = future.result()
            except (RuntimeError, ImportError) as exc:
                mapped = environment_error(exc, self.scheduler)
                if mapped is None:
                    raise
                raise mapped from None
            yield result


@contextmanager
def open_workers_and_study(out: Path, command: str, settings: dict, units: list[Unit], jobs: int,
                           scheduler: str | None, scheduler_timeout_s: float,
                           console) -> Iterator[tuple[Workers, Study, list[Unit]]]:
    """The workers, then the study folder ``out`` (:func:`~amphibot.studies.study_folder.open_study`):
    yields them and the units still to measure, and says on ``console`` when the study resumes.

    The scheduler first: a study that cannot run leaves no folder behind.
    """
    with Workers(jobs, scheduler, scheduler_timeout_s) as workers, \
            open_study(out, command, settings, [u.key for u in units]) as study:
        todo = study.missing(units)
        if study.resumed:
            console.print(f"resuming {out}: {study.resumed} of {len(units)} units from its units.jsonl, "
                          f"measuring {len(todo)}", soft_wrap=True, markup=False, highlight=False)
        yield workers, study, todo


def measure_study(out: Path, command: str, settings: dict, units: list[Unit], jobs: int, scheduler: str | None,
                  scheduler_timeout_s: float, description: str, measured: set[str] | None = None) -> list[dict]:
    """Every unit of a study folder (``open_workers_and_study``: resumed where it stopped) with a progress bar on
    stderr; returns the results of ``units`` in their order (``amphibot compare`` and ``tune``). ``measured``, when
    given, receives the keys of the units this call measured (not those resumed from the folder)."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    with open_workers_and_study(out, command, settings, units, jobs, scheduler, scheduler_timeout_s,
                                console) as (workers, study, todo):
        (out / "stores").mkdir(exist_ok=True)
        if measured is not None:
            measured.update(u.key for u in todo)
        with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      console=console) as bar:
            task = bar.add_task(description, total=len(units), completed=study.resumed)
            for result in workers.run(todo):
                study.record(result)
                bar.advance(task)
        return study.results(units)


def scheduler_address(text: str) -> str:
    """An argparse type: ``tcp://HOST:PORT`` or ``local``."""
    if text != "local" and not text.startswith("tcp://"):
        raise argparse.ArgumentTypeError(f"--scheduler {text!r}: expected tcp://HOST:PORT or local")
    return text


def add_worker_arguments(p: argparse.ArgumentParser) -> None:
    """--jobs, --scheduler, --scheduler-timeout (``amphibot reproduce`` and ``compare``)."""
    p.add_argument("--jobs", type=jobs, default=0,
                   help="parallel worker processes (0: one per core)")
    p.add_argument("--scheduler", type=scheduler_address, default=None, metavar="ADDR|local",
                   help="run on a Dask cluster: tcp://HOST:PORT, or 'local' for a LocalCluster")
    p.add_argument("--scheduler-timeout", type=bounded("--scheduler-timeout", 0, 600, " s", above_lo=True),
                   default=SCHEDULER_TIMEOUT_S, metavar="S",
                   help=f"wait this long for the Dask scheduler to answer (default {SCHEDULER_TIMEOUT_S:g} s)")


