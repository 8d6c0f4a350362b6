"""Embedded SQLite run store: every evaluation of every run, voided ones included.

One file holds any number of runs. Table ``runs``: one row per optimization run
(world, frequency, optimizer name + settings JSON, protocol name + settings JSON,
status, finished flag). Table ``evaluations``: one row per attempt, keyed by
``(run_id, eval_index, attempt)``; ``eval_index`` counts the optimizer's points
(0-based) and ``attempt`` the tries of that point (> 0 after a voided attempt).

Durability: WAL journal (readers such as a plotting CLI never block the writer) with
``synchronous=FULL``, so each committed evaluation survives a power cut, not only a
process crash (``NORMAL`` in WAL mode may lose the last commits on power loss). The
store writes one small transaction per evaluation, tens of seconds of sim time
apart, so the fsync per commit costs nothing that matters.

Bookkeeping invariants, checked in the same transaction as each insert: a run's valid
(non-voided) evaluations have indices 0, 1, ..., k-1, each exactly once (a partial
unique index backs this), a new record is either a further attempt at index k or the
first attempt at the next index, and attempts of an index are numbered 0, 1, ... in
order. So a log can have neither a lost nor a duplicated evaluation.

Safety: a file that is not a run store (not SQLite, damaged, another schema) raises
:class:`StoreError` naming the file, never a traceback from deep inside sqlite3, and
``RunStore(path, create=False)`` (what a resume opens) also refuses a missing or empty
file instead of starting a fresh store in its place.

Test hook: with ``AMPHIBOT_STORE_COMMIT_DELAY_S`` set, :meth:`RunStore.append` waits that
long [s] inside its transaction, after touching the file named by
``AMPHIBOT_STORE_COMMIT_MARK`` (if set), so a fault test can kill the process in the
middle of a store write.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sqlite3
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from optimizer_node.ask_tell import Status
from optimizer_node.protocols import Outcome

SCHEMA_VERSION = 1
"""``PRAGMA user_version`` of the schema below."""


class StoreError(ValueError):
    """The store file is missing, empty, damaged or not a run store; the message names the file."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run_id TEXT PRIMARY KEY,
    created_wall_s REAL NOT NULL,
    world TEXT NOT NULL,
    frequency_hz REAL NOT NULL,
    optimizer TEXT NOT NULL,
    optimizer_settings TEXT NOT NULL,
    protocol TEXT NOT NULL,
    protocol_settings TEXT NOT NULL,
    status TEXT NOT NULL,
    message TEXT NOT NULL,
    finished INTEGER NOT NULL CHECK (finished IN (0, 1))
);
CREATE TABLE IF NOT EXISTS evaluations (
    run_id TEXT NOT NULL REFERENCES runs (run_id),
    eval_index INTEGER NOT NULL CHECK (eval_index >= 0),
    attempt INTEGER NOT NULL CHECK (attempt >= 0),
    amplitude_rad REAL NOT NULL,
    phase_lag_cycles REAL NOT NULL,
    amplitude_gain REAL NOT NULL,
    distance_m REAL,
    duration_s REAL,
    speed_mps REAL,
    speed_blps REAL,
    voided INTEGER NOT NULL CHECK (voided IN (0, 1)),
    reason TEXT NOT NULL,
    start_x_m REAL,
    start_y_m REAL,
    end_x_m REAL,
    end_y_m REAL,
    sim_time_sent_s REAL NOT NULL,
    sim_time_start_s REAL,
    sim_time_end_s REAL NOT NULL,
    wall_time_s REAL NOT NULL,
    UNIQUE (run_id, eval_index, attempt)
);
CREATE UNIQUE INDEX IF NOT EXISTS one_valid_evaluation_per_index
    ON evaluations (run_id, eval_index) WHERE voided = 0;
