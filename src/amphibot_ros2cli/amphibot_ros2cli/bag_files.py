"""Opening a bag that `ros2 bag info|play` reads: check that it is what it claims before use.

A rosbag2 bag folder claims, in its metadata.yaml, a format version, a storage, the
storage files, and how many messages of which topics they hold. A bag comes from
anywhere (another machine, a recorder that was killed, a copy cut short), and the CLI
does not own it: it is opened read-only, never repaired, and each claim is checked
before anything uses it.

Two levels, both run before any ROS node exists:

- :func:`read_metadata` (info and play): the folder and metadata.yaml exist; the file
  is UTF-8 YAML shaped like rosbag2's `rosbag2_bagfile_information` (every key rosbag2
  requires, with its type); the version is one this reader knows (<= 9); the storage id
  is mcap or sqlite3; each listed file exists and looks whole from its ends (MCAP: the
  magic at the start, the footer and magic at the end; SQLite: its header, and a size
  equal to the pages the header counts). These reads are a few bytes per file, so
  `info` stays fast on a large bag.
- :func:`open_checked` (play): the bag opened with rosbags and every message read once
  (MCAP chunks decompressed and checked against their CRC, the SQLite rows read),
  counted per topic against what metadata.yaml claims.

A bag that fails a check is refused with one line naming the file and what is wrong:
a :class:`CliError` worded like ros2bag's print_error. A truncated MCAP is refused even
when its first chunks are readable: rosbags reads no MCAP without its footer, and
playing the readable prefix would hand subscribers a run that looks whole.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path, PurePath
from typing import Any

import yaml

from amphibot_ros2cli import CliError

STORAGES = ("mcap", "sqlite3")
NEWEST_VERSION = 9
"""The newest rosbag2 metadata version this reader (rosbags 0.11) understands."""
MCAP_MAGIC = b"\x89MCAP0\r\n"
MCAP_FOOTER_OPCODE = 0x02
MCAP_FOOTER_BYTES = 1 + 8 + 20 + 8
"""The footer record (opcode, length, 20 bytes of summary offsets and CRC) and the closing magic."""
SQLITE_MAGIC = b"SQLite format 3\x00"
ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
"""The start of a zstd frame: how rosbag2's `--compression-mode file` stores each file."""


def error(text: str) -> CliError:
    """A failure worded like ros2bag's print_error, on one line."""
    return CliError("[ERROR] [ros2bag]: " + re.sub(r"\s*\n\s*", " ", text.strip()))


# --- metadata.yaml ------------------------------------------------------------------


