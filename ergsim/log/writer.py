"""The run log writer: an MCAP file of protobuf channels, written by foxglove-sdk (zstd chunks).

foxglove-sdk's MCAP writer (Rust) writes the file; every channel lives in the log's own
foxglove-sdk context (:attr:`RunLog.context`), so a live view (:mod:`ergsim.log.live`) that
serves that context on Foxglove's WebSocket server gets every message the file gets.
ergsim's own channels carry the messages of ``ergsim/log/proto/ergsim.proto``
(:mod:`ergsim.log.messages`), the Foxglove ones foxglove-sdk's typed messages
(:mod:`ergsim.log.scene`, foxglove.Log for ``/events``); :mod:`ergsim.log.schemas` lists them.

No message holds a non-finite number where Foxglove or a reader would read a number: a number of
``/erg/state`` or ``/constraints/clearance`` that is not finite, or was not computed, is left out
(an absent ``optional`` field, a missing map entry); a joint vector with a non-finite entry is
refused (ParameterError), as are names the run did not declare to :class:`RunLog`.

The file is written to ``<path>.partial`` and renamed to ``<path>`` only by :meth:`RunLog.close`,
so a run that is killed leaves nothing that looks complete; what it leaves is still readable up
to its last complete chunk (:func:`ergsim.log.reader.read_log`).
"""

from __future__ import annotations

import itertools
import json
import math
import os
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import foxglove
import numpy as np
from foxglove import channel as module
from foxglove.channels import FrameTransformsChannel, LogChannel, SceneUpdateChannel
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from foxglove.messages import FrameTransforms, Log, LogLevel, SceneUpdate, Timestamp

from ergsim import files
from ergsim._compiled import native_module as compiled_module  # tests swap it for the Python path
from ergsim.errors import ParameterError
from ergsim.log import messages
from ergsim.log.reader import LogError
from ergsim.log.schemas import (
    BODY_SCENE_TOPIC,
    CHANNELS_RECORD,
    CLEARANCE_TOPIC,
    COMPUTE_PARTS,
    ERG_STATE_TOPIC,
    EVENTS_TOPIC,
    JOINT_STATE_TOPIC,
    LATCHED_TOPICS,
    LIMIT_NAMES,
    LOG_LEVELS,
    MAX_TIME,
    OWN_TOPICS,
    ROBOT_SCENE_TOPIC,
    SCENE_TOPIC,
    SCENE_TOPICS,
    SCHEMA_NAMES,
    TF_TOPIC,
    channel_metadata,
    names_of,
    sec_nsec,
    time_stamp,
)
from ergsim.sim.status import STATUSES

#: Uncompressed size at which a chunk is compressed and written, bytes. A hard kill loses at
#: most this much (about half a second of a 1 kHz run).
CHUNK_SIZE = 256 * 1024
#: zstd's level for the chunks: its fastest, 1 (the default, 3, took about 2.5 µs more per 1 kHz
#: tick of a run to compress Exp. 6's chunks; the 30 s log is 2 % larger: 9.05 against 8.85 MB).
COMPRESSION_LEVEL = 1
#: Joint states :meth:`RunLog.queue_joint_state` keeps at most before it writes them (a run's
#: ERG-rate channels write them every ERG period, long before).
JOINT_QUEUE = 1000

PARTIAL_SUFFIX = ".partial"
#: Name and media type of the attachment holding the robot's URDF as the run used it.
ROBOT_DESCRIPTION = ("robot_description.urdf", "application/xml")

_ENCODE = json.JSONEncoder(separators=(",", ":"), allow_nan=False, ensure_ascii=False).encode
_CLEARANCE_KEYS = frozenset(("clearance", "mesh_clearance", "perceived_clearance", "delta"))
_RESERVED_SCENARIO_KEYS = frozenset(("name", "yaml"))
_LEVELS = {1: LogLevel.Debug, 2: LogLevel.Info, 3: LogLevel.Warning, 4: LogLevel.Error}
_NDARRAY = np.ndarray
_MAX_NS = round(MAX_TIME * 1e9)


def partial_path(path: Path | str) -> Path:
    """Where the log for final path ``path`` is written until it is closed: ``<path>.partial``."""
    path = Path(path)
    return path.with_name(path.name + PARTIAL_SUFFIX)


def jsonable(value: Any, name: str = "value") -> Any:
    """``value`` as plain JSON data: numpy scalars and arrays to Python, tuples to lists,
    non-finite floats to None, dict keys to str. Raises ParameterError for anything else.
    (For the free-form event ``data`` and the summary; the typed channels hold no null.)"""
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, (int, np.integer)) and not isinstance(value, np.bool_):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist(), name)
    if isinstance(value, Mapping):
        return {str(k): jsonable(v, name) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v, name) for v in value]
    raise ParameterError(name, f"cannot be written as JSON: {type(value).__name__} {value!r}")


