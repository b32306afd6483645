"""Reading an ergsim run log back, including one cut short by a crash or a kill, in either format.

Logs are MCAP files. Those of this version have protobuf channels (:mod:`ergsim.log.schemas`);
logs written before had JSON channels with JSON Schemas under the same topics and schema names.
:func:`read_log` reads both into the same form: each message a dict, as its JSON form (field
names as in the schema; a protobuf Timestamp or Duration as {"sec", "nsec"}; maps as dicts; an
absent ``optional`` field left out). The protobuf messages are decoded with the descriptors the
log embeds (no schema of ergsim's is needed to read a log). Every message dict holds ``t``, the
simulation time in s: ergsim's messages carry it, the reader adds it to the others from their
log time; an ``/events`` message also holds ``kind`` and ``data`` (the foxglove.Log's ``name``
and the JSON on its text's second line, as the older logs wrote them).

The whole file is read in one forward pass over its records (no seeking, no reliance on the
summary section), so a finalised log and a truncated one are read the same way: every message
of every complete chunk is kept, and the pass stops quietly at the first damaged or missing
record. A log counts as complete only if its footer and closing magic were read and it holds the
``run`` metadata record that :meth:`ergsim.log.writer.RunLog.close` writes.
"""

from __future__ import annotations

import io
import json
import struct
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import zstandard
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.descriptor import Descriptor, FieldDescriptor
from mcap.exceptions import EndOfFile, McapError
from mcap.records import (
    Attachment,
    Channel,
    Chunk,
    Footer,
    Header,
    Message,
    Metadata,
    Schema,
    Statistics,
)
from mcap.stream_reader import StreamReader, breakup_chunk

from ergsim import files
from ergsim.errors import ErgsimError
from ergsim.log import messages as own
from ergsim.log.schemas import CHANNELS_RECORD

MCAP_MAGIC = b"\x89MCAP0\r\n"

# What a cut-short or corrupted record raises inside the mcap package.
# (CRCValidationError and UnicodeDecodeError are ValueErrors.)
_DAMAGE = (McapError, struct.error, zstandard.ZstdError, zlib.error, ValueError)


class LogError(ErgsimError):
    """A run log cannot be read or written; the message names the file and what is wrong."""


