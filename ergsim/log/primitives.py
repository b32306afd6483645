"""Foxglove 3-D primitives (foxglove-sdk's typed messages) for the scene: cubes, spheres, cylinders.

Lengths in m; a pose is a position and an orientation quaternion (x, y, z, w); a cylinder stands
along its local z axis, centred on its pose, with size (diameter, diameter, height); a sphere's
size is its diameter along each axis; a cube's size is its edge lengths; colours (r, g, b, a) in
0…1. The obstacle kinds (:mod:`ergsim.obstacles`) draw themselves with these; orientations are
given as quaternions so this module needs no rotation library.

Foxglove's messages have no null and the SDK accepts any float: :func:`finite` is the check the
builders run on what they are given.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from foxglove.messages import (
    Color,
    CubePrimitive,
    CylinderPrimitive,
    Point3,
    Pose,
    Quaternion,
    SpherePrimitive,
    Vector3,
)

from ergsim.errors import ParameterError


@dataclass
class Primitives:
    """The Foxglove primitives that draw one obstacle in /scene (an obstacle kind's ``draw``)."""

    cubes: list[CubePrimitive] = field(default_factory=list)
    spheres: list[SpherePrimitive] = field(default_factory=list)
    cylinders: list[CylinderPrimitive] = field(default_factory=list)


#: Segments shorter than this (m) have no cylinder (coincident Panda joint origins).
MIN_LENGTH = 1e-9

QuaternionXYZW = tuple[float, float, float, float]
IDENTITY: QuaternionXYZW = (0.0, 0.0, 0.0, 1.0)


def finite(name: str, values: Sequence[float]) -> list[float]:
    """``values`` as floats; ParameterError naming ``name`` if one is not finite."""
    out = [float(v) for v in values]
    if not all(math.isfinite(v) for v in out):
        raise ParameterError(name, f"must be finite, got {out}")
    return out


def xyz(p: Sequence[float]) -> Vector3:
    return Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def point(p: Sequence[float]) -> Point3:
    return Point3(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def rgba(color: Sequence[float], alpha: float | None = None) -> Color:
    return Color(r=color[0], g=color[1], b=color[2], a=color[3] if alpha is None else alpha)


def pose(position: Sequence[float], quaternion: Sequence[float] = IDENTITY) -> Pose:
    x, y, z, w = quaternion
    return Pose(position=xyz(position), orientation=Quaternion(x=float(x), y=float(y), z=float(z), w=float(w)))


def sphere(center: Sequence[float], diameter: float, color: Color) -> SpherePrimitive:
    return SpherePrimitive(pose=pose(center), size=xyz((diameter, diameter, diameter)), color=color)


def cube(center: Sequence[float], size: Sequence[float], quaternion: QuaternionXYZW, color: Color) -> CubePrimitive:
    """A box with edge lengths ``size`` (m) about ``center``, its axes rotated by ``quaternion``."""
    return CubePrimitive(pose=pose(center, quaternion), size=xyz(size), color=color)


def cylinder(
    start: Sequence[float], end: Sequence[float], diameter: float, quaternion: QuaternionXYZW, color: Color
) -> CylinderPrimitive:
    """A cylinder of the given diameter (m) from ``start`` to ``end``; ``quaternion`` takes +z
    along end − start."""
    middle = [0.5 * (a + b) for a, b in zip(start, end, strict=True)]
    return CylinderPrimitive(
        pose=pose(middle, quaternion),
        size=xyz((diameter, diameter, math.dist(start, end))),
        bottom_scale=1.0,
        top_scale=1.0,
        color=color,
    )


def capsule(
    start: Sequence[float], end: Sequence[float], radius: float, quaternion: QuaternionXYZW, color: Color
) -> tuple[list[CylinderPrimitive], list[SpherePrimitive]]:
    """(cylinders, spheres) of a capsule of ``radius`` (m) around segment start → end; a point
    gives one sphere."""
    if math.dist(start, end) <= MIN_LENGTH:
        return [], [sphere(start, 2.0 * radius, color)]
    return [cylinder(start, end, 2.0 * radius, quaternion, color)], [
        sphere(start, 2.0 * radius, color),
        sphere(end, 2.0 * radius, color),
    ]
