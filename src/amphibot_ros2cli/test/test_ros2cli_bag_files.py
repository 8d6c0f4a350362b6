"""`ros2 bag info|play` on damaged bags: one line on stderr naming the file, exit status 1, nothing written.

Each bag is a small good one written by the recorder's writer (rosbags, no DDS), then
damaged the way bags arrive damaged: a folder or file missing, metadata.yaml that is
not UTF-8, not YAML or not rosbag2's shape, a storage file cut short or corrupted. The
checks run before rclpy is initialised, which the tests enforce by making
`bag_signals.init_rclpy` fail.
"""

from __future__ import annotations

import hashlib
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from rosbags.typesys import Stores, get_typestore

from amphibot_ros2cli import CliError, bag_files, bag_record, bag_signals, cli

MESSAGES = 5
PREFIX = "[ERROR] [ros2bag]: "


def write_bag(path: Path, storage: str) -> Path:
    """A bag of MESSAGES std_msgs/String on /chatter, written and closed like `ros2 bag record` does."""
    store = get_typestore(Stores.ROS2_JAZZY)
    writer = bag_record._open_writer(path, storage, {})
    conn = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
    for i in range(MESSAGES):
        msg = store.types["std_msgs/msg/String"](data=f"message {i}")
        writer.write(conn, 1_700_000_000_000_000_000 + i, store.serialize_cdr(msg, "std_msgs/msg/String"))
    bag_record._close_writer(writer)
    return path


def storage_file(path: Path) -> Path:
    return next(p for p in path.iterdir() if p.name != "metadata.yaml")


