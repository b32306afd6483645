"""ergsim's own log messages (ergsim.JointState, ergsim.ErgState, ergsim.Clearance), compiled at import.

``ergsim/log/proto/ergsim.proto`` is their only definition. When this module is first imported,
the protobuf compiler bundled with ``grpcio-tools`` (run in-process, no subprocess) compiles it
into a FileDescriptorSet (:data:`DESCRIPTOR_SET`); protobuf's message factory builds the message
classes from it, and :class:`~ergsim.log.RunLog` embeds its bytes as the Schema record of each
of these channels. No generated code is kept in the repository, so the classes, the schema in
the logs and the published ``.proto`` cannot drift apart. (Compiling takes about 10 ms.)

:class:`PackedDoubles` writes the 1 kHz :class:`JointState` without building a protobuf object:
its wire bytes are a fixed layout of tags and little-endian doubles, packed by one
:class:`struct.Struct` that is derived from the message's descriptor; the tests check its bytes
against protobuf's own serialisation.
"""

from __future__ import annotations

import struct
import tempfile
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.descriptor import Descriptor, FieldDescriptor

from ergsim.errors import ErgsimError

#: The folder of the published schema files.
PROTO_DIR = Path(__file__).with_name("proto")
#: ergsim's schema file, relative to :data:`PROTO_DIR` (its name inside the descriptors).
PROTO_FILE = "ergsim.proto"


class SchemaError(ErgsimError):
    """ergsim's .proto file cannot be compiled (a broken installation)."""


def compile_proto(folder: Path = PROTO_DIR, name: str = PROTO_FILE) -> bytes:
    """The serialized FileDescriptorSet of ``folder/name``, compiled by grpcio-tools' protoc."""
    # deferred: protoc (grpcio-tools) loads only when the .proto must be compiled
    from grpc_tools import protoc

    with tempfile.TemporaryDirectory(prefix="ergsim-proto-") as scratch:
        out = Path(scratch) / "set.binpb"
        include = resources.files("grpc_tools") / "_proto"
        code = protoc.main(["protoc", f"-I{folder}", f"-I{include}", f"--descriptor_set_out={out}", name])
        if code != 0 or not out.is_file():
            raise SchemaError(f"{folder / name}: protoc failed (exit code {code}); its message is above")
        return out.read_bytes()


#: The compiled schema file, as embedded in the logs' Schema records.
DESCRIPTOR_SET: bytes = compile_proto()

_FILES = descriptor_pb2.FileDescriptorSet.FromString(DESCRIPTOR_SET)
_POOL = descriptor_pool.DescriptorPool()
for _file in _FILES.file:
    _POOL.Add(_file)


def message_class(full_name: str) -> type:
    """The protobuf class of ``full_name`` (e.g. ``ergsim.JointState``) from ergsim.proto."""
    return message_factory.GetMessageClass(_POOL.FindMessageTypeByName(full_name))


JointState = message_class("ergsim.JointState")
ErgState = message_class("ergsim.ErgState")
ObstacleClearance = message_class("ergsim.ObstacleClearance")
Clearance = message_class("ergsim.Clearance")


_FIXED64, _LENGTH_DELIMITED = 1, 2  # protobuf wire types


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


class PackedDoubles:
    """The wire layout of a message of double and repeated double fields, each repeated field of a
    fixed length, as protobuf serialises it: fields in number order, a scalar as its tag and 8
    bytes, a repeated field packed (tag, byte length, the doubles), an empty one left out.

    ``struct.pack(heads[0], *values of the first field, heads[1], ...)`` gives the message's
    bytes: one call, no protobuf object (what the 1 kHz joint state needs).

    Args:
        descriptor: the message type (its fields must all be doubles).
        lengths: per repeated field name, its number of entries (0 or missing: left out).

    Attributes:
        fields: the names of the fields written, in order.
        heads: each written field's tag (and byte length) bytes.
        struct: packs heads and values, in order.
        counts: each written field's number of doubles.
    """

    def __init__(self, descriptor: Descriptor, lengths: dict[str, int]) -> None:
        fmt = ["<"]
        fields, heads, counts = [], [], []
        for field in sorted(descriptor.fields, key=lambda f: f.number):
            if field.type != FieldDescriptor.TYPE_DOUBLE:
                raise TypeError(f"{descriptor.full_name}.{field.name} is not a double field")
            if field.is_repeated:
                n = lengths.get(field.name, 0)
                if n == 0:
                    continue
                head = _varint(field.number << 3 | _LENGTH_DELIMITED) + _varint(8 * n)
            else:
                n = 1
                head = _varint(field.number << 3 | _FIXED64)
            fmt.append(f"{len(head)}s{n}d")
            fields.append(field.name)
            heads.append(head)
            counts.append(n)
        self.fields = tuple(fields)
        self.heads = tuple(heads)
        self.struct = struct.Struct("".join(fmt))
        self.counts = tuple(counts)


class PackedBlock:
    """Blocks of messages of one :class:`PackedDoubles` layout whose first field is a double (the
    time) and whose other fields hold n doubles each (the joint vectors), encoded in one go: the
    messages' bytes back to back in a preallocated buffer whose heads are written once, the
    values put in place through two strided views (the times, and the vectors as messages ×
    fields × n). What the queued 1 kHz joint states are written through.

    The compiled ``ergsim._native.PackedBlock`` (what a run's log queues its joint states in) is
    built from the same layout (:attr:`message`, :attr:`time_offset`, :attr:`vector_offsets`)
    and gives the same bytes (tests/log/test_native_block.py).

    Args:
        layout: the layout (TypeError unless it is of that shape).
        capacity: the most messages in a block.

    Attributes:
        size: one message's size, bytes.
        message: one message's bytes, its heads in place and every value 0.
        time_offset: where the time's 8 bytes start in a message.
        vector_offsets: where each vector's first double starts in a message.
    """

    def __init__(self, layout: PackedDoubles, capacity: int) -> None:
        counts, heads = layout.counts, layout.heads
        n = counts[1] if len(counts) > 1 else 0
        if counts[0] != 1 or n < 1 or set(counts[1:]) != {n} or len({len(h) for h in heads[1:]}) != 1:
            raise TypeError(f"{layout.fields}: not a time and vectors of one length")
        self.layout = layout
        self.size = size = layout.struct.size
        self.message = layout.struct.pack(
            *(v for head, count in zip(heads, counts, strict=True) for v in (head, *[0.0] * count))
        )
        self.time_offset = len(heads[0])
        stride = 8 * n + len(heads[1])
        first = self.time_offset + 8 + len(heads[1])
        self.vector_offsets = [first + j * stride for j in range(len(counts) - 1)]
        self._buffer = np.tile(np.frombuffer(self.message, np.uint8), capacity)
        self._times = np.ndarray((capacity,), "<f8", self._buffer, self.time_offset, (size,))
        shape = (capacity, len(counts) - 1, n)
        self._vectors = np.ndarray(shape, "<f8", self._buffer, first, (size, stride, 8))

    def encode(self, times: Sequence[float], vectors: np.ndarray) -> bytes:
        """The bytes of m messages (m <= capacity), each :attr:`size` long: ``times`` (s) and
        ``vectors`` (m × fields × n, in the layout's field order)."""
        m = len(times)
        self._times[:m] = times
        self._vectors[:m] = vectors
        return self._buffer[: m * self.size].tobytes()
