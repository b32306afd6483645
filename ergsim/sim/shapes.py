"""How an obstacle is shaped in PyBullet's mesh-clearance world (:mod:`ergsim.sim.mesh_clearance`):
a plain record, importable without PyBullet (the obstacle kinds build one; the world makes it)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class MeshShape:
    """An obstacle in PyBullet's mesh-clearance world (:class:`ergsim.sim.mesh_clearance.MeshClearance`).

    Attributes:
        key: what the shape is made of (sizes, to 1 µm): when it changes, the body is rebuilt
            rather than moved.
        create: ``create(pybullet, client)`` makes the collision shape and returns its id.
        position: where the body's origin is, m; orientation: its rotation (x, y, z, w).
        static: True if the shape never moves (walls): its pose is not refreshed.
    """

    key: tuple[Any, ...]
    create: Callable[[Any, int], int]
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    static: bool = False
