"""The run log: an MCAP file of protobuf channels, readable by Foxglove and any MCAP reader (docs/log.md).

:class:`RunLog` writes it with foxglove-sdk (``<name>.mcap.partial`` until closed), :func:`read_log`
reads it back (also when it was cut short, and also logs of the older JSON format).
:mod:`ergsim.log.schemas` lists the channels; ergsim's own messages are defined by
``ergsim/log/proto/ergsim.proto`` (:mod:`ergsim.log.messages`), Foxglove's are foxglove-sdk's
typed messages. :mod:`ergsim.log.scene` builds the 3-D scene (``/scene``, ``/scene/robot``,
``/scene/body``, ``/tf``). :mod:`ergsim.log.live` serves a run on Foxglove's WebSocket server,
:mod:`ergsim.log.layout` builds a Foxglove layout, :mod:`ergsim.log.export` writes a ROS 2 bag and
:mod:`ergsim.bench.log` times the writing (``ergsim bench --log``).
"""

from __future__ import annotations

from ergsim.log import scene
from ergsim.log.reader import LogError, RunLogContents, decoded, read_log
from ergsim.log.schemas import (
    BODY_SCENE_TOPIC,
    CLEARANCE_TOPIC,
    COMPUTE_PARTS,
    ERG_STATE_TOPIC,
    EVENTS_TOPIC,
    JOINT_STATE_TOPIC,
    LIMIT_NAMES,
    LOG_LEVELS,
    ROBOT_SCENE_TOPIC,
    SCENE_TOPIC,
    SCENE_TOPICS,
    SCHEMA_NAMES,
    TF_TOPIC,
    channel_metadata,
)
from ergsim.log.writer import CHUNK_SIZE, RunLog, jsonable, partial_path

__all__ = [
    "BODY_SCENE_TOPIC",
    "CHUNK_SIZE",
    "CLEARANCE_TOPIC",
    "COMPUTE_PARTS",
    "ERG_STATE_TOPIC",
    "EVENTS_TOPIC",
    "JOINT_STATE_TOPIC",
    "LIMIT_NAMES",
    "LOG_LEVELS",
    "ROBOT_SCENE_TOPIC",
    "SCENE_TOPIC",
    "SCENE_TOPICS",
    "SCHEMA_NAMES",
    "TF_TOPIC",
    "LogError",
    "RunLog",
    "RunLogContents",
    "channel_metadata",
    "decoded",
    "jsonable",
    "partial_path",
    "read_log",
    "scene",
]
