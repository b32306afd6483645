"""Ground-truth clearances from PyBullet: the robot's collision meshes against each obstacle.

The ERG sees the robot as the segments between its joint origins; a user judges it by its
shell. This keeps a second, kinematic-only PyBullet world (the plant's world holds the robot
alone, so obstacles never touch the dynamics: the paper's walls are virtual) with a copy of
the robot and one static body per obstacle:

- a wall is a half-space (Bullet's static plane) whose normal points to the admissible side,
- a sphere is a sphere,
- a cylinder is the capsule around its axis segment, which is the shape the ERG's
  constraint (8) describes (points within r of the segment).

:meth:`MeshClearance.measure` poses the robot and returns, per obstacle, the signed distance
(m, negative when penetrating) between the closest pair of points.
"""

from __future__ import annotations

import numpy as np

from ergsim._pybullet import pybullet
from ergsim.erg.constraints import CylinderConstraint, ObstacleConstraint, SphereConstraint, WallConstraint
from ergsim.robot.description import JOINT_NAMES, PandaDescription

#: Beyond this distance (m) an obstacle is reported at this distance.
MAX_DISTANCE = 5.0


def _quaternion_from_z(axis: np.ndarray) -> list[float]:
    """The rotation taking +z onto the unit vector ``axis``, as (x, y, z, w)."""
    z = np.array([0.0, 0.0, 1.0])
    cross = np.cross(z, axis)
    dot = float(z @ axis)
    if np.linalg.norm(cross) < 1e-12:
        return [0.0, 0.0, 0.0, 1.0] if dot > 0 else [1.0, 0.0, 0.0, 0.0]
    quaternion = np.array([*cross, 1.0 + dot])
    return (quaternion / np.linalg.norm(quaternion)).tolist()


class MeshClearance:
    """Signed mesh distances between the Panda and a set of obstacles."""

    def __init__(self, description: PandaDescription, obstacles: list[ObstacleConstraint]) -> None:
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
        self._shapes: dict[str, tuple] = {}
        for obstacle in self.obstacles:
            self._add(obstacle)

    def _add(self, obstacle: ObstacleConstraint) -> None:
        c = self.client
        if isinstance(obstacle, WallConstraint):
            shape = pybullet.createCollisionShape(
                pybullet.GEOM_PLANE, planeNormal=(-obstacle.normal).tolist(), physicsClientId=c
            )
            position = (obstacle.offset * obstacle.normal).tolist()
            orientation = [0.0, 0.0, 0.0, 1.0]
            key = self._key(obstacle)
        elif isinstance(obstacle, SphereConstraint):
            shape = pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=obstacle.radius, physicsClientId=c)
            position, orientation = obstacle.center.tolist(), [0.0, 0.0, 0.0, 1.0]
            key = self._key(obstacle)
        elif isinstance(obstacle, CylinderConstraint):
            axis = obstacle.end - obstacle.start
            length = float(np.linalg.norm(axis))
            if length < 1e-9:
                shape = pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=obstacle.radius, physicsClientId=c)
                orientation = [0.0, 0.0, 0.0, 1.0]
            else:
                shape = pybullet.createCollisionShape(
                    pybullet.GEOM_CAPSULE, radius=obstacle.radius, height=length, physicsClientId=c
                )
                orientation = _quaternion_from_z(axis / length)
            position = (0.5 * (obstacle.start + obstacle.end)).tolist()
            key = self._key(obstacle)
        else:
            raise TypeError(f"no mesh shape for {type(obstacle).__name__}")
        body = pybullet.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=shape,
            basePosition=position,
            baseOrientation=orientation,
            physicsClientId=c,
        )
        self.bodies[obstacle.name] = body
        self._shapes[obstacle.name] = key

    @staticmethod
    def _key(obstacle: ObstacleConstraint) -> tuple:
        """What a shape is made of (to 1 µm): a change means rebuilding the body, not moving it."""
        if isinstance(obstacle, WallConstraint):
            return ("wall", *np.round(obstacle.normal, 9), round(obstacle.offset, 6))
        if isinstance(obstacle, SphereConstraint):
            return ("sphere", round(obstacle.radius, 6))
        return ("cylinder", round(obstacle.radius, 6), round(float(np.linalg.norm(obstacle.end - obstacle.start)), 6))

    def _sync(self, obstacle: ObstacleConstraint) -> None:
        """Follow an obstacle that moved (or changed size) since it was added."""
        key = self._key(obstacle)
        if key != self._shapes[obstacle.name]:
            pybullet.removeBody(self.bodies.pop(obstacle.name), physicsClientId=self.client)
            self._add(obstacle)
            return
        if isinstance(obstacle, SphereConstraint):
            position, orientation = obstacle.center.tolist(), [0.0, 0.0, 0.0, 1.0]
        elif isinstance(obstacle, CylinderConstraint):
            axis = obstacle.end - obstacle.start
            length = float(np.linalg.norm(axis))
            position = (0.5 * (obstacle.start + obstacle.end)).tolist()
            orientation = _quaternion_from_z(axis / length) if length >= 1e-9 else [0.0, 0.0, 0.0, 1.0]
        else:
            return
        pybullet.resetBasePositionAndOrientation(
            self.bodies[obstacle.name], position, orientation, physicsClientId=self.client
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
