"""The evaluation cache: a full-reset evaluation's physics computed once, replayed bit for bit.

Under the ``simulation`` protocol every evaluation starts from a full reset (the robot at its
start pose and at rest, the oscillators at their power-on state, the gait applied from the
reposition tick), so what the tracker sees of it is a pure function of what decides the
trajectory: the robot (its preset's parameters), the world, the protocol and its settings, the
gait, the MCU's integrator and oscillator model, where the evaluation starts within the
tracker's frame pattern (15 Hz frames fall on 10 ms ticks in a 7, 7, 6 pattern: the start tick
modulo 20), and the code of the physics, the MCU and the lab loop. That is the key
(:func:`evaluation_key`); the value is the LED's **noise-free** position at every frame of the
evaluation, from the frame after the reposition up to the frame at which the next evaluation
was placed (:class:`Segment`; the driver places a full reset only on a frame where the pattern
starts again, so an evaluation's last frames are the wait for that frame).

On a hit the in-process lab (:mod:`amphibot.inprocess`) runs everything but the physics: the
MCU computes its setpoints, the lockstep gate and the driver run as ever, the sim clock ticks
without ``mj_step``, and at each frame the tracker gets the cached position and draws its noise
from its own generator exactly as it does live. So every number of a run with the cache equals
the run without it, bit for bit (a test checks it). Not cached: the protocols that carry state
from one evaluation to the next (``online``, ``reset``, ``swim``), a radio link that loses or
delays gaits (its decisions hash the absolute send time), worlds whose friction changes at a
sim time. A run's last evaluation is recorded too: the lab runs on (physics only, nobody
watching) to the frame where the next evaluation would have been placed.

A noise-free grid cell is one evaluation from a fresh lab (tick 0, the start pose, the MCU
at power-on) and nothing after it, so under any protocol its result is a pure function of the
same inputs: the cache keeps the cell's result itself (:func:`cell_key`, :meth:`EvaluationCache.get_record`).

On disk (``--cache DIR``, default :data:`DEFAULT_CACHE_DIR`), one file per entry,
``<sha256 of the key>.eval``: :data:`MAGIC`, one line of JSON (the key itself, the payload's
length and SHA-256), then the payload (frames x (relative tick, x m, y m), float64
little-endian; or a cell's result as JSON). An entry whose magic, key, length or checksum does not match (a damaged file, a
hash collision, another program's file) is ignored and computed again, never trusted. Files are
written to a temporary name and renamed, so parallel workers never see half an entry. The
directory carries a ``CACHEDIR.TAG`` (backup tools skip it); a non-empty directory without it is
refused rather than written into.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import tempfile
from dataclasses import asdict, dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from optimizer_node.driver import frame_pattern_ticks

DEFAULT_CACHE_DIR = "runs/evaluation-cache"
"""Where the studies keep the cache unless told otherwise (``--cache DIR``; ``--no-cache``: none)."""
CACHE_DIR_ENV = "AMPHIBOT_CACHE_DIR"
"""An environment variable that moves the default (the test suite points it at a temporary directory)."""
MAGIC = b"amphibot evaluation cache 1\n"
TAG_NAME = "CACHEDIR.TAG"
TAG = (b"Signature: 8a477f597d28d172789f06886806bc55\n"
       b"# This file is a cache directory tag created by amphibot (the evaluation cache).\n")
MEMORY_ENTRIES = 20_000
"""Entries kept in memory per process (about 11 kB each at 450 frames)."""

CODE_FILES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("sim_bridge", ("sim.py", "mjcf.py", "robot.py", "friction.py", "presets.py", "presets/*.yaml", "_step_c.c")),
    ("cpg_node", ("mcu.py", "oscillators.py", "fixed_point.py", "model.py", "_mcu_c.c")),
    ("lab_core", ("gait.py", "lockstep.py", "robot.py", "worlds.py", "link.py")),
    ("tracker_node", ("frame_clock.py", "head.py")),
    ("optimizer_node", ("protocols.py", "driver.py", "campaign.py")),
    ("amphibot", ("inprocess.py", "evaluation_cache.py")),
)
"""The source that decides a trajectory: any change to it invalidates every entry."""


def default_cache_dir() -> str:
    """``$AMPHIBOT_CACHE_DIR`` if set, else :data:`DEFAULT_CACHE_DIR`."""
    return os.environ.get(CACHE_DIR_ENV) or DEFAULT_CACHE_DIR


@cache
def code_version() -> str:
    """SHA-256 over :data:`CODE_FILES` (names and contents) and MuJoCo's and NumPy's versions."""
    import mujoco

    digest = hashlib.sha256(f"mujoco {mujoco.__version__} numpy {np.__version__}\n".encode())
    for package, patterns in CODE_FILES:
        spec = importlib.util.find_spec(package)
        if spec is None or not spec.submodule_search_locations:
            raise RuntimeError(f"evaluation cache: package {package} not found")
        root = Path(next(iter(spec.submodule_search_locations))).resolve()
        for pattern in patterns:
            for path in sorted(root.glob(pattern)):
                digest.update(f"{package}/{path.relative_to(root)}\n".encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()


def _key(kind: str, world: str, spec: Any, physics_dt_s: float, protocol: str, **rest: Any) -> str:
    """The canonical text of an entry's key: what every kind shares (the code, the world, the robot, the physics
    step, the protocol) and ``rest``; floats as their repr, so that no two inputs share a key."""
    return json.dumps({"kind": kind, "code": code_version(), "world": world, "robot": asdict(spec),
                       "physics_dt_s": repr(physics_dt_s), "protocol": protocol, **rest}, sort_keys=True, default=repr)


def evaluation_key(*, world: str, spec: Any, physics_dt_s: float, protocol: str, protocol_settings: dict,
                   gait: Any, integrator: str, oscillator: str, frame_rate_hz: float, start_tick: int) -> str:
    """The key of everything that decides a full-reset evaluation's trajectory (module docstring)."""
    return _key("evaluation", world, spec, physics_dt_s, protocol, protocol_settings=protocol_settings,
                gait={k: repr(v) for k, v in asdict(gait).items()}, integrator=integrator, oscillator=oscillator,
                frame_rate_hz=repr(frame_rate_hz), frame_phase=start_tick % frame_pattern_ticks(frame_rate_hz))