@dataclass
class RunLogContents:
    """Everything read from a run log.

    Attributes:
        path: the file read.
        metadata: metadata records by name (``scenario``, ``run``, ``channels``), each a dict of strings.
        attachments: attachment bytes by name (the original scenario file, the robot's URDF).
        schemas: the parsed JSON Schema of each JSON topic (logs of the older format).
        messages: the decoded messages of each topic, in log-time order, as dicts (see the
            module's docstring). A topic of another encoding than JSON and protobuf is left out.
        complete: False if the file was cut short (no footer) or has no ``run`` metadata.
        status: the run's status from the ``run`` metadata, or None.
        schema_names: the schema name of each topic (e.g. ``foxglove.Log`` for /events).
        damage: for an incomplete file, where reading stopped and why; None otherwise.
        encodings: the message encoding of each topic (``protobuf``, or ``json`` in older logs).
        channel_metadata: the metadata of each topic's channel (the declared names of its maps).
        descriptors: the protobuf message type of each protobuf topic.
    """

    path: Path
    metadata: dict[str, dict[str, str]]
    attachments: dict[str, bytes]
    schemas: dict[str, dict]
    messages: dict[str, list[dict]]
    complete: bool
    status: str | None
    schema_names: dict[str, str] = field(default_factory=dict)
    damage: str | None = None
    encodings: dict[str, str] = field(default_factory=dict)
    channel_metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    descriptors: dict[str, Descriptor] = field(default_factory=dict)

    @property
    def summary(self) -> dict | None:
        """The summary given to ``RunLog.close`` (parsed from the ``run`` metadata), or None."""
        text = self.metadata.get("run", {}).get("summary")
        return None if text is None else json.loads(text)

    def declared_names(self, topic: str, field: str) -> list[str]:
        """The names the run declared for a map field of a topic (``delta_terms`` of
        ``/erg/state``, ``obstacles`` of ``/constraints/clearance``, ...): from its channel's
        metadata, or in older logs its JSON Schema's properties. Empty when none were declared
        (an open map) or the topic is unknown."""
        return _declared(self, topic, field.split("."))

    def series(self, topic: str, field: str) -> tuple[np.ndarray, np.ndarray]:
        """One field of a topic's messages as arrays: (t in s, values).

        ``field`` addresses nested objects with dots, e.g. ``"delta_terms.torque"`` or
        ``"obstacles.wall.clearance"`` (a key that itself contains dots is found too). Values
        are stacked as floats: a scalar field gives shape (n,), a list field (n, len). A field
        absent from a message is NaN there: ergsim leaves out a number that is not finite or was
        not computed (e.g. a DSM term of −inf, a mesh clearance not computed). A numeric field
        that the topic's schema declares (its message type, with the names of its channel's
        metadata; the JSON Schema of an older log) but no message has is NaN throughout. JSON
        ``null`` (which logs written before that held instead) becomes NaN too.

        Raises:
            LogError: unknown topic, a field no message has (and the schema does not declare as a
                number), non-numeric or ragged values.
        """
        if topic not in self.messages:
            known = ", ".join(sorted(self.messages)) or "none"
            raise LogError(f"{self.path}: no topic {topic!r} in the log (topics: {known})")
        messages = self.messages[topic]
        t = np.array([m.get("t", np.nan) for m in messages], dtype=float)
        parts = field.split(".")
        found = [_lookup(m, parts) for m in messages]
        present = [v for ok, v in found if ok]
        if messages and not present:
            if _declares_number(self, topic, parts):
                return t, np.full(len(messages), np.nan)
            raise LogError(f"{self.path}: no message on {topic} has a field {field!r}")
        try:
            shape = np.shape(np.array(present[0], dtype=float)) if present else ()
            nan = np.full(shape, np.nan)
            values = np.array([np.array(v, dtype=float) if ok else nan for ok, v in found], dtype=float)
        except (TypeError, ValueError) as exc:
            raise LogError(f"{self.path}: {topic} field {field!r} is not a numeric series of one shape: {exc}") from exc
        return t, values


def _lookup(obj: Any, parts: list[str]) -> tuple[bool, Any]:
    """Follow a dotted path through nested dicts; keys may contain dots themselves."""
    if not parts:
        return True, obj
    if not isinstance(obj, dict):
        return False, None
    for n in range(len(parts), 0, -1):
        key = ".".join(parts[:n])
        if key in obj:
            ok, value = _lookup(obj[key], parts[n:])
            if ok:
                return True, value
    return False, None


def _declares_number(contents: RunLogContents, topic: str, parts: list[str]) -> bool:
    if topic in contents.descriptors:
        return _proto_declares_number(contents.descriptors[topic], contents.channel_metadata.get(topic, {}), parts)
    return _schema_declares_number(contents.schemas.get(topic), parts)


def _schema_declares_number(schema: Any, parts: list[str]) -> bool:
    """Whether a JSON Schema declares the dotted field, through ``properties`` (keys may contain
    dots), as a number (also a ``["number", "null"]`` of older logs)."""
    if not isinstance(schema, dict):
        return False
    if not parts:
        kind = schema.get("type")
        kinds = {kind} if isinstance(kind, str) else set(kind) if isinstance(kind, list) else set()
        return bool(kinds & {"number", "integer"})
    properties = schema.get("properties")
    if not isinstance(properties, dict):
        return False
    for n in range(len(parts), 0, -1):
        key = ".".join(parts[:n])
        if key in properties and _schema_declares_number(properties[key], parts[n:]):
            return True
    return False


