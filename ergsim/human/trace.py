"""Marker traces: where the human's motion-capture markers are over time (paper Sec. V-E).

In the paper's dynamic-obstacle experiments (Sec. V-E, Exp. 5 and 6) a Vicon system (Vicon
Nexus, 100 Hz, Sec. V-A) tracks reflective markers on the operator: the baseball cap (the
head sphere) and the shoulder, elbow and forearm (the upper- and lower-arm cylinders). A
:class:`MarkerTrace` replays such markers in simulation. It comes from

* keyframes (:func:`keyframe_trace`), interpolated with the minimum-jerk profile, the
  standard model of a human reaching movement;
* a CSV file (:func:`read_csv_trace`) or a C3D file as Vicon Nexus exports it
  (:func:`read_c3d_trace`), interpolated linearly between samples.

Positions are in metres, times in seconds. A marker that the cameras did not see (occluded)
is NaN at that sample; :class:`ergsim.human.tracking.MarkerTracker` turns that into what a
motion-capture consumer sees.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import os
import re
import struct
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from ergsim import checks, files
from ergsim.errors import ErgsimError, ParameterError, excerpt, listing
from ergsim.interpolation import minimum_jerk

#: The interpolation schemes of :class:`MarkerTrace`.
INTERPOLATIONS = ("linear", "min_jerk")

#: Metres per unit of the length units the readers and writers accept.
_CSV_UNITS = {"m": 1.0, "mm": 1e-3}
_C3D_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}

#: A CSV marker column: ``<label>_x`` (axis suffix case-insensitive, label case-sensitive).
_AXIS_COLUMN = re.compile(r"^(?P<label>.+)_(?P<axis>[xyzXYZ])$")
_TIME_COLUMNS = ("time", "t")

#: Relative spread of the sample intervals below which a trace counts as uniformly sampled.
_UNIFORM_RTOL = 1e-6

_Where = TypeVar("_Where")


class TraceError(ErgsimError):
    """A trace that cannot be used.

    ``str()`` is ``"<file>: marker '<name>': <what is wrong>"``, the marker part omitted when
    the problem is not about one marker, e.g. ``"traces/op.csv: marker 'elbow': line 12:
    column 'RELB_y': not a number: 'abc'"``.

    Attributes:
        file: the file path, or ``"keyframes"`` (or the trace's source) when there is no file.
        marker: the scenario-side marker name, None when not about one marker.
        reason: what is wrong.
    """

    def __init__(self, file: str | os.PathLike[str], marker: str | None, reason: str) -> None:
        self.file = str(file)
        self.marker = marker
        self.reason = reason
        where = self.file if marker is None else f"{self.file}: marker {excerpt(marker)}"
        super().__init__(f"{where}: {reason}")

    def __reduce__(self) -> tuple[type[TraceError], tuple[str, str | None, str]]:
        return (type(self), (self.file, self.marker, self.reason))


def _listing(names: Sequence[str]) -> str:
    return listing(names)


@dataclass(frozen=True, eq=False)
class MarkerTrace:
    """Positions of M markers over time, in one frame (the capture frame, or the robot base
    frame after :meth:`transformed`).

    Attributes:
        markers: scenario-side marker names, in column order.
        times: (T,) sample or keyframe times, s, strictly increasing, T ≥ 2.
        positions: (T, M, 3) positions, m; a marker sample is NaN (all three coordinates)
            where the marker was not seen (occluded).
        source: the file path or ``"keyframes"``, for messages.
        interpolation: ``"linear"`` (sampled data) or ``"min_jerk"`` (keyframes).

    The arrays are stored as read-only copies, so a trace can be shared and cached. Two
    traces are equal when all of the above are (NaN equal to NaN); traces are not hashable.
    """

    markers: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    source: str
    interpolation: str
    #: The first and last sample times, s (set once, with the arrays).
    _first: float = dataclasses.field(init=False, repr=False, compare=False)
    _last: float = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        source = str(self.source)
        markers = tuple(self.markers)
        if not markers:
            raise TraceError(source, None, "the trace has no markers")
        for name in markers:
            if not isinstance(name, str) or not name:
                raise TraceError(source, None, f"marker names must be non-empty strings, got {excerpt(name)}")
        duplicates = sorted({name for name in markers if markers.count(name) > 1})
        if duplicates:
            raise TraceError(source, duplicates[0], "the name is given to more than one marker")
        if self.interpolation not in INTERPOLATIONS:
            raise TraceError(
                source, None, f"interpolation must be one of {INTERPOLATIONS}, got {excerpt(self.interpolation)}"
            )
        times = np.array(self.times, dtype=float)
        if times.ndim != 1 or times.shape[0] < 2:
            raise TraceError(source, None, f"expected at least 2 samples, got times of shape {times.shape}")
        if not np.all(np.isfinite(times)):
            raise TraceError(source, None, "times must be finite")
        steps = np.diff(times)
        if np.any(steps <= 0.0):
            k = int(np.flatnonzero(steps <= 0.0)[0]) + 1
            raise TraceError(
                source, None, f"times must increase strictly: sample {k} ({times[k]} s) follows {times[k - 1]} s"
            )
        positions = np.array(self.positions, dtype=float)
        if positions.shape != (times.shape[0], len(markers), 3):
            raise TraceError(
                source, None, f"positions must have shape {(times.shape[0], len(markers), 3)}, got {positions.shape}"
            )
        if np.any(np.isinf(positions)):
            m = int(np.flatnonzero(np.isinf(positions).any(axis=(0, 2)))[0])
            raise TraceError(source, markers[m], "positions must be finite or NaN (occluded), got an infinity")
        # A sample with any coordinate missing is a sample not seen: make it NaN as a whole.
        positions[np.isnan(positions).any(axis=2)] = np.nan
        times.setflags(write=False)
        positions.setflags(write=False)
        object.__setattr__(self, "markers", markers)
        object.__setattr__(self, "source", source)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "_first", float(times[0]))
        object.__setattr__(self, "_last", float(times[-1]))

    def __eq__(self, other: object) -> bool:
        """Same markers, source, interpolation and samples (NaN equal to NaN)."""
        if not isinstance(other, MarkerTrace):
            return NotImplemented
        return (
            (self.markers, self.source, self.interpolation) == (other.markers, other.source, other.interpolation)
            and np.array_equal(self.times, other.times)
            and np.array_equal(self.positions, other.positions, equal_nan=True)
        )

    __hash__ = None  # type: ignore[assignment]

    @property
    def end_time(self) -> float:
        """The last sample or keyframe time, s."""
        return self._last

    def index(self, marker: str) -> int:
        """Column of ``marker`` in :attr:`positions`; :class:`TraceError` naming it and listing those present."""
        try:
            return self.markers.index(marker)
        except ValueError:
            raise TraceError(
                self.source, marker, f"not in the trace; markers present: {_listing(self.markers)}"
            ) from None

    def position(self, t: float) -> np.ndarray:
        """(M, 3) marker positions at time ``t`` (s), m; a new array.

        ``"linear"``: linear interpolation between the two samples around ``t``, NaN for a
        marker if either sample is NaN (a sample time itself gives that sample).
        ``"min_jerk"``: between keyframes (t0, p0) and (t1, p1),
        p = p0 + (p1 − p0)(10s³ − 15s⁴ + 6s⁵) with s = (t − t0)/(t1 − t0): zero velocity and
        acceleration at every keyframe. Before the first time the first value, after the last
        the last value.

        Cost: one binary search and a few (M, 3) array operations, no loop over markers.
        """
        if not self._first < t < self._last:
            if t <= self._first:
                return self.positions[0].copy()
            if t >= self._last:
                return self.positions[-1].copy()
            raise ParameterError("t", f"expected a time in s, got {excerpt(t)}")
        times = self.times
        k = int(np.searchsorted(times, t, side="right")) - 1
        t0 = times[k]
        s = (t - t0) / (times[k + 1] - t0)
        p0 = self.positions[k]
        if s == 0.0:
            return p0.copy()
        if self.interpolation == "min_jerk":
            s = minimum_jerk(s)
        return p0 + (self.positions[k + 1] - p0) * s

    def positions_at(self, times: np.ndarray) -> np.ndarray:
        """(N, M, 3) positions at each of ``times`` (s, finite), m: :meth:`position` at each time,
        value for value (the same operations on each element, vectorised over time), for the
        control ticks of a block of a run (:class:`ergsim.sim.environment.Person`)."""
        query = np.asarray(times, dtype=float).reshape(-1)
        count = self.times.shape[0]
        k = np.clip(np.searchsorted(self.times, query, side="right") - 1, 0, count - 2)
        t0 = self.times[k]
        s = (query - t0) / (self.times[k + 1] - t0)
        p0 = self.positions[k]
        weight = minimum_jerk(s) if self.interpolation == "min_jerk" else s
        out = p0 + (self.positions[k + 1] - p0) * weight[:, None, None]
        out[s == 0.0] = p0[s == 0.0]
        out[query <= self._first] = self.positions[0]
        out[query >= self._last] = self.positions[-1]
        return out

    def sample(self, times: Sequence[float] | np.ndarray) -> np.ndarray:
        """(N, M, 3) positions at each of ``times`` (s), m: :meth:`position` vectorised over time."""
        query = np.asarray(times, dtype=float).reshape(-1)
        k = np.clip(np.searchsorted(self.times, query, side="right") - 1, 0, self.times.shape[0] - 2)
        t0 = self.times[k]
        s = np.clip((query - t0) / (self.times[k + 1] - t0), 0.0, 1.0)
        if self.interpolation == "min_jerk":
            s = minimum_jerk(s)
        p0 = self.positions[k]
        p1 = self.positions[k + 1]
        out = p0 + (p1 - p0) * s[:, None, None]
        # At s = 0 or 1 the value is the sample itself, even when its neighbour is NaN.
        out[s == 0.0] = p0[s == 0.0]
        out[s == 1.0] = p1[s == 1.0]
        return out

    def resampled(self, rate: float) -> MarkerTrace:
        """The trace sampled every 1/``rate`` s (Hz) from its first time to its end, as a
        ``"linear"`` trace (e.g. keyframes written out as a 100 Hz Vicon-like recording).

        The last sample is at the last whole period not after :attr:`end_time`.
        """
        rate = checks.positive("rate", rate)
        count = math.floor((self.end_time - float(self.times[0])) * rate + 1e-9) + 1
        if count < 2:
            raise TraceError(
                self.source, None, f"a {rate} Hz sampling gives fewer than 2 samples over {self.end_time} s"
            )
        times = float(self.times[0]) + np.arange(count) / rate
        return MarkerTrace(self.markers, times, self.sample(times), self.source, "linear")

    def started_at(self, start: float) -> MarkerTrace:
        """The trace with its time ``start`` (s, ≥ 0, of its own clock) at 0: every time less
        ``start``, so a run begins ``start`` into the recording (what came before is kept at
        negative times, for the interpolation and the markers' first sightings). 0: this trace."""
        start = checks.nonnegative("start", start)
        if start == 0.0:
            return self
        return MarkerTrace(self.markers, self.times - start, self.positions, self.source, self.interpolation)

    def played_at(self, speed: float) -> MarkerTrace:
        """The trace played ``speed`` times as fast (> 0): every time divided by ``speed``, so
        every marker moves ``speed`` times faster along the same path. ``speed`` 1: this trace."""
        speed = checks.positive("speed", speed)
        if speed == 1.0:
            return self
        return MarkerTrace(self.markers, self.times / speed, self.positions, self.source, self.interpolation)

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> MarkerTrace:
        """The trace in another frame: p_base = R p_capture + t for every sample.

        Args:
            rotation: R, a 3×3 rotation matrix (orthonormal, det +1) from the capture frame to
                the robot base frame.
            translation: t, the capture frame's origin in the base frame, m.

        NaN (occluded) samples stay NaN.
        """
        rot = np.array(rotation, dtype=float)
        if rot.shape != (3, 3) or not np.all(np.isfinite(rot)):
            raise ParameterError("rotation", f"expected a finite 3x3 matrix, got shape {rot.shape}")
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0.0:
            raise ParameterError("rotation", "must be a rotation matrix (orthonormal, determinant +1)")
        shift = np.array(translation, dtype=float)
        if shift.shape != (3,) or not np.all(np.isfinite(shift)):
            raise ParameterError("translation", f"expected 3 finite numbers, got {np.asarray(translation).tolist()}")
        positions = self.positions @ rot.T + shift
        return MarkerTrace(self.markers, self.times, positions, self.source, self.interpolation)


# --------------------------------------------------------------------------------------------
# Keyframes
# --------------------------------------------------------------------------------------------


def keyframe_trace(
    keyframes: Sequence[tuple[float, Mapping[str, Sequence[float]]]], source: str = "keyframes"
) -> MarkerTrace:
    """A minimum-jerk trace through keyframes ``[(t, {marker: [x, y, z]}), ...]`` (s, m).

    Every keyframe must give every marker (marker order: first appearance); times must
    increase strictly; at least 2 keyframes; finite values. Between keyframes each marker
    follows the minimum-jerk profile (see :meth:`MarkerTrace.position`), so it comes to rest
    at every keyframe, like a human reaching from one point to the next.
    """
    frames = list(keyframes)
    if len(frames) < 2:
        raise TraceError(
            source,
            None,
            f"expected at least 2 keyframes, got {len(frames)} (a still marker: repeat its keyframe later)",
        )
    markers: list[str] = []
    for i, frame in enumerate(frames):
        if not isinstance(frame, tuple | list) or len(frame) != 2 or not isinstance(frame[1], Mapping):
            raise TraceError(
                source, None, f"keyframe {i}: expected (time, {{marker: [x, y, z]}}), got {excerpt(frame)}"
            )
        for name in frame[1]:
            if not isinstance(name, str) or not name:
                raise TraceError(
                    source, None, f"keyframe {i}: marker names must be non-empty strings, got {excerpt(name)}"
                )
            if name not in markers:
                markers.append(name)
    if not markers:
        raise TraceError(source, None, "the keyframes give no markers")
    times = np.empty(len(frames))
    positions = np.empty((len(frames), len(markers), 3))
    for i, (t, values) in enumerate(frames):
        try:
            times[i] = float(t)
        except (TypeError, ValueError):
            raise TraceError(source, None, f"keyframe {i}: time must be a number, got {excerpt(t)}") from None
        if not math.isfinite(times[i]):
            raise TraceError(source, None, f"keyframe {i}: time must be finite, got {excerpt(t)}")
        if i > 0 and not times[i] > times[i - 1]:
            raise TraceError(
                source, None, f"keyframe {i}: times must increase strictly: {times[i]} s follows {times[i - 1]} s"
            )
        for m, name in enumerate(markers):
            if name not in values:
                raise TraceError(source, name, f"keyframe {i} (t = {times[i]} s) does not give this marker")
            try:
                point = np.array(values[name], dtype=float)
            except (TypeError, ValueError):
                raise TraceError(
                    source, name, f"keyframe {i}: expected 3 numbers, got {excerpt(values[name])}"
                ) from None
            if point.shape != (3,) or not np.all(np.isfinite(point)):
                raise TraceError(source, name, f"keyframe {i}: expected 3 finite numbers, got {excerpt(values[name])}")
            positions[i, m] = point
    return MarkerTrace(tuple(markers), times, positions, source, "min_jerk")


# --------------------------------------------------------------------------------------------
# CSV
# --------------------------------------------------------------------------------------------


def _select(
    present: Sequence[str], markers: Mapping[str, str] | None, match: Callable[[str, str], _Where]
) -> list[tuple[str, _Where]]:
    """(scenario name, where) for each requested marker, ``where = match(name, label)`` the
    column(s) of ``label`` in the file (``match`` raises if there are none)."""
    if markers is None:
        return [(label, match(label, label)) for label in present]
    if not isinstance(markers, Mapping):
        raise ParameterError("markers", f"expected a mapping of scenario names to file labels, got {excerpt(markers)}")
    chosen = []
    for name, label in markers.items():
        if not isinstance(name, str) or not isinstance(label, str) or not name or not label:
            raise ParameterError(
                "markers", f"names and labels must be non-empty strings, got {excerpt(name)}: {excerpt(label)}"
            )
        chosen.append((name, match(name, label)))
    return chosen


def read_csv_trace(
    path: str | os.PathLike[str], markers: Mapping[str, str] | None = None, units: str = "m"
) -> MarkerTrace:
    """A sampled marker trace from a CSV file, interpolated linearly.

    The header row names the columns: one time column ``time`` or ``t`` (s), and
    ``<label>_x, <label>_y, <label>_z`` for each marker, in any order (label case-sensitive,
    axis suffix case-insensitive). Other columns (e.g. ``frame``) are ignored. An empty cell or
    ``nan`` is an occluded sample.

    Args:
        path: the file.
        markers: scenario name → CSV label; None takes every label, named as in the file.
        units: ``"m"`` or ``"mm"``: the unit of the position columns.

    Raises:
        TraceError: naming the file, the marker and, for a bad cell, the line: unreadable
            file, no time column, a requested label missing (the labels present are listed), a
            label with only some of x/y/z, a non-numeric cell, times not strictly increasing,
            fewer than 2 rows.
    """
    if units not in _CSV_UNITS:
        raise ParameterError("units", f"must be one of {tuple(_CSV_UNITS)}, got {excerpt(units)}")
    source = str(path)
    try:
        content = files.read_bytes(path, "trace")
    except files.FileRefused as error:
        raise TraceError(source, None, f"cannot read the file: {error.reason}") from error
    try:
        rows = list(_numbered_rows(csv.reader(io.StringIO(content.decode("utf-8-sig"), newline=""))))
    except (UnicodeDecodeError, csv.Error) as error:
        raise TraceError(source, None, f"not a readable CSV file: {error}") from error
    if not rows:
        raise TraceError(source, None, "the file is empty (expected a header row)")
    header_line, header = rows[0]
    header = [cell.strip() for cell in header]
    time_columns = [k for k, cell in enumerate(header) if cell.lower() in _TIME_COLUMNS]
    if not time_columns:
        raise TraceError(source, None, f"line {header_line}: no time column (named 'time' or 't') in the header")
    if len(time_columns) > 1:
        names = [header[k] for k in time_columns]
        raise TraceError(source, None, f"line {header_line}: more than one time column: {_listing(names)}")
    time_column = time_columns[0]

    axes: dict[str, dict[str, int]] = {}
    for k, cell in enumerate(header):
        found = _AXIS_COLUMN.match(cell)
        if found is None:
            continue
        label, axis = found.group("label"), found.group("axis").lower()
        if axis in axes.setdefault(label, {}):
            raise TraceError(source, None, f"line {header_line}: column {excerpt(cell)} appears more than once")
        axes[label][axis] = k
    complete = [label for label, columns in axes.items() if len(columns) == 3]

    def match(name: str, label: str) -> list[int]:
        columns = axes.get(label)
        if columns is None:
            raise TraceError(
                source,
                name,
                f"label {excerpt(label)} has no columns {label}_x/_y/_z; labels present: {_listing(complete)}",
            )
        if len(columns) != 3:
            missing = ", ".join(f"{label}_{axis}" for axis in "xyz" if axis not in columns)
            given = ", ".join(header[columns[axis]] for axis in "xyz" if axis in columns)
            raise TraceError(source, name, f"label {excerpt(label)} has columns {given} but no {missing}")
        return [columns[axis] for axis in "xyz"]

    cells = _select(list(axes), markers, match)
    if not cells:
        raise TraceError(source, None, f"line {header_line}: no marker columns (<label>_x, <label>_y, <label>_z)")

    body = rows[1:]
    if len(body) < 2:
        raise TraceError(source, None, f"expected at least 2 data rows, got {len(body)}")
    times = np.empty(len(body))
    positions = np.empty((len(body), len(cells), 3))
    width = len(header)
    for i, (line, row) in enumerate(body):
        if len(row) < width or any(cell.strip() for cell in row[width:]):
            raise TraceError(source, None, f"line {line}: expected {width} cells, got {len(row)}")
        text = row[time_column].strip()
        try:
            t = float(text)
        except ValueError:
            raise TraceError(
                source, None, f"line {line}: column {excerpt(header[time_column])}: not a number: {excerpt(text)}"
            ) from None
        if not math.isfinite(t):
            raise TraceError(
                source,
                None,
                f"line {line}: column {excerpt(header[time_column])}: time must be finite, got {excerpt(text)}",
            )
        if i > 0 and not t > times[i - 1]:
            raise TraceError(source, None, f"line {line}: times must increase strictly: {t} s follows {times[i - 1]} s")
        times[i] = t
        for m, (name, columns) in enumerate(cells):
            for a, k in enumerate(columns):
                text = row[k].strip()
                if not text or text.lower() == "nan":
                    positions[i, m, a] = np.nan
                    continue
                try:
                    value = float(text)
                except ValueError:
                    raise TraceError(
                        source, name, f"line {line}: column {excerpt(header[k])}: not a number: {excerpt(text)}"
                    ) from None
                if not math.isfinite(value):
                    raise TraceError(
                        source, name, f"line {line}: column {excerpt(header[k])}: must be finite, got {excerpt(text)}"
                    )
                positions[i, m, a] = value
    positions *= _CSV_UNITS[units]
    return MarkerTrace(tuple(name for name, _ in cells), times, positions, source, "linear")


def _numbered_rows(reader: Any) -> Iterator[tuple[int, list[str]]]:
    """(1-based line of the row's start, row) for each non-blank row of a csv.reader."""
    line = 1
    for row in reader:
        if any(cell.strip() for cell in row):
            yield line, row
        line = reader.line_num + 1


def write_csv_trace(path: str | os.PathLike[str], trace: MarkerTrace, rate: float | None = None) -> None:
    """Write ``trace`` as a CSV file that :func:`read_csv_trace` reads back exactly.

    Columns: ``time`` (s), then ``<marker>_x, <marker>_y, <marker>_z`` (m) per marker; an
    occluded sample is an empty cell. Numbers are written in full (shortest round-trip form).

    Args:
        rate: sample the trace at this rate (Hz) first (:meth:`MarkerTrace.resampled`);
            required for a ``"min_jerk"`` (keyframe) trace, which a CSV file cannot express.
    """
    trace = _sampled_for_writing(path, trace, rate)
    header = ["time"] + [f"{name}_{axis}" for name in trace.markers for axis in "xyz"]
    try:
        with open(path, "w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle, lineterminator="\n")
            writer.writerow(header)
            for t, sample in zip(trace.times, trace.positions, strict=True):
                values = sample.reshape(-1)
                writer.writerow([repr(float(t))] + ["" if math.isnan(v) else repr(float(v)) for v in values])
    except OSError as error:
        raise TraceError(str(path), None, f"cannot write the file: {error.strerror or error}") from error


def _sampled_for_writing(path: str | os.PathLike[str], trace: MarkerTrace, rate: float | None) -> MarkerTrace:
    if rate is not None:
        return trace.resampled(rate)
    if trace.interpolation != "linear":
        raise TraceError(
            str(path),
            None,
            f"the trace from {trace.source} is minimum-jerk keyframes, not samples: give a sampling rate (Hz)",
        )
    return trace


# --------------------------------------------------------------------------------------------
# C3D
# --------------------------------------------------------------------------------------------


def _ezc3d(file: str) -> Any:
    """The ezc3d module (imported on first use: only C3D files need it)."""
    try:
        import ezc3d
    except ImportError as error:
        raise TraceError(file, None, "C3D files need the ezc3d package (pip install ezc3d)") from error
    return ezc3d


def _c3d_labels(source: str, point: Mapping[str, Any], count: int) -> list[str]:
    """POINT:LABELS followed by LABELS2, LABELS3... (files of more than 255 markers)."""
    first = [str(label).strip() for label in point.get("LABELS", {}).get("value", [])]
    labels = list(first)
    k = 2
    while f"LABELS{k}" in point:
        labels.extend(str(label).strip() for label in point[f"LABELS{k}"]["value"])
        k += 1
    if len(labels) == count:
        return labels
    if len(first) == count:  # ezc3d's own writer repeats LABELS2 inside LABELS
        return first
    raise TraceError(source, None, f"POINT:LABELS names {len(labels)} markers but the file holds {count}")


def _c3d_column(source: str, labels: Sequence[str], name: str, label: str) -> int:
    """The column of ``label``: an exact match, else the one label whose part after the last
    ':' (Vicon Nexus writes ``Subject:LABEL``) is ``label``."""
    exact = [k for k, present in enumerate(labels) if present == label]
    if len(exact) == 1:
        return exact[0]
    if len(exact) > 1:
        raise TraceError(source, name, f"label {excerpt(label)} appears {len(exact)} times in the file")
    suffix = [k for k, present in enumerate(labels) if present.rsplit(":", 1)[-1] == label]
    if len(suffix) == 1:
        return suffix[0]
    if len(suffix) > 1:
        candidates = _listing([labels[k] for k in suffix])
        raise TraceError(source, name, f"label {excerpt(label)} is ambiguous: it matches {candidates}")
    raise TraceError(source, name, f"label {excerpt(label)} is not in the file; labels present: {_listing(labels)}")


_C3D_BLOCK = 512  # bytes: C3D files are written in blocks of 512 bytes
_C3D_KEY = 0x50  # the second byte of every C3D file
_C3D_PROCESSORS = {84: "<", 85: "<", 86: ">"}  # Intel, DEC (little-endian words), MIPS (big-endian)


def _check_c3d_size(source: str, head: bytes, size: int) -> None:
    """Refuse a C3D file shorter than its header says (cut short): ezc3d reads such a file as
    garbage frames, or never returns.

    The header (the first 512-byte block) gives the parameter block, the number of points, the
    analog values per frame, the first and last frame, the scale (< 0: 4-byte floats, else
    2-byte integers) and the first block of the data; the parameter section's header gives the
    byte order. The data of F frames of P points (x, y, z, residual) and A analog values per
    frame end at (data block - 1) · 512 + F · (4 P + A) · (4 or 2) bytes. A header that does not
    parse is left to ezc3d to report.
    """
    if len(head) < 24 or head[1] != _C3D_KEY:
        return
    parameters = (head[0] - 1) * _C3D_BLOCK
    if head[0] < 1 or size < parameters + 4:
        raise TraceError(source, None, f"not a readable C3D file: cut short ({size} bytes) before its parameters")
    if parameters + 4 > len(head):
        return  # parameters beyond the first blocks: leave it to ezc3d
    order = _C3D_PROCESSORS.get(head[parameters + 3])
    if order is None:
        return
    points, analog, first, last = struct.unpack(f"{order}4H", head[2:10])
    data_block = struct.unpack(f"{order}H", head[16:18])[0]
    negative = bool(head[13] & 0x80) if head[parameters + 3] == 85 else struct.unpack(f"{order}f", head[12:16])[0] < 0
    frames = last - first + 1
    if data_block < 1 or frames < 1:
        return
    expected = (data_block - 1) * _C3D_BLOCK + frames * (4 * points + analog) * (4 if negative else 2)
    if size < expected:
        raise TraceError(
            source,
            None,
            f"not a readable C3D file: cut short: its header gives {frames} frames of {points} points, "
            f"{expected} bytes, but the file holds {size}",
        )


def read_c3d_trace(path: str | os.PathLike[str], markers: Mapping[str, str] | None = None) -> MarkerTrace:
    """A sampled marker trace from a C3D file (e.g. exported by Vicon Nexus), interpolated linearly.

    Positions come from the point data, converted from ``POINT:UNITS`` (mm, cm or m) to m;
    times are t = (frame − first_frame)/``POINT:RATE``, so the first frame is at t = 0 s
    whatever the header's first frame; labels from ``POINT:LABELS`` (and ``LABELS2``...).
    A sample is occluded (NaN) where the file has NaN or a negative residual.

    Args:
        path: the file.
        markers: scenario name → C3D label. A label matches a C3D label exactly, or the part
            after the last ':' of one (Vicon Nexus prefixes the subject: ``"Subject:LABEL"``);
            several such matches are an error. None takes every marker, named by its full
            C3D label.

    Raises:
        TraceError: naming the file (and the marker): missing, unreadable or corrupt file,
            unknown units, a requested label missing or ambiguous, fewer than 2 frames.
    """
    source = str(path)
    try:
        size = files.check_file(path, "trace")  # ezc3d opens the file itself: no FIFO, device or huge file
        head = files.read_bytes(path, "trace", head=_C3D_BLOCK + 4)
    except files.FileRefused as error:
        raise TraceError(source, None, f"cannot read the file: {error.reason}") from error
    _check_c3d_size(source, head, size)
    ezc3d = _ezc3d(source)
    try:
        c3d = ezc3d.c3d(os.fspath(path))
        point = c3d["parameters"]["POINT"]
        data = np.array(c3d["data"]["points"], dtype=float)
        residuals = np.array(c3d["data"]["meta_points"]["residuals"], dtype=float)
        units = [str(unit).strip() for unit in point.get("UNITS", {}).get("value", [])]
        rate_value = np.asarray(point.get("RATE", {}).get("value", []), dtype=float).reshape(-1)
    except Exception as error:  # ezc3d raises OSError, RuntimeError, ValueError... on a bad file
        raise TraceError(source, None, f"not a readable C3D file: {error}") from error
    if data.ndim != 3 or data.shape[0] < 3:
        raise TraceError(source, None, f"unexpected point data of shape {data.shape}")
    count, frames = data.shape[1], data.shape[2]
    if count == 0:
        raise TraceError(source, None, "the file holds no markers")
    if frames < 2:
        raise TraceError(source, None, f"expected at least 2 frames, got {frames}")
    if not units or units[0].lower() not in _C3D_UNITS:
        given = excerpt(units[0]) if units else "none"
        raise TraceError(source, None, f"POINT:UNITS must be one of {tuple(_C3D_UNITS)}, got {given}")
    scale = _C3D_UNITS[units[0].lower()]
    if rate_value.size == 0 or not math.isfinite(rate_value[0]) or rate_value[0] <= 0.0:
        raise TraceError(source, None, f"POINT:RATE must be a frame rate > 0 Hz, got {rate_value.tolist()}")
    rate = float(rate_value[0])
    labels = _c3d_labels(source, point, count)
    chosen = _select(labels, markers, lambda name, label: _c3d_column(source, labels, name, label))
    columns = [k for _, k in chosen]
    xyz = data[:3, columns, :].transpose(2, 1, 0) * scale  # (T, M, 3)
    if residuals.shape == (1, count, frames):
        xyz[(residuals[0, columns, :] < 0.0).T] = np.nan
    times = np.arange(frames) / rate
    return MarkerTrace(tuple(name for name, _ in chosen), times, xyz, source, "linear")


def write_c3d_trace(
    path: str | os.PathLike[str],
    trace: MarkerTrace,
    rate: float | None = None,
    units: str = "mm",
    subject: str | None = None,
) -> None:
    """Write ``trace`` as a C3D file that :func:`read_c3d_trace` reads back (within float32).

    Args:
        rate: frame rate, Hz. None: the trace's own samples, which must be uniformly spaced
            (a ``"min_jerk"`` keyframe trace needs a rate); given: the trace is sampled at it
            (:meth:`MarkerTrace.resampled`).
        units: ``"mm"`` (as Vicon Nexus writes), ``"cm"`` or ``"m"``.
        subject: labels are written ``"<subject>:<marker>"`` as Vicon Nexus does; None: the
            bare marker names.

    Occluded samples are written as NaN with a residual of −1. Frame times are relative to
    the trace's first time: the reader returns times from 0 s.
    """
    if units not in _C3D_UNITS:
        raise ParameterError("units", f"must be one of {tuple(_C3D_UNITS)}, got {excerpt(units)}")
    if subject is not None and (not isinstance(subject, str) or not subject or ":" in subject):
        raise ParameterError("subject", f"must be a non-empty name without ':', got {excerpt(subject)}")
    trace = _sampled_for_writing(path, trace, rate)
    if rate is None:
        steps = np.diff(trace.times)
        period = float(np.mean(steps))
        if np.max(np.abs(steps - period)) > _UNIFORM_RTOL * period:
            raise TraceError(
                str(path), None, f"the samples of {trace.source} are not uniformly spaced: give a sampling rate"
            )
        rate = 1.0 / period
    ezc3d = _ezc3d(str(path))
    count, frames = len(trace.markers), trace.times.shape[0]
    occluded = np.isnan(trace.positions).any(axis=2)  # (T, M)
    points = np.ones((4, count, frames))
    points[:3] = trace.positions.transpose(2, 1, 0) / _C3D_UNITS[units]
    residuals = np.where(occluded.T, -1.0, 0.0)[None]
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [float(rate)]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = [
        name if subject is None else f"{subject}:{name}" for name in trace.markers
    ]
    c3d.add_parameter("POINT", "UNITS", [units])
    c3d["data"]["points"] = points
    c3d["data"]["meta_points"] = {"residuals": residuals, "camera_masks": np.zeros((7, count, frames), dtype=bool)}
    # ezc3d appends ".c3d" to any other name: write into a temporary directory beside the
    # target (so the file gets the usual permissions), then move the file into place.
    target = Path(path)
    try:
        with tempfile.TemporaryDirectory(prefix=f".{target.name}.", dir=target.parent) as folder:
            temporary = os.path.join(folder, "trace.c3d")
            c3d.write(temporary)
            os.replace(temporary, target)
    except Exception as error:
        raise TraceError(str(path), None, f"cannot write the file: {error}") from error
