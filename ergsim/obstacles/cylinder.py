"""Cylinders: constraint (8) with repulsion (27)-(30) and DSM term (40); also a person's arms."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints import SegmentObstacleConstraint
from ergsim.erg.geometry import segment_segment
from ergsim.human import PartGeometry
from ergsim.keys import Positive, Vec3, key, spec
from ergsim.log import primitives
from ergsim.obstacles.kind import FAR_AWAY, MeshShape, Obstacle, ObstacleKind, Placement, Primitives
from ergsim.obstacles.sphere import COLOR, INFLUENCE_ALPHA
from ergsim.rotations import quaternion_z_to


class CylinderConstraint(SegmentObstacleConstraint):
    """‖p^c_ij − t^c_ij‖ ≥ r^c_j for every link i, with p^c_ij on link i and t^c_ij on the
    cylinder's axis segment c0 → c1 the closest pair (Appendix B, eqs. 48-52).

    As in the paper the cylinder is the set of points within r^c of its axis segment (its
    ends are rounded). Clearance of segment i: ‖p^c_ij − t^c_ij‖ − r^c − r_i, m (r_i: the
    segment's capsule radius).

    Repulsion, eqs. (27)-(30), with the exact Jacobian of the closest point (footnote 3):
        v = p^c_ij − t^c_ij,  J_p = (1 − λ) J_i + λ J_{i+1},
        ρ^c = Σ_i max((ζ − (‖v‖ − r))/(ζ − δ), 0) · J_p† v / max(‖J_p† v‖, η)
    Margin, eq. (40): the least link clearance over the horizon.

    Args:
        start, end: c0 and c1, the axis end points, m.  radius: r^c > 0, m.
    """

    kind = "cylinder"

    def __init__(
        self,
        name: str,
        start: np.ndarray,
        end: np.ndarray,
        radius: float,
        kappa: float,
        delta: float,
        zeta: float,
        eta: float = 1e-3,
        dsm: bool = True,
        body=None,
    ) -> None:
        super().__init__(name, kappa, delta, zeta, eta, dsm, body)
        self.move(start, end, radius)

    def move(self, start: np.ndarray, end: np.ndarray, radius: float | None = None, *, checked: bool = False) -> None:
        """Move the cylinder (dynamic obstacles): new axis end points (m), optionally radius (m).

        ``checked=True`` takes ``start`` and ``end`` as they are, for a caller that has already
        made them finite float arrays of shape (3,) (the body-part geometry, every control tick)."""
        if checked:
            self.start, self.end = start, end
        else:
            self.start = checks.vector(f"{self.name}.p0", start, 3)
            self.end = checks.vector(f"{self.name}.p1", end, 3)
        if radius is not None:
            self.radius = checks.positive(f"{self.name}.radius", radius)

    def _closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        starts, ends = self.body_for(points).segments(points)
        lam, _, on_link, on_axis = segment_segment(starts, ends, self.start, self.end)
        return lam, on_link - on_axis

    def closest_points(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """As a segment obstacle's; beside the axis (0 < μ < 1) the offset is perpendicular to
        it, so its rounding's axial part is dropped and the surface point is exactly the radius
        from the axis."""
        body = self.body_for(points)
        starts, ends = body.segments(points)
        _, mu, on_link, on_axis = segment_segment(starts, ends, self.start, self.end)
        offsets = on_link - on_axis
        distances = np.linalg.norm(offsets, axis=-1)
        i = int(np.argmin(distances - body.radii))
        offset = offsets[i]
        if 0.0 < mu[i] < 1.0:
            axis = self.end - self.start
            offset = offset - (offset @ axis) / (axis @ axis) * axis
        return self._surface_pair(on_link[i], on_axis[i], offset, float(distances[i]), body, i)

    def _fallback_direction(self) -> np.ndarray:
        """A unit vector perpendicular to the axis (any unit vector for a zero-length axis)."""
        axis = self.end - self.start
        helper = np.zeros(3)
        helper[int(np.argmin(np.abs(axis)))] = 1.0
        normal = np.cross(axis, helper)
        size = float(np.linalg.norm(normal))
        return normal / size if size > 0.0 else np.array([0.0, 0.0, 1.0])

    # The adapters of the layers below, dispatched on the constraint class: the mesh-clearance
    # world asks an obstacle for its shape, /scene for its drawing (this module's functions).
    def mesh(self) -> MeshShape:
        return mesh(self)

    def draw(self, influence: bool) -> Primitives:
        return draw(self, influence)

    def follow(self, geometry: PartGeometry) -> None:
        """Move to a person's body part (the environment, each tick)."""
        follow(self, geometry)


@spec
class CylinderSpec(Obstacle):
    """A capsule of ``radius`` (m) about the segment ``p0``-``p1`` (m); the rest as for :class:`Obstacle`."""

    p0: Vec3 = key("m, one end of the axis")
    p1: Vec3 = key("m, the other end")
    radius: Positive = key("m")


def build(spec: CylinderSpec, body=None) -> CylinderConstraint:
    shape = {"kappa": spec.kappa, "delta": spec.delta, "zeta": spec.zeta, "eta": spec.eta, "dsm": spec.dsm}
    return CylinderConstraint(spec.name, spec.p0, spec.p1, spec.radius, body=body, **shape)


def mesh(cylinder: CylinderConstraint) -> MeshShape:
    """The capsule around the axis segment (the shape constraint (8) describes); a sphere for a
    zero-length axis."""
    axis = cylinder.end - cylinder.start
    length = float(np.linalg.norm(axis))
    radius = cylinder.radius
    middle = tuple(0.5 * (cylinder.start + cylinder.end))
    if length < 1e-9:

        def sphere(pybullet, client: int) -> int:
            return pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=radius, physicsClientId=client)

        return MeshShape(("cylinder", round(radius, 6), round(length, 6)), sphere, middle)

    def capsule(pybullet, client: int) -> int:
        return pybullet.createCollisionShape(
            pybullet.GEOM_CAPSULE, radius=radius, height=length, physicsClientId=client
        )

    key = ("cylinder", round(radius, 6), round(length, 6))
    return MeshShape(key, capsule, middle, quaternion_z_to(axis))


