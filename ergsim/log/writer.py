"""The run log writer: an MCAP file with JSON-encoded channels, JSON Schemas and zstd chunks.

The file is written to ``<path>.partial`` and renamed to ``<path>`` only by :meth:`RunLog.close`,
so a run that is killed leaves nothing that looks complete; what it leaves is still readable up
to its last complete chunk (:func:`ergsim.log.reader.read_log`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np
from mcap.writer import CompressionType, Writer

from ergsim.errors import ParameterError
from ergsim.log.reader import LogError
from ergsim.log.schemas import (
    CHANNELS,
    CLEARANCE_TOPIC,
    ERG_STATE_TOPIC,
    EVENTS_TOPIC,
    JOINT_STATE_TOPIC,
    LOG_LEVELS,
    schema_bytes,
)

#: Uncompressed size at which a chunk is compressed and written, bytes. A hard kill loses at
#: most this much (about a quarter of a second of a 1 kHz run).
CHUNK_SIZE = 256 * 1024

#: The run statuses of DESIGN.md ("summary.json").
STATUSES = ("completed", "interrupted", "failed", "halted_by_reflex")

PARTIAL_SUFFIX = ".partial"

_NS_PER_S = 1_000_000_000
_MAX_T = 1.8e10  # s; keeps log_time (ns) well inside uint64
_ENCODE = json.JSONEncoder(separators=(",", ":"), allow_nan=False, ensure_ascii=False).encode
_CLEARANCE_KEYS = frozenset(("clearance", "mesh_clearance", "perceived_clearance"))
_RESERVED_SCENARIO_KEYS = frozenset(("name", "yaml"))


def partial_path(path: Path | str) -> Path:
    """Where the log for final path ``path`` is written until it is closed: ``<path>.partial``."""
    path = Path(path)
    return path.with_name(path.name + PARTIAL_SUFFIX)


def _finite(value: Any) -> Any:
    """``value`` (JSON-ready: dicts, lists, floats, ...) with every non-finite float replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def jsonable(value: Any, name: str = "value") -> Any:
    """``value`` as plain JSON data: numpy scalars and arrays to Python, tuples to lists,
    non-finite floats to None, dict keys to str. Raises ParameterError for anything else."""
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


def _floats(value: Sequence[float] | np.ndarray, name: str) -> list[float]:
    """A 1-D array or sequence as a list of Python floats."""
    array = np.asarray(value, dtype=float)
    if array.ndim != 1:
        raise ParameterError(name, f"expected a 1-D list of numbers, got shape {array.shape}")
    return array.tolist()


def _float_map(values: Mapping[str, float]) -> dict[str, float]:
    return {str(k): float(v) for k, v in values.items()}


def _optional_float(value: float | None) -> float | None:
    return None if value is None else float(value)


