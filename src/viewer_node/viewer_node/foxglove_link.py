"""The viewer's Foxglove WebSocket server (``foxglove-sdk``): the scene, the joints, the evaluations.

Channels (protobuf-encoded Foxglove schemas unless noted), logged with the sim
time of the state they carry:

- ``/viewer/scene`` (foxglove.SceneUpdate): entity ``elements`` (one cube per box
  of :class:`viewer_node.scene.SceneSnapshot`), ``led_trace`` (line strip), ``arena``
  (line loop) and, where the world has water, ``water`` (a translucent cube), all in
  the ``arena`` frame;
- ``/tf`` (foxglove.FrameTransforms): each body's frame in ``arena``;
- ``/cpg/setpoints``, ``/joint_states`` (foxglove.JointStates): positions [rad] (and
  velocities [rad/s], efforts [Nm] where given);
- ``/optimizer/evaluations`` (JSON): one object per evaluation record.

The server binds to 127.0.0.1 unless told otherwise: the lab's state is for the
operator's machine, not the network. Port 0 lets the OS pick a free port
(:attr:`FoxgloveLink.port` says which).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import foxglove
from foxglove.channels import FrameTransformsChannel, JointStatesChannel, SceneUpdateChannel
from foxglove.messages import (
    Color,
    CubePrimitive,
    FrameTransform,
    FrameTransforms,
    JointState,
    JointStates,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    Timestamp,
    Vector3,
)

from viewer_node.scene import ARENA_FRAME, Box, Polyline, SceneSnapshot

SCENE_TOPIC = "/viewer/scene"
TF_TOPIC = "/tf"
JOINT_TOPICS = ("/cpg/setpoints", "/joint_states")
EVALUATIONS_TOPIC = "/optimizer/evaluations"

EVALUATION_SCHEMA: dict[str, Any] = {
    "type": "object",
    "title": "amphibot_msgs/EvaluationRecord",
    "properties": {
        "run_id": {"type": "string"}, "index": {"type": "integer"}, "attempt": {"type": "integer"},
        "frequency_hz": {"type": "number"}, "amplitude_deg": {"type": "number"},
        "phase_lag_cycles": {"type": "number"}, "amplitude_gain": {"type": "number"},
        "distance_m": {"type": "number"}, "duration_s": {"type": "number"},
        "speed_mps": {"type": ["number", "null"]}, "speed_blps": {"type": ["number", "null"]},  # null: voided
        "voided": {"type": "boolean"}, "reason": {"type": "string"},
        "sim_time_start_s": {"type": "number"}, "sim_time_end_s": {"type": "number"},
    },
}
"""JSON schema of the ``/optimizer/evaluations`` channel (the fields the node fills in, SI units, A in degrees)."""


def app_url(port: int, host: str = "127.0.0.1") -> str:
    """The Foxglove app's URL that opens the server at ``ws://host:port``."""
    return f"https://app.foxglove.dev/?ds=foxglove-websocket&ds.url=ws://{host}:{port}"


def _stamp(ns: int) -> Timestamp:
    return Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def _color(rgba) -> Color:
    return Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _pose(center, wxyz) -> Pose:
    w, x, y, z = wxyz
    return Pose(position=Vector3(x=center[0], y=center[1], z=center[2]), orientation=Quaternion(x=x, y=y, z=z, w=w))


def _cube(box: Box) -> CubePrimitive:
    return CubePrimitive(pose=_pose(box.center, box.rotation), size=Vector3(x=box.size[0], y=box.size[1], z=box.size[2]),
                         color=_color(box.rgba))


def _line(line: Polyline) -> LinePrimitive:
    kind = LinePrimitiveLineType.LineLoop if line.closed else LinePrimitiveLineType.LineStrip
    return LinePrimitive(type=kind, pose=_pose((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)), thickness=line.width_m,
                         points=[Point3(x=p[0], y=p[1], z=p[2]) for p in line.points], color=_color(line.rgba))


