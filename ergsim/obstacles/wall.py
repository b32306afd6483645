"""Walls: planar virtual walls, constraint (6) with repulsion (19)-(22) and DSM term (38)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pydantic

from ergsim import checks
from ergsim.erg.constraints import ObstacleConstraint
from ergsim.keys import KeyPath, Real, Vec3, frozen_array, key, spec
from ergsim.log import primitives
from ergsim.obstacles.kind import MeshShape, Obstacle, ObstacleKind, Placement, Primitives
from ergsim.robot.model import Configuration
from ergsim.rotations import quaternion_z_to

#: A wall is drawn as a square plate of this edge (m) and thickness (m), centred on the point of
#: its plane closest to the robot base.
DRAWN_SIZE = 2.0
DRAWN_THICKNESS = 0.005
COLOR = (0.45, 0.55, 0.68, 0.4)
INFLUENCE_ALPHA = 0.12


class WallConstraint(ObstacleConstraint):
    """c^w · p_i ≤ d^w for every body point (p_1…p_{n+1} and the payload's centre).

    Clearance of point i: d^w − c^w · p_i − r_i (m), positive on the admissible side, with r_i
    the largest radius of the capsules ending at p_i (0 in the paper's model). For a capsule the
    least clearance is at an end point, so the points suffice.

    Repulsion, eqs. (19)-(22): with v^w = −c^w,
        ρ^w = Σ_{i=2}^{n+1} max((ζ − (d − c·p_{v,i}))/(ζ − δ), 0) · J_i† v / max(‖J_i† v‖, η)
    Margin, eq. (38): min over the horizon and points of d − c·p̂_i. The paper writes the
    absolute value ‖d − c·p̂‖; the signed distance is used so that a predicted crossing
    gives a negative margin (and Δ = 0), which is what the DSM is for.

    Args:
        normal: unit normal c^w pointing into the forbidden side (normalised here).
        offset: d^w, the plane's distance from the base along c^w, m.
    """

    kind = "wall"
    per_point = True

    def __init__(
        self,
        name: str,
        normal: np.ndarray,
        offset: float,
        kappa: float,
        delta: float,
        zeta: float,
        eta: float = 1e-3,
        dsm: bool = True,
        body=None,
    ) -> None:
        super().__init__(name, kappa, delta, zeta, eta, dsm, body)
        self.set_plane(normal, offset)

    def set_plane(self, normal: np.ndarray, offset: float) -> None:
        """Move the wall (dynamic obstacles): new unit normal and offset (m)."""
        self.normal = checks.unit_vector(f"{self.name}.normal", normal)
        self.offset = checks.scalar(f"{self.name}.d", offset)

    def clearances(self, points: np.ndarray) -> np.ndarray:
        return self.offset - points @ self.normal - self.body_for(points).point_radii

    def repulsion_terms(self, config: Configuration) -> np.ndarray:
        amplitude = self._amplitude(self.clearances(config.points))
        amplitude[0] = 0.0  # the base joint p_1 is left out, eq. (22)
        if not np.any(amplitude):  # out of the influence margin: no Jacobians needed
            return np.zeros((amplitude.shape[0], config.q.shape[0]))
        pinvs = config.jacobian_pinvs
        directions = np.broadcast_to(-self.normal, (pinvs.shape[0], 3))
        return amplitude[:, None] * self._unit_joint_direction(pinvs, directions)

    def closest_points(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """The surface point p_i + r_i c of the body point with the least clearance, and its
        projection on the plane c·p = d."""
        clearances = self.clearances(points)
        i = int(np.argmin(clearances))
        surface = points[i] + self.body_for(points).point_radii[i] * self.normal
        return surface, surface + clearances[i] * self.normal, float(clearances[i])

    # The adapters of the layers below, dispatched on the constraint class: the mesh-clearance
    # world asks an obstacle for its shape, /scene for its drawing (this module's functions).
    def mesh(self) -> MeshShape:
        return mesh(self)

    def draw(self, influence: bool) -> Primitives:
        return draw(self, influence)


@spec
class WallSpec(Obstacle):
    """The half-space c·p > d is forbidden: unit ``normal`` c pointing into it (given as a
    vector, or as ``normal_deg``: c = [cos, sin, 0]), offset ``d`` (m)."""

    normal: Vec3 = key("the normal pointing into the forbidden side (normalised)", None)
    d: Real = key("m, offset")
    normal_deg: Real = key("deg, the normal's direction in the base xy plane, instead of normal", None)

    @pydantic.model_validator(mode="after")
    def _unit_normal(self) -> WallSpec:
        """``normal`` becomes the unit normal (kept as it is if unit to 1e-12, so that the resolved
        scenario reloads to the same bits)."""
        if self.normal_deg is not None and self.normal is None:
            object.__setattr__(self, "normal", _deg_normal(self.normal_deg))
        elif self.normal is not None and self.normal_deg is None:
            norm = float(np.linalg.norm(self.normal))
            if norm > 1e-9 and abs(norm - 1.0) > 1e-12:
                object.__setattr__(self, "normal", frozen_array(self.normal / norm))
        return self

    def plain(self, data: dict[str, Any]) -> dict[str, Any]:
        """``normal`` is not written when it comes from ``normal_deg``."""
        return {k: v for k, v in super().plain(data).items() if not (k == "normal" and self.normal_deg is not None)}

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        given = [name for name in ("normal", "normal_deg") if getattr(self, name) is not None]
        if len(given) == 2 and np.allclose(self.normal, _deg_normal(self.normal_deg), rtol=0.0, atol=1e-12):
            given = ["normal_deg"]  # the normal is the one normal_deg gives (validated again)
        if len(given) != 1:
            both = "both normal and normal_deg are given" if given else "neither normal nor normal_deg is given"
            yield (), f"give exactly one of normal (3 values) or normal_deg (degrees): {both}"
        elif self.normal_deg is None and np.linalg.norm(self.normal) < 1e-9:
            yield ("normal",), "must be a non-zero vector, got [0, 0, 0]"


def _deg_normal(degrees: float) -> np.ndarray:
    angle = math.radians(degrees)
    return frozen_array([math.cos(angle), math.sin(angle), 0.0])


def build(spec: WallSpec, body=None) -> WallConstraint:
    return WallConstraint(spec.name, spec.normal, spec.d, spec.kappa, spec.delta, spec.zeta, spec.eta, spec.dsm, body)


def mesh(wall: WallConstraint) -> MeshShape:
    """Bullet's static plane, its normal pointing to the admissible side."""
    normal = (-wall.normal).tolist()

    def create(pybullet, client: int) -> int:
        return pybullet.createCollisionShape(pybullet.GEOM_PLANE, planeNormal=normal, physicsClientId=client)

    key = ("wall", *np.round(wall.normal, 9), round(wall.offset, 6))
    return MeshShape(key, create, tuple(wall.offset * wall.normal), static=True)


def _plate(wall: WallConstraint, offset: float, alpha: float) -> dict:
    """The plane c·p = offset as a thin square plate centred on offset · c."""
    size = (DRAWN_SIZE, DRAWN_SIZE, DRAWN_THICKNESS)
    return primitives.cube(offset * wall.normal, size, quaternion_z_to(wall.normal), primitives.rgba(COLOR, alpha))


def draw(wall: WallConstraint, influence: bool) -> Primitives:
    """A 2 m × 2 m × 5 mm plate on the plane (and the plane c·p = d − ζ, where repulsion starts)."""
    cubes = [_plate(wall, wall.offset, COLOR[3])]
    if influence:
        cubes.append(_plate(wall, wall.offset - wall.zeta, INFLUENCE_ALPHA))
    return Primitives(cubes=cubes)


def sample(rng: np.random.Generator, name: str, placement: Placement) -> dict:
    """A wall through the placement point, its normal pointing away from where that link point
    started (κ = 100, the paper's)."""
    normal = placement.point - placement.start_point + rng.normal(size=3) * 0.05
    normal /= np.linalg.norm(normal)
    return {
        "name": name,
        "delta": placement.delta,
        "zeta": placement.zeta,
        "normal": [round(float(v), 6) for v in normal],
        "d": round(float(normal @ placement.point), 4),
        "kappa": 100.0,
    }


KIND = ObstacleKind("wall", "walls", WallConstraint, WallSpec, build, mesh, draw, sample)
