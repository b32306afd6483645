"""What moves around the robot: humans from marker traces, their perception, pose references.

SI units, degrees only in ``_deg`` keys; examples in docs/scenarios.md. Traces are read once, by
the semantic pass (a bad trace is bad input, exit 2), and cached for the run.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import PlainValidator

from ergsim.errors import excerpt
from ergsim.human import TraceError, keyframe_trace, read_c3d_trace, read_csv_trace
from ergsim.keys import (
    Flag,
    Integer,
    Items,
    KeyPath,
    Names,
    NonNegative,
    Number,
    Positive,
    Real,
    Spec,
    Text,
    Vec3,
    fail,
    frozen_array,
    increasing,
    key,
    spec,
    walk,
)
from ergsim.rotations import rotation_from_rpy_deg


def _labels(value: object) -> dict[str, str]:
    if not isinstance(value, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in value.items()):
        fail("expected a mapping of scenario marker names to file labels (strings)")
    return dict(value)


@spec
class FrameSpec(Spec):
    """The capture frame in the robot base frame."""

    translation: Vec3 = key("m, the capture origin in the base frame", (0.0, 0.0, 0.0))
    rpy_deg: Vec3 = key("deg, roll, pitch, yaw of the capture frame (URDF convention)", (0.0, 0.0, 0.0))


@spec
class MarkerKeyframe(Spec):
    """From ``t`` (s) on (minimum-jerk in between), the markers are at these positions (m)."""

    t: NonNegative = key("s")
    markers: dict[str, Vec3] = key("m, marker name: position in the capture frame")


def trace_files(resolved: Any) -> list[tuple[tuple[str | int, ...], str]]:
    """(key path, file) of every trace file of a scenario document: ``(("humans", 0, "trace", "csv"), "op.csv")``."""
    traces = [(path, item) for path, item in walk(resolved) if path and path[-1] == "trace" and isinstance(item, dict)]
    found = [((*path, k), item[k]) for path, item in traces for k in ("csv", "c3d") if isinstance(item.get(k), str)]
    return sorted(found, key=lambda entry: [str(p) for p in entry[0]])


@spec
class TraceSpec(Spec):
    """A marker trace in its capture ``frame``: exactly one of ``csv``, ``c3d`` (files, absolute once
    loaded) or ``keyframes`` (``kind``)."""

    csv: Text() = key("a CSV file (columns time, <label>_x, _y, _z), relative to the file that says it", None)
    c3d: Text() = key("a C3D file (Vicon Nexus export), relative to the file that says it", None)
    keyframes: Items(MarkerKeyframe) = key("marker positions at times, minimum-jerk in between", None)
    units: Text(choices=("m", "mm")) = key("csv only: the units of the file (a C3D file says its own)", "m")
    markers: Annotated[dict[str, str], PlainValidator(_labels)] = key(
        "scenario name: file label (none: the file's)", None
    )
    frame: FrameSpec = key("the capture frame -> robot base", {})
    max_gap: NonNegative = key("s, how long an occluded marker is held before it is lost", 0.1)
    speed: Positive = key("playback speed: 2 plays the trace twice as fast (its times halved), 0.5 half as fast", 1.0)
    start: NonNegative = key(
        "s, the trace's own time at the run's start: 5 skips its first 5 s (before speed: 5 s of the file)", 0.0
    )

    @property
    def given(self) -> list[str]:
        return [kind for kind in ("csv", "c3d", "keyframes") if getattr(self, kind) is not None]

    @property
    def kind(self) -> str:
        return self.given[0]

    @property
    def path(self) -> Path | None:
        """The trace file (absolute), None for keyframes."""
        return None if self.kind == "keyframes" else Path(getattr(self, self.kind))

    def load(self):
        """The trace in the robot base frame (a :class:`ergsim.human.MarkerTrace`), cached."""
        path = None if self.path is None else str(self.path)
        mtime = 0.0
        if path is not None:
            try:
                mtime = os.stat(path).st_mtime
            except OSError as error:
                raise TraceError(path, None, f"cannot read the file: {error.strerror}") from error
        markers = None if self.markers is None else tuple(sorted(self.markers.items()))
        keyframes = None
        if self.keyframes is not None:
            keyframes = tuple(
                (k.t, tuple((name, tuple(float(v) for v in p)) for name, p in k.markers.items()))
                for k in self.keyframes
            )
        trace = _cached_trace(self.kind, path, mtime, self.units, markers, keyframes)
        frame = rotation_from_rpy_deg(self.frame.rpy_deg), self.frame.translation
        return trace.transformed(*frame).started_at(self.start).played_at(self.speed)

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        if len(self.given) != 1:
            yield (), f"give exactly one of csv, c3d or keyframes (given: {', '.join(self.given) or 'none'})"


@functools.lru_cache(maxsize=32)
def _cached_trace(kind: str, path: str | None, mtime: float, units: str, markers: tuple | None, keyframes):
    mapping = dict(markers) if markers is not None else None
    if kind == "csv":
        return read_csv_trace(path, mapping, units=units)
    if kind == "c3d":
        return read_c3d_trace(path, mapping)
    return keyframe_trace([(t, dict(positions)) for t, positions in keyframes])


@spec
class BodyPart(Spec):
    """A body part as an obstacle (defaults: the paper's); the keys of each part come first."""

    delta: NonNegative = key("m, static margin δ", 0.01, kw_only=True)
    zeta: Positive = key("m, influence distance ζ", 0.40, kw_only=True)
    kappa: Positive = key("DSM gain κ", 150.0, kw_only=True)
    eta: Positive = key("m, repulsion smoothing η", 0.001, kw_only=True)
    dsm: Flag = key("whether the part takes part in the DSM", True, kw_only=True)

    MARKERS: ClassVar[tuple[str, ...]] = ()

    @property
    def markers(self) -> tuple[str, ...]:
        return tuple(getattr(self, name) for name in self.MARKERS)

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        if len(self.MARKERS) == 2 and self.markers[0] == self.markers[1]:
            first, second = self.MARKERS
            same = f"must differ from the {first} marker ({excerpt(self.markers[0])})"
            yield (second,), f"{same}: the cylinder runs from one to the other"


@spec
class HeadSpec(BodyPart):
    """The head: a sphere of ``radius`` (m) about its marker."""

    marker: Text() = key("the marker on the head (a scenario marker name)")
    radius: Positive = key("m", 0.10)

    MARKERS: ClassVar[tuple[str, ...]] = ("marker",)


@spec
class UpperArmSpec(BodyPart):
    """The upper arm: a cylinder of ``radius`` (m) from the shoulder marker to the elbow marker."""

    shoulder: Text() = key("the shoulder marker")
    elbow: Text() = key("the elbow marker")
    radius: Positive = key("m", 0.05)

    MARKERS: ClassVar[tuple[str, ...]] = ("shoulder", "elbow")


@spec
class LowerArmSpec(BodyPart):
    """The lower arm: a cylinder of ``radius`` (m) from the elbow marker to the wrist, which is
    ``wrist_shift`` m beyond the forearm marker along the forearm."""

    elbow: Text() = key("the elbow marker")
    forearm: Text() = key("the forearm marker")
    wrist_shift: NonNegative = key("m, from the forearm marker to the wrist, along the forearm")
    radius: Positive = key("m", 0.05)

    MARKERS: ClassVar[tuple[str, ...]] = ("elbow", "forearm")


@dataclass(frozen=True)
class HumanPartSpec:
    """One body part (``head``, ``upper_arm``, ``lower_arm``) as the obstacle ``<human>_<part>``;
    its other attributes are those of its ``block`` (``wrist_shift`` None but for the lower arm)."""

    name: str
    part: str
    block: BodyPart

    def __getattr__(self, key: str) -> Any:
        if key.startswith("_") or key == "block":
            raise AttributeError(key)
        return getattr(self.block, key, None) if key == "wrist_shift" else getattr(self.block, key)


PART_SPECS = {"head": HeadSpec, "upper_arm": UpperArmSpec, "lower_arm": LowerArmSpec}
PARTS = tuple(PART_SPECS)
HumanName = Text(pattern=r"[A-Za-z0-9-]+", why=" (it prefixes the obstacle names <human>_<part>)")


@spec
class HumanSpec(Spec):
    """A person: a marker trace and the body parts the ERG avoids (at least one)."""

    name: HumanName = key("names the person's obstacles <name>_head, <name>_upper_arm, <name>_lower_arm")
    trace: TraceSpec = key("where the person's markers are")
    head: HeadSpec = key("the head as an obstacle", None)
    upper_arm: UpperArmSpec = key("the upper arm as an obstacle", None)
    lower_arm: LowerArmSpec = key("the lower arm as an obstacle", None)

    @functools.cached_property
    def parts(self) -> tuple[HumanPartSpec, ...]:
        """The body parts given, as obstacles."""
        blocks = {name: getattr(self, name) for name in PARTS}
        return tuple(HumanPartSpec(f"{self.name}_{name}", name, block) for name, block in blocks.items() if block)

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        if not any(getattr(self, name) for name in PARTS):
            yield (), "give at least one body part: head, upper_arm or lower_arm"


@spec
class PerceptionSpec(Spec):
    """Perception of moving obstacles and plates; its rate is ``rates.perception``."""

    latency: NonNegative = key("s", 0.0)
    noise_std: NonNegative = key("m, Gaussian per marker coordinate (seeded)", 0.0)
    dropout: Number(ge=0, lt=1, why=" (a probability)") = key("probability that a whole sample is lost", 0.0)


@spec
class PlateSpec(Spec):
    """A hand-held plate whose pose, ``offset`` along its normal, is the reference (paper Sec. V-D2)."""

    trace: TraceSpec = key("where the plate's markers are")
    markers: Names(3, "marker names") = key("at least 3 marker names on the plate")
    offset: Real = key("m, along the plate normal", 0.25)
    up: Vec3 = key("the side the plate normal points to (base frame)", (0.0, 0.0, 1.0))

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        if np.linalg.norm(self.up) < 1e-9:
            yield ("up",), "must be a non-zero vector"


@spec
class PoseKeyframe(Spec):
    """The end-effector pose from ``t`` (base frame); minimum-jerk position and slerp in between."""

    t: NonNegative = key("s")
    position: Vec3 = key("m, base frame")
    rpy_deg: Vec3 = key("deg, roll, pitch, yaw (URDF convention)")

    @functools.cached_property
    def rotation(self) -> np.ndarray:
        return frozen_array(rotation_from_rpy_deg(self.rpy_deg))


@spec
class IKSpec(Spec):
    """The IK that turns a pose into q_r each perception tick (damped least squares)."""

    iterations: Integer(ge=1, le=10_000, why=" (they run every perception tick)") = key(
        "Newton-Raphson iterations per tick", 20
    )
    damping: Positive = key("damping of the least squares", 1e-3)


@spec
class PoseReferenceSpec(Spec):
    """An end-effector pose reference (``keyframes`` or ``plate``) and the IK that turns it into q_r."""

    keyframes: Items(PoseKeyframe) = key("the pose at times", None)
    plate: PlateSpec = key("a hand-held plate whose pose is the reference", None)
    ik: IKSpec = key("the IK", {})

    @property
    def ik_iterations(self) -> int:
        return self.ik.iterations

    @property
    def ik_damping(self) -> float:
        return self.ik.damping

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        given = [name for name in ("keyframes", "plate") if getattr(self, name) is not None]
        if len(given) != 1:
            yield (), f"give exactly one of keyframes or plate (given: {', '.join(given) or 'none'})"
        elif self.keyframes is not None:
            if not self.keyframes:
                yield ("keyframes",), "expected at least one keyframe"
            yield from increasing(self.keyframes, "keyframes", "times")