class _Shape:
    """Checks of one mapping of metadata.yaml; failures name the file and the key's path."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, text: str) -> CliError:
        return error(f"{self.path}: {text}")

    def mapping(self, value: Any, where: str) -> dict:
        if not isinstance(value, dict):
            raise self.fail(f"{where} must be a mapping, not {_kind(value)}")
        return value

    def get(self, mapping: dict, key: str, kind: type, where: str, optional: bool = False) -> Any:
        name = f"{where}.{key}"
        if key not in mapping:
            if optional:
                return None
            raise self.fail(f"{name} is missing")
        value = mapping[key]
        if optional and value is None:
            return None
        # YAML's true/false are Python bools, which are ints too: a count is never a bool.
        if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            raise self.fail(f"{name} must be {_KIND_NAMES[kind]}, not {_kind(value)}")
        return value

    def count(self, mapping: dict, key: str, where: str) -> int:
        value = self.get(mapping, key, int, where)
        if value < 0:
            raise self.fail(f"{where}.{key} must be >= 0, not {value}")
        return value


_KIND_NAMES = {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list",
               dict: "a mapping"}


def _kind(value: Any) -> str:
    """What a YAML value is, for an error line: 'a string 'many'', 'a list', 'empty'."""
    if value is None:
        return "empty"
    name = _KIND_NAMES.get(type(value), type(value).__name__)
    shown = repr(value)
    return f"{name} {shown}" if isinstance(value, (bool, int, float, str)) and len(shown) <= 40 else name


def _parse_metadata(path: Path) -> dict[str, Any]:
    """The `rosbag2_bagfile_information` mapping of ``path``, checked for rosbag2's keys and types."""
    try:
        data = path.read_bytes()
    except OSError as e:
        raise error(f"{path}: cannot be read ({e.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{path}: not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start})") from None
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise error(f"{path}: not YAML ({getattr(e, 'problem', None) or 'unreadable'}{where})") from None
    shape = _Shape(path)
    top = "rosbag2_bagfile_information"
    if not isinstance(document, dict) or top not in document:
        raise shape.fail(f"not rosbag2 metadata: no '{top}' mapping at the top")
    info = shape.mapping(document[top], top)
    version = shape.get(info, "version", int, top)
    if version > NEWEST_VERSION:
        raise shape.fail(f"rosbag2 metadata version {version} is newer than {NEWEST_VERSION}, the newest this reader knows")
    if version < 1:
        raise shape.fail(f"{top}.version must be >= 1, not {version}")
    storage = shape.get(info, "storage_identifier", str, top)
    if storage not in STORAGES:
        raise shape.fail(f"unknown storage id '{storage}' (known: {', '.join(STORAGES)})")
    for i, name in enumerate(shape.get(info, "relative_file_paths", list, top)):
        if not isinstance(name, str) or not PurePath(name).name:
            raise shape.fail(f"{top}.relative_file_paths[{i}] must be a file name, not {_kind(name)}")
    shape.count(shape.get(info, "duration", dict, top), "nanoseconds", f"{top}.duration")
    shape.count(shape.get(info, "starting_time", dict, top), "nanoseconds_since_epoch", f"{top}.starting_time")
    shape.count(info, "message_count", top)
    for i, topic in enumerate(shape.get(info, "topics_with_message_count", list, top)):
        where = f"{top}.topics_with_message_count[{i}]"
        shape.count(shape.mapping(topic, where), "message_count", where)
        meta = shape.get(topic, "topic_metadata", dict, where)
        for key in ("name", "type", "serialization_format"):
            shape.get(meta, key, str, f"{where}.topic_metadata")
    for key in ("ros_distro", "compression_format", "compression_mode"):
        shape.get(info, key, str, top, optional=True)
    shape.get(info, "custom_data", dict, top, optional=True)
    shape.get(info, "files", list, top, optional=True)
    return info


# --- storage files ------------------------------------------------------------------


def storage_files(bag: Path, info: dict[str, Any]) -> list[Path]:
    """The bag's storage files, in metadata order (rosbag2 < 4 listed them with the folder's name in front)."""
    return [bag / PurePath(name).name for name in info["relative_file_paths"]]


def _ends(path: Path, head: int, tail: int) -> tuple[bytes, bytes, int]:
    """The first ``head`` and last ``tail`` bytes of a file, and its size."""
    try:
        with path.open("rb") as f:
            first = f.read(head)
            size = f.seek(0, 2)
            f.seek(max(0, size - tail))
            return first, f.read(), size
    except OSError as e:
        raise error(f"{path}: cannot be read ({e.strerror})") from None


def _check_mcap_ends(path: Path) -> None:
    first, last, size = _ends(path, len(MCAP_MAGIC), MCAP_FOOTER_BYTES)
    if size == 0:
        raise error(f"{path}: empty file, not an MCAP file")
    if first != MCAP_MAGIC:
        raise error(f"{path}: not an MCAP file (no MCAP magic at the start)")
    if size < 2 * len(MCAP_MAGIC) + MCAP_FOOTER_BYTES or last[-8:] != MCAP_MAGIC or last[0] != MCAP_FOOTER_OPCODE:
        raise error(f"{path}: truncated MCAP file: no footer at its end ({size} bytes; "
                    "the recording was cut off or the file was not closed)")