"""

_EVALUATION_COLUMNS = (
    "eval_index, attempt, amplitude_rad, phase_lag_cycles, amplitude_gain, distance_m, "
    "duration_s, speed_mps, speed_blps, voided, reason, start_x_m, start_y_m, end_x_m, "
    "end_y_m, sim_time_sent_s, sim_time_start_s, sim_time_end_s, wall_time_s"
)

_RUN_COLUMNS = (
    "run_id, created_wall_s, world, frequency_hz, optimizer, optimizer_settings, "
    "protocol, protocol_settings, status, message, finished"
)


@dataclass(frozen=True)
class EvaluationRecord:
    """One attempt at one point, as stored (and published on the evaluations topic).

    ``x`` = (A [rad], Phi [cycles], alpha_1 [1]); distances [m], durations and sim
    times [s], speeds [m/s] and [body lengths/s] (``None`` when voided), positions of
    the tracked point [m]; ``wall_time_s`` [s since the epoch] when it was recorded.
    """

    index: int
    attempt: int
    x: tuple[float, float, float]
    voided: bool
    reason: str
    distance_m: float | None
    duration_s: float | None
    speed_mps: float | None
    speed_blps: float | None
    start_xy_m: tuple[float, float] | None
    end_xy_m: tuple[float, float] | None
    sim_time_sent_s: float
    sim_time_start_s: float | None
    sim_time_end_s: float
    wall_time_s: float

    def __post_init__(self) -> None:
        if len(self.x) != 3:
            raise ValueError(f"x must be (A rad, Phi cycles, alpha_1), got {self.x}")
        if self.voided == (self.speed_mps is not None):
            raise ValueError("speed_mps must be None exactly when the record is voided")
        # SQLite would store NaN as NULL without a word: reject it here.
        for field in ("distance_m", "duration_s", "speed_mps", "speed_blps", "sim_time_start_s"):
            value = getattr(self, field)
            if value is not None and not math.isfinite(value):
                raise ValueError(f"{field} must be finite or None, got {value}")
        for field in ("sim_time_sent_s", "sim_time_end_s", "wall_time_s"):
            if not math.isfinite(getattr(self, field)):
                raise ValueError(f"{field} must be finite, got {getattr(self, field)}")

    @classmethod
    def from_outcome(
        cls,
        index: int,
        attempt: int,
        x: tuple[float, float, float],
        outcome: Outcome,
        wall_time_s: float,
    ) -> EvaluationRecord:
        """The record of a protocol's outcome for point ``x``."""
        return cls(
            index=index,
            attempt=attempt,
            x=x,
            voided=outcome.voided,
            reason=outcome.reason,
            distance_m=outcome.distance_m,
            duration_s=outcome.duration_s,
            speed_mps=outcome.speed_mps,
            speed_blps=outcome.speed_blps,
            start_xy_m=outcome.start_xy_m,
            end_xy_m=outcome.end_xy_m,
            sim_time_sent_s=outcome.t_sent_s,
            sim_time_start_s=outcome.t_start_s,
            sim_time_end_s=outcome.t_end_s,
            wall_time_s=wall_time_s,
        )


@dataclass(frozen=True)
class RunInfo:
    """A row of ``runs``; the settings dicts are decoded JSON (treat as read-only)."""

    run_id: str
    created_wall_s: float
    world: str
    frequency_hz: float
    optimizer: str
    optimizer_settings: dict[str, Any]
    protocol: str
    protocol_settings: dict[str, Any]
    status: Status
    message: str
    finished: bool


