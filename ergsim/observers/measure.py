"""What the observers of a tick read of the true state, computed once per control tick."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ergsim.erg.constraints import ObstacleConstraint
from ergsim.erg.native import compiled_obstacle, native_module, sync_obstacle
from ergsim.robot.model import RobotModel
from ergsim.sim.loop import ControlTick
from ergsim.sim.mesh_clearance import MeshClearance


class Measure:
    """Lazily computed, per-tick quantities of the true state, shared by the observers.

    Each quantity is computed on the first request for a tick and reused by the others for the
    same tick (the tick number ``k`` keys the cache); nothing is computed that no observer asks for.

    Args:
        robot: the robot (its own Pinocchio data is made here).
        true_obstacles: where the obstacles really are (static ones, people's true parts).
        perceived: people's body parts as the ERG perceives them, by name.
        mesh: PyBullet's collision-mesh clearances of the true obstacles, or None.
        compiled: compute the clearances with the compiled kernel's geometry
            (:class:`CompiledClearances`; the same method, parity-tested), as runs of the
            compiled ERG kernel do; the Python constraints' ``clearance`` otherwise.
        kernel: the compiled ERG kernel of the run, whose ``body_points`` (the same forward
            kinematics as :meth:`RobotData.body_points`, value for value, in one call) then
            gives the body points; None: the robot's Pinocchio data in Python.
    """

    def __init__(
        self,
        robot: RobotModel,
        true_obstacles: Sequence[ObstacleConstraint],
        perceived: dict[str, ObstacleConstraint],
        mesh: MeshClearance | None = None,
        compiled: bool = False,
        kernel=None,
    ) -> None:
        self.data = robot.create_data()
        self._body_points = kernel.body_points if kernel is not None else self.data.body_points
        self.true_obstacles = tuple(true_obstacles)
        self.true_names = [o.name for o in self.true_obstacles]
        self.perceived_obstacles = dict(perceived)
        self.mesh = mesh
        self._k: int | None = None
        self._cache: dict[str, object] = {}
        n_points = robot.body.n_points
        moving = [o.name in self.perceived_obstacles for o in self.true_obstacles]  # people's parts
        self._true = (
            CompiledClearances(self.true_obstacles, n_points, moving) if compiled and self.true_obstacles else None
        )
        self._perceived = (
            CompiledClearances(tuple(self.perceived_obstacles.values()), n_points)
            if compiled and self.perceived_obstacles
            else None
        )

    def _cached(self, tick: ControlTick, key: str, compute):
        if tick.k != self._k:
            self._k, self._cache = tick.k, {}
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]

    def points(self, tick: ControlTick) -> np.ndarray:
        """The robot's body points at the true q (p_1…p_{n+1} and the payload's centre), (P, 3), m."""
        return self._cached(tick, "points", lambda: self._body_points(tick.q))

    def clearance_values(self, tick: ControlTick) -> np.ndarray:
        """The body's clearance (segments less their capsules' radii) to every true obstacle, m
        (negative inside), in the order of ``true_obstacles``; the array is this tick's (read
        it, do not keep it)."""

        def compute() -> np.ndarray:
            if not self.true_obstacles:
                return np.zeros(0)
            points = self.points(tick)
            if self._true is not None:
                return self._true(points)
            return np.array([float(o.clearance(points)) for o in self.true_obstacles])

        return self._cached(tick, "clearance_values", compute)

    def clearances(self, tick: ControlTick) -> dict[str, float]:
        """:meth:`clearance_values` by obstacle name, m."""
        return self._cached(
            tick, "clearances", lambda: dict(zip(self.true_names, self.clearance_values(tick).tolist(), strict=True))
        )

    def perceived_clearances(self, tick: ControlTick) -> dict[str, float]:
        """Segment-model clearance of every perceived body part, m."""

        def compute() -> dict[str, float]:
            if not self.perceived_obstacles:
                return {}
            points = self.points(tick)
            if self._perceived is not None:
                return dict(zip(self.perceived_obstacles, self._perceived(points).tolist(), strict=True))
            return {name: float(o.clearance(points)) for name, o in self.perceived_obstacles.items()}

        return self._cached(tick, "perceived", compute)

    def mesh_clearances(self, tick: ControlTick) -> dict[str, float]:
        """PyBullet's collision-mesh clearance of every true obstacle, m ({} without a mesh world)."""
        return self._cached(tick, "mesh", lambda: self.mesh.measure(tick.q) if self.mesh is not None else {})


class CompiledClearances:
    """The least clearance of the body to each of ``obstacles`` (m), computed by the compiled
    kernel's geometry (``ergsim._native``) in one call; the current geometry of the obstacles
    that move (``moving``, default all: people's parts) is copied to it first."""

    def __init__(
        self, obstacles: Sequence[ObstacleConstraint], n_points: int, moving: Sequence[bool] | None = None
    ) -> None:

        self.native = native_module()
        self._sync = sync_obstacle
        self.obstacles = tuple(obstacles)
        self.names = [o.name for o in self.obstacles]
        self.compiled = [compiled_obstacle(o, n_points) for o in self.obstacles]
        moves = [True] * len(self.obstacles) if moving is None else list(moving)
        self._moving = [(o, twin) for o, twin, m in zip(self.obstacles, self.compiled, moves, strict=True) if m]
        self._out = np.zeros(len(self.obstacles))

    def __call__(self, points: np.ndarray) -> np.ndarray:
        for obstacle, twin in self._moving:
            self._sync(obstacle, twin)
        self.native.least_clearances(self.compiled, points, self._out)
        return self._out
