"""The 3-D scene of the run log, as foxglove-sdk's typed messages (foxglove.SceneUpdate, foxglove.FrameTransforms).

Three SceneUpdate topics, each a layer Foxglove's 3D panel shows or hides (docs/log.md, "The
3-D scene"), and the frames they hang on:

- ``/tf`` (:func:`frame_transforms`, :func:`transforms`): the pose of every link frame in the
  robot's base frame, called ``world``, at every ERG tick;
- ``/scene/robot`` (:func:`robot_update`): the Panda's link meshes (the URDF's collision
  meshes, :mod:`ergsim.log.meshes`) and its payload, each entity locked to its link's frame:
  written once, moved by ``/tf``;
- ``/scene/body`` (:func:`body_update`): the ERG's body model, a capsule at its radius around each
  segment (thin for the paper's segment model), locked to the link frame that carries the segment:
  written once;
- ``/scene`` (:func:`scene_update`): what the ERG sees around the robot, in ``world``: each
  obstacle (people's parts too) as its kind draws it, and magenta lines from each obstacle's
  closest robot point to the obstacle, labelled with the clearance (like the paper's RViz view,
  Fig. 11). A SceneUpdate replaces the entities with the same id, so every call returns the
  whole of it.

Lengths are in m, times in s. Foxglove conventions
(https://docs.foxglove.dev/docs/visualization/message-schemas/): a pose is a position and a unit
quaternion (x, y, z, w); a cylinder stands along its local z axis, centred on its pose, with size
(diameter, diameter, height); a sphere's size is its diameter along each axis; colours (r, g, b,
a) in 0…1. Foxglove's messages have no null: the builders refuse what is not finite.

Each obstacle draws itself (its ``draw(influence)``: the drawing its kind's constraint class
defines, :mod:`ergsim.obstacles`, dispatched on the class, so this module imports no obstacle
kind and nothing of the ERG) and its distance line runs between the points its constraint
reports (its ``closest_points``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
from foxglove.messages import (
    Duration,
    FrameTransform,
    FrameTransforms,
    KeyValuePair,
    LinePrimitive,
    LinePrimitiveLineType,
    ModelPrimitive,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    TextPrimitive,
    Timestamp,
    Vector3,
)

from ergsim.errors import ParameterError
from ergsim.log import primitives
from ergsim.log.meshes import STL_MEDIA_TYPE, LinkShape, stl
from ergsim.log.primitives import Primitives
from ergsim.log.schemas import sec_nsec, time_stamp

#: Radius of a segment whose capsule has none (the paper's segment model), m: drawn thin, so the
#: skeleton the ERG measures to stays visible.
SKELETON_RADIUS = 0.01
#: Radius of the marker drawn for a payload of no size (a point mass), m.
PAYLOAD_MARKER_RADIUS = 0.02

#: Distance lines: width in screen pixels; labels: font height in screen pixels.
LINE_THICKNESS_PX = 2.0
FONT_SIZE_PX = 14.0

#: Colours (r, g, b, a), 0…1 (the obstacles' are their kinds').
BODY_COLOR = (0.3, 0.6, 1.0, 0.45)
MESH_COLOR = (0.85, 0.85, 0.87, 1.0)
PAYLOAD_COLOR = (0.9, 0.6, 0.1, 1.0)
DISTANCE_COLOR = (1.0, 0.0, 1.0, 1.0)

#: Entity ids of /scene besides the obstacles' names, and the prefixes of /scene/robot and /scene/body.
DISTANCES_ID = "distances"
ROBOT_ID = "robot"
PAYLOAD_ID = "payload"
BODY_ID = "body"

#: Frame of the robot's base, the parent of every /tf frame and the frame of /scene.
WORLD_FRAME = "world"


# -- pieces -------------------------------------------------------------------------------------


def _stamp(ns: int) -> Timestamp:
    return Timestamp(*sec_nsec(ns))


def _entity(
    ns: int,
    frame_id: str,
    entity_id: str,
    *,
    frame_locked: bool = False,
    metadata: Sequence[tuple[str, str]] = (),
    **primitives_by_kind: list,
) -> SceneEntity:
    """An entity that stays until replaced (lifetime 0)."""
    return SceneEntity(
        timestamp=_stamp(ns),
        frame_id=frame_id,
        id=entity_id,
        lifetime=Duration(0, 0),
        frame_locked=frame_locked,
        metadata=[KeyValuePair(key=key, value=value) for key, value in metadata],
        **primitives_by_kind,
    )


def _points(points: np.ndarray, name: str = "points") -> np.ndarray:
    """Points as a finite (m, 3) float array, m ≥ 1."""
    array = np.asarray(points, dtype=float)
    if array.ndim != 2 or array.shape[0] < 1 or array.shape[1] != 3:
        raise ParameterError(name, f"expected points as an (m, 3) array, got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ParameterError(name, "values must be finite")
    return array


def _pose_matrix(pose: Any, name: str) -> np.ndarray:
    """A 4×4 rigid transform (finite, orthonormal rotation of determinant 1 within 1e-6, last row
    0 0 0 1), or ParameterError."""
    array = np.asarray(pose, dtype=float)
    if array.shape != (4, 4) or not np.isfinite(array).all():
        raise ParameterError(name, f"expected a finite 4×4 pose, got shape {array.shape}")
    rotation = array[:3, :3]
    if (
        np.abs(rotation.T @ rotation - np.eye(3)).max() >= 1e-6
        or np.linalg.det(rotation) <= 0.0
        or np.any(array[3] != (0.0, 0.0, 0.0, 1.0))
    ):
        raise ParameterError(name, "not a rigid transform (4×4, orthonormal rotation)")
    return array


def _xyzquat(pose: np.ndarray) -> tuple[list[float], tuple[float, float, float, float]]:
    # deferred: rotations loads Pinocchio; import ergsim.log stays light
    from ergsim.rotations import quaternion_from_matrix

    return pose[:3, 3].tolist(), quaternion_from_matrix(pose[:3, :3])


class DrawnObstacle(Protocol):
    """What /scene needs of an obstacle: its name, kind name and ζ (m), its drawing, and the
    robot point and obstacle point of its clearance (the constraints of :mod:`ergsim.obstacles`)."""

    name: str
    kind: str
    zeta: float

    def draw(self, influence: bool) -> Primitives: ...

    def closest_points(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]: ...


def _drawn(obstacle: Any) -> DrawnObstacle:
    """``obstacle`` if it can be drawn (an obstacle constraint of a kind), else ParameterError."""
    if not all(callable(getattr(obstacle, name, None)) for name in ("draw", "closest_points")):
        raise ParameterError(
            "obstacles", f"cannot draw {obstacle!r}: expected an obstacle constraint of a kind of ergsim.obstacles"
        )
    drawn: DrawnObstacle = obstacle
    return drawn


def closest_pair(points: np.ndarray, obstacle: Any) -> tuple[np.ndarray, np.ndarray]:
    """The robot point and the obstacle point that realise the obstacle's clearance, m.

    For a wall (c·p ≤ d admissible), the robot point p_i with the least d − c·p_i and its
    projection on the plane c·p = d; for the other kinds, the point of the robot's segments
    nearest to the obstacle and the point of the obstacle's surface towards it. So
    ‖a − b‖ = |clearance|, whether the robot is outside or inside; never NaN.

    Args:
        points: the robot's points p_1…p_{n+1}, shape (n+1, 3), m (e.g. RobotData.joint_points).
        obstacle: an obstacle constraint of a kind of :mod:`ergsim.obstacles`.

    Returns:
        (a, b): the robot point and the obstacle point, each shape (3,), m.
    """
    array = _points(points)
    if array.shape[0] < 2:
        raise ParameterError("points", f"expected the robot's points p_1…p_(n+1), got {array.shape[0]}")
    robot_point, obstacle_point, _ = _drawn(obstacle).closest_points(array)
    return np.array(robot_point), np.array(obstacle_point)


# -- /scene ---------------------------------------------------------------------------------------


def _obstacle_entity(obstacle: DrawnObstacle, ns: int, frame_id: str, influence: bool) -> SceneEntity:
    drawn = obstacle.draw(influence)
    metadata = [("kind", obstacle.kind)]
    if influence:
        metadata.append(("zeta", f"{float(obstacle.zeta):.4f} m"))
    return _entity(
        ns,
        frame_id,
        str(obstacle.name),
        metadata=metadata,
        cubes=list(drawn.cubes),
        spheres=list(drawn.spheres),
        cylinders=list(drawn.cylinders),
    )


def _distances_entity(pairs: list[tuple[str, np.ndarray, np.ndarray, float]], ns: int, frame_id: str) -> SceneEntity:
    line_points = []
    texts = []
    metadata = []
    color = primitives.rgba(DISTANCE_COLOR)
    for name, robot_point, obstacle_point, clearance in pairs:
        a = primitives.finite(f"distances.{name}", np.asarray(robot_point, dtype=float).tolist())
        b = primitives.finite(f"distances.{name}", np.asarray(obstacle_point, dtype=float).tolist())
        line_points += [primitives.point(a), primitives.point(b)]
        middle = [0.5 * (u + v) for u, v in zip(a, b, strict=True)]
        texts.append(
            TextPrimitive(
                pose=primitives.pose(middle),
                billboard=True,
                font_size=FONT_SIZE_PX,
                scale_invariant=True,
                color=color,
                text=f"{name}: {clearance:.3f} m",
            )
        )
        metadata.append((name, f"{clearance:.4f} m"))
    lines = []
    if line_points:
        lines.append(
            LinePrimitive(
                type=LinePrimitiveLineType.LineList,
                pose=primitives.pose((0.0, 0.0, 0.0)),
                thickness=LINE_THICKNESS_PX,
                scale_invariant=True,
                points=line_points,
                color=color,
            )
        )
    return _entity(ns, frame_id, DISTANCES_ID, metadata=metadata, lines=lines, texts=texts)


def scene_update(
    t: float,
    points: np.ndarray,
    obstacles: Sequence[Any],
    frame_id: str = WORLD_FRAME,
    show_distances: bool = True,
    influence: bool = False,
) -> SceneUpdate:
    """What the ERG sees around the robot at simulation time t, as the ``/scene`` SceneUpdate.

    Entities (all in ``frame_id``, timestamp t, lifetime 0 = until replaced, not frame-locked):

    - one per obstacle, its id the obstacle's name, drawn by its kind (:mod:`ergsim.obstacles`):
      a sphere; a capsule (cylinder and end spheres) for a cylinder (a person's part); a box; a
      2 m × 2 m × 5 mm plate for a wall, centred on the point of its plane closest to the base,
      its thin axis along the normal. Translucent. With ``influence``, also the surface at the
      influence margin ζ (the plane c·p = d − ζ, radius r + ζ, the box grown by ζ), fainter;
    - ``distances`` (when ``show_distances``): one magenta LINE_LIST segment per obstacle from
      :func:`closest_pair`'s robot point to its obstacle point, a label "name: clearance m" at
      its middle, and metadata {obstacle name: "clearance m"} (signed clearance, 4 decimals).

    Deletions are empty: an entity left out of a later message (an obstacle no longer passed,
    distances switched off) stays in Foxglove until it is deleted.

    Args:
        t: simulation time, s (finite, ≥ 0).
        points: the robot's body points (p_1…p_{n+1}, then the body's extra points), shape
            (P, 3), m, in ``frame_id``.
        obstacles: obstacle constraints of the kinds of :mod:`ergsim.obstacles`, with unique
            names other than ``distances``.
        frame_id: the frame of every entity (the robot's base frame).
        show_distances: whether to include the ``distances`` entity.
        influence: whether to draw each obstacle's influence zone.

    Raises:
        ParameterError: bad t or points, an obstacle of no known kind, or a duplicate or
            reserved obstacle name.
    """
    _, ns = time_stamp(t)
    array = _points(points)
    drawn = [_drawn(obstacle) for obstacle in obstacles]
    names = [str(obstacle.name) for obstacle in drawn]
    if len(set(names)) != len(names) or DISTANCES_ID in names:
        raise ParameterError("obstacles", f"entity ids must be unique and not {DISTANCES_ID!r}, got names {names}")
    entities = [_obstacle_entity(obstacle, ns, frame_id, influence) for obstacle in drawn]
    if show_distances:
        pairs = [(name, *obstacle.closest_points(array)) for name, obstacle in zip(names, obstacles, strict=True)]
        entities.append(_distances_entity(pairs, ns, frame_id))
    return SceneUpdate(deletions=[], entities=entities)


# -- /scene/body and /scene/robot ------------------------------------------------------------------


def body_update(
    t: float, body: Any, points: np.ndarray, segment_frames: Sequence[tuple[str, np.ndarray]]
) -> SceneUpdate:
    """The ERG's body model as the ``/scene/body`` SceneUpdate: each segment's capsule, locked to
    the link frame that carries it.

    Each segment p_a → p_b of ``body`` (:class:`ergsim.robot.body.Body`) is a cylinder and two
    end spheres of its radius (:data:`SKELETON_RADIUS` for one of no radius: the paper's segment
    model; a zero-length segment, a payload, is one sphere), expressed in its frame from
    ``points`` and that frame's pose at the same configuration. One entity per frame, id
    ``body/<frame>``, frame-locked, lifetime 0, metadata: the model and each segment's radius.
    Written once: ``/tf`` moves it.

    Args:
        t: simulation time, s (finite, ≥ 0).
        body: the robot's body.
        points: its body points at some configuration, shape (P, 3), m, in the base frame.
        segment_frames: per segment, (frame id, the frame's 4×4 pose in the base frame at that
            configuration); the segment must be fixed in that frame.

    Raises:
        ParameterError: bad t, points, frames or poses.
    """
    # deferred: rotations loads Pinocchio; import ergsim.log stays light
    from ergsim.rotations import quaternion_z_to

    _, ns = time_stamp(t)
    array = _points(points)
    starts, ends = np.asarray(body.starts), np.asarray(body.ends)
    if array.shape[0] < body.n_points:
        raise ParameterError("points", f"the body spans {body.n_points} points, got {array.shape[0]}")
    if len(segment_frames) != len(starts):
        count = len(segment_frames)
        raise ParameterError("segment_frames", f"expected one frame per segment ({len(starts)}), got {count}")
    model = "segments (the paper's model)" if body.is_skeleton else "capsules at their radii"
    color = primitives.rgba(BODY_COLOR)
    grouped: dict[str, dict[str, list]] = {}
    for index, (a, b) in enumerate(zip(starts, ends, strict=True)):
        frame, pose = segment_frames[index]
        matrix = _pose_matrix(pose, f"segment_frames[{index}]")
        inverse = np.linalg.inv(matrix)
        start = (inverse[:3, :3] @ array[a] + inverse[:3, 3]).tolist()
        end = (inverse[:3, :3] @ array[b] + inverse[:3, 3]).tolist()
        radius = float(body.radii[index]) if body.radii[index] > 0.0 else SKELETON_RADIUS
        direction = [v - u for u, v in zip(start, end, strict=True)]
        cylinders, spheres = primitives.capsule(start, end, radius, quaternion_z_to(direction), color)
        entry = grouped.setdefault(str(frame), {"cylinders": [], "spheres": [], "metadata": [("model", model)]})
        entry["cylinders"] += cylinders
        entry["spheres"] += spheres
        entry["metadata"].append((body.label(index), f"radius {float(body.radii[index]):.4f} m"))
    entities = [
        _entity(
            ns,
            frame,
            f"{BODY_ID}/{frame}",
            frame_locked=True,
            metadata=entry["metadata"],
            cylinders=entry["cylinders"],
            spheres=entry["spheres"],
        )
        for frame, entry in grouped.items()
    ]
    return SceneUpdate(deletions=[], entities=entities)


def robot_update(
    t: float,
    shapes: Sequence[LinkShape],
    payload: tuple[str, Sequence[float], float, str] | None = None,
) -> SceneUpdate:
    """The robot itself as the ``/scene/robot`` SceneUpdate: its link shapes and its payload,
    each entity locked to its link's frame.

    Every mesh is a ModelPrimitive holding the mesh as binary STL (``model/stl``, drawn in
    :data:`MESH_COLOR`), a sphere, box or cylinder shape the matching primitive. One entity per
    frame, id ``robot/<frame>``, frame-locked, lifetime 0. The payload is a sphere of its radius
    (:data:`PAYLOAD_MARKER_RADIUS` for a point mass) at its centre of mass, entity ``payload``,
    metadata its description. Written once: ``/tf`` moves it.

    Args:
        t: simulation time, s (finite, ≥ 0).
        shapes: the links' shapes (:func:`ergsim.log.meshes.link_shapes`).
        payload: (frame id, centre of mass in that frame (m), radius (m, 0 for a point mass),
            description), or None.
    """
    # deferred: rotations loads Pinocchio; import ergsim.log stays light
    from ergsim.rotations import quaternion_z_to

    _, ns = time_stamp(t)
    color = primitives.rgba(MESH_COLOR)
    grouped: dict[str, dict[str, list]] = {}
    for shape in shapes:
        pose = _pose_matrix(shape.pose, f"shapes.{shape.name}.pose")
        position, quaternion = _xyzquat(pose)
        entry = grouped.setdefault(shape.frame, {"models": [], "spheres": [], "cubes": [], "cylinders": []})
        if shape.kind == "mesh":
            _points(shape.vertices, f"shapes.{shape.name}.vertices")
            entry["models"].append(
                ModelPrimitive(
                    pose=primitives.pose(position, quaternion),
                    scale=Vector3(x=1.0, y=1.0, z=1.0),
                    color=color,
                    override_color=True,
                    media_type=STL_MEDIA_TYPE,
                    data=stl(shape.vertices, shape.triangles, f"ergsim {shape.name}"),
                )
            )
        elif shape.kind == "sphere":
            center = (pose[:3, 3]).tolist()
            entry["spheres"].append(primitives.sphere(center, 2.0 * float(shape.size[0]), color))
        elif shape.kind == "box":
            entry["cubes"].append(primitives.cube(position, shape.size.tolist(), quaternion, color))
        elif shape.kind == "cylinder":
            radius, length = (float(v) for v in shape.size)
            axis = pose[:3, 2] * (0.5 * length)
            start, end = (pose[:3, 3] - axis).tolist(), (pose[:3, 3] + axis).tolist()
            entry["cylinders"].append(primitives.cylinder(start, end, 2.0 * radius, quaternion_z_to(axis), color))
        else:
            raise ParameterError(f"shapes.{shape.name}", f"unknown shape kind {shape.kind!r}")
    entities = [
        _entity(ns, frame, f"{ROBOT_ID}/{frame}", frame_locked=True, metadata=[("link", frame)], **entry)
        for frame, entry in grouped.items()
    ]
    if payload is not None:
        frame, center, radius, description = payload
        center = primitives.finite("payload.center", center)
        radius = float(radius)
        if not (math.isfinite(radius) and radius >= 0.0):
            raise ParameterError("payload.radius", f"must be finite and >= 0 m, got {radius!r}")
        drawn = radius if radius > 0.0 else PAYLOAD_MARKER_RADIUS
        entities.append(
            _entity(
                ns,
                str(frame),
                PAYLOAD_ID,
                frame_locked=True,
                metadata=[("payload", str(description)), ("radius", f"{radius:.4f} m")],
                spheres=[primitives.sphere(center, 2.0 * drawn, primitives.rgba(PAYLOAD_COLOR))],
            )
        )
    return SceneUpdate(deletions=[], entities=entities)


# -- /tf ------------------------------------------------------------------------------------------


def transforms(t: float, children: Sequence[str], xyzquat: np.ndarray, parent: str = WORLD_FRAME) -> FrameTransforms:
    """Frame poses at simulation time t as the ``/tf`` FrameTransforms, from positions and unit
    quaternions: ``xyzquat[i]`` = (x, y, z in m, qx, qy, qz, qw) of ``children[i]`` in ``parent``.

    The tree is flat: every child frame is given relative to ``parent`` (the robot's base frame).
    This is the per-ERG-tick path (Pinocchio's ``SE3ToXYZQUAT`` gives the rows); it checks that
    the values are finite and the names unique, not that the quaternions are unit ones
    (:func:`frame_transforms` checks rigid 4×4 poses).

    Raises:
        ParameterError: bad t, a value that is not finite, a shape other than (len(children), 7),
            a repeated child or the parent as a child.
    """
    _, ns = time_stamp(t)
    rows = np.asarray(xyzquat, dtype=float)
    if rows.shape != (len(children), 7):
        raise ParameterError("xyzquat", f"expected shape ({len(children)}, 7), got {rows.shape}")
    if not np.isfinite(rows).all():
        raise ParameterError("xyzquat", "values must be finite")
    if len(set(children)) != len(children) or parent in children:
        raise ParameterError("children", f"child frames must be unique and not {parent!r}, got {list(children)}")
    stamp = Timestamp(*sec_nsec(ns))  # one for all (each transform takes a copy)
    return FrameTransforms(
        transforms=[
            FrameTransform(
                timestamp=stamp,
                parent_frame_id=parent,
                child_frame_id=child,
                translation=Vector3(x=x, y=y, z=z),
                rotation=Quaternion(x=qx, y=qy, z=qz, w=qw),
            )
            for child, (x, y, z, qx, qy, qz, qw) in zip(children, rows.tolist(), strict=True)
        ]
    )


def frame_transforms(
    t: float, placements: Sequence[tuple[str, np.ndarray]], parent: str = WORLD_FRAME
) -> FrameTransforms:
    """Frame poses at simulation time t as the ``/tf`` FrameTransforms, from 4×4 poses.

    The tree is flat: every child frame is given relative to ``parent`` (the robot's base
    frame), translation in m and rotation as a unit quaternion (x, y, z, w) with w ≥ 0.

    Args:
        t: simulation time, s (finite, ≥ 0).
        placements: (child frame id, 4×4 homogeneous pose in the parent frame) pairs, e.g.
            :meth:`ergsim.robot.RobotData.link_placements`. Child ids must be unique and differ from ``parent``.
        parent: the parent frame id.

    Raises:
        ParameterError: bad t, a pose that is not a finite rigid transform (rotation
            orthonormal with determinant 1 within 1e-6, last row 0 0 0 1), a repeated child or
            the parent as a child.
    """
    children = [str(child) for child, _ in placements]
    rows = []
    for child, pose in placements:
        position, quaternion = _xyzquat(_pose_matrix(pose, f"placements.{child}"))
        rows.append([*position, *quaternion])
    return transforms(t, children, np.array(rows, dtype=float).reshape(len(children), 7), parent)