class RunStore:
    """The SQLite store at ``path`` (created if missing). Use as a context manager."""

    def __init__(self, path: str | os.PathLike[str], *, create: bool = True) -> None:
        """Open the store at ``path``; ``create`` False: it must exist already (a resume), not be empty.

        Raises :class:`StoreError` naming the file when it cannot be used.
        """
        self.path = os.fspath(path)
        exists = os.path.exists(self.path)
        if not create and not exists:
            raise StoreError(f"{self.path}: the run store file is missing")
        if not create and os.path.getsize(self.path) == 0:
            raise StoreError(f"{self.path}: the run store file is empty (0 bytes)")
        try:
            self._open(self.path, check=exists and os.path.getsize(self.path) > 0)
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: not a usable run store ({exc})") from None

    def _open(self, path: str, check: bool) -> None:
        # Autocommit mode: every write below opens its own explicit transaction.
        self._db = sqlite3.connect(path, isolation_level=None)
        self._db.execute("PRAGMA busy_timeout = 5000")
        if check:
            problems = [row[0] for row in self._db.execute("PRAGMA quick_check")]
            if problems != ["ok"]:
                self._db.close()
                raise StoreError(f"{path}: the run store is damaged ({'; '.join(problems[:3])})")
            tables = {row[0] for row in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            if not {"runs", "evaluations"} <= tables:
                self._db.close()
                raise StoreError(f"{path}: not a run store (tables {sorted(tables)}, expected runs and evaluations)")
        mode = self._db.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if mode != "wal":
            raise StoreError(f"{path}: cannot switch the journal to WAL (got {mode!r})")
        self._db.execute("PRAGMA synchronous = FULL")
        self._db.execute("PRAGMA foreign_keys = ON")
        version = self._db.execute("PRAGMA user_version").fetchone()[0]
        if version not in (0, SCHEMA_VERSION):
            raise StoreError(f"{path}: schema version {version}, expected {SCHEMA_VERSION}")
        self._db.executescript(_SCHEMA)
        self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    def close(self) -> None:
        """Close the connection (committed data is already on disk)."""
        self._db.close()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def pragma(self, name: str) -> Any:
        """Value of a read-only ``PRAGMA name`` (e.g. ``journal_mode``, ``synchronous``)."""
        if not name.isidentifier():
            raise ValueError(f"not a pragma name: {name!r}")
        return self._db.execute(f"PRAGMA {name}").fetchone()[0]

    def create_run(
        self,
        *,
        world: str,
        frequency_hz: float,
        optimizer: str,
        optimizer_settings: dict[str, Any],
        protocol: str,
        protocol_settings: dict[str, Any],
        run_id: str | None = None,
        created_wall_s: float | None = None,
    ) -> str:
        """Insert a new, unfinished run and return its id (a fresh UUID by default).

        ``frequency_hz`` [Hz] is the fixed CPG frequency of the run; the settings are
        stored as JSON and must rebuild the optimizer and the protocol exactly.
        """
        run_id = uuid.uuid4().hex if run_id is None else run_id
        created = time.time() if created_wall_s is None else created_wall_s
        with self._transaction():
            self._db.execute(
                f"INSERT INTO runs ({_RUN_COLUMNS}) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 0)",
                (
                    run_id,
                    float(created),
                    world,
                    float(frequency_hz),
                    optimizer,
                    _to_json(optimizer_settings),
                    protocol,
                    _to_json(protocol_settings),
                    Status.RUNNING.value,
                    Status.RUNNING.message,
                ),
            )
        return run_id

    def run(self, run_id: str) -> RunInfo:
        """The run ``run_id``; ``KeyError`` if there is none."""
        row = self._db.execute(f"SELECT {_RUN_COLUMNS} FROM runs WHERE run_id = ?", (run_id,)).fetchone()
        if row is None:
            raise KeyError(f"no run {run_id!r} in the store")
        return _run_info(row)

    def runs(self) -> list[RunInfo]:
        """All runs, newest first."""
        rows = self._db.execute(f"SELECT {_RUN_COLUMNS} FROM runs ORDER BY created_wall_s DESC, rowid DESC")
        return [_run_info(row) for row in rows]

    def find_unfinished(
        self,
        *,
        world: str | None = None,
        frequency_hz: float | None = None,
        optimizer: str | None = None,
        protocol: str | None = None,
    ) -> list[RunInfo]:
        """Unfinished runs matching the given fields (``None``: any), newest first."""
        wanted = {"world": world, "frequency_hz": frequency_hz, "optimizer": optimizer, "protocol": protocol}
        return [
            run
            for run in self.runs()
            if not run.finished and all(value is None or getattr(run, key) == value for key, value in wanted.items())
        ]

    def append(self, run_id: str, record: EvaluationRecord) -> None:
        """Commit one evaluation record of run ``run_id`` (durable on return).

        Raises ``ValueError`` if the run is unknown or finished, or if the record's
        ``(index, attempt)`` is not the next one of the run (see the module doc).
        """
        with self._transaction():
            finished = self._db.execute("SELECT finished FROM runs WHERE run_id = ?", (run_id,)).fetchone()
            if finished is None:
                raise ValueError(f"append: no run {run_id!r} in the store")
            if finished[0]:
                raise ValueError(f"append: run {run_id!r} is finished")
            next_index = self._db.execute(
                "SELECT COUNT(*) FROM evaluations WHERE run_id = ? AND voided = 0", (run_id,)
            ).fetchone()[0]
            if record.index != next_index:
                raise ValueError(
                    f"append: run {run_id!r} expects index {next_index}, got {record.index} "
                    f"(it would {'duplicate' if record.index < next_index else 'skip'} an evaluation)"
                )
            next_attempt = self._db.execute(
                "SELECT COUNT(*) FROM evaluations WHERE run_id = ? AND eval_index = ?",
                (run_id, record.index),
            ).fetchone()[0]
            if record.attempt != next_attempt:
                raise ValueError(
                    f"append: index {record.index} of run {run_id!r} expects attempt "
                    f"{next_attempt}, got {record.attempt}"
                )
            start = record.start_xy_m or (None, None)
            end = record.end_xy_m or (None, None)
            self._db.execute(
                f"INSERT INTO evaluations (run_id, {_EVALUATION_COLUMNS}) VALUES ({', '.join('?' * 20)})",
                (
                    run_id,
                    record.index,
                    record.attempt,
                    *(float(c) for c in record.x),
                    record.distance_m,
                    record.duration_s,
                    record.speed_mps,
                    record.speed_blps,
                    int(record.voided),
                    record.reason,
                    *start,
                    *end,
                    record.sim_time_sent_s,
                    record.sim_time_start_s,
                    record.sim_time_end_s,
                    record.wall_time_s,
                ),
            )
            _commit_delay_hook(record)

    def evaluations(self, run_id: str, include_voided: bool = True) -> list[EvaluationRecord]:
        """The run's records ordered by (index, attempt); valid ones only if asked."""
        where = "run_id = ?" + ("" if include_voided else " AND voided = 0")
        rows = self._db.execute(
            f"SELECT {_EVALUATION_COLUMNS} FROM evaluations WHERE {where} ORDER BY eval_index, attempt",
            (run_id,),
        )
        return [_record(row) for row in rows]

    def mark_finished(self, run_id: str, status: Status, message: str) -> None:
        """Close run ``run_id`` with its final status and message."""
        if status is Status.RUNNING:
            raise ValueError("mark_finished: a finished run cannot have status RUNNING")
        with self._transaction():
            updated = self._db.execute(
                "UPDATE runs SET status = ?, message = ?, finished = 1 WHERE run_id = ?",
                (status.value, message, run_id),
            ).rowcount
            if updated != 1:
                raise ValueError(f"mark_finished: no run {run_id!r} in the store")

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[None]:
        # IMMEDIATE takes the write lock before append's checks read, so a second
        # writer cannot slip an insert in between check and insert.
        self._db.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")


def _commit_delay_hook(record: EvaluationRecord) -> None:
    """Test hook (see the module doc): hold the open transaction so a test can kill the writer in it."""
    delay = os.environ.get("AMPHIBOT_STORE_COMMIT_DELAY_S")
    if not delay:
        return
    mark = os.environ.get("AMPHIBOT_STORE_COMMIT_MARK")
    if mark:
        with open(mark, "a") as fh:
            fh.write(f"{record.index}.{record.attempt}\n")
    time.sleep(float(delay))


def _to_json(settings: dict[str, Any]) -> str:
    # allow_nan=False: NaN/inf are not JSON and would not round-trip.
    return json.dumps(settings, sort_keys=True, allow_nan=False)


def _run_info(row: tuple[Any, ...]) -> RunInfo:
    return RunInfo(
        run_id=row[0],
        created_wall_s=row[1],
        world=row[2],
        frequency_hz=row[3],
        optimizer=row[4],
        optimizer_settings=json.loads(row[5]),
        protocol=row[6],
        protocol_settings=json.loads(row[7]),
        status=Status(row[8]),
        message=row[9],
        finished=bool(row[10]),
    )


def _pair(a: float | None, b: float | None) -> tuple[float, float] | None:
    return None if a is None or b is None else (a, b)


def _record(row: tuple[Any, ...]) -> EvaluationRecord:
    return EvaluationRecord(
        index=row[0],
        attempt=row[1],
        x=(row[2], row[3], row[4]),
        distance_m=row[5],
        duration_s=row[6],
        speed_mps=row[7],
        speed_blps=row[8],
        voided=bool(row[9]),
        reason=row[10],
        start_xy_m=_pair(row[11], row[12]),
        end_xy_m=_pair(row[13], row[14]),
        sim_time_sent_s=row[15],
        sim_time_start_s=row[16],
        sim_time_end_s=row[17],
        wall_time_s=row[18],
    )