_NUMERIC = frozenset(
    (
        FieldDescriptor.TYPE_DOUBLE,
        FieldDescriptor.TYPE_FLOAT,
        FieldDescriptor.TYPE_INT64,
        FieldDescriptor.TYPE_UINT64,
        FieldDescriptor.TYPE_INT32,
        FieldDescriptor.TYPE_UINT32,
        FieldDescriptor.TYPE_SINT32,
        FieldDescriptor.TYPE_SINT64,
        FieldDescriptor.TYPE_FIXED32,
        FieldDescriptor.TYPE_FIXED64,
        FieldDescriptor.TYPE_SFIXED32,
        FieldDescriptor.TYPE_SFIXED64,
    )
)


def _names(metadata: dict[str, str], key: str) -> list[str] | None:
    """The JSON list of names under ``key`` of a channel's metadata; None if absent or not a list."""
    try:
        names = json.loads(metadata[key])
    except (KeyError, ValueError):
        return None
    return [str(n) for n in names] if isinstance(names, list) else None


def _proto_declares_number(
    descriptor: Descriptor, metadata: dict[str, str], parts: list[str], prefix: str = ""
) -> bool:
    """Whether the protobuf message type declares the dotted field as a number: a numeric
    scalar field, or an entry of a map field whose key is among the names the channel's
    metadata lists for it (a metadata key ``<map>.<value field>`` narrows the names that have
    that value field)."""
    if not parts:
        return False
    field = descriptor.fields_by_name.get(parts[0])
    if field is None:
        return False
    rest = parts[1:]
    entry = field.message_type
    if entry is not None and entry.GetOptions().map_entry:
        names = _names(metadata, prefix + field.name) or []
        value = entry.fields_by_name["value"]
        for n in range(len(rest), 0, -1):
            key = ".".join(rest[:n])
            if key not in names:
                continue
            inner = rest[n:]
            if value.message_type is None:
                if not inner and value.type in _NUMERIC:
                    return True
                continue
            narrowed = _names(metadata, f"{prefix}{field.name}.{inner[0]}") if inner else None
            if narrowed is not None and key not in narrowed:
                continue
            if _proto_declares_number(value.message_type, {}, inner):
                return True
        return False
    if field.is_repeated:
        return False
    if entry is not None:
        return _proto_declares_number(entry, metadata, rest, f"{prefix}{field.name}.")
    return not rest and field.type in _NUMERIC


def _declared(contents: RunLogContents, topic: str, parts: list[str]) -> list[str]:
    if topic in contents.descriptors:
        return _names(contents.channel_metadata.get(topic, {}), ".".join(parts)) or []
    node: Any = contents.schemas.get(topic, {})
    for part in parts:
        node = node.get("properties", {}).get(part, {}) if isinstance(node, dict) else {}
    properties = node.get("properties", {}) if isinstance(node, dict) else {}
    return list(properties) if isinstance(properties, dict) else []


# -- protobuf messages as dicts ---------------------------------------------------------------------

_TIME_TYPES = frozenset(("google.protobuf.Timestamp", "google.protobuf.Duration"))


class _Plan:
    """How to turn one protobuf message type into a dict (computed once per type): its fields by
    kind, so that each kind is converted in one loop."""

    def __init__(self, descriptor: Descriptor) -> None:
        self.time = descriptor.full_name in _TIME_TYPES
        self.scalars: list[str] = []  # always present (proto3 scalars without presence)
        self.optional: list[str] = []  # scalars with presence: left out when not set
        self.repeated: list[str] = []
        self.messages: list[str] = []  # left out when not set
        self.repeated_messages: list[str] = []
        self.maps: list[str] = []
        self.maps_of_messages: list[str] = []
        for item in descriptor.fields:
            entry = item.message_type
            if entry is not None and entry.GetOptions().map_entry:
                value = entry.fields_by_name["value"].message_type
                (self.maps_of_messages if value is not None else self.maps).append(item.name)
            elif item.is_repeated:
                (self.repeated_messages if entry is not None else self.repeated).append(item.name)
            elif entry is not None:
                self.messages.append(item.name)
            else:
                (self.optional if item.has_presence else self.scalars).append(item.name)


