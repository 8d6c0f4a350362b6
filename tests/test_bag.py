"""`ros2 bag record / info / play` and `amphibot launch --record` on a real lockstep graph.

One graph for both recorders (starting the nodes is most of the time): `amphibot launch
--mode lockstep --record A` records from the start, `ros2 bag record -a -o B` joins once
the graph runs and is stopped with SIGINT while it still runs. Then: `ros2 bag info B`
lists the graph's topics with their types and counts; rosbags reads B back and
deserializes a SimTick; B's frames are a gapless slice of A's; `ros2 bag play B`
republishes them and a subscriber here gets the recorded bytes. Own ROS_DOMAIN_ID
(conftest), localhost-only discovery. Skipped where a system ros2cli is installed.
"""

from __future__ import annotations

import os
import re
import signal
import time

import pytest
from ros2cli_check import SKIP_REASON, is_ours

from graph_util import processes, run_cli, wait_for

pytestmark = [pytest.mark.graph, pytest.mark.skipif(not is_ours(os.environ), reason=SKIP_REASON)]

MAIN_TOPICS = {
    "/sim/tick": "amphibot_msgs/msg/SimTick",
    "/lockstep/setpoints": "amphibot_msgs/msg/SetpointBatch",
    "/lockstep/ack": "amphibot_msgs/msg/LockstepAck",
    "/tracker/observation": "amphibot_msgs/msg/TrackerObservation",
    "/robot_description": "std_msgs/msg/String",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/cpg/gait": "amphibot_msgs/msg/GaitParameters",
    "/joint_states": "sensor_msgs/msg/JointState",
}
# Published once the optimizer node is up: from then on the lockstep graph moves.
UP = {*MAIN_TOPICS, "/optimizer/evaluations"}
PLAYED = ("/sim/tick", "/tracker/observation", "/robot_description")
TOPIC_LINE = re.compile(r"Topic: (\S+) \| Type: (\S+) \| Count: (\d+) \| Serialization Format: (\S+)")


def _subscribed(log: str) -> set[str]:
    return set(re.findall(r"Subscribed to topic '([^']+)'", log))


def _read(bag) -> tuple[dict[str, list[bytes]], object]:
    """Raw messages per topic, in bag order, and a rosbags typestore with the bag's own definitions."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    messages: dict[str, list[bytes]] = {}
    with Reader(bag) as reader:
        for c in reader.connections:
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        for c, _, raw in reader.messages():
            messages.setdefault(c.topic, []).append(bytes(raw))
    return messages, store


def _ticks(store, raws: list[bytes]) -> list[int]:
    return [store.deserialize_cdr(raw, "amphibot_msgs/msg/SimTick").tick for raw in raws]


def _play_and_receive(bag, procs) -> dict[str, list[bytes]]:
    """`ros2 bag play` the PLAYED topics of `bag` to raw subscriptions of a node in this process."""
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    from amphibot_ros2cli.message_yaml import get_message

    received: dict[str, list[bytes]] = {topic: [] for topic in PLAYED}
    context = Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("bag_play_check", context=context)
        executor = EventsExecutor(context=context)
        executor.add_node(node)
        for topic in PLAYED:
            latched = topic == "/robot_description"
            qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
            node.create_subscription(get_message(MAIN_TOPICS[topic]), topic,
                                     lambda raw, topic=topic: received[topic].append(raw), qos, raw=True)
        # -d 3: the player's publishers are matched before the first message goes out.
        play = procs.start("play", ["ros2", "bag", "play", str(bag), "--topics", *PLAYED, "-r", "4", "-d", "3",
                                    "--wait-for-all-acked", "5000"])
        deadline = time.monotonic() + 60.0
        while play.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert play.returncode == 0, procs.log("play")
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return received


def test_record_info_play_on_a_lockstep_graph(tmp_path):
    whole, joined = tmp_path / "whole", tmp_path / "joined"
    with processes(tmp_path) as procs:
        launch = procs.start("launch", ["amphibot", "launch", "--mode", "lockstep", "--record", str(whole)])
        wait_for(lambda: UP <= _subscribed(procs.log("launch")) or not procs.alive("launch"),
                 120.0, 0.2, what="launch --record subscribed to the graph's topics")
        assert procs.alive("launch"), procs.log("launch")
        record = procs.start("record", ["ros2", "bag", "record", "-a", "-o", str(joined)])
        wait_for(lambda: UP <= _subscribed(procs.log("record")) or not procs.alive("record"),
                 60.0, 0.2, what="ros2 bag record -a subscribed to the graph's topics")
        time.sleep(3.0)
        os.kill(record.pid, signal.SIGINT)
        assert record.wait(timeout=30) == 0, procs.log("record")
        assert "Recording stopped" in procs.log("record")
        os.killpg(launch.pid, signal.SIGINT)
        assert launch.wait(timeout=60) == 0, procs.log("launch")
        assert f"amphibot: recorded {whole}" in procs.log("launch")

        info = run_cli(["ros2", "bag", "info", str(joined)])
        assert info.returncode == 0, info.stderr
        listed = {m[0]: (m[1], int(m[2]), m[3]) for m in TOPIC_LINE.findall(info.stdout)}
        for topic, type_name in MAIN_TOPICS.items():
            assert topic in listed, info.stdout
            assert listed[topic][0] == type_name and listed[topic][2] == "cdr"
            assert listed[topic][1] > 0, f"{topic} recorded no message:\n{info.stdout}"
        total = int(re.search(r"^Messages: +(\d+)$", info.stdout, re.M).group(1))
        assert total == sum(count for _, count, _ in listed.values())
        for label in ("Files:", "Bag size:", "Storage id:        mcap", "Duration:", "Start:", "End:"):
            assert f"\n{label}" in info.stdout

        recorded, store = _read(joined)
        tick = store.deserialize_cdr(recorded["/sim/tick"][-1], "amphibot_msgs/msg/SimTick")
        assert tick.stamp.sec * 10**9 + tick.stamp.nanosec == tick.tick * 10_000_000 and len(tick.qpos) > 0
        frames = list(dict.fromkeys(_ticks(store, recorded["/sim/tick"])))  # re-announced frames once
        assert frames == sorted(frames) and len(frames) >= 3
        # Nothing lost: the frames of the joined recording are a gapless slice of the whole run's.
        whole_frames = list(dict.fromkeys(_ticks(store, _read(whole)[0]["/sim/tick"])))
        start = whole_frames.index(frames[0])
        assert whole_frames[start:start + len(frames)] == frames

        received = _play_and_receive(joined, procs)
    for topic in PLAYED:
        assert received[topic] == recorded[topic], f"{topic}: {len(received[topic])} received, {len(recorded[topic])} recorded"