def draw(cylinder: CylinderConstraint, influence: bool) -> Primitives:
    """The capsule: a cylinder along the axis and a sphere on each end (and the capsule of
    radius r + ζ, where repulsion starts)."""
    layers = [(cylinder.radius, COLOR[3])] + ([(cylinder.radius + cylinder.zeta, INFLUENCE_ALPHA)] if influence else [])
    drawn = Primitives()
    quaternion = quaternion_z_to(cylinder.end - cylinder.start)
    for r, alpha in layers:
        more_cylinders, more_spheres = primitives.capsule(
            cylinder.start.tolist(), cylinder.end.tolist(), r, quaternion, primitives.rgba(COLOR, alpha)
        )
        drawn.cylinders.extend(more_cylinders)
        drawn.spheres.extend(more_spheres)
    return drawn


def sample(rng: np.random.Generator, name: str, placement: Placement) -> dict:
    """A post of 3-6 cm radius and 0.2-0.6 m length through the placement point, in a random
    direction (κ = 150, the paper's)."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    half = rng.uniform(0.1, 0.3)
    point = placement.point
    return {
        "name": name,
        "delta": placement.delta,
        "zeta": placement.zeta,
        "p0": [round(float(v), 4) for v in point - half * axis],
        "p1": [round(float(v), 4) for v in point + half * axis],
        "radius": round(float(rng.uniform(0.03, 0.06)), 4),
        "kappa": 150.0,
    }


def body_part(name: str, radius: float, shape: dict, body=None) -> CylinderConstraint:
    """A person's upper or lower arm: a cylinder (paper Sec. V-E)."""
    return CylinderConstraint(name, FAR_AWAY, FAR_AWAY + [0.0, 0.0, 0.1], radius, body=body, **shape)


def follow(cylinder: CylinderConstraint, geometry: PartGeometry) -> None:
    cylinder.move(geometry.start, geometry.end, checked=True)


KIND = ObstacleKind(
    "cylinder", "cylinders", CylinderConstraint, CylinderSpec, build, mesh, draw, sample, body_part, follow
)