@dataclass
class Segment:
    """One evaluation's frames: (tick after the start tick, x m, y m) of the noise-free LED."""

    key: str
    start_tick: int
    frames: list[tuple[float, float, float]] = field(default_factory=list)

    def position(self, index: int, tick: int) -> tuple[float, float]:
        """The cached position of frame ``index`` of the replay, which the lab takes at ``tick``."""
        if index >= len(self.frames):
            raise RuntimeError(f"evaluation cache: the replay asks frame {index + 1} at tick {tick}, the entry holds "
                               f"{len(self.frames)}; the evaluation is not the pure function the cache assumes")
        rel, x, y = self.frames[index]
        if rel != tick - self.start_tick:
            raise RuntimeError(f"evaluation cache: frame {index} cached at {rel:g} ticks after the start, replayed "
                               f"at {tick - self.start_tick}")
        return x, y


@dataclass
class CacheStats:
    """What a cache did: replayed evaluations (hits), computed ones (misses), stored entries, refused entries."""

    hits: int = 0
    misses: int = 0
    stored: int = 0
    rejected: int = 0


class EvaluationCache:
    """Entries in memory and, with ``directory``, on disk (see the module docstring). An entry is one evaluation's
    frames (:meth:`get`, :meth:`put`) or one noise-free grid cell's result (:meth:`get_record`, :meth:`put_record`)."""

    def __init__(self, directory: str | os.PathLike[str] | None) -> None:
        self.directory = None if directory is None else Path(directory)
        self.stats = CacheStats()
        self._memory: dict[str, bytes] = {}
        if self.directory is not None:
            claim_directory(self.directory)

    @staticmethod
    def _name(key: str) -> str:
        return hashlib.sha256(key.encode()).hexdigest() + ".eval"

    def get(self, key: str) -> np.ndarray | None:
        """The frames of ``key`` (n x 3), or None: never a damaged or foreign entry."""
        payload = self._payload(key)
        frames = None if payload is None or len(payload) % 24 else np.frombuffer(payload, "<f8").reshape(-1, 3)
        return self._counted(payload, frames)

    def put(self, key: str, frames: list[tuple[float, float, float]]) -> None:
        """Store one evaluation's frames."""
        self._store(key, np.asarray(frames, dtype="<f8").reshape(-1, 3).tobytes())

    def get_record(self, key: str) -> dict | None:
        """The stored result of ``key`` (a JSON object), or None."""
        payload = self._payload(key)
        try:
            record = None if payload is None else json.loads(payload)
        except (UnicodeDecodeError, json.JSONDecodeError):
            record = None
        return self._counted(payload, record if isinstance(record, dict) else None)

    def put_record(self, key: str, record: dict) -> None:
        """Store one result (JSON: floats exactly, as their shortest repr)."""
        self._store(key, json.dumps(record, allow_nan=False).encode())

    def _payload(self, key: str) -> bytes | None:
        payload = self._memory.get(key)
        if payload is None and self.directory is not None:
            payload = self._read(self.directory / self._name(key), key)
            if payload is not None:
                self._remember(key, payload)
        return payload

    def _counted(self, payload: bytes | None, value: Any) -> Any:
        """``value`` decoded from ``payload``, counted a hit, or None, a miss (and a refused entry when a whole
        payload did not decode: checksummed, so only another program's entry under this name)."""
        if value is None:
            self.stats.misses += 1
            self.stats.rejected += payload is not None
        else:
            self.stats.hits += 1
        return value

    def _store(self, key: str, payload: bytes) -> None:
        self._remember(key, payload)
        self.stats.stored += 1
        if self.directory is None:
            return
        header = json.dumps({"key": key, "bytes": len(payload), "sha256": hashlib.sha256(payload).hexdigest()})
        fd, tmp = tempfile.mkstemp(dir=self.directory, prefix=".tmp-", suffix=".eval")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(MAGIC + header.encode() + b"\n" + payload)
            os.replace(tmp, self.directory / self._name(key))
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    def _remember(self, key: str, payload: bytes) -> None:
        if len(self._memory) >= MEMORY_ENTRIES:
            self._memory.pop(next(iter(self._memory)))
        self._memory[key] = payload

    def _read(self, path: Path, key: str) -> bytes | None:
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return None
        except OSError:
            self.stats.rejected += 1
            return None
        payload = parse_entry(data, key)
        if payload is None:
            self.stats.rejected += 1
        return payload


