"""What moves around the robot: humans from marker traces, their perception, pose references.

YAML (SI units; angles in degrees only where the key says ``_deg``):

```yaml
rates: {perception: 100}                 # Hz; the control rate must be a multiple of it
perception:                              # how the ERG sees moving obstacles and the plate
  latency: 0.02                          # s
  noise_std: 0.002                       # m, Gaussian, per marker coordinate (seeded)
  dropout: 0.05                          # probability that a whole perception sample is lost
humans:
  - name: operator                       # obstacles are named <human>_<part>
    trace:                               # exactly one of csv, c3d, keyframes
      csv: traces/operator.csv           # relative to the file that says it; columns t, <label>_x ...
      units: m                           # csv only: m or mm (a C3D file says its own units)
      markers: {cap: CAP, shoulder: RSHO, elbow: RELB, forearm: RFRM}   # scenario name: file label
      frame: {translation: [1.2, 0, 0], rpy_deg: [0, 0, 180]}           # capture frame -> robot base
      max_gap: 0.1                       # s an occluded marker is held before it is lost
    head: {marker: cap, radius: 0.10, delta: 0.01, zeta: 0.40, kappa: 150}
    upper_arm: {shoulder: shoulder, elbow: elbow, radius: 0.05, delta: 0.01, zeta: 0.40, kappa: 150}
    lower_arm: {elbow: elbow, forearm: forearm, wrist_shift: 0.08, radius: 0.05,
                delta: 0.01, zeta: 0.40, kappa: 150}
reference:
  pose:                                  # an end-effector pose reference, turned into q_r by IK
    keyframes:                           # minimum-jerk position, slerp orientation
      - {t: 0.0, position: [0.45, 0.0, 0.4], rpy_deg: [180, 0, 0]}
    # or plate: {trace: {...as above...}, markers: [p1, p2, p3], offset: 0.25, up: [0, 0, 1]}
    ik: {iterations: 20, damping: 0.001}
```

Traces are read while the scenario is validated (a bad trace is bad input: exit 2 naming the
file and the marker) and cached, so a run does not read them again.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ergsim.pose import rotation_from_rpy_deg
from ergsim.scenario.errors import OVERRIDE_FILE, KeyPath, Report
from ergsim.scenario.fields import (
    BAD,
    OMIT,
    REQUIRED,
    Block,
    Boolean,
    ByValue,
    Field,
    Integer,
    Items,
    Number,
    Raw,
    String,
    Vector,
    fmt,
    frozen_array,
    ok,
    show,
    suggest,
    whole_multiple,
)

# --------------------------------------------------------------------------------------------
# Field tables
# --------------------------------------------------------------------------------------------


class Names(Field):
    """A list of at least ``least`` marker names (strings)."""

    def __init__(self, least: int, **kw) -> None:
        super().__init__(**kw)
        self.least = least

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        if not isinstance(raw, list) or len(raw) < self.least or not all(isinstance(m, str) for m in raw):
            report.error(path, f"expected a list of at least {self.least} marker names, got {show(raw)}")
            return BAD, raw
        return tuple(raw), list(raw)


_FRAME = {"translation": Vector(3, (0.0, 0.0, 0.0)), "rpy_deg": Vector(3, (0.0, 0.0, 0.0))}
_MARKER_KEYFRAME = {"t": Number(ge=0), "markers": Raw()}
TRACE_TABLE = {
    "csv": String(OMIT),
    "c3d": String(OMIT),
    "keyframes": Items(_MARKER_KEYFRAME, OMIT),
    "units": String("m", choices=("m", "mm")),
    "markers": Raw(OMIT),
    "frame": Block(_FRAME),
    "max_gap": Number(0.1, ge=0),
}
_SHAPE = {
    "delta": Number(0.01, ge=0),
    "zeta": Number(0.40, gt=0),
    "kappa": Number(150.0, gt=0),
    "eta": Number(0.001, gt=0),
    "dsm": Boolean(True),
}
_HEAD = {"marker": String(), "radius": Number(0.10, gt=0), **_SHAPE}
_UPPER_ARM = {"shoulder": String(), "elbow": String(), "radius": Number(0.05, gt=0), **_SHAPE}
_LOWER_ARM = {
    "elbow": String(),
    "forearm": String(),
    "wrist_shift": Number(ge=0),
    "radius": Number(0.05, gt=0),
    **_SHAPE,
}
PART_TABLES = {"head": _HEAD, "upper_arm": _UPPER_ARM, "lower_arm": _LOWER_ARM}
HUMAN_TABLE = {
    "name": String(pattern=r"[A-Za-z0-9-]+", why=" (it prefixes the obstacle names <human>_<part>)"),
    "trace": Block(TRACE_TABLE, REQUIRED),
    **{part: Block(table, OMIT) for part, table in PART_TABLES.items()},
}
PERCEPTION_TABLE = {
    "latency": Number(0.0, ge=0),
    "noise_std": Number(0.0, ge=0),
    "dropout": Number(0.0, ge=0),
}
_POSE_KEYFRAME = {"t": Number(ge=0), "position": Vector(3), "rpy_deg": Vector(3)}
_PLATE = {
    "trace": Block(TRACE_TABLE, REQUIRED),
    "markers": Names(3),
    "offset": Number(0.25),
    "up": Vector(3, (0.0, 0.0, 1.0)),
}
_IK = {"iterations": Integer(20, ge=1), "damping": Number(1e-3, gt=0)}
POSE_TABLE = {
    "keyframes": Items(_POSE_KEYFRAME, OMIT),
    "plate": Block(_PLATE, OMIT),
    "ik": Block(_IK),
}

# --------------------------------------------------------------------------------------------
# Typed objects
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class TraceSpec(ByValue):
    """A marker trace and how to read it. ``kind``: ``"csv"``, ``"c3d"`` or ``"keyframes"``;
    ``path``: the file (absolute) or None; ``markers``: scenario name → file label (None: the
    file's labels); ``rotation`` (3×3) and ``translation`` (m) map the capture frame into the
    robot base frame; ``max_gap`` (s): how long an occluded marker is held."""

    kind: str
    path: Path | None
    units: str
    markers: dict[str, str] | None
    keyframes: tuple[tuple[float, tuple[tuple[str, tuple[float, float, float]], ...]], ...] | None
    rotation: np.ndarray
    translation: np.ndarray
    max_gap: float

    def load(self):
        """The trace in the robot base frame (a :class:`ergsim.human.MarkerTrace`), cached."""
        return _load_trace(self)


@dataclass(frozen=True)
class HumanPartSpec:
    """One body part as an obstacle: ``part`` is ``head`` (a sphere on ``markers[0]``),
    ``upper_arm`` (a cylinder shoulder → elbow) or ``lower_arm`` (a cylinder elbow → wrist,
    the wrist ``wrist_shift`` m beyond the forearm marker along the forearm)."""

    name: str
    part: str
    markers: tuple[str, ...]
    wrist_shift: float | None
    radius: float
    delta: float
    zeta: float
    kappa: float
    eta: float
    dsm: bool


@dataclass(frozen=True)
class HumanSpec:
    """A person: a marker trace and the body parts the ERG avoids."""

    name: str
    trace: TraceSpec
    parts: tuple[HumanPartSpec, ...]


@dataclass(frozen=True)
class PerceptionSpec:
    """Perception of moving obstacles and plates: ``latency`` (s), Gaussian ``noise_std`` (m)
    per coordinate, ``dropout`` probability per sample; the rate is ``rates.perception``."""

    latency: float = 0.0
    noise_std: float = 0.0
    dropout: float = 0.0


@dataclass(frozen=True, eq=False)
class PlateSpec(ByValue):
    """A hand-held plate of ≥ 3 markers whose pose, ``offset`` m along its normal (oriented
    towards ``up``), is the end-effector reference (paper Sec. V-D2: 25 cm)."""

    trace: TraceSpec
    markers: tuple[str, ...]
    offset: float
    up: np.ndarray


@dataclass(frozen=True, eq=False)
class PoseKeyframe(ByValue):
    """From ``t`` (s): end-effector ``position`` (m) and ``rotation`` (3×3), base frame."""

    t: float
    position: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class PoseReferenceSpec:
    """An end-effector pose reference (keyframes or a plate) and the IK that turns it into
    q_r at the perception rate: ``ik_iterations`` per tick, damping ``ik_damping``."""

    keyframes: tuple[PoseKeyframe, ...] | None
    plate: PlateSpec | None
    ik_iterations: int
    ik_damping: float


# --------------------------------------------------------------------------------------------
# Checks and construction
# --------------------------------------------------------------------------------------------


def _file_of(report: Report, path: KeyPath) -> Path:
    file, _ = report.where(path)
    return Path(file).parent if file and file != OVERRIDE_FILE else Path.cwd()


def read_trace(report: Report, here: KeyPath, values: dict[str, Any], duration: object) -> TraceSpec | None:
    """Check a trace block, read the trace; None (and reported problems) if unusable."""
    from ergsim.human import TraceError

    if not ok(values):
        return None
    given = [key for key in ("csv", "c3d", "keyframes") if values[key] is not None]
    if len(given) != 1:
        both = ", ".join(given) if given else "none"
        report.error(here, f"give exactly one of csv, c3d or keyframes (given: {both})")
        return None
    kind = given[0]
    markers = values["markers"]
    if markers is not None:
        bad = [k for k, v in markers.items() if not isinstance(k, str) or not isinstance(v, str)]
        if bad:
            report.error((*here, "markers"), "expected a mapping of scenario marker names to file labels (strings)")
            return None
        markers = dict(markers)
    keyframes = None
    path = None
    if kind == "keyframes":
        keyframes = _marker_keyframes(report, (*here, "keyframes"), values["keyframes"])
        if keyframes is None:
            return None
    else:
        if not ok(values[kind]):
            return None
        path = Path(os.path.normpath(_file_of(report, (*here, kind)) / values[kind])).absolute()
    frame = values["frame"]
    if not ok(frame) or not ok(frame["translation"], frame["rpy_deg"]) or not ok(values["max_gap"]):
        return None
    spec = TraceSpec(
        kind=kind,
        path=path,
        units=values["units"],
        markers=markers,
        keyframes=keyframes,
        rotation=frozen_array(rotation_from_rpy_deg(frame["rpy_deg"])),
        translation=frozen_array(frame["translation"]),
        max_gap=values["max_gap"],
    )
    try:
        trace = spec.load()
    except TraceError as error:
        report.error((*here, kind), str(error))
        return None
    if ok(duration) and trace.end_time < duration - 1e-9:
        report.error(
            (*here, kind),
            f"the trace ends at {fmt(trace.end_time)} s, before the end of the run (duration {fmt(duration)} s)",
        )
        return None
    return spec


def _marker_keyframes(report: Report, here: KeyPath, items) -> tuple | None:
    out = []
    good = True
    for i, item in enumerate(items):
        if not ok(item) or not ok(item["t"], item["markers"]):
            good = False
            continue
        positions = {}
        for name, value in item["markers"].items():
            vector = Vector(3).read(report, (*here, i, "markers", name), value, True)[0]
            if not ok(vector):
                good = False
                continue
            positions[str(name)] = tuple(float(v) for v in vector)
        out.append((item["t"], tuple(positions.items())))
    return tuple(out) if good else None


@functools.lru_cache(maxsize=32)
def _cached_trace(kind: str, path: str | None, mtime: float, units: str, markers: tuple | None, keyframes):
    from ergsim.human import keyframe_trace, read_c3d_trace, read_csv_trace

    mapping = dict(markers) if markers is not None else None
    if kind == "csv":
        return read_csv_trace(path, mapping, units=units)
    if kind == "c3d":
        return read_c3d_trace(path, mapping)
    return keyframe_trace([(t, dict(positions)) for t, positions in keyframes])


def _load_trace(spec: TraceSpec):
    from ergsim.human import TraceError

    path = None if spec.path is None else str(spec.path)
    mtime = 0.0
    if path is not None:
        try:
            mtime = os.stat(path).st_mtime
        except OSError as error:
            raise TraceError(path, None, f"cannot read the file: {error.strerror}") from error
    markers = None if spec.markers is None else tuple(sorted(spec.markers.items()))
    trace = _cached_trace(spec.kind, path, mtime, spec.units, markers, spec.keyframes)
    return trace.transformed(spec.rotation, spec.translation)


def read_humans(report: Report, humans: tuple, duration: object) -> tuple[HumanSpec, ...]:
    """Check every human: its trace, the markers its parts need; build the specs."""
    built = []
    for i, human in enumerate(humans):
        here = ("humans", i)
        if not ok(human) or not ok(human["name"]):
            continue
        trace = read_trace(report, (*here, "trace"), human["trace"], duration)
        given = [part for part in PART_TABLES if human[part] is not None]
        if not given:
            report.error(here, "give at least one body part: head, upper_arm or lower_arm")
        parts = []
        for part in given:
            spec = _read_part(report, (*here, part), f"{human['name']}_{part}", part, human[part], trace)
            if spec is not None:
                parts.append(spec)
        if trace is not None:
            built.append(HumanSpec(human["name"], trace, tuple(parts)))
    return tuple(built)


def _read_part(
    report: Report, here: KeyPath, name: str, part: str, values: Any, trace: TraceSpec | None
) -> HumanPartSpec | None:
    """Check one body part (ζ > δ, its markers distinct and in the trace) and build its spec;
    None if the block itself is invalid. (A spec with invalid values is built all the same, so
    that its obstacle name is still checked; the scenario is not built then.)"""
    if not ok(values):
        return None
    if ok(values["delta"], values["zeta"]) and not values["zeta"] > values["delta"]:
        report.error((*here, "zeta"), f"must exceed delta ({fmt(values['delta'])} m), got {fmt(values['zeta'])}")
    marker_keys = [key for key, field in PART_TABLES[part].items() if isinstance(field, String)]
    names = tuple(values[key] for key in marker_keys)
    if len(names) == 2 and ok(*names) and names[0] == names[1]:
        report.error(
            (*here, marker_keys[1]),
            f"must differ from the {marker_keys[0]} marker ({names[0]!r}): the cylinder runs from one to the other",
        )
    if trace is not None:
        present = trace.load().markers
        for key, marker in zip(marker_keys, names, strict=True):
            if ok(marker) and marker not in present:
                report.error((*here, key), f"marker {marker!r} is not in the trace{suggest(marker, list(present))}")
    return HumanPartSpec(
        name=name,
        part=part,
        markers=names,
        wrist_shift=values.get("wrist_shift"),
        radius=values["radius"],
        delta=values["delta"],
        zeta=values["zeta"],
        kappa=values["kappa"],
        eta=values["eta"],
        dsm=values["dsm"],
    )


def read_perception(report: Report, values: dict[str, Any], rates: dict[str, Any]) -> PerceptionSpec | None:
    if not ok(values):
        return None
    if ok(values["dropout"]) and not values["dropout"] < 1.0:
        report.error(("perception", "dropout"), f"must be < 1 (a probability), got {fmt(values['dropout'])}")
    whole_multiple(report, ("rates", "perception"), rates, "perception", "perception")
    if not ok(values["latency"], values["noise_std"], values["dropout"]):
        return None
    return PerceptionSpec(values["latency"], values["noise_std"], values["dropout"])


def read_pose(report: Report, values: dict[str, Any] | None, duration: object) -> PoseReferenceSpec | None:
    """Check a pose reference block (keyframes or plate); None if absent or invalid."""
    if values is None or not ok(values):
        return None
    here = ("reference", "pose")
    given = [key for key in ("keyframes", "plate") if values[key] is not None]
    if len(given) != 1:
        report.error(here, f"give exactly one of keyframes or plate (given: {', '.join(given) or 'none'})")
        return None
    ik = values["ik"]
    if not ok(ik) or not ok(ik["iterations"], ik["damping"]):
        return None
    keyframes = plate = None
    if given == ["keyframes"]:
        keyframes = []
        previous = None
        for i, item in enumerate(values["keyframes"]):
            if not ok(item) or not ok(item["t"], item["position"], item["rpy_deg"]):
                return None
            if previous is not None and not item["t"] > previous:
                report.error(
                    (*here, "keyframes", i, "t"),
                    f"times must increase strictly: {fmt(item['t'])} follows {fmt(previous)}",
                )
            previous = item["t"]
            keyframes.append(
                PoseKeyframe(item["t"], item["position"], frozen_array(rotation_from_rpy_deg(item["rpy_deg"])))
            )
        if not keyframes:
            report.error((*here, "keyframes"), "expected at least one keyframe")
            return None
        keyframes = tuple(keyframes)
    else:
        block = values["plate"]
        trace = read_trace(report, (*here, "plate", "trace"), block["trace"], duration)
        markers = block["markers"]
        if trace is None or not ok(markers, block["offset"], block["up"]):
            return None
        present = trace.load().markers
        for j, name in enumerate(markers):
            if name not in present:
                report.error(
                    (*here, "plate", "markers", j), f"marker {name!r} is not in the trace{suggest(name, list(present))}"
                )
        if np.linalg.norm(block["up"]) < 1e-9:
            report.error((*here, "plate", "up"), "must be a non-zero vector")
            return None
        plate = PlateSpec(trace, tuple(markers), block["offset"], block["up"])
    return PoseReferenceSpec(keyframes, plate, ik["iterations"], ik["damping"])