_PLANS: dict[Descriptor, _Plan] = {}


def as_dict(message: Any) -> dict[str, Any]:
    """A protobuf message as a dict, in its JSON form (field names as in the schema; a Timestamp
    or Duration as {"sec", "nsec"}; maps as dicts; enums as numbers; bytes as bytes; a field with
    presence that is not set left out)."""
    descriptor = message.DESCRIPTOR
    plan = _PLANS.get(descriptor)
    if plan is None:
        plan = _PLANS[descriptor] = _Plan(descriptor)
    if plan.time:
        return {"sec": message.seconds, "nsec": message.nanos}
    out: dict[str, Any] = {name: getattr(message, name) for name in plan.scalars}
    for name in plan.repeated:
        out[name] = list(getattr(message, name))
    has = message.HasField
    for name in plan.optional:
        if has(name):
            out[name] = getattr(message, name)
    for name in plan.messages:
        if has(name):
            out[name] = as_dict(getattr(message, name))
    for name in plan.repeated_messages:
        out[name] = [as_dict(v) for v in getattr(message, name)]
    for name in plan.maps:
        out[name] = dict(getattr(message, name))
    for name in plan.maps_of_messages:
        out[name] = {k: as_dict(v) for k, v in getattr(message, name).items()}
    return out


def message_class(schema_name: str, descriptor_set: bytes) -> type:
    """The protobuf class of ``schema_name`` built from a serialized FileDescriptorSet (as a
    protobuf channel's MCAP Schema record holds it), in a pool of its own. Raises ValueError for a
    set that does not parse or lacks the type."""
    files = descriptor_pb2.FileDescriptorSet.FromString(descriptor_set).file
    pool = descriptor_pool.DescriptorPool()
    added: set[str] = set()
    by_name = {f.name: f for f in files}

    def add(name: str) -> None:  # dependencies first
        if name in added or name not in by_name:
            return
        added.add(name)
        for dependency in by_name[name].dependency:
            add(dependency)
        pool.Add(by_name[name])

    for file in files:
        add(file.name)
    try:
        return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))
    except KeyError as exc:
        raise ValueError(f"the descriptors do not define {schema_name}") from exc


def decoded(message: Any) -> dict[str, Any]:
    """A foxglove-sdk typed message (e.g. a SceneUpdate of :mod:`ergsim.log.scene`) or a protobuf
    message as the dict :func:`read_log` gives for it (its JSON form, without ``t``)."""
    if hasattr(message, "DESCRIPTOR"):
        return as_dict(message)
    schema = type(message).get_schema()
    return as_dict(_class_of(schema.name, bytes(schema.data)).FromString(message.encode()))


_CLASSES: dict[tuple[str, bytes], type] = {}


def _class_of(name: str, data: bytes) -> type:
    key = (name, data)
    if key not in _CLASSES:
        _CLASSES[key] = message_class(name, data)
    return _CLASSES[key]


def _event(message: dict[str, Any], t: float) -> dict[str, Any]:
    """A foxglove.Log of /events as ergsim's event: ``t``, ``kind`` (the Log's name) and ``data``
    (the JSON object on the text's second line; {} without one); ``message`` is the first line."""
    text, _, details = message.get("message", "").partition("\n")
    try:
        data = json.loads(details) if details else {}
    except ValueError:
        text, data = message.get("message", ""), {}
    return {**message, "message": text, "t": t, "kind": message.get("name", ""), "data": data}


