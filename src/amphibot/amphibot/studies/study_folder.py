"""The folder of a study (`amphibot reproduce`, `amphibot compare`): its settings first, then one line per unit.

A study is a fixed list of units (grid cells, optimization runs), each named by a key
(``Unit.key``). Its folder holds ``study.json`` (the command and the settings that decide
the units and their numbers, written before anything else) and ``units.jsonl`` (one
result per line, appended as each unit finishes). A rerun into the same folder with the
same settings resumes: it reads the lines already there, measures only the missing
units and appends. Each line goes out in one ``write`` followed by ``fsync``, so a kill
leaves at most one incomplete last line; that line (no newline at its end) is dropped,
every complete line is kept as it is.

The folder is the program's only when it says so: a folder with other files and no
``study.json``, or a ``study.json`` of another command or with other settings, is
refused with one line naming it, and nothing is written there; so is a second command
on a study that one is running (a lock on ``units.jsonl``, released by any exit).
"""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

SCHEMA = "amphibot-study/1"
"""The ``schema`` field of ``study.json``."""

STUDY_FILE = "study.json"
UNITS_FILE = "units.jsonl"


def _canonical(settings: dict[str, Any]) -> dict[str, Any]:
    """Settings as they read back from JSON (tuples become lists), so an old and a new set compare equal."""
    return json.loads(json.dumps(settings, allow_nan=False))


def read_units(path: Path) -> tuple[list[dict], int]:
    """The results in a ``units.jsonl`` and the byte length of its complete lines.

    An incomplete last line (the file does not end with a newline: a kill in the middle
    of its write) is left out; a complete line that is not a JSON object raises
    ``ValueError`` naming the file and the line.
    """
    data = path.read_bytes() if path.is_file() else b""
    complete = data.rfind(b"\n") + 1
    results = []
    for number, line in enumerate(data[:complete].splitlines(), start=1):
        if not line.strip():
            continue
        try:
            result = json.loads(line)
        except ValueError:
            result = None
        if not isinstance(result, dict):
            raise ValueError(f"{path}: line {number} is not a unit's result (a JSON object); "
                             "the file was edited or damaged, pick another --out")
        results.append(result)
    return results, complete


class Study:
    """An open study folder: the results logged so far (``done``, by unit key) and :meth:`record` for new ones."""

    def __init__(self, path: Path, done: dict[str, dict], log_fd: int) -> None:
        self.path = path
        self.done = done
        self.resumed = len(done)
        """How many results came from an earlier command's ``units.jsonl``."""
        self._fd = log_fd

    def missing(self, units: Iterable) -> list:
        """The units (objects with a ``key``) that have no result yet, in the given order."""
        return [u for u in units if u.key not in self.done]

    def record(self, result: dict) -> None:
        """Append one result (it carries its ``unit`` key) as one line: one write, then fsync."""
        data = (json.dumps(result, allow_nan=False) + "\n").encode()
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view):]
        os.fsync(self._fd)
        self.done[result["unit"]] = result

    def results(self, units: Iterable) -> list[dict]:
        """Every unit's result, in the order of ``units`` (so a resumed study reports like an uninterrupted one)."""
        return [self.done[u.key] for u in units]

    def close(self) -> None:
        os.close(self._fd)

    def __enter__(self) -> Study:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_study(path: Path, command: str, settings: dict[str, Any], keys: Iterable[str]) -> Study:
    """Create the folder of a new study, or reopen the one of the same study to resume it.

    ``settings``: what decides the units and their numbers, keyed by the command-line
    flag (compared with the folder's ``study.json``; the first difference is named).
    ``keys``: the key of every unit of the study. Raises ``ValueError`` (one line) for a
    folder that is not this command's, holds another study, or logs a unit not in it.
    """
    settings = _canonical(settings)
    where = f"--out {path}"
    study_file, log_path = path / STUDY_FILE, path / UNITS_FILE
    if path.exists() and not path.is_dir():
        raise ValueError(f"{where}: not a folder")
    if study_file.is_file():
        try:
            claimed = json.loads(study_file.read_text())
        except ValueError:
            claimed = None
        if not (isinstance(claimed, dict) and claimed.get("schema") == SCHEMA and claimed.get("command") == command
                and isinstance(claimed.get("settings"), dict)):
            raise ValueError(f"{where}: {STUDY_FILE} there is not an amphibot {command} study's; "
                             "refusing to write into that folder")
        for flag in dict.fromkeys([*claimed["settings"], *settings]):
            old, new = claimed["settings"].get(flag), settings.get(flag)
            if old != new:
                raise ValueError(f"{where} holds another {command} study ({flag} {_show(old)} there, "
                                 f"{_show(new)} now): rerun with its settings to resume it, or pick another --out")
    # A study.json.tmp alone is a kill before the settings were in place: the folder is still empty.
    elif path.is_dir() and (found := sorted(p.name for p in path.iterdir() if p.name != STUDY_FILE + ".tmp")):
        raise ValueError(f"{where}: not an amphibot {command} folder (no {STUDY_FILE}; holds "
                         f"{', '.join(found[:3])}{', ...' if len(found) > 3 else ''}); refusing to write into it")
    else:
        path.mkdir(parents=True, exist_ok=True)
        _write_atomically(study_file, json.dumps({"schema": SCHEMA, "command": command, "settings": settings},
                                                 indent=1) + "\n")
    logged, complete = read_units(log_path)
    wanted = set(keys)
    done: dict[str, dict] = {}
    for result in logged:
        key = result.get("unit")
        if key not in wanted:
            raise ValueError(f"{log_path}: unit {key!r} is not one of this study's; the file was edited or damaged, "
                             "pick another --out")
        done.setdefault(key, result)
    fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    try:
        # Held until the command ends (a kill included): two commands never append to one study.
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise ValueError(f"{where}: another command is running this study now") from None
    # Drop the torn tail a kill left (not a result) so the next line starts on a line of its own.
    os.ftruncate(fd, complete)
    return Study(path, done, fd)


def _show(value: Any) -> str:
    return "unset" if value is None else (value if isinstance(value, str) else json.dumps(value))


def _write_atomically(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
