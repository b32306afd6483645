"""The run log: an MCAP file with JSON-encoded channels and JSON Schemas (DESIGN.md, "MCAP log").

:class:`RunLog` writes it (``<name>.mcap.partial`` until closed), :func:`read_log` reads it
back, also when it was cut short.
"""

from __future__ import annotations

from ergsim.log.reader import LogError, RunLogContents, read_log
from ergsim.log.schemas import (
    CHANNELS,
    CLEARANCE_TOPIC,
    ERG_STATE_TOPIC,
    EVENTS_TOPIC,
    JOINT_STATE_TOPIC,
    LOG_LEVELS,
)
from ergsim.log.writer import CHUNK_SIZE, STATUSES, RunLog, jsonable, partial_path

__all__ = [
    "CHANNELS",
    "CHUNK_SIZE",
    "CLEARANCE_TOPIC",
    "ERG_STATE_TOPIC",
    "EVENTS_TOPIC",
    "JOINT_STATE_TOPIC",
    "LOG_LEVELS",
    "STATUSES",
    "LogError",
    "RunLog",
    "RunLogContents",
    "jsonable",
    "partial_path",
    "read_log",
]
