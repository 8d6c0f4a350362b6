"""The gait library: the best known gait per environment and CPG frequency, in one SQLite file.

Seed 000 sec. VIII ends with what the optimization is for: "a database of optimal gaits
for each environment", from which interface functions pick the gait for a wanted speed
and direction. Each row of ``gaits`` is one optimum found once (by a run folder, a
reproduce report, ``amphibot library build`` or the operator node's re-optimization),
with where it came from; the library never forgets a row, and the gait it *uses* for
(environment, frequency) is the fastest row there (the view ``best``).

Schema (``PRAGMA user_version`` = :data:`SCHEMA_VERSION`)::

    gaits(id INTEGER PRIMARY KEY,
          environment TEXT      -- library key: a world name (flat, water, ...) or a label such
                                --   as 'flat+blocked_joint_4'
          frequency_hz REAL     -- nu [Hz], 0 < nu <= 3
          amplitude_rad REAL    -- A = A_L + A_R, tail peak angle [rad], 0..1.4
          phase_lag_cycles REAL -- Phi [cycles], -2..2
          amplitude_gain REAL   -- alpha_1 [1], 0..1.5
          speed_mps REAL        -- the speed the run measured for this gait [m/s]
          world TEXT            -- the world the run ran in
          optimizer TEXT, protocol TEXT, preset TEXT (e.g. a reproduce condition, 'build', 'operator'),
          run_id TEXT, source TEXT (run folder / report / store path), evaluations INTEGER,
          code_version TEXT (git commit of the code that ran it),
          created_utc TEXT      -- ISO 8601, UTC)
    best: per (environment, frequency_hz) the row with the highest speed_mps (ties: the newest).

A frequency is matched to 1e-6 Hz (the key is the rounded value). Writes are one
transaction each; WAL, so a reader (the operator node) never blocks a writer (a build).

Safety: the library is opened in one of three modes (``dbm``'s letters): ``"r"`` reads an
existing library through a read-only connection (``file:...?mode=ro``; nothing is created,
not even a ``-wal``/``-shm`` beside the file), ``"w"`` adds to an existing library, ``"c"`` adds
and creates a missing (or 0-byte) file with the schema. Before anything is written, an existing
file must say it is a gait library of this schema: SQLite's header, ``PRAGMA application_id``
(:data:`APPLICATION_ID`, or 0 in libraries written before it was set), ``PRAGMA user_version``
= :data:`SCHEMA_VERSION`, the ``gaits`` table with its columns and the ``best`` view, and a clean
``PRAGMA quick_check``. Anything else (a missing file, a run store, another SQLite file, a damaged
or truncated file, a newer schema) raises :class:`LibraryError` naming the file, and the file is
left as it was.
"""

from __future__ import annotations

import math
import os
import sqlite3
import subprocess
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from lab_core.gait import AMPLITUDE_GAIN_MAX, AMPLITUDE_SIDE_MAX_RAD, PHASE_LAG_MAX_CYCLES, GaitParams

SCHEMA_VERSION = 1
APPLICATION_ID = 0x41424C47
"""``PRAGMA application_id`` of a gait library ('ABLG'), set when the file is created."""
MODES = ("r", "w", "c")
"""``"r"``: read an existing library; ``"w"``: add to an existing one; ``"c"``: add, creating it if missing."""
FREQUENCY_DIGITS = 6
"""Frequencies are keys rounded to this many decimals [Hz]."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS gaits (
    id INTEGER PRIMARY KEY,
    environment TEXT NOT NULL,
    frequency_hz REAL NOT NULL,
    amplitude_rad REAL NOT NULL,
    phase_lag_cycles REAL NOT NULL,
    amplitude_gain REAL NOT NULL,
    speed_mps REAL NOT NULL,
    world TEXT NOT NULL,
    optimizer TEXT NOT NULL DEFAULT '',
    protocol TEXT NOT NULL DEFAULT '',
    preset TEXT NOT NULL DEFAULT '',
    run_id TEXT NOT NULL DEFAULT '',
    source TEXT NOT NULL DEFAULT '',
    evaluations INTEGER,
    code_version TEXT NOT NULL DEFAULT '',
    created_utc TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS gaits_key ON gaits (environment, frequency_hz);
CREATE VIEW IF NOT EXISTS best AS
    SELECT * FROM gaits g WHERE g.id = (
        SELECT h.id FROM gaits h WHERE h.environment = g.environment AND h.frequency_hz = g.frequency_hz
        ORDER BY h.speed_mps DESC, h.id DESC LIMIT 1);
"""