def scene_update(snap: SceneSnapshot) -> SceneUpdate:
    """The Foxglove SceneUpdate of a snapshot (entities ``elements``, ``led_trace``, ``arena``, ``water``)."""
    t = _stamp(snap.stamp_ns)

    def entity(name: str, **primitives) -> SceneEntity:
        return SceneEntity(timestamp=t, frame_id=ARENA_FRAME, id=name, **primitives)

    entities = [entity("elements", cubes=[_cube(b) for b in snap.elements]),
                entity("led_trace", lines=[_line(snap.led_trace)] if len(snap.led_trace.points) >= 2 else []),
                entity("arena", lines=[_line(snap.arena)])]
    if snap.water is not None:
        entities.append(entity("water", cubes=[_cube(snap.water)]))
    return SceneUpdate(entities=entities)


def frame_transforms(snap: SceneSnapshot) -> FrameTransforms:
    """Each body's frame in ``arena``, as Foxglove FrameTransforms."""
    t = _stamp(snap.stamp_ns)
    return FrameTransforms(transforms=[
        FrameTransform(timestamp=t, parent_frame_id=ARENA_FRAME, child_frame_id=f.name,
                       translation=Vector3(x=f.translation[0], y=f.translation[1], z=f.translation[2]),
                       rotation=Quaternion(w=f.rotation[0], x=f.rotation[1], y=f.rotation[2], z=f.rotation[3]))
        for f in snap.frames])


class FoxgloveLink:
    """A running Foxglove WebSocket server with the viewer's channels; ``close()`` stops it.

    Args:
        port: TCP port; 0 picks a free one.
        host: address to bind (127.0.0.1: this machine only).
    """

    def __init__(self, port: int, host: str = "127.0.0.1") -> None:
        if not 0 <= port <= 65535:
            raise ValueError(f"port = {port}, allowed 0..65535")
        self._server = foxglove.start_server(name="amphibot viewer", host=host, port=port)
        self.host = host
        self._scene = SceneUpdateChannel(SCENE_TOPIC)
        self._tf = FrameTransformsChannel(TF_TOPIC)
        self._joints = {topic: JointStatesChannel(topic) for topic in JOINT_TOPICS}
        self._evaluations = foxglove.Channel(EVALUATIONS_TOPIC, schema=EVALUATION_SCHEMA)

    @property
    def port(self) -> int:
        """The port the server listens on."""
        return self._server.port

    @property
    def url(self) -> str:
        """The Foxglove app's URL for this server."""
        return app_url(self.port, self.host)

    def log_scene(self, snap: SceneSnapshot) -> None:
        """The scene and the bodies' frames of ``snap``."""
        self._scene.log(scene_update(snap), log_time=snap.stamp_ns)
        self._tf.log(frame_transforms(snap), log_time=snap.stamp_ns)

    def log_joints(self, topic: str, stamp_ns: int, names: Sequence[str], positions: Sequence[float],
                   velocities: Sequence[float] = (), efforts: Sequence[float] = ()) -> None:
        """Joint positions [rad] (velocities [rad/s], efforts [Nm] where given) on ``topic`` (one of JOINT_TOPICS)."""
        joints = [JointState(name=n, position=p,
                             velocity=velocities[i] if i < len(velocities) else None,
                             effort=efforts[i] if i < len(efforts) else None)
                  for i, (n, p) in enumerate(zip(names, positions, strict=True))]
        self._joints[topic].log(JointStates(timestamp=_stamp(stamp_ns), joints=joints), log_time=stamp_ns)

    def log_evaluation(self, stamp_ns: int, record: dict[str, Any]) -> None:
        """One evaluation record (keys of :data:`EVALUATION_SCHEMA`)."""
        self._evaluations.log(record, log_time=stamp_ns)

    def close(self) -> None:
        self._server.stop()