def _check_sqlite_ends(path: Path) -> None:
    header, _, size = _ends(path, 100, 0)
    if size == 0:
        raise error(f"{path}: empty file, not an SQLite database")
    if not header.startswith(SQLITE_MAGIC):
        raise error(f"{path}: not an SQLite database (no SQLite header at the start)")
    if len(header) < 100:
        raise error(f"{path}: truncated SQLite database: {size} bytes, shorter than its header")
    page_size = int.from_bytes(header[16:18], "big")
    page_size = 65536 if page_size == 1 else page_size
    pages = int.from_bytes(header[28:32], "big")
    # The page count is trustworthy only where the header says so (SQLite >= 3.7.0 writers).
    counted = header[24:28] == header[92:96] and pages > 0
    if page_size < 512 or size % page_size or (counted and size < pages * page_size):
        expected = f"{pages * page_size} bytes" if counted else f"a multiple of {page_size} bytes"
        raise error(f"{path}: truncated SQLite database: {size} bytes, its header claims {expected}")


def _check_file_ends(path: Path, storage: str, compression_mode: str) -> None:
    if not path.is_file():
        what = "is not a file" if path.exists() else "is missing"
        raise error(f"{path}: listed in {path.parent / 'metadata.yaml'} but {what}")
    if compression_mode == "file":
        first, _, size = _ends(path, len(ZSTD_MAGIC), 0)
        if first != ZSTD_MAGIC:
            raise error(f"{path}: not a zstd-compressed file, as the bag's compression_mode 'file' says "
                        f"({size} bytes)")
    elif storage == "mcap":
        _check_mcap_ends(path)
    else:
        _check_sqlite_ends(path)


# --- the checks ---------------------------------------------------------------------


def read_metadata(bag: Path, storage: str = "") -> dict[str, Any]:
    """The checked `rosbag2_bagfile_information` of a bag folder's metadata.yaml.

    :raises CliError: (one line) if the path does not exist, is not a bag folder, its
        metadata is not rosbag2's, its storage is not ``storage`` (when given), or a
        listed file is missing or does not look whole.
    """
    if not bag.exists():
        raise error(f"Bag path {bag} does not exist.")
    if not bag.is_dir():
        raise error(f"{bag} is not a bag folder: only rosbag2's directory format (metadata.yaml) is read here")
    path = bag / "metadata.yaml"
    if not path.is_file():
        raise error(f"Could not find metadata in bag directory {bag}")
    info = _parse_metadata(path)
    if storage and info["storage_identifier"] != storage:
        raise error(f"No storage could be initialized from the inputs: {bag} is a "
                    f"{info['storage_identifier']} bag, not {storage}")
    mode = (info.get("compression_mode") or "").lower()
    for file in storage_files(bag, info):
        _check_file_ends(file, info["storage_identifier"], mode)
    return info


@contextmanager
def open_checked(bag: Path, storage: str = "") -> Iterator[Any]:
    """An open rosbags Reader of a bag that passed :func:`read_metadata` and a full read.

    Every message is read once and counted per topic against metadata.yaml. Errors name
    the storage file where the bag has one, else the folder.

    :raises CliError: (one line) if a check fails.
    """
    from rosbags.rosbag2 import Reader

    info = read_metadata(bag, storage)
    files = storage_files(bag, info)
    where = files[0] if len(files) == 1 else bag
    try:
        reader = Reader(bag)
        reader.open()
    except Exception as e:  # rosbags' parser fails on damaged files in many ways (ReaderError, struct.error, ...)
        raise error(f"{where}: cannot be read ({_reason(e)})") from None
    try:
        counts: Counter[int] = Counter()
        try:
            for conn, _, _ in reader.messages():
                counts[conn.id] += 1
        except Exception as e:  # as above: a chunk that fails its CRC, a cut row, a bad zstd frame
            raise error(f"{where}: damaged after {sum(counts.values())} readable messages ({_reason(e)})") from None
        metadata = bag / "metadata.yaml"
        for conn in reader.connections:
            if counts[conn.id] != conn.msgcount:
                raise error(f"{metadata}: claims {conn.msgcount} messages on {conn.topic}, "
                            f"the storage holds {counts[conn.id]}")
        if sum(counts.values()) != info["message_count"]:
            raise error(f"{metadata}: claims {info['message_count']} messages, the storage holds {sum(counts.values())}")
        yield reader
    finally:
        reader.close()


def _reason(e: Exception) -> str:
    text = str(e).strip()
    return f"{type(e).__name__}: {text}" if text and type(e).__name__ != "ReaderError" else text or type(e).__name__