def code_version() -> str:
    """The git commit of the code that runs (``-dirty`` with uncommitted changes), or 'unknown'."""
    here = os.path.dirname(os.path.realpath(__file__))
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=12"], cwd=here,
                             capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() or "unknown"


def _finite(name: str, value: object, low: float, high: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} must be a finite number, allowed {low} <= {name} <= {high}{unit}")
    if not low <= value <= high:
        raise ValueError(f"{name} = {value!r} is out of range, allowed {low} <= {name} <= {high}{unit}")
    return float(value)


@dataclass(frozen=True)
class LibraryGait:
    """One library row (see the module docstring for the fields and units)."""

    environment: str
    frequency_hz: float
    amplitude_rad: float
    phase_lag_cycles: float
    amplitude_gain: float
    speed_mps: float
    world: str
    optimizer: str = ""
    protocol: str = ""
    preset: str = ""
    run_id: str = ""
    source: str = ""
    evaluations: int | None = None
    code_version: str = ""
    created_utc: str = field(default_factory=lambda: datetime.now(timezone.utc).isoformat(timespec="seconds"))
    id: int | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.environment, str) or not self.environment.strip():
            raise ValueError(f"environment = {self.environment!r} must be a non-empty name")
        if not isinstance(self.world, str) or not self.world:
            raise ValueError(f"world = {self.world!r} must be a non-empty world name")
        if isinstance(self.frequency_hz, bool) or not isinstance(self.frequency_hz, (int, float)) or not (
                math.isfinite(self.frequency_hz) and 0.0 < self.frequency_hz <= 3.0):
            raise ValueError(f"frequency_hz = {self.frequency_hz!r}, allowed 0 < frequency_hz <= 3 Hz")
        object.__setattr__(self, "frequency_hz", round(float(self.frequency_hz), FREQUENCY_DIGITS))
        _finite("amplitude_rad", self.amplitude_rad, 0.0, 2 * AMPLITUDE_SIDE_MAX_RAD, " rad")
        _finite("phase_lag_cycles", self.phase_lag_cycles, -PHASE_LAG_MAX_CYCLES, PHASE_LAG_MAX_CYCLES, " cycles")
        _finite("amplitude_gain", self.amplitude_gain, 0.0, AMPLITUDE_GAIN_MAX, "")
        _finite("speed_mps", self.speed_mps, -1e3, 1e3, " m/s")
        if self.evaluations is not None and not (isinstance(self.evaluations, int) and self.evaluations >= 0):
            raise ValueError(f"evaluations = {self.evaluations!r} must be a count >= 0 or None")

    @property
    def amplitude_deg(self) -> float:
        return math.degrees(self.amplitude_rad)

    def gait(self) -> GaitParams:
        """The straight gait of this row (A_L = A_R = A/2) at its frequency."""
        return GaitParams.straight(self.frequency_hz, self.amplitude_rad, self.phase_lag_cycles, self.amplitude_gain)

    def to_dict(self) -> dict:
        out = asdict(self)
        out["amplitude_deg"] = self.amplitude_deg
        return out


_COLUMNS = ("environment", "frequency_hz", "amplitude_rad", "phase_lag_cycles", "amplitude_gain", "speed_mps",
            "world", "optimizer", "protocol", "preset", "run_id", "source", "evaluations", "code_version",
            "created_utc")


class LibraryError(ValueError):
    """The library file is missing, empty, damaged, of another schema or not a gait library; names the file."""


_SQLITE_MAGIC = b"SQLite format 3\x00"


def _read_only(path: str) -> sqlite3.Connection:
    """A read-only connection that creates no file: a WAL file without its ``-wal`` (no connection has
    it open) is read as immutable, since SQLite would otherwise leave a ``-wal`` and ``-shm`` beside it."""
    with open(path, "rb") as fh:
        header = fh.read(100)
    if not header.startswith(_SQLITE_MAGIC):
        raise LibraryError(f"{path}: not a gait library (not an SQLite database)")
    immutable = header[18:20] == b"\x02\x02" and not os.path.exists(path + "-wal")
    uri = Path(path).resolve().as_uri() + "?mode=ro" + ("&immutable=1" if immutable else "")
    db = sqlite3.connect(uri, uri=True, isolation_level=None)
    db.execute("PRAGMA busy_timeout = 5000")
    return db