def snapshot(root: Path) -> dict[str, tuple[int, str]]:
    """Every file under root: (mtime, content hash)."""
    return {str(p.relative_to(root)): (p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture
def no_rclpy(monkeypatch):
    def init() -> None:
        pytest.fail("rclpy was initialised before the bag was checked")

    monkeypatch.setattr(bag_signals, "init_rclpy", init)


def refused(capsys, argv: list[str], root: Path) -> str:
    """Run `ros2 ARGV`, assert it fails with one line and writes nothing under root; the line without its prefix."""
    before = snapshot(root)
    assert cli.main(argv) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "Traceback" not in captured.err
    assert captured.err.count("\n") == 1 and captured.err.startswith(PREFIX), captured.err
    assert snapshot(root) == before
    return captured.err[len(PREFIX):].rstrip("\n")


def edit_metadata(change: Callable[[dict], None]) -> Callable[[Path], None]:
    def damage(path: Path) -> None:
        document = yaml.safe_load((path / "metadata.yaml").read_text())
        change(document["rosbag2_bagfile_information"])
        (path / "metadata.yaml").write_text(yaml.safe_dump(document))

    return damage


def write_metadata(data: bytes) -> Callable[[Path], None]:
    return lambda path: (path / "metadata.yaml").write_bytes(data)


def cut(path: Path, keep: Callable[[int], int]) -> None:
    file = storage_file(path)
    data = file.read_bytes()
    file.write_bytes(data[: keep(len(data))])


def corrupt_mcap_chunk(path: Path) -> None:
    """Flip bytes of the zstd data inside the (only) chunk: the MCAP's ends stay whole."""
    file = storage_file(path)
    data = bytearray(file.read_bytes())
    start = data.index(b"zstd") + len(b"zstd") + 8 + 8  # compression name, compressed size, into the frame
    for i in range(start, start + 8):
        data[i] ^= 0x5A
    file.write_bytes(bytes(data))


def corrupt_sqlite_pages(path: Path) -> None:
    """Scramble every page after the first two: the header and size stay right, the b-trees do not."""
    file = storage_file(path)
    data = bytearray(file.read_bytes())
    for i in range(2 * 4096, len(data)):
        data[i] ^= 0x5A
    file.write_bytes(bytes(data))


def remove(name: str) -> Callable[[Path], None]:
    return lambda path: (path / name).unlink() if name != "*storage*" else storage_file(path).unlink()


def set_key(key: str, value) -> Callable[[Path], None]:
    return edit_metadata(lambda info: info.__setitem__(key, value))


def set_topic_name(value) -> Callable[[Path], None]:
    return edit_metadata(lambda info: info["topics_with_message_count"][0]["topic_metadata"].__setitem__("name", value))


# (storage, damage, the line after "[ERROR] [ros2bag]: " with {bag} for the bag folder and {file} for its storage file)
DAMAGED = {
    "missing folder": ("mcap", lambda path: shutil.rmtree(path), "Bag path {bag} does not exist."),
    "no metadata.yaml": ("mcap", remove("metadata.yaml"), "Could not find metadata in bag directory {bag}"),
    "metadata not utf-8": ("mcap", write_metadata(b"rosbag2_bagfile_information:\n  version: \xff\xfe9\n"),
                           "{bag}/metadata.yaml: not UTF-8 text (byte 0xff at offset 40)"),
    "metadata not yaml": ("mcap", write_metadata(b"rosbag2_bagfile_information: [version: 9\n"),
                          "{bag}/metadata.yaml: not YAML (expected ',' or ']', but got '<stream end>' "
                          "at line 2, column 1)"),
    "metadata a list": ("mcap", write_metadata(b"- version: 9\n"),
                        "{bag}/metadata.yaml: not rosbag2 metadata: no 'rosbag2_bagfile_information' mapping at the top"),
    "metadata empty": ("mcap", write_metadata(b""),
                       "{bag}/metadata.yaml: not rosbag2 metadata: no 'rosbag2_bagfile_information' mapping at the top"),
    "key missing": ("mcap", edit_metadata(lambda info: info.pop("duration")),
                    "{bag}/metadata.yaml: rosbag2_bagfile_information.duration is missing"),
    "wrong type": ("mcap", set_key("message_count", "many"),
                   "{bag}/metadata.yaml: rosbag2_bagfile_information.message_count must be an integer, "
                   "not a string 'many'"),
    "count a boolean": ("mcap", set_key("message_count", True),
                        "{bag}/metadata.yaml: rosbag2_bagfile_information.message_count must be an integer, "
                        "not a boolean True"),
    "negative duration": ("mcap", set_key("duration", {"nanoseconds": -1}),
                          "{bag}/metadata.yaml: rosbag2_bagfile_information.duration.nanoseconds must be >= 0, not -1"),
    "topic name wrong type": ("mcap", set_topic_name(5),
                              "{bag}/metadata.yaml: rosbag2_bagfile_information.topics_with_message_count[0]"
                              ".topic_metadata.name must be a string, not an integer 5"),
    "files not a list": ("mcap", set_key("relative_file_paths", "mcap.mcap"),
                         "{bag}/metadata.yaml: rosbag2_bagfile_information.relative_file_paths must be a list, "
                         "not a string 'mcap.mcap'"),
    "unknown storage id": ("mcap", set_key("storage_identifier", "rosbag_v1"),
                           "{bag}/metadata.yaml: unknown storage id 'rosbag_v1' (known: mcap, sqlite3)"),
    "newer version": ("mcap", set_key("version", 10),
                      "{bag}/metadata.yaml: rosbag2 metadata version 10 is newer than 9, the newest this reader knows"),
    "listed file missing": ("mcap", remove("*storage*"),
                            "{file}: listed in {bag}/metadata.yaml but is missing"),
    "mcap truncated": ("mcap", lambda path: cut(path, lambda n: 600),
                       "{file}: truncated MCAP file: no footer at its end (600 bytes; the recording was cut off "
                       "or the file was not closed)"),
    "mcap empty": ("mcap", lambda path: cut(path, lambda n: 0), "{file}: empty file, not an MCAP file"),
    "not an mcap": ("mcap", lambda path: storage_file(path).write_bytes(b"PK\x03\x04" + bytes(100)),
                    "{file}: not an MCAP file (no MCAP magic at the start)"),
    "db3 truncated": ("sqlite3", lambda path: cut(path, lambda n: n - 4096),
                      "{file}: truncated SQLite database: 24576 bytes, its header claims 28672 bytes"),
    "db3 cut mid-page": ("sqlite3", lambda path: cut(path, lambda n: n - 100),
                         "{file}: truncated SQLite database: 28572 bytes, its header claims 28672 bytes"),
    "not a db3": ("sqlite3", lambda path: storage_file(path).write_bytes(b"\x89MCAP0\r\n" + bytes(100)),
                  "{file}: not an SQLite database (no SQLite header at the start)"),
}

# Damage that only a full read finds: `info` reads the metadata and the files' ends, `play` every message.
DAMAGED_INSIDE = {
    "mcap chunk corrupt": ("mcap", corrupt_mcap_chunk,
                           "{file}: damaged after 0 readable messages (ZstdError: Unable to decompress Zstandard "
                           "data: Data corruption detected)"),
    "db3 pages corrupt": ("sqlite3", corrupt_sqlite_pages,
                          "{file}: cannot be read (Cannot open database {file}: database disk image is malformed)"),
    "topic count wrong": ("mcap", edit_metadata(lambda info: info["topics_with_message_count"][0].update(message_count=9)),
                          "{bag}/metadata.yaml: claims 9 messages on /chatter, the storage holds 5"),
    "total count wrong": ("mcap", set_key("message_count", 6),
                          "{bag}/metadata.yaml: claims 6 messages, the storage holds 5"),
}


def damaged_bag(tmp_path: Path, storage: str, damage: Callable[[Path], None]) -> tuple[Path, str]:
    path = write_bag(tmp_path / "bag", storage)
    file = storage_file(path)
    damage(path)
    return path, str(file)


@pytest.mark.parametrize("verb", ["info", "play"])
@pytest.mark.parametrize("storage, damage, line", DAMAGED.values(), ids=DAMAGED.keys())
def test_a_damaged_bag_is_refused_with_one_line(verb, storage, damage, line, tmp_path, capsys, no_rclpy):
    path, file = damaged_bag(tmp_path, storage, damage)
    assert refused(capsys, ["bag", verb, str(path)], tmp_path) == line.format(bag=path, file=file)


@pytest.mark.parametrize("storage, damage, line", DAMAGED_INSIDE.values(), ids=DAMAGED_INSIDE.keys())
def test_play_reads_every_message_before_it_starts(storage, damage, line, tmp_path, capsys, no_rclpy):
    path, file = damaged_bag(tmp_path, storage, damage)
    assert refused(capsys, ["bag", "play", str(path)], tmp_path) == line.format(bag=path, file=file)


@pytest.mark.parametrize("storage", bag_files.STORAGES)
def test_a_good_bag_passes_every_check(storage, tmp_path, capsys):
    path = write_bag(tmp_path / "bag", storage)
    before = snapshot(tmp_path)
    assert cli.main(["bag", "info", str(path)]) == 0
    assert "Topic: /chatter | Type: std_msgs/msg/String | Count: 5 |" in capsys.readouterr().out
    with bag_files.open_checked(path, storage) as reader:
        assert [conn.topic for conn, _, _ in reader.messages()] == ["/chatter"] * MESSAGES
    assert snapshot(tmp_path) == before


def test_info_names_the_recorded_distribution(tmp_path, capsys, monkeypatch):
    """rosbags' Writer writes 'rosbags' as the distribution; the recorder writes the workspace's."""
    monkeypatch.delenv("ROS_DISTRO", raising=False)
    path = write_bag(tmp_path / "bag", "mcap")
    assert yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["ros_distro"] == "jazzy"
    # The copy of the metadata inside the MCAP (rosbag2 reads it where metadata.yaml is lost) says the same.
    assert b"ros_distro: jazzy" in storage_file(path).read_bytes()
    assert b"ros_distro: rosbags" not in storage_file(path).read_bytes()
    assert cli.main(["bag", "info", str(path)]) == 0
    assert "ROS Distro:        jazzy\n" in capsys.readouterr().out
    monkeypatch.setenv("ROS_DISTRO", "kilted")
    assert bag_record.recorded_distro() == "kilted"


def test_record_never_overwrites(tmp_path, capsys, no_rclpy):
    path = write_bag(tmp_path / "bag", "mcap")
    assert refused(capsys, ["bag", "record", "-a", "-o", str(path)], tmp_path) == f"Output folder '{path}' already exists."
    with pytest.raises(CliError, match="already exists"):
        bag_record._open_writer(path, "mcap", {})
