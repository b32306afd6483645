"""Ground-truth clearances from PyBullet: the robot's collision meshes against each obstacle.

The ERG sees the robot as the segments between its joint origins; a user judges it by its
shell. This keeps a second, kinematic-only PyBullet world (the plant's world holds the robot
alone, so obstacles never touch the dynamics: the paper's walls are virtual) with a copy of
the robot and one static body per obstacle, shaped as the obstacle says (its ``mesh()``, a
:class:`ergsim.sim.shapes.MeshShape`, defined by its kind's constraint class in :mod:`ergsim.obstacles`: a wall is
Bullet's static plane, a sphere a sphere, a cylinder the capsule around its axis segment, a box
a box).

:meth:`MeshClearance.measure` poses the robot and returns, per obstacle, the signed distance
(m, negative when penetrating) between the closest pair of points.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from ergsim._pybullet import pybullet
from ergsim.robot.description import JOINT_NAMES, PandaDescription
from ergsim.sim.shapes import MeshShape

#: Beyond this distance (m) an obstacle is reported at this distance.
MAX_DISTANCE = 5.0


class MeshedObstacle(Protocol):
    """What the mesh-clearance world needs of an obstacle: its name and its current shape."""

    name: str

    def mesh(self) -> MeshShape: ...


class MeshClearance:
    """Signed mesh distances between the Panda and a set of obstacles (which may move)."""

    def __init__(self, description: PandaDescription, obstacles: Sequence[MeshedObstacle]) -> None:
        self.client = pybullet.connect(pybullet.DIRECT)
        c = self.client
        self.robot = pybullet.loadURDF(str(description.urdf_path()), useFixedBase=True, physicsClientId=c)
        index = {
            pybullet.getJointInfo(self.robot, j, physicsClientId=c)[1].decode(): j
            for j in range(pybullet.getNumJoints(self.robot, physicsClientId=c))
        }
        self.joint_indices = [index[name] for name in JOINT_NAMES]
        self.obstacles = list(obstacles)
        self.bodies: dict[str, int] = {}
        self._shapes: dict[str, MeshShape] = {}
        for obstacle in self.obstacles:
            self._add(obstacle, obstacle.mesh())

    def _add(self, obstacle: MeshedObstacle, shape: MeshShape) -> None:
        c = self.client
        body = pybullet.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=shape.create(pybullet, c),
            basePosition=list(shape.position),
            baseOrientation=list(shape.orientation),
            physicsClientId=c,
        )
        self.bodies[obstacle.name] = body
        self._shapes[obstacle.name] = shape

    def _sync(self, obstacle: MeshedObstacle) -> None:
        """Follow an obstacle that moved (or changed size) since it was added."""
        previous = self._shapes[obstacle.name]
        if previous.static:
            return
        shape = obstacle.mesh()
        if shape.key != previous.key:
            pybullet.removeBody(self.bodies.pop(obstacle.name), physicsClientId=self.client)
            self._add(obstacle, shape)
            return
        pybullet.resetBasePositionAndOrientation(
            self.bodies[obstacle.name], list(shape.position), list(shape.orientation), physicsClientId=self.client
        )

    def measure(self, q: np.ndarray) -> dict[str, float]:
        """Signed mesh clearance (m) of each obstacle with the robot at ``q`` (rad)."""
        c = self.client
        for index, angle in zip(self.joint_indices, q, strict=True):
            pybullet.resetJointState(self.robot, index, float(angle), physicsClientId=c)
        clearances = {}
        for obstacle in self.obstacles:
            self._sync(obstacle)
            points = pybullet.getClosestPoints(self.robot, self.bodies[obstacle.name], MAX_DISTANCE, physicsClientId=c)
            clearances[obstacle.name] = min((p[8] for p in points), default=MAX_DISTANCE)
        return clearances

    def close(self) -> None:
        if self.client is not None:
            pybullet.disconnect(physicsClientId=self.client)
            self.client = None