def _check(path: str, db: sqlite3.Connection) -> None:
    """Raise LibraryError unless the open database ``db`` is a gait library of :data:`SCHEMA_VERSION`."""
    app_id = db.execute("PRAGMA application_id").fetchone()[0]
    if app_id not in (0, APPLICATION_ID):
        raise LibraryError(f"{path}: not a gait library (SQLite application_id {app_id:#x}, "
                           f"a gait library has {APPLICATION_ID:#x})")
    objects = {(r[0], r[1]) for r in db.execute("SELECT type, name FROM sqlite_master")}
    tables = sorted(name for kind, name in objects if kind == "table")
    if ("table", "gaits") not in objects:
        held = f"tables {', '.join(tables)}" if tables else "no tables"
        raise LibraryError(f"{path}: not a gait library (it holds {held}; a gait library holds the table gaits)")
    version = db.execute("PRAGMA user_version").fetchone()[0]
    if version > SCHEMA_VERSION:
        raise LibraryError(f"{path}: gait library schema version {version} is newer than this program's "
                           f"{SCHEMA_VERSION} (update amphibot to read it)")
    columns = {r[1] for r in db.execute("PRAGMA table_info(gaits)")}
    missing = [c for c in ("id", *_COLUMNS) if c not in columns]
    if missing:
        more = ", ..." if len(missing) > 4 else ""
        raise LibraryError(f"{path}: not a gait library (its table gaits lacks the columns "
                           f"{', '.join(missing[:4])}{more})")
    if ("view", "best") not in objects:
        raise LibraryError(f"{path}: not a gait library (no view best)")
    if version != SCHEMA_VERSION:
        raise LibraryError(f"{path}: not a gait library of this program (schema version {version}, "
                           f"expected {SCHEMA_VERSION})")
    problems = [r[0] for r in db.execute("PRAGMA quick_check")]
    if problems != ["ok"]:
        found = "; ".join(" ".join(str(p).split()) for p in problems[:3])  # one line: SQLite's reports span several
        raise LibraryError(f"{path}: not a usable gait library (damaged: {found})")


def _vet(path: str, mode: str) -> sqlite3.Connection | None:
    """The checks of :class:`GaitLibrary` before it opens ``path`` in ``mode``: a checked read-only
    connection to the existing library, or None where mode ``"c"`` is to create it."""
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r}, allowed: {', '.join(MODES)}")
    if not os.path.exists(path):
        if mode != "c":
            raise LibraryError(f"{path}: no such gait library (fill one with `amphibot library build` or "
                               f"`amphibot library add`)")
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise LibraryError(f"{path}: cannot create the gait library, the folder {folder} does not exist")
        return None
    if not os.path.isfile(path):
        raise LibraryError(f"{path}: not a gait library (not a regular file)")
    if os.path.getsize(path) == 0:
        if mode != "c":
            raise LibraryError(f"{path}: the gait library file is empty (0 bytes)")
        return None
    try:
        db = _read_only(path)
    except OSError as exc:
        raise LibraryError(f"{path}: cannot read the gait library ({exc.strerror or exc})") from None
    except sqlite3.Error as exc:
        raise LibraryError(f"{path}: not a usable gait library ({exc})") from None
    try:
        _check(path, db)
    except sqlite3.Error as exc:
        db.close()
        raise LibraryError(f"{path}: not a usable gait library ({exc})") from None
    except BaseException:
        db.close()
        raise
    return db


def check_library(path: str | os.PathLike[str], mode: str = "r") -> None:
    """Raise :class:`LibraryError` if ``GaitLibrary(path, mode=mode)`` would refuse the file, without
    creating or writing anything (e.g. before a long build that ends by adding to it)."""
    db = _vet(os.fspath(path), mode)
    if db is not None:
        db.close()


