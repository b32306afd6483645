"""The Panda's fixed base (link 0): no controller can move it, so no obstacle may cut into it.

The ERG's body (:mod:`ergsim.robot.body`) starts at joint 1: the base does not move and the
paper's model has no segment below it, so nothing in a run keeps an obstacle out of it. An
obstacle that cuts into the base is a scene that no controller can pass (the mesh clearances
report the base inside it whatever the arm does). :func:`base_points` samples the surface of
the base's collision mesh (the one ``pybullet_data`` ships, as for the capsules): its vertices,
its edges' midpoints and its faces' centroids, in the base frame (the world's: the robot stands
at the origin), so that an obstacle crossing a face is found as well as one that swallows a
corner. Scenario validation and the campaigns' scene generators use it.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ergsim.robot.body import Body
from ergsim.robot.description import _mesh_dir

#: An obstacle counts as cutting into the base beyond this depth (m): a floor at z = 0 touches the
#: base's underside (its mesh reaches z = −3e-5 m) without cutting into it.
BASE_TOLERANCE = 0.001


@functools.lru_cache(maxsize=1)
def base_points() -> np.ndarray:
    """Points of the base's collision mesh surface, (P, 3), m, in the base frame."""
    path = Path(_mesh_dir()) / "link0.obj"
    vertices: list[list[float]] = []
    faces: list[list[int]] = []
    with path.open() as file:
        for line in file:
            if line.startswith("v "):
                vertices.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                faces.append([int(item.split("/")[0]) - 1 for item in line.split()[1:]])
    points = np.array(vertices)
    samples = [points]
    for face in faces:
        corners = points[face]
        samples.append(corners.mean(axis=0, keepdims=True))
        samples.append((corners + np.roll(corners, -1, axis=0)) / 2.0)
    result = np.unique(np.vstack(samples).round(9), axis=0)
    result.setflags(write=False)
    return result


@functools.lru_cache(maxsize=1)
def base_body() -> Body:
    """Each base point as a capsule of no size (a zero-length segment), for the obstacles'
    ``clearances``."""
    index = np.arange(base_points().shape[0])
    return Body(index, index, np.zeros(index.shape[0]))


def base_depth(build: Callable[[Body], Any]) -> float:
    """How deep an obstacle cuts into the base, m (≤ 0: it does not): ``build(body)`` makes the
    obstacle's constraint kept off ``body`` (an obstacle kind's ``build`` with its spec)."""
    obstacle = build(base_body())
    return float(-obstacle.clearances(base_points()).min())