def _floats(value: Any, name: str) -> list[float]:
    """A 1-D array or sequence of numbers as a list of Python floats (finiteness is checked apart)."""
    if type(value) is _NDARRAY and value.ndim == 1 and value.dtype == np.float64:
        return value.tolist()
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, f"expected a 1-D list of numbers: {exc}") from None
    if array.ndim != 1:
        raise ParameterError(name, f"expected a 1-D list of numbers, got shape {array.shape}")
    return array.tolist()


def _refuse_nonfinite(vectors: Sequence[tuple[str, list[float]]]) -> None:
    """Raise ParameterError for the first vector with a non-finite entry (the caller saw a
    non-finite sum: an entry is NaN or ±inf, or finite entries overflowed, which passes)."""
    for name, values in vectors:
        for i, v in enumerate(values):
            if not math.isfinite(v):
                raise ParameterError(
                    name, f"entry {i} is {v!r}; the joint vectors must be finite (a bug upstream, not logged)"
                )


def _finite_map(values: Mapping[str, Any], allowed: frozenset[str] | None, name: str) -> dict[str, float]:
    """``values`` as name → float, leaving out the entries that are None or not finite.
    With ``allowed``, a name outside it is refused (ParameterError naming it)."""
    if allowed is not None:
        unknown = values.keys() - allowed
        if unknown:
            raise ParameterError(name, _unknown(unknown, allowed))
    out = {}
    for key, value in values.items():
        if value is not None:
            value = float(value)
            if math.isfinite(value):
                out[str(key)] = value
    return out


def _unknown(unknown: Any, allowed: frozenset[str]) -> str:
    return (
        f"names not declared to RunLog: {', '.join(sorted(map(str, unknown)))}"
        f" (declared: {', '.join(sorted(allowed)) or 'none'})"
    )


def _finite_or_none(value: Any) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def event_text(message: str, data: Mapping | None) -> str:
    """The text of an ``/events`` foxglove.Log: the message on one line (line breaks become
    spaces) and, when ``data`` is not empty, its JSON on a second line."""
    text = " ".join(str(message).splitlines())
    details = jsonable(dict(data), "data") if data else {}
    return f"{text}\n{_ENCODE(details)}" if details else text


