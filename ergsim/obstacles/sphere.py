"""Spheres: constraint (7) with repulsion (23)-(26) and DSM term (39); also a person's head."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints import SegmentObstacleConstraint
from ergsim.erg.geometry import point_segment
from ergsim.human import PartGeometry
from ergsim.keys import Positive, Vec3, key, spec
from ergsim.log import primitives
from ergsim.obstacles.kind import FAR_AWAY, MeshShape, Obstacle, ObstacleKind, Placement, Primitives

#: Spheres and cylinders, the people's parts included, are drawn translucent orange.
COLOR = (1.0, 0.55, 0.1, 0.5)
INFLUENCE_ALPHA = 0.12


class SphereConstraint(SegmentObstacleConstraint):
    """‖p^s_ij − c^s_j‖ ≥ r^s_j for every link i, with p^s_ij the point of link i closest to
    the centre (Appendix A, eqs. 44-47).

    Clearance of segment i: ‖p^s_ij − c^s‖ − r^s − r_i, m (r_i: the segment's capsule radius).

    Repulsion, eqs. (23)-(26), with the exact Jacobian of the closest point (footnote 2):
        v = p^s_ij − c^s,  J_p = (1 − λ) J_i + λ J_{i+1},
        ρ^s = Σ_i max((ζ − (‖p^s_ij − c^s‖ − r))/(ζ − δ), 0) · J_p† v / max(‖J_p† v‖, η)
    Margin, eq. (39): the least link clearance over the horizon.

    Args:
        center: c^s, m.  radius: r^s > 0, m.
    """

    kind = "sphere"

    def __init__(
        self,
        name: str,
        center: np.ndarray,
        radius: float,
        kappa: float,
        delta: float,
        zeta: float,
        eta: float = 1e-3,
        dsm: bool = True,
        body=None,
    ) -> None:
        super().__init__(name, kappa, delta, zeta, eta, dsm, body)
        self.move(center, radius)

    def move(self, center: np.ndarray, radius: float | None = None, *, checked: bool = False) -> None:
        """Move the sphere (dynamic obstacles): new centre (m) and optionally radius (m).

        ``checked=True`` takes ``center`` as it is, for a caller that has already made it a
        finite float array of shape (3,) (the body-part geometry, every control tick)."""
        self.center = center if checked else checks.vector(f"{self.name}.center", center, 3)
        if radius is not None:
            self.radius = checks.positive(f"{self.name}.radius", radius)

    def _closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        starts, ends = self.body_for(points).segments(points)
        lam, closest = point_segment(starts, ends, self.center)
        return lam, closest - self.center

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
class SphereSpec(Obstacle):
    """A ball of ``radius`` (m) about ``center`` (m); the rest as for :class:`Obstacle`."""

    center: Vec3 = key("m, base frame")
    radius: Positive = key("m")


def build(spec: SphereSpec, body=None) -> SphereConstraint:
    shape = {"kappa": spec.kappa, "delta": spec.delta, "zeta": spec.zeta, "eta": spec.eta, "dsm": spec.dsm}
    return SphereConstraint(spec.name, spec.center, spec.radius, body=body, **shape)


def mesh(sphere: SphereConstraint) -> MeshShape:
    radius = sphere.radius

    def create(pybullet, client: int) -> int:
        return pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=radius, physicsClientId=client)

    return MeshShape(("sphere", round(radius, 6)), create, tuple(sphere.center))


def draw(sphere: SphereConstraint, influence: bool) -> Primitives:
    """The ball (and the sphere of radius r + ζ, where repulsion starts)."""
    layers = [(sphere.radius, COLOR[3])] + ([(sphere.radius + sphere.zeta, INFLUENCE_ALPHA)] if influence else [])
    return Primitives(
        spheres=[primitives.sphere(sphere.center, 2.0 * r, primitives.rgba(COLOR, alpha)) for r, alpha in layers]
    )


def sample(rng: np.random.Generator, name: str, placement: Placement) -> dict:
    """A ball of 4-10 cm near the placement point (κ = 150, the paper's)."""
    radius = float(rng.uniform(0.04, 0.1))
    return {
        "name": name,
        "delta": placement.delta,
        "zeta": placement.zeta,
        "center": [round(float(v), 4) for v in placement.point + rng.normal(size=3) * 0.03],
        "radius": round(radius, 4),
        "kappa": 150.0,
    }


def body_part(name: str, radius: float, shape: dict, body=None) -> SphereConstraint:
    """A person's head: a sphere (paper Sec. V-E)."""
    return SphereConstraint(name, FAR_AWAY, radius, body=body, **shape)


def follow(sphere: SphereConstraint, geometry: PartGeometry) -> None:
    sphere.move(geometry.center, checked=True)


KIND = ObstacleKind("sphere", "spheres", SphereConstraint, SphereSpec, build, mesh, draw, sample, body_part, follow)