class GaitLibrary:
    """The library file at ``path`` in ``mode`` "r" (read), "w" (add) or "c" (add, create if missing);
    see the module docstring. Raises :class:`LibraryError` naming the file. Use as a context manager."""

    def __init__(self, path: str | os.PathLike[str], *, mode: str = "r") -> None:
        self.path = os.fspath(path)
        self.mode = mode
        checked = _vet(self.path, mode)
        if mode == "r":
            self._db = checked
            self._db.row_factory = sqlite3.Row
            return
        if checked is not None:
            checked.close()
        db = None
        try:
            db = sqlite3.connect(self.path, isolation_level=None)
            db.row_factory = sqlite3.Row
            db.execute("PRAGMA busy_timeout = 5000")
            db.execute("PRAGMA journal_mode = WAL")
            if checked is None:  # a new library (vetted: nothing was there): schema and identity at once
                db.executescript(f"BEGIN IMMEDIATE; {_SCHEMA} PRAGMA application_id = {APPLICATION_ID}; "
                                 f"PRAGMA user_version = {SCHEMA_VERSION}; COMMIT;")
        except sqlite3.Error as exc:
            if db is not None:
                db.close()
            raise LibraryError(f"{self.path}: cannot open the gait library for writing ({exc})") from None
        self._db = db

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> GaitLibrary:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def add(self, gait: LibraryGait) -> LibraryGait:
        """Insert ``gait`` (one transaction); returns it with its row id."""
        if self.mode == "r":
            raise ValueError(f"{self.path}: the gait library is open for reading (mode 'r'), not for adding")
        values = [getattr(gait, c) for c in _COLUMNS]
        try:
            with self._db:
                cur = self._db.execute(
                    f"INSERT INTO gaits ({', '.join(_COLUMNS)}) VALUES ({', '.join('?' * len(_COLUMNS))})", values)
        except sqlite3.Error as exc:
            raise LibraryError(f"{self.path}: cannot add to the gait library ({exc})") from None
        return LibraryGait(**{**asdict(gait), "id": cur.lastrowid})

    def _select(self, sql: str, args: tuple = ()) -> list[sqlite3.Row]:
        try:
            return self._db.execute(sql, args).fetchall()
        except sqlite3.Error as exc:  # damage quick_check did not see, or the file changed under us
            raise LibraryError(f"{self.path}: cannot read the gait library ({exc})") from None

    def _gaits(self, sql: str, args: tuple = ()) -> list[LibraryGait]:
        out = []
        for r in self._select(sql, args):
            try:
                out.append(LibraryGait(**{k: r[k] for k in r.keys()}))  # noqa: SIM118 (sqlite3.Row: no key iterator)
            except (TypeError, ValueError) as exc:
                raise LibraryError(f"{self.path}: the gait library's row id {r['id']} is invalid ({exc})") from None
        return out

    def entries(self, environment: str | None = None) -> list[LibraryGait]:
        """Every row (the history), by environment, frequency, id."""
        sql, args = "SELECT * FROM gaits", ()
        if environment is not None:
            sql, args = sql + " WHERE environment = ?", (environment,)
        return self._gaits(sql + " ORDER BY environment, frequency_hz, id", args)

    def best(self, environment: str | None = None) -> list[LibraryGait]:
        """The gait in use per (environment, frequency): the fastest row, by environment and frequency."""
        sql, args = "SELECT * FROM best", ()
        if environment is not None:
            sql, args = sql + " WHERE environment = ?", (environment,)
        return self._gaits(sql + " ORDER BY environment, frequency_hz", args)

    def lookup(self, environment: str, frequency_hz: float) -> LibraryGait | None:
        """The gait in use at exactly this (environment, frequency), or None."""
        rows = self._gaits("SELECT * FROM best WHERE environment = ? AND frequency_hz = ?",
                           (environment, round(float(frequency_hz), FREQUENCY_DIGITS)))
        return rows[0] if rows else None

    def environments(self) -> list[str]:
        return [r[0] for r in self._select("SELECT DISTINCT environment FROM gaits ORDER BY environment")]

    def require(self, environment: str) -> list[LibraryGait]:
        """``best(environment)``; raises ValueError naming the known environments if it has none."""
        rows = self.best(environment)
        if not rows:
            known = ", ".join(self.environments()) or "none"
            raise ValueError(f"environment = {environment!r} has no gait in the library {self.path} (known: {known})")
        return rows