def _describe(exc: BaseException) -> str:
    if isinstance(exc, (EndOfFile, struct.error)):
        return "the file ends inside a record"
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def read_log(path: Path | str) -> RunLogContents:
    """Read a run log (finalised, or cut short, e.g. a ``.partial`` left by a killed run).

    Raises:
        LogError: the file cannot be read, is empty, is not an MCAP file, holds no readable
            record, a channel's schema cannot be loaded, or a complete chunk holds a message
            that does not decode.
    """
    path = Path(path)
    try:
        data = files.read_bytes(path, "log")
    except files.FileRefused as exc:
        raise LogError(f"{path}: cannot read the log: {exc.reason}") from exc
    if not data:
        raise LogError(f"{path}: empty file")
    if not data.startswith(MCAP_MAGIC):
        if MCAP_MAGIC.startswith(data):
            raise LogError(f"{path}: truncated inside the MCAP magic ({len(data)} bytes)")
        raise LogError(f"{path}: not an MCAP file (bad magic)")

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    raw: list[Message] = []
    metadata: dict[str, dict[str, str]] = {}
    attachments: dict[str, bytes] = {}
    statistics: Statistics | None = None
    header = footer = False
    content_records = 0
    damage: str | None = None

    def take(record: object) -> None:
        nonlocal header, footer, statistics, content_records
        if isinstance(record, Header):
            header = True
            return
        content_records += 1
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            raw.append(record)
        elif isinstance(record, Metadata):
            metadata[record.name] = dict(record.metadata)
        elif isinstance(record, Attachment):
            attachments[record.name] = bytes(record.data)
        elif isinstance(record, Statistics):
            statistics = record
        elif isinstance(record, Footer):
            footer = True

    buffer = io.BytesIO(data)
    records = StreamReader(buffer, emit_chunks=True, record_size_limit=len(data)).records
    offset = len(MCAP_MAGIC)
    while True:
        try:
            record = next(records)
            # Unpack a whole chunk first: a damaged chunk contributes nothing.
            inner = breakup_chunk(record, validate_crc=True) if isinstance(record, Chunk) else [record]
        except StopIteration:
            break
        except _DAMAGE as exc:
            if footer:
                damage = "the closing MCAP magic after the footer is missing or damaged"
            elif offset == len(data):
                damage = f"the file ends after {offset} bytes, at a record boundary, without a footer"
            else:
                damage = f"reading stopped after {offset} of {len(data)} bytes: {_describe(exc)}"
            break
        offset = buffer.tell()  # bytes consumed, for the damage report
        for item in inner:
            take(item)
        if not header:
            damage = "the first record is not an MCAP header"
            break

    if not header or content_records == 0:
        reason = damage or "no records after the header"
        raise LogError(f"{path}: no readable records ({reason})")

    by_topic: dict[str, list[tuple[int, dict]]] = {}
    topic_schemas: dict[str, dict] = {}
    schema_names: dict[str, str] = {}
    encodings: dict[str, str] = {}
    channel_metadata: dict[str, dict[str, str]] = {}
    descriptors: dict[str, Descriptor] = {}
    decoders: dict[int, Callable[[bytes, int], dict]] = {}
    for channel in channels.values():
        if channel.message_encoding not in ("json", "protobuf"):
            continue
        topic = channel.topic
        by_topic.setdefault(topic, [])
        encodings[topic] = channel.message_encoding
        channel_metadata[topic] = dict(channel.metadata)
        schema = schemas.get(channel.schema_id)
        if schema is not None:
            schema_names[topic] = schema.name
        if channel.message_encoding == "json":
            if schema is not None and schema.encoding == "jsonschema":
                try:
                    topic_schemas[topic] = json.loads(schema.data)
                except ValueError as exc:
                    raise LogError(f"{path}: the schema {schema.name!r} of {topic} is not valid JSON: {exc}") from exc
            decoders[channel.id] = _json_decoder(path, topic)
        else:
            if schema is None or schema.encoding != "protobuf":
                raise LogError(f"{path}: the protobuf channel {topic} has no protobuf schema")
            try:
                cls = _class_of(schema.name, bytes(schema.data))
            except Exception as exc:  # protobuf raises TypeError/ValueError subclasses for bad descriptors
                raise LogError(f"{path}: the schema {schema.name!r} of {topic} cannot be loaded: {exc}") from exc
            descriptors[topic] = cls.DESCRIPTOR
            decoders[channel.id] = _protobuf_decoder(path, topic, cls, channel_metadata[topic])
    for message in raw:
        decoder = decoders.get(message.channel_id)
        if decoder is not None:
            topic = channels[message.channel_id].topic
            by_topic[topic].append((message.log_time, decoder(message.data, message.log_time)))
    for topic, text in metadata.get(CHANNELS_RECORD, {}).items():  # channels that got no message
        if topic in by_topic:
            continue
        try:
            declared = json.loads(text)
            schema_names[topic] = str(declared["schema"])
            channel_metadata[topic] = {str(k): str(v) for k, v in declared.get("metadata", {}).items()}
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise LogError(f"{path}: the {CHANNELS_RECORD!r} metadata of {topic} is not ergsim's: {exc}") from exc
        by_topic[topic] = []
        encodings[topic] = "protobuf"
        if schema_names[topic].startswith("ergsim."):
            descriptors[topic] = own.message_class(schema_names[topic]).DESCRIPTOR
    messages: dict[str, list[dict]] = {}
    for topic, timed in by_topic.items():
        timed.sort(key=lambda item: item[0])  # stable: equal times keep their written order
        messages[topic] = [m for _, m in timed]

    if footer and damage is None and statistics is not None:
        counts: dict[str, int] = {}
        for channel_id, n in statistics.channel_message_counts.items():
            if channel_id in channels:
                topic = channels[channel_id].topic
                counts[topic] = counts.get(topic, 0) + n
        for topic, n in counts.items():
            if topic in messages and len(messages[topic]) != n:
                raise LogError(f"{path}: {topic} holds {len(messages[topic])} messages but its summary counts {n}")

    run = metadata.get("run")
    complete = footer and damage is None and run is not None
    if not complete and damage is None:
        damage = "no footer (the file was cut short)" if not footer else "no `run` metadata record"
    return RunLogContents(
        path=path,
        metadata=metadata,
        attachments=attachments,
        schemas=topic_schemas,
        messages=messages,
        complete=complete,
        status=None if run is None else run.get("status"),
        schema_names=schema_names,
        damage=None if complete else damage,
        encodings=encodings,
        channel_metadata=channel_metadata,
        descriptors=descriptors,
    )


