"""`ros2 bag info`: a bag's metadata as rosbag2_py's format_bag_meta_data prints it.

It reads metadata.yaml and the ends of the storage files only (bag_files.read_metadata),
so that it stays fast on a large bag and needs neither rclpy nor rosbags.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from amphibot_ros2cli.bag_files import read_metadata

INDENT = 19
"""The column of the values of `ros2 bag info` (the longest label, "Topic information:", plus one)."""
SERVICE_EVENT_SUFFIX = "/_service_event"


def format_duration(ns: int) -> str:
    """Seconds with nine decimals: 1500000000 -> '1.500000000'."""
    seconds, fraction = divmod(ns, 1_000_000_000)
    return f"{seconds}.{fraction:09d}"


def format_time_point(ns: int) -> str:
    """rosbag2's time point: local date and time with nanoseconds, then seconds since the epoch."""
    seconds, fraction = divmod(ns, 1_000_000_000)
    local = time.localtime(seconds)
    return f"{time.strftime('%b %e %Y', local)} {time.strftime('%H:%M:%S', local)}.{fraction:09d} ({format_duration(ns)})"


def format_file_size(size: int) -> str:
    """Bytes in binary units, one decimal above 1 KiB: 512 -> '512 B', 1536 -> '1.5 KiB'."""
    value, index = float(size), 0
    units = ("B", "KiB", "MiB", "GiB", "TiB")
    while value >= 1024 and index < len(units) - 1:
        value /= 1024
        index += 1
    return f"{value:.{0 if index == 0 else 1}f} {units[index]}"


def is_service_event_topic(name: str, type_name: str) -> bool:
    """Service introspection topics ('/srv_name/_service_event' of 'pkg/srv/Name_Event')."""
    return (
        len(name) > len(SERVICE_EVENT_SUFFIX)
        and name.endswith(SERVICE_EVENT_SUFFIX)
        and "/srv/" in type_name
        and type_name.endswith("_Event")
    )


def format_bag_metadata(info: dict[str, Any], bag_size: int) -> str:
    """The text `ros2 bag info` prints, as rosbag2_py's format_bag_meta_data writes it.

    ``info`` is the `rosbag2_bagfile_information` mapping of metadata.yaml, ``bag_size``
    the bytes of the bag's folder.
    """
    start = info["starting_time"]["nanoseconds_since_epoch"]
    duration = info["duration"]["nanoseconds"]
    topics = info.get("topics_with_message_count") or []
    services = [t for t in topics if is_service_event_topic(t["topic_metadata"]["name"], t["topic_metadata"]["type"])]
    plain = [t for t in topics if t not in services]
    pad = " " * INDENT

    def listed(lines: list[str], indent: str) -> str:
        return (lines[0] + "\n" + "".join(f"{indent}{line}\n" for line in lines[1:])) if lines else "\n"

    topic_lines = [
        f"Topic: {m['name']} | Type: {m['type']} | Count: {t['message_count']} | "
        f"Serialization Format: {m['serialization_format']}"
        for t in plain
        for m in [t["topic_metadata"]]
    ]
    service_lines = [
        f"Service: {m['name'][: -len(SERVICE_EVENT_SUFFIX)]} | Type: {m['type'][: -len('_Event')]} | "
        f"Event Count: {t['message_count']} | Serialization Format: {m['serialization_format']}"
        for t in services
        for m in [t["topic_metadata"]]
    ]
    files = [str(p) for p in info.get("relative_file_paths") or []]
    text = (
        "\n"
        f"Files:             {listed(files, pad)}"
        f"Bag size:          {format_file_size(bag_size)}\n"
        f"Storage id:        {info.get('storage_identifier', '')}\n"
        f"ROS Distro:        {info.get('ros_distro') or 'unknown'}\n"
        f"Duration:          {format_duration(duration)}s\n"
        f"Start:             {format_time_point(start)}\n"
        f"End:               {format_time_point(start + duration)}\n"
        f"Messages:          {info['message_count'] - sum(t['message_count'] for t in services)}\n"
        f"Topic information: {listed(topic_lines, pad)}"
        f"Service:           {len(services)}\n"
        "Service information: "
    )
    if service_lines:
        text += listed(service_lines, pad + "  ")
    return text


def directory_size(bag: Path) -> int:
    """Bytes of the files directly in the bag folder (rcutils_calculate_directory_size)."""
    return sum(p.stat().st_size for p in bag.iterdir() if p.is_file())


def main(args: argparse.Namespace) -> None:
    """`ros2 bag info BAG_PATH [-t]`."""
    bag = Path(args.bag_path)
    info = read_metadata(bag, args.storage)
    if args.topic_name:
        for t in info.get("topics_with_message_count") or []:
            m = t["topic_metadata"]
            if not is_service_event_topic(m["name"], m["type"]):
                print(m["name"])
        return
    print(format_bag_metadata(info, directory_size(bag)))