class _Closed:
    """Stands in for the MCAP writer's add_message once the log is closed."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __call__(self, *args: object, **kwargs: object) -> None:
        raise LogError(f"{self.path}: the run log is closed, no more messages can be written")


class RunLog:
    """An ergsim run log: an MCAP file, JSON-encoded channels with JSON Schemas, zstd chunks.

    Channels (DESIGN.md, "MCAP log"): ``/robot/joint_state`` (ergsim.JointState),
    ``/erg/state`` (ergsim.ErgState), ``/constraints/clearance`` (ergsim.Clearance) and
    ``/events`` (foxglove.Log). Every message carries ``t`` (simulation time, s) and a
    Foxglove ``timestamp`` {sec, nsec} equal to it; the MCAP log and publish times are
    round(t · 1e9) ns. Non-finite floats are written as ``null``.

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
    """

    def __init__(
        self,
        path: Path | str,
        scenario_name: str,
        resolved_yaml: str,
        source_path: Path | str | None,
        versions: Mapping[str, str],
    ) -> None:
        self.path = Path(path)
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
                source = (source_path.name, source_path.read_bytes())
            except OSError as exc:
                raise LogError(f"{source_path}: cannot read the scenario file to attach: {exc.strerror}") from exc

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[bytes] = open(self.partial_path, "wb")  # noqa: SIM115 - closed by close()
        self._closed = False
        try:
            self._writer = Writer(self._file, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD)
            self._writer.start(profile="", library="ergsim")
            self._writer.add_metadata("scenario", scenario)
            if source is not None:
                self._writer.add_attachment(
                    create_time=0, log_time=0, name=source[0], media_type="application/yaml", data=source[1]
                )
            channel_ids: dict[str, int] = {}
            for topic, (schema_name, schema) in CHANNELS.items():
                schema_id = self._writer.register_schema(schema_name, "jsonschema", schema_bytes(schema))
                metadata = {}
                if topic == EVENTS_TOPIC:
                    metadata = {
                        "extra_fields": "t: simulation time, s; kind: the event's kind; data: the event's details"
                    }
                channel_ids[topic] = self._writer.register_channel(topic, "json", schema_id, metadata)
            self._file.flush()
        except BaseException:
            self._file.close()
            self.partial_path.unlink(missing_ok=True)
            raise
        self._joint_state_id = channel_ids[JOINT_STATE_TOPIC]
        self._erg_state_id = channel_ids[ERG_STATE_TOPIC]
        self._clearance_id = channel_ids[CLEARANCE_TOPIC]
        self._events_id = channel_ids[EVENTS_TOPIC]
        self._add_message = self._writer.add_message

    # -- hot path -------------------------------------------------------------------------------

    def _time(self, t: float) -> tuple[float, int, dict[str, int]]:
        t = float(t)
        if not 0.0 <= t < _MAX_T:  # also rejects NaN
            raise ParameterError("t", f"simulation time must be finite and >= 0 s, got {t!r}")
        ns = round(t * 1e9)
        sec, nsec = divmod(ns, _NS_PER_S)
        return t, ns, {"sec": sec, "nsec": nsec}

    def _write(self, channel_id: int, ns: int, message: dict[str, Any]) -> None:
        try:
            text = _ENCODE(message)
        except ValueError:  # a non-finite float somewhere: write it as null
            text = _ENCODE(_finite(message))
        self._add_message(channel_id, ns, text.encode(), ns)

    def joint_state(
        self,
        t: float,
        q: Sequence[float] | np.ndarray,
        dq: Sequence[float] | np.ndarray,
        tau_cmd: Sequence[float] | np.ndarray,
        tau_applied: Sequence[float] | np.ndarray,
    ) -> None:
        """Log ``/robot/joint_state`` at simulation time t (s): q (rad), dq (rad/s), commanded and
        applied torques (Nm)."""
        t, ns, stamp = self._time(t)
        self._write(
            self._joint_state_id,
            ns,
            {
                "timestamp": stamp,
                "t": t,
                "q": _floats(q, "q"),
                "dq": _floats(dq, "dq"),
                "tau_cmd": _floats(tau_cmd, "tau_cmd"),
                "tau_applied": _floats(tau_applied, "tau_applied"),
            },
        )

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
        the number of predictions run."""
        t, ns, stamp = self._time(t)
        self._write(
            self._erg_state_id,
            ns,
            {
                "timestamp": stamp,
                "t": t,
                "q_r": _floats(q_r, "q_r"),
                "q_v": _floats(q_v, "q_v"),
                "delta": float(delta),
                "delta_terms": _float_map(delta_terms),
                "rho_att": _floats(rho_att, "rho_att"),
                "rho_rep": _floats(rho_rep, "rho_rep"),
                "compute_ms": _float_map(compute_ms),
                "step_fraction": float(step_fraction),
                "predictions": int(predictions),
            },
        )

    def clearance(
        self,
        t: float,
        obstacles: Mapping[str, Mapping[str, float | None]],
        limits: Mapping[str, float],
    ) -> None:
        """Log ``/constraints/clearance`` at simulation time t (s).

        Args:
            obstacles: per obstacle name, ``clearance`` and ``mesh_clearance`` (m; None when not
                computed; a missing key counts as None) and, for perceived obstacles,
                ``perceived_clearance`` (m).
            limits: per limit name, its margin in the limit's own units.
        """
        t, ns, stamp = self._time(t)
        by_obstacle = {}
        for name, values in obstacles.items():
            if values.keys() - _CLEARANCE_KEYS:
                unknown = ", ".join(sorted(map(str, values.keys() - _CLEARANCE_KEYS)))
                raise ParameterError(
                    f"obstacles.{name}",
                    f"unknown keys {unknown} (expected clearance, mesh_clearance, perceived_clearance)",
                )
            entry = {
                "clearance": _optional_float(values.get("clearance")),
                "mesh_clearance": _optional_float(values.get("mesh_clearance")),
            }
            if "perceived_clearance" in values:
                entry["perceived_clearance"] = _optional_float(values["perceived_clearance"])
            by_obstacle[str(name)] = entry
        self._write(
            self._clearance_id,
            ns,
            {"timestamp": stamp, "t": t, "obstacles": by_obstacle, "limits": _float_map(limits)},
        )

    def event(self, t: float, kind: str, message: str, level: str = "info", data: Mapping | None = None) -> None:
        """Log an ``/events`` message (foxglove.Log) at simulation time t (s).

        Args:
            kind: what happened, e.g. ``reflex``, ``reference_change``, ``dsm_zero``.
            message: the human-readable text.
            level: ``debug``, ``info``, ``warning`` or ``error``.
            data: details as JSON-ready data (numpy values are converted, non-finite floats
                become null), written as the message's ``data`` object.
        """
        if level not in LOG_LEVELS:
            raise ParameterError("level", f"must be one of {', '.join(LOG_LEVELS)}, got {level!r}")
        t, ns, stamp = self._time(t)
        self._write(
            self._events_id,
            ns,
            {
                "timestamp": stamp,
                "level": LOG_LEVELS[level],
                "message": str(message),
                "name": "ergsim",
                "file": "",
                "line": 0,
                "t": t,
                "kind": str(kind),
                "data": jsonable(dict(data), "data") if data is not None else {},
            },
        )

    # -- finishing ------------------------------------------------------------------------------

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    def flush(self) -> None:
        """Hand every complete chunk to the operating system. The chunk being filled stays in
        memory (it is written when full or at close), as it would be lost by a hard kill."""
        if not self._closed:
            self._file.flush()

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
        record = {"status": status}
        if summary is not None:
            record["summary"] = _ENCODE(jsonable(dict(summary), "summary"))
        if error is not None:
            record["error"] = str(error)
        self._closed = True
        self._add_message = _Closed(self.path)
        try:
            self._writer.add_metadata("run", record)
            self._writer.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
        finally:
            self._file.close()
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