class _Closed:
    """Stands in for a channel's log once the log is closed."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __call__(self, *args: object, **kwargs: object) -> None:
        raise LogError(f"{self.path}: the run log is closed, no more messages can be written")


class RunLog:
    """An ergsim run log: an MCAP file of protobuf channels (zstd chunks), written by foxglove-sdk.

    Channels (:mod:`ergsim.log.schemas`, docs/log.md): ``/robot/joint_state``
    (ergsim.JointState), ``/erg/state`` (ergsim.ErgState), ``/constraints/clearance``
    (ergsim.Clearance), ``/events`` (foxglove.Log), ``/tf`` (foxglove.FrameTransforms) and the
    scene's ``/scene``, ``/scene/robot`` and ``/scene/body`` (foxglove.SceneUpdate). The MCAP log
    and publish times are round(t · 1e9) ns of the simulation time t; ergsim's messages carry t
    (s) too.

    Numbers: ``/erg/state``'s Δ and step fraction and the entries of ``delta_terms`` and
    ``compute_ms``, and ``/constraints/clearance``'s clearances and limit margins, are left out
    when None or not finite. The joint vectors (q, dq, τ, q_r, q_v, ρ) must be finite: a
    non-finite entry raises ParameterError and nothing is written (it means a bug upstream). The
    3-D messages are checked by their builders (:mod:`ergsim.log.scene`). The ``data`` of an
    event is JSON (non-finite floats become null) on the second line of its text.

    The names of the maps are declared here and listed in the channels' metadata: writing a
    name that was not declared raises ParameterError. A list left empty leaves its map open
    (any name), e.g. ``constraint_names`` of a run without the ERG.

    While the run goes, the file is ``<path>.partial``; :meth:`close` finalises it and renames
    it to ``path`` (replacing an existing file). Used as a context manager, a run that raises
    is closed with status ``failed`` (``interrupted`` for KeyboardInterrupt) and the exception
    propagates; one that ends normally without calling :meth:`close` is closed ``completed``.

    Args:
        path: the final path of the log, e.g. ``outputs/exp1/exp1.mcap``. Its folder is created.
        scenario_name: the scenario's name.
        resolved_yaml: the resolved scenario as YAML text.
        source_path: the original scenario file, stored as an attachment; None for none.
        versions: package versions to record, e.g. {"ergsim": "0.1.0", "pybullet": "3.2.6"}.
        constraint_names: the DSM constraints, the keys of ``/erg/state`` ``delta_terms``.
        obstacle_names: the obstacles, the keys of ``/constraints/clearance`` ``obstacles``.
        perceived_names: those of ``obstacle_names`` whose entry also has ``perceived_clearance``
            (the moving obstacles the ERG sees through perception).
        limit_names: the keys of ``/constraints/clearance`` ``limits``.
        compute_parts: the keys of ``/erg/state`` ``compute_ms``.
        plant: the metadata record ``plant``: how the simulated robot differed from the model
            (:func:`ergsim.build.plant_record`); None (no record) when it is the model.
        robot_description: the URDF the run used, stored as the attachment
            :data:`ROBOT_DESCRIPTION` (``ergsim export --ros2`` publishes it); None for none.
        live: a foxglove-sdk context that a live view serves (:mod:`ergsim.log.live`): every
            message goes to its copy of the channel too. A separate context, so that the scene
            written once can be sent again to a client that subscribes late (:meth:`send_again`)
            without writing it into the file twice.
        compiled: write a run's messages through ``ergsim._native`` where it is built (the
            joint states' block, the ERG-rate encoders: the same messages); False: the Python
            path alone (``ergsim bench --log`` times both).
    """

    def __init__(
        self,
        path: Path | str,
        scenario_name: str,
        resolved_yaml: str,
        source_path: Path | str | None,
        versions: Mapping[str, str],
        *,
        constraint_names: Sequence[str] = (),
        obstacle_names: Sequence[str] = (),
        perceived_names: Sequence[str] = (),
        limit_names: Sequence[str] = LIMIT_NAMES,
        compute_parts: Sequence[str] = COMPUTE_PARTS,
        plant: Mapping[str, str] | None = None,
        robot_description: str | None = None,
        live: foxglove.Context | None = None,
        compiled: bool = True,
    ) -> None:
        self.path = Path(path)
        constraint_names = names_of("constraint_names", constraint_names)
        obstacle_names = names_of("obstacle_names", obstacle_names)
        perceived_names = names_of("perceived_names", perceived_names)
        limit_names = names_of("limit_names", limit_names)
        compute_parts = names_of("compute_parts", compute_parts)
        #: topic → the channel's metadata (the declared names of its maps).
        self.channel_metadata = channel_metadata(
            constraint_names, obstacle_names, perceived_names, limit_names, compute_parts
        )
        # The declared names of each map; None for an open one (no names given).
        self._terms = frozenset(constraint_names) or None
        self._parts = frozenset(compute_parts) or None
        self._limits = frozenset(limit_names) or None
        self._obstacles = frozenset(obstacle_names) or None
        self._perceived = frozenset(perceived_names) if obstacle_names else None
        self.partial_path = partial_path(self.path)
        reserved = sorted(_RESERVED_SCENARIO_KEYS.intersection(versions))
        if reserved:
            raise ParameterError("versions", f"keys {', '.join(reserved)} are reserved for the scenario record")
        scenario = {"name": str(scenario_name), "yaml": str(resolved_yaml)}
        scenario.update({str(k): str(v) for k, v in versions.items()})
        source: tuple[str, bytes] | None = None
        if source_path is not None:
            source_path = Path(source_path)
            try:
                source = (source_path.name, files.read_bytes(source_path, "scenario"))
            except files.FileRefused as exc:
                raise LogError(f"{source_path}: cannot read the scenario file to attach: {exc.reason}") from exc

        self.path.parent.mkdir(parents=True, exist_ok=True)
        #: The foxglove-sdk context of the log's channels (a live view serves it too).
        self.context = foxglove.Context()
        options = MCAPWriteOptions(
            compression=MCAPCompression.Zstd,
            compression_level=COMPRESSION_LEVEL,
            chunk_size=CHUNK_SIZE,
            compression_threads=0,
            profile="",
        )
        try:
            self._mcap = foxglove.open_mcap(
                self.partial_path, allow_overwrite=True, context=self.context, writer_options=options
            )
        except Exception as exc:  # the SDK raises its own error types for I/O failures
            raise LogError(f"{self.partial_path}: cannot write the log: {exc}") from exc
        self._closed = False
        try:
            self._mcap.write_metadata("scenario", scenario)
            self._mcap.write_metadata(
                CHANNELS_RECORD,
                {
                    topic: _ENCODE({"schema": name, "metadata": self.channel_metadata[topic]})
                    for topic, name in SCHEMA_NAMES.items()
                },
            )
            if plant is not None:
                self._mcap.write_metadata("plant", {str(k): str(v) for k, v in plant.items()})
            if source is not None:
                self._mcap.attach(
                    log_time=0, create_time=0, name=source[0], media_type="application/yaml", data=source[1]
                )
            if robot_description is not None:
                name, media_type = ROBOT_DESCRIPTION
                self._mcap.attach(
                    log_time=0, create_time=0, name=name, media_type=media_type, data=robot_description.encode()
                )
            meta = self.channel_metadata
            #: The contexts the channels live in: the file's, and a live view's when given.
            self._contexts = [self.context] if live is None else [self.context, live]
            own = {
                topic: [
                    foxglove.Channel(
                        topic,
                        schema=foxglove.Schema(
                            name=SCHEMA_NAMES[topic], encoding="protobuf", data=messages.DESCRIPTOR_SET
                        ),
                        message_encoding="protobuf",
                        context=context,
                        metadata=meta[topic],
                    )
                    for context in self._contexts
                ]
                for topic in OWN_TOPICS
            }
            self._own = [channel for channels in own.values() for channel in channels]
            typed = {EVENTS_TOPIC: LogChannel, TF_TOPIC: FrameTransformsChannel}
            typed |= dict.fromkeys(SCENE_TOPICS, SceneUpdateChannel)
            copies = {
                topic: [kind(topic, context=context, metadata=meta[topic]) for context in self._contexts]
                for topic, kind in typed.items()
            }
            self._typed = [channel for channels in copies.values() for channel in channels]
        except BaseException:
            self._mcap.close()
            self.partial_path.unlink(missing_ok=True)
            raise
        # The hot channels' raw log(bytes, log_time) (foxglove.Channel.log adds type checks).
        self._joint_log = _tee([c.base.log for c in own[JOINT_STATE_TOPIC]])
        self._erg_log = _tee([c.base.log for c in own[ERG_STATE_TOPIC]])
        self._clearance_log = _tee([c.base.log for c in own[CLEARANCE_TOPIC]])
        self._events = _Typed(copies[EVENTS_TOPIC])
        self._tf = _Typed(copies[TF_TOPIC])
        self._scenes = {topic: _Typed(copies[topic]) for topic in SCENE_TOPICS}
        #: The live view's copies of the scene topics written once (to send them again to a client
        #: that subscribes later), and what was written on them: topic → (log time ns, message).
        self._live_scenes = {topic: copies[topic][1] for topic in LATCHED_TOPICS} if live is not None else {}
        self.latched: dict[str, tuple[int, SceneUpdate]] = {}
        #: (number of joints, measured separately) → the joint state's wire layout.
        self._layouts: dict[tuple[int, bool], messages.PackedDoubles] = {}
        # The fast path's joint count and layout (set by the first joint state).
        self._joints = -1
        self._joint_heads: tuple[bytes, ...] = ()
        self._joint_pack = None
        #: Joint states queued (:meth:`queue_joint_state`) through the checked path: (t s, log
        #: time ns, the vectors).
        self._queue: list[tuple[float, int, tuple]] = []
        #: The compiled block the 1 kHz path queues in (``ergsim._native.PackedBlock``, for the
        #: last layout the checked path wrote; None before it or without the compiled module) and
        #: whether that layout has the measured vectors. At most one of it and the queue holds
        #: entries (each is written before the other takes one), so the calls' order is kept.
        self._native: Any | None = None
        self._native_measured = False
        # The compiled encoders of /erg/state and /constraints/clearance (protobuf's deterministic
        # bytes, tests/log/test_native_messages.py), for declared names only; None: protobuf's.
        self._compiled = compiled = compiled_module() if compiled else None
        self._erg_encoder = self._clearance_encoder = None
        if compiled is not None and self._terms is not None and self._parts is not None:
            self._erg_encoder = compiled.ErgStateEncoder(sorted(self._terms), sorted(self._parts))
        if compiled is not None and self._obstacles is not None and self._limits is not None:
            self._clearance_encoder = compiled.ClearanceEncoder(
                sorted(self._obstacles), sorted(self._perceived or ()), sorted(self._limits)
            )
        #: Per number of vectors (4, or 6 with the measured ones), the block encoder of the
        #: queued joint states (for the fast path's joint count).
        self._blocks: dict[int, messages.PackedBlock] = {}

    # -- hot path -------------------------------------------------------------------------------

    def _layout(self, n: int, measured: bool) -> messages.PackedDoubles:
        lengths = {"q": n, "dq": n, "tau_cmd": n, "tau_applied": n}
        if measured:
            lengths |= {"q_measured": n, "dq_measured": n}
        layout = self._layouts[n, measured] = messages.PackedDoubles(messages.JointState.DESCRIPTOR, lengths)
        return layout

    def joint_state(
        self,
        t: float,
        q: Sequence[float] | np.ndarray,
        dq: Sequence[float] | np.ndarray,
        tau_cmd: Sequence[float] | np.ndarray,
        tau_applied: Sequence[float] | np.ndarray,
        q_measured: Sequence[float] | np.ndarray | None = None,
        dq_measured: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        """Log ``/robot/joint_state`` at simulation time t (s): q (rad), dq (rad/s), commanded and
        applied torques (Nm) and, when the plant measures with error, the measured q and dq
        (None, or the very arrays q and dq: measured exactly, not written).

        The 1 kHz path: for four float arrays of the run's joint count it converts, checks the
        time and the entries' finiteness (through their sum) and packs the message in one call
        (:class:`~ergsim.log.messages.PackedDoubles`); anything else takes :meth:`_joint_state`,
        which checks each input and names what is wrong (ParameterError)."""
        if self.queued:
            self.write_queued()
        if (q_measured is None or q_measured is q) and (dq_measured is None or dq_measured is dq):
            try:
                a, b, c, d = q.tolist(), dq.tolist(), tau_cmd.tolist(), tau_applied.tolist()  # type: ignore[union-attr]
                ns = round(t * 1e9)
                n = self._joints
                if (
                    0 <= ns < _MAX_NS
                    and len(a) == n
                    and len(b) == n
                    and len(c) == n
                    and len(d) == n
                    and math.isfinite(sum(a) + sum(b) + sum(c) + sum(d))
                ):
                    h = self._joint_heads
                    data = self._joint_pack(h[0], t, h[1], *a, h[2], *b, h[3], *c, h[4], *d)
                    self._joint_log(data, ns)
                    return
            except (AttributeError, TypeError, ValueError, OverflowError, struct.error):
                pass
        self._joint_state(t, q, dq, tau_cmd, tau_applied, q_measured, dq_measured)

    def queue_joint_state(
        self,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        tau_cmd: np.ndarray,
        tau_applied: np.ndarray,
        q_measured: np.ndarray | None = None,
        dq_measured: np.ndarray | None = None,
    ) -> None:
        """:meth:`joint_state`, written later with the joint states queued before it: at the next
        write on another channel (so the file keeps the order of the calls), at :meth:`flush` and
        :meth:`close`, or once :data:`JOINT_QUEUE` are queued: the 1 kHz path of a run.

        Float64 arrays of the layout the log last wrote go into the compiled block
        (``ergsim._native.PackedBlock``: one call copies the time and the doubles into the block's
        messages, after checking the time, the lengths and that every value is finite). Anything
        else, and every call while the other queue holds entries, is kept (the arrays, not
        copies: they must not change until written, as a run's ticks' arrays do not,
        :class:`~ergsim.sim.loop.ControlTick`) and written as a block whose checks and encoding
        are vectorised (:class:`~ergsim.log.messages.PackedBlock`). The time is checked now; such
        a kept block with a vector that is not finite or not of the others' length is written
        message by message by :meth:`joint_state`, which raises ParameterError for the first bad
        one (those before it are written, those after it are not)."""
        native = self._native
        if native is not None and not self._queue:
            try:
                if (q_measured is None or q_measured is q) and (dq_measured is None or dq_measured is dq):
                    if not self._native_measured:
                        if native.push(t, q, dq, tau_cmd, tau_applied):
                            self._write_native()
                        return
                elif self._native_measured:
                    q_m = q if q_measured is None else q_measured
                    if native.push_measured(
                        t, q, dq, tau_cmd, tau_applied, q_m, dq if dq_measured is None else dq_measured
                    ):
                        self._write_native()
                    return
            except (TypeError, ValueError):
                pass  # kept for the checked path, which names what is wrong
        t = float(t)
        if not 0.0 <= t < MAX_TIME:
            time_stamp(t)  # raises, naming t
        if self._closed:
            self._joint_log(b"", 0)  # raises: the log is closed
        if (q_measured is None or q_measured is q) and (dq_measured is None or dq_measured is dq):
            vectors: tuple = (q, dq, tau_cmd, tau_applied)
        else:
            vectors = (q, dq, tau_cmd, tau_applied, q if q_measured is None else q_measured)
            vectors += (dq if dq_measured is None else dq_measured,)
        if native is not None and native.count:
            self._write_native()
        queue = self._queue
        queue.append((t, round(t * 1e9), vectors))
        if len(queue) >= JOINT_QUEUE:
            self.write_queued()

    @property
    def queued(self) -> int:
        """The joint states queued and not yet written."""
        return len(self._queue) + (self._native.count if self._native is not None else 0)

    def write_queued(self) -> None:
        """Write the queued joint states now, in order, a block per layout (4 or 6 vectors)."""
        if self._native is not None and self._native.count:
            self._write_native()
        queue, self._queue = self._queue, []
        for _, entries in itertools.groupby(queue, key=lambda entry: len(entry[2])):
            self._write_block(list(entries))

    def _write_queued_before(self, t: float) -> None:
        """Write the queue if it holds a time before ``t`` (s): the file keeps the calls' order."""
        if self._queue:
            if self._queue[0][0] < t:
                self.write_queued()
        elif self._native is not None and self._native.earliest < t:
            self._write_native()

    def _write_native(self) -> None:
        log = self._joint_log
        for data, ns in self._native.take():
            log(data, ns)

    def _write_block(self, entries: list[tuple[float, int, tuple]]) -> None:
        arrays = [vector for _, _, vectors in entries for vector in vectors]
        n = self._joints
        try:
            block = np.concatenate(arrays)
        except (TypeError, ValueError):
            block = None
        if (
            block is None
            or block.ndim != 1
            or block.dtype.kind not in "fiu"
            or set(map(len, arrays)) != {n}
            or not math.isfinite(float(block.sum()))
        ):  # the checked path names what is wrong
            for t, _, vectors in entries:
                self._joint_state(t, *vectors[:4], *(vectors[4:] or (None, None)))
            return
        m, count = len(entries), len(entries[0][2])
        packer = self._blocks.get(count)
        if packer is None or packer.layout.counts[1] != n:
            layout = self._layouts.get((n, count == 6)) or self._layout(n, count == 6)
            packer = self._blocks[count] = messages.PackedBlock(layout, JOINT_QUEUE)
        data = packer.encode([t for t, _, _ in entries], block.reshape(m, count, n))
        size, log = packer.size, self._joint_log
        for i, (_, ns, _) in enumerate(entries):
            log(data[i * size : (i + 1) * size], ns)

    def _joint_state(self, t, q, dq, tau_cmd, tau_applied, q_measured, dq_measured) -> None:
        """:meth:`joint_state` with every input checked (the first call, lists, measured vectors)."""
        t, ns = time_stamp(t)
        a, b = _floats(q, "q"), _floats(dq, "dq")
        c, d = _floats(tau_cmd, "tau_cmd"), _floats(tau_applied, "tau_applied")
        measured = (q_measured is not None and q_measured is not q) or (
            dq_measured is not None and dq_measured is not dq
        )
        names = ["q", "dq", "tau_cmd", "tau_applied"]
        vectors = [a, b, c, d]
        if measured:
            names += ["q_measured", "dq_measured"]
            vectors += [
                _floats(q if q_measured is None else q_measured, "q_measured"),
                _floats(dq if dq_measured is None else dq_measured, "dq_measured"),
            ]
        n = len(a)
        if n == 0 or any(len(v) != n for v in vectors):
            lengths = dict(zip(names, map(len, vectors), strict=True))
            raise ParameterError("joint_state", f"the joint vectors must have one length >= 1, got {lengths}")
        if not math.isfinite(sum(map(sum, vectors))):
            _refuse_nonfinite(list(zip(names, vectors, strict=True)))
        layout = self._layouts.get((n, measured)) or self._layout(n, measured)
        if not measured:  # the fast path's layout is the last seen joint count's
            self._joints, self._joint_heads, self._joint_pack = n, layout.heads, layout.struct.pack
        native = self._native
        if not self._closed and (native is None or native.joints != n or self._native_measured != measured):
            if native is not None and native.count:
                self._write_native()
            self._native, self._native_measured = native_block(self._compiled, layout), measured
        args: list = [layout.heads[0], t]
        for head, values in zip(layout.heads[1:], vectors, strict=True):
            args.append(head)
            args.extend(values)
        self._joint_log(layout.struct.pack(*args), ns)

    def erg_state(
        self,
        t: float,
        q_r: Sequence[float] | np.ndarray,
        q_v: Sequence[float] | np.ndarray,
        delta: float,
        delta_terms: Mapping[str, float],
        rho_att: Sequence[float] | np.ndarray,
        rho_rep: Sequence[float] | np.ndarray,
        compute_ms: Mapping[str, float],
        step_fraction: float,
        predictions: int,
    ) -> None:
        """Log ``/erg/state`` at simulation time t (s): q_r and q_v (rad), Δ and its terms κ_k·margin_k
        (dimensionless), ρ_att and ρ_rep, compute times (ms), the applied step fraction (0…1) and
        the number of predictions run.

        Δ, the step fraction and the entries of ``delta_terms`` and ``compute_ms`` that are not
        finite (a term is −inf when the prediction diverged) are left out of the message. The
        names of ``delta_terms`` and ``compute_ms`` must be among those declared to RunLog
        (``constraint_names``, ``compute_parts``), and the vectors finite (ParameterError).

        With declared names, float64 vectors and dicts of floats (a run's), the compiled encoder
        writes the message; anything else, and anything it refuses, takes protobuf's path below,
        which converts or names what is wrong."""
        t, ns = time_stamp(t)
        self._write_queued_before(t)
        if self._erg_encoder is not None:
            try:
                data = self._erg_encoder.encode(
                    t, q_r, q_v, delta, delta_terms, rho_att, rho_rep, compute_ms, step_fraction, predictions
                )
            except (TypeError, ValueError):
                pass
            else:
                self._erg_log(data, ns)
                return
        vectors = (
            ("q_r", _floats(q_r, "q_r")),
            ("q_v", _floats(q_v, "q_v")),
            ("rho_att", _floats(rho_att, "rho_att")),
            ("rho_rep", _floats(rho_rep, "rho_rep")),
        )
        if not math.isfinite(sum(sum(v) for _, v in vectors)):
            _refuse_nonfinite(vectors)
        count = int(predictions)
        if count < 0:
            raise ParameterError("predictions", f"must be >= 0, got {count}")
        message = messages.ErgState(
            t=t, q_r=vectors[0][1], q_v=vectors[1][1], rho_att=vectors[2][1], rho_rep=vectors[3][1], predictions=count
        )
        value = _finite_or_none(delta)
        if value is not None:
            message.delta = value
        value = _finite_or_none(step_fraction)
        if value is not None:
            message.step_fraction = value
        message.delta_terms.update(_finite_map(delta_terms, self._terms, "delta_terms"))
        message.compute_ms.update(_finite_map(compute_ms, self._parts, "compute_ms"))
        self._erg_log(message.SerializeToString(), ns)

    def clearance(
        self,
        t: float,
        obstacles: Mapping[str, Mapping[str, float | None]],
        limits: Mapping[str, float],
    ) -> None:
        """Log ``/constraints/clearance`` at simulation time t (s).

        Args:
            obstacles: per obstacle name, ``clearance`` and ``mesh_clearance`` (m), for
                perceived obstacles ``perceived_clearance`` (m), and the obstacle's δ (``delta``,
                m). A value that is None (not computed) or not finite, like a missing key, is left
                out of the entry.
            limits: per limit name, its margin in the limit's own units; one that is None or not
                finite is left out.

        Obstacle and limit names must be among those declared to RunLog (``obstacle_names``,
        ``limit_names``), and ``perceived_clearance`` is for the ``perceived_names`` only
        (ParameterError). As for :meth:`erg_state`, the compiled encoder writes a run's message
        (dicts of floats or None) and protobuf's path below anything else.
        """
        t, ns = time_stamp(t)
        self._write_queued_before(t)
        if self._clearance_encoder is not None:
            try:
                data = self._clearance_encoder.encode(t, obstacles, limits)
            except (TypeError, ValueError):
                pass
            else:
                self._clearance_log(data, ns)
                return
        known, perceived = self._obstacles, self._perceived
        if known is not None and obstacles.keys() - known:
            raise ParameterError("obstacles", _unknown(obstacles.keys() - known, known))
        message = messages.Clearance(t=t)
        for name, values in obstacles.items():
            if values.keys() - _CLEARANCE_KEYS:
                unknown = ", ".join(sorted(map(str, values.keys() - _CLEARANCE_KEYS)))
                raise ParameterError(
                    f"obstacles.{name}",
                    f"unknown keys {unknown} (expected clearance, mesh_clearance, perceived_clearance, delta)",
                )
            if "perceived_clearance" in values and perceived is not None and name not in perceived:
                raise ParameterError(
                    f"obstacles.{name}",
                    "perceived_clearance is for the perceived obstacles only"
                    f" (declared: {', '.join(sorted(perceived)) or 'none'})",
                )
            entry = message.obstacles[str(name)]
            for key, value in values.items():
                value = _finite_or_none(value)
                if value is not None:
                    setattr(entry, key, value)
        message.limits.update(_finite_map(limits, self._limits, "limits"))
        self._clearance_log(message.SerializeToString(), ns)

    def event(self, t: float, kind: str, message: str, level: str = "info", data: Mapping | None = None) -> None:
        """Log an ``/events`` message (foxglove.Log) at simulation time t (s).

        Args:
            kind: what happened, e.g. ``reflex``, ``reference_change``, ``delta_zero``: the Log's
                ``name``.
            message: the human-readable text (one line).
            level: ``debug``, ``info``, ``warning`` or ``error``.
            data: details as JSON-ready data (numpy values are converted, non-finite floats
                become null), written as a JSON object on the text's second line.
        """
        if level not in LOG_LEVELS:
            raise ParameterError("level", f"must be one of {', '.join(LOG_LEVELS)}, got {level!r}")
        t, ns = time_stamp(t)
        self._write_queued_before(t)
        self._events.log(
            Log(
                timestamp=Timestamp(*sec_nsec(ns)),
                level=_LEVELS[LOG_LEVELS[level]],
                message=event_text(message, data),
                name=str(kind),
                file="",
                line=0,
            ),
            log_time=ns,
        )

    def scene(self, t: float, message: SceneUpdate, topic: str = SCENE_TOPIC) -> None:
        """Log a foxglove.SceneUpdate (from :mod:`ergsim.log.scene`) on ``topic`` (``/scene``,
        ``/scene/robot`` or ``/scene/body``) at simulation time t (s)."""
        t, ns = time_stamp(t)
        self._write_queued_before(t)
        if topic not in self._scenes:
            raise ParameterError("topic", f"must be one of {', '.join(SCENE_TOPICS)}, got {topic!r}")
        if not isinstance(message, SceneUpdate):
            raise ParameterError("scene", f"expected a foxglove SceneUpdate, got {type(message).__name__}")
        self._scenes[topic].log(message, log_time=ns)
        if topic in LATCHED_TOPICS:
            self.latched[topic] = (ns, message)

    def send_again(self, topic: str) -> None:
        """Send the last message of a scene topic written once (``/scene/robot``, ``/scene/body``)
        again, to the live view only (a client that subscribed after it was written); nothing
        without a live view or before the message was written."""
        if topic in self._live_scenes and topic in self.latched:
            ns, message = self.latched[topic]
            self._live_scenes[topic].log(message, log_time=ns)

    def robot(self, t: float, message: SceneUpdate) -> None:
        """Log the ``/scene/robot`` SceneUpdate (:func:`ergsim.log.scene.robot_update`) at t (s)."""
        self.scene(t, message, ROBOT_SCENE_TOPIC)

    def body(self, t: float, message: SceneUpdate) -> None:
        """Log the ``/scene/body`` SceneUpdate (:func:`ergsim.log.scene.body_update`) at t (s)."""
        self.scene(t, message, BODY_SCENE_TOPIC)

    def transforms(self, t: float, message: FrameTransforms) -> None:
        """Log a ``/tf`` foxglove.FrameTransforms (:func:`ergsim.log.scene.transforms`) at t (s)."""
        t, ns = time_stamp(t)
        self._write_queued_before(t)
        if not isinstance(message, FrameTransforms):
            raise ParameterError("transforms", f"expected a foxglove FrameTransforms, got {type(message).__name__}")
        self._tf.log(message, log_time=ns)

    # -- finishing ------------------------------------------------------------------------------

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    def flush(self) -> None:
        """Write the queued joint states, end the chunk being filled and hand the file's bytes to
        the operating system: a hard kill after this loses nothing written before it."""
        if self.queued:
            self.write_queued()
        if not self._closed:
            self._mcap.flush()

    def close(self, status: str, summary: Mapping[str, Any] | None = None, error: str | None = None) -> Path:
        """Finalise the log and rename it to its final path; return that path.

        Writes the metadata record ``run`` = {"status": status, "summary": JSON of summary (if
        given), "error": error (if given)}, the MCAP summary section and footer, syncs the file
        and renames ``<path>.partial`` to ``path`` (replacing an existing file).

        Args:
            status: one of :data:`STATUSES`.
            summary: the run's summary (JSON-ready; numpy values converted, non-finite → null).
            error: what went wrong, for a failed run.
        """
        if self._closed:
            raise LogError(f"{self.path}: the run log is already closed")
        if status not in STATUSES:
            raise ParameterError("status", f"must be one of {', '.join(STATUSES)}, got {status!r}")
        try:
            if self.queued:
                self.write_queued()
        except ParameterError as exc:  # the log is finalised all the same, saying what was not written
            error = f"{error}; {exc}" if error else f"joint states not written: {exc}"
        record = {"status": status}
        if summary is not None:
            record["summary"] = _ENCODE(jsonable(dict(summary), "summary"))
        if error is not None:
            record["error"] = str(error)
        self._closed = True
        self._native = None
        closed = _Closed(self.path)
        self._joint_log = self._erg_log = self._clearance_log = closed
        self._events = self._tf = _ClosedChannel(closed)
        self._scenes = dict.fromkeys(self._scenes, _ClosedChannel(closed))
        self._live_scenes = {}
        self._mcap.write_metadata("run", record)
        self._mcap.close()
        for channel in self._own:
            _forget(channel)
        for typed in self._typed:
            typed.close()
        with open(self.partial_path, "rb+") as file:
            os.fsync(file.fileno())
        os.replace(self.partial_path, self.path)
        return self.path

    def __enter__(self) -> RunLog:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if self._closed:
            return
        if exc is None:
            self.close("completed")
        elif isinstance(exc, KeyboardInterrupt):
            self.close("interrupted", error="KeyboardInterrupt")
        else:
            self.close("failed", error=f"{type(exc).__name__}: {exc}")


