"""The robot's link shapes for the 3-D scene: the URDF's collision geometry, meshes as binary STL.

Pinocchio parses the URDF the run used (its ``<collision>`` elements; the Panda's are the
collision meshes bundled with PyBullet, the same the plant simulates and the mesh clearances
measure) and loads each mesh (:func:`link_shapes`); :func:`stl` converts a mesh once into binary
STL (``model/stl``), which Foxglove's ModelPrimitive draws from the embedded bytes, so the log
needs no file outside itself. Each shape is placed in its link's frame, the frame ``/tf`` names,
so the scene draws it once, locked to that frame.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

#: STL media type (Foxglove's ModelPrimitive ``media_type``).
STL_MEDIA_TYPE = "model/stl"

_STL_TRIANGLE = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])


@dataclass(frozen=True)
class LinkShape:
    """One collision shape of a link, in the link's frame.

    Attributes:
        frame: the link's frame (a child frame of ``/tf``).
        name: the shape's name (Pinocchio's geometry object name, e.g. ``panda_link3_0``).
        pose: the shape's pose in the frame, 4×4, m.
        kind: ``mesh``, ``sphere``, ``box`` or ``cylinder``.
        vertices, triangles: a mesh's vertices (V, 3), m (scaled), and vertex indices (T, 3).
        size: a sphere's radius (1,), a box's edge lengths (3,), a cylinder's (radius, length), m.
    """

    frame: str
    name: str
    pose: np.ndarray
    kind: str
    vertices: np.ndarray | None = None
    triangles: np.ndarray | None = None
    size: np.ndarray | None = None


@functools.lru_cache(maxsize=4)
def link_shapes(urdf: str, exclude_frames: frozenset[str] = frozenset()) -> tuple[LinkShape, ...]:
    """The collision shapes of every link of ``urdf`` (text), except those of ``exclude_frames``.

    Loaded once per process and URDF (loading the meshes takes 40-70 ms here: the runs of a sweep
    or campaign in one worker share them); their arrays are read-only.

    Raises ValueError for a shape of a kind ergsim does not draw (a convex hull, a height field).
    """
    # deferred: coal and Pinocchio load only to read the URDF's meshes (import ergsim.log stays light)
    import coal
    import pinocchio as pin

    model = pin.buildModelFromXML(urdf)
    geometry = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.COLLISION)
    shapes = []
    for item in geometry.geometryObjects:
        frame = model.frames[item.parentFrame]
        if frame.name in exclude_frames:
            continue
        # item.placement is relative to the parent joint; the frame's placement too.
        pose = np.array((frame.placement.inverse() * item.placement).homogeneous)
        shape = item.geometry
        if isinstance(shape, coal.BVHModelBase):
            vertices = np.asarray(shape.vertices(), dtype=float) * np.asarray(item.meshScale, dtype=float)
            triangles = np.array(
                [[shape.tri_indices(i)[k] for k in range(3)] for i in range(shape.num_tris)], dtype=np.int64
            ).reshape(-1, 3)
            shapes.append(LinkShape(frame.name, item.name, pose, "mesh", vertices, triangles))
        elif isinstance(shape, coal.Sphere):
            shapes.append(LinkShape(frame.name, item.name, pose, "sphere", size=np.array([shape.radius])))
        elif isinstance(shape, coal.Box):
            shapes.append(LinkShape(frame.name, item.name, pose, "box", size=2.0 * np.asarray(shape.halfSide)))
        elif isinstance(shape, coal.Cylinder):
            size = np.array([shape.radius, 2.0 * shape.halfLength])
            shapes.append(LinkShape(frame.name, item.name, pose, "cylinder", size=size))
        else:
            raise ValueError(f"{item.name}: cannot draw a collision shape of type {type(shape).__name__}")
    for each in shapes:
        for array in (each.pose, each.vertices, each.triangles, each.size):
            if array is not None:
                array.flags.writeable = False
    return tuple(shapes)


def stl(vertices: np.ndarray, triangles: np.ndarray, header: str = "ergsim") -> bytes:
    """A binary STL of the mesh (vertices (V, 3) m, triangles (T, 3) indices), with each facet's
    unit normal (zero for a degenerate facet) and single-precision coordinates."""
    corners = np.asarray(vertices, dtype=float)[np.asarray(triangles, dtype=np.int64)]  # (T, 3, 3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 0)
    facets = np.zeros(len(corners), dtype=_STL_TRIANGLE)
    facets["normal"] = normals
    facets["vertices"] = corners
    head = header.encode()[:80].ljust(80, b" ")
    return head + np.uint32(len(facets)).tobytes() + facets.tobytes()


def read_stl(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """(normals (T, 3), corners (T, 3, 3)) of a binary STL, as float32 (tests, inspection)."""
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    if len(data) != 84 + count * _STL_TRIANGLE.itemsize:
        raise ValueError(f"a binary STL of {count} facets has {84 + count * 50} bytes, got {len(data)}")
    facets = np.frombuffer(data, dtype=_STL_TRIANGLE, count=count, offset=84)
    return facets["normal"].copy(), facets["vertices"].copy()