def _json_decoder(path: Path, topic: str) -> Callable[[bytes, int], dict]:
    def decode(data: bytes, log_time: int) -> dict:
        try:
            return json.loads(data)
        except ValueError as exc:
            raise LogError(f"{path}: a message on {topic} at log time {log_time} ns is not valid JSON: {exc}") from exc

    return decode


def _protobuf_decoder(path: Path, topic: str, cls: type, metadata: dict[str, str]) -> Callable[[bytes, int], dict]:
    """Decodes one channel's messages. A protobuf map has no order: the entries of a map whose
    names the channel declares come in the declared order (then any others), as written."""
    parse = cls.FromString
    fields = cls.DESCRIPTOR.fields_by_name
    has_t = "t" in fields
    is_log = cls.DESCRIPTOR.full_name == "foxglove.Log"
    orders = {}
    for name, item in fields.items():
        declared = _names(metadata, name) if item.message_type is not None else None
        if declared and item.message_type.GetOptions().map_entry:
            orders[name] = {key: i for i, key in enumerate(declared)}

    def decode(data: bytes, log_time: int) -> dict:
        try:
            message = as_dict(parse(data))
        except Exception as exc:  # protobuf's DecodeError
            raise LogError(f"{path}: a message on {topic} at log time {log_time} ns does not decode: {exc}") from exc
        for name, order in orders.items():
            entries = message[name]
            if len(entries) > 1:
                last = len(order)
                message[name] = dict(sorted(entries.items(), key=lambda item: order.get(item[0], last)))
        if is_log:
            return _event(message, log_time / 1e9)
        if not has_t:
            message["t"] = log_time / 1e9
        return message

    return decode