def native_block(compiled: Any | None, layout: messages.PackedDoubles) -> Any | None:
    """The compiled block of :data:`JOINT_QUEUE` joint states of ``layout``, the same bytes as
    :class:`~ergsim.log.messages.PackedBlock`'s, from ``compiled`` (:func:`compiled_module`);
    None without it."""
    if compiled is None:
        return None
    python = messages.PackedBlock(layout, 1)
    n = layout.counts[1]
    return compiled.PackedBlock(python.message, python.time_offset, python.vector_offsets, n, JOINT_QUEUE, MAX_TIME)


def _tee(logs: list) -> object:
    """One channel's raw log, or a function logging to each copy (a live view's too)."""
    if len(logs) == 1:
        return logs[0]

    def log(data: bytes, ns: int) -> None:
        for each in logs:
            each(data, ns)

    return log


class _Typed:
    """A typed channel and its copy in a live view's context, logged together."""

    def __init__(self, channels: list) -> None:
        self.channels = channels
        self.log = channels[0].log if len(channels) == 1 else self._log

    def _log(self, message, log_time: int) -> None:
        for channel in self.channels:
            channel.log(message, log_time=log_time)


class _ClosedChannel:
    def __init__(self, closed: _Closed) -> None:
        self.log = closed


def _forget(channel: foxglove.Channel) -> None:
    """Close a channel and drop it from foxglove-sdk's table of channels by id (which keeps every
    Channel object of the process, for its module-level ``log``): a process that writes many
    logs (a sweep's worker) would otherwise keep them all."""
    channel.close()

    getattr(module, "_channels_by_id", {}).pop(channel.id(), None)