def parse_entry(data: bytes, key: str) -> bytes | None:
    """The payload of an entry file's bytes if it is whole and of ``key``, else None."""
    if not data.startswith(MAGIC):
        return None
    line_end = data.find(b"\n", len(MAGIC))
    if line_end < 0:
        return None
    try:
        header = json.loads(data[len(MAGIC):line_end])
    except (UnicodeDecodeError, json.JSONDecodeError):
        return None
    payload = data[line_end + 1:]
    if (not isinstance(header, dict) or header.get("key") != key or not isinstance(header.get("bytes"), int)
            or len(payload) != header["bytes"] or hashlib.sha256(payload).hexdigest() != header.get("sha256")):
        return None
    return payload


def cell_key(*, world: str, frequency_hz: float, protocol: str, gait: tuple[float, float, float], spec: Any,
             physics_dt_s: float) -> str:
    """The key of a noise-free grid cell: one evaluation from a fresh lab (tick 0, the start pose, the MCU at
    power-on), a pure function of these and the code, whatever the protocol."""
    return _key("grid cell", world, spec, physics_dt_s, protocol, frequency_hz=repr(frequency_hz),
                gait=[repr(v) for v in gait])


def claim_directory(directory: Path) -> None:
    """Create the cache directory with its tag, or check that an existing one is a cache; ``ValueError`` naming it."""
    if directory.exists() and not directory.is_dir():
        raise ValueError(f"--cache {directory}: not a directory")
    tag = directory / TAG_NAME
    if directory.is_dir() and any(directory.iterdir()):
        try:
            ours = tag.read_bytes().startswith(TAG[:43])
        except OSError:
            ours = False
        if not ours:
            raise ValueError(f"--cache {directory}: a non-empty directory that is not an evaluation cache (no "
                             f"{TAG_NAME}); name an empty or new directory, or --no-cache")
        return
    directory.mkdir(parents=True, exist_ok=True)
    tag.write_bytes(TAG)


@cache
def shared_cache(directory: str) -> EvaluationCache:
    """The cache of ``directory`` in this process (each worker process opens its own; they share the files)."""
    return EvaluationCache(directory or None)
