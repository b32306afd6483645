"""Boxes: oriented boxes (tables, shelves, fixtures) the robot's links must keep clear of.

Not one of the paper's obstacles; built like its sphere and cylinder constraints (7)-(8): the
clearance of link i is the signed distance of the segment p_i → p_{i+1} to the box, with the
repulsion (23)-(30) of a segment obstacle along the unit direction from the box to the link's
closest point, and the DSM margin (39)-(40): the least link clearance over the horizon.

The segment–box distance is exact: along a segment the signed distance to a convex set is a
convex function of the segment parameter λ, piecewise quadratic outside the box (the set of
axes the point is beyond changes only where a coordinate crosses a face plane) and piecewise
linear inside it (the nearest face changes where two faces are equally near, or where a
coordinate crosses the centre plane). Its minimum over [0, 1] therefore lies at λ = 0 or 1, at a
face-plane or centre-plane crossing, where two faces are equally near, or at the stationary
point of one of the quadratic pieces; :func:`segment_box` evaluates the signed distance at all
these candidates and keeps the least, so no iteration or tolerance is involved.
"""

from __future__ import annotations

import itertools

import numpy as np

from ergsim import checks
from ergsim.erg.constraints import ObstacleConstraint
from ergsim.keys import Vec3, Vector, key, spec
from ergsim.log import primitives
from ergsim.obstacles.kind import MeshShape, Obstacle, ObstacleKind, Placement, Primitives
from ergsim.pose import check_rotation
from ergsim.robot.model import Configuration
from ergsim.rotations import quaternion_from_matrix, rotation_from_rpy_deg

COLOR = (0.6, 0.5, 0.4, 0.5)
INFLUENCE_ALPHA = 0.12

#: Segment components below this (m) count as parallel to a face: no crossing there.
_PARALLEL = 1e-15

# The active sets of the quadratic pieces outside the box: for each axis, not beyond a face
# (0), beyond the + face (1) or beyond the − face (−1); all but the empty set.
_ACTIVE = np.array([signs for signs in itertools.product((0, 1, -1), repeat=3) if any(signs)], dtype=float)
# The pairs of faces whose equal depth makes a kink inside the box: (a, b, s_a, s_b).
_EQUAL = [(a, b, sa, sb) for a, b in ((0, 1), (0, 2), (1, 2)) for sa in (1.0, -1.0) for sb in (1.0, -1.0)]


def signed_distance(local: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance (m, negative inside) of points given in the box frame (..., 3) to the
    axis-aligned box [−half, half]."""
    beyond = np.abs(local) - half
    out = np.maximum(beyond, 0.0)
    outside = np.sqrt(np.einsum("...i,...i->...", out, out))
    inside = np.minimum(beyond.max(axis=-1), 0.0)
    return outside + inside


def _candidates(p0: np.ndarray, d: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Every λ at which the signed distance along p0 + λ d can be least, clipped to [0, 1],
    shape (..., K)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        parallel = np.abs(d) <= _PARALLEL
        safe = np.where(parallel, 1.0, d)
        crossings = [np.where(parallel, 0.0, (s * half - p0) / safe) for s in (1.0, -1.0, 0.0)]
        kinks = []
        for a, b, sa, sb in _EQUAL:
            slope = sa * d[..., a] - sb * d[..., b]
            value = half[a] - half[b] - sa * p0[..., a] + sb * p0[..., b]
            flat = np.abs(slope) <= _PARALLEL
            kinks.append(np.where(flat, 0.0, value / np.where(flat, 1.0, slope)))
        # Stationary points of Σ_{a active} (s_a x_a − h_a)², x = p0 + λ d.
        weights = np.abs(_ACTIVE)  # (26, 3)
        targets = _ACTIVE * half  # s_a h_a
        numerator = ((targets - p0[..., None, :]) * d[..., None, :] * weights).sum(axis=-1)
        denominator = np.einsum("sa,...a->...s", weights, d * d)
        degenerate = denominator <= _PARALLEL**2
        stationary = np.where(degenerate, 0.0, numerator / np.where(degenerate, 1.0, denominator))
    ends = np.stack(np.broadcast_arrays(np.zeros(p0.shape[:-1]), np.ones(p0.shape[:-1])), axis=-1)
    every = np.concatenate([ends, *crossings, np.stack(kinks, axis=-1), stationary], axis=-1)
    return np.minimum(np.maximum(every, 0.0), 1.0)


def segment_box(
    starts: np.ndarray, ends: np.ndarray, center: np.ndarray, rotation: np.ndarray, half: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The exact least signed distance of segments start → end (..., 3) to an oriented box.

    Args:
        center: the box's centre, m; rotation: its axes as the columns of a rotation matrix;
            half: half its edge lengths along those axes, m.

    Returns:
        (λ, signed distance m, box point, unit direction): λ ∈ [0, 1] of each segment's point
        nearest the box (the first of several equally near), shape (...); the box surface point
        nearest to it, (..., 3); the unit direction from the box to it (outward through the
        nearest face when the point is inside or on the surface), (..., 3). World frame.
    """
    p0 = (starts - center) @ rotation
    d = (ends - center) @ rotation - p0
    lam_all = _candidates(p0, d, half)
    local = p0[..., None, :] + lam_all[..., None] * d[..., None, :]
    distance_all = signed_distance(local, half)
    best = np.argmin(distance_all, axis=-1)
    lam = np.take_along_axis(lam_all, best[..., None], axis=-1)[..., 0]
    distance = np.take_along_axis(distance_all, best[..., None], axis=-1)[..., 0]
    point = p0 + lam[..., None] * d
    clamped = np.minimum(np.maximum(point, -half), half)
    offset = point - clamped
    size = np.sqrt((offset * offset).sum(axis=-1))
    # Inside or on the surface: out through the nearest face.
    face = np.argmax(np.abs(point) - half, axis=-1)
    sign = np.where(np.take_along_axis(point, face[..., None], axis=-1)[..., 0] < 0.0, -1.0, 1.0)
    normal = np.zeros_like(point)
    np.put_along_axis(normal, face[..., None], sign[..., None], axis=-1)
    outside = size > 1e-12
    direction = np.where(outside[..., None], offset / np.where(outside, size, 1.0)[..., None], normal)
    on_face = point.copy()
    np.put_along_axis(on_face, face[..., None], (half[face] * sign)[..., None], axis=-1)
    surface = np.where(outside[..., None], clamped, on_face)
    return lam, distance, center + surface @ rotation.T, direction @ rotation.T


class BoxConstraint(ObstacleConstraint):
    """Signed distance(link i, box) ≥ 0 for every link p_i → p_{i+1} (exact, :func:`segment_box`).

    Clearance of segment i: its signed distance to the box less its capsule radius, m
    (negative inside).

    Repulsion (as (23)-(30) for a segment obstacle): with v_i the unit direction from the box to
    link i's nearest point and J_p = (1 − λ) J_i + λ J_{i+1} that point's Jacobian,
        ρ^b = Σ_i max((ζ − clearance_i)/(ζ − δ), 0) · J_p† v_i / max(‖J_p† v_i‖, η).
    v_i is a unit vector, as a wall's: a box's surface, like a wall's, has no centre to point
    away from. Margin: the least link clearance over the horizon.

    Args:
        center: the box's centre, m.  size: its edge lengths (full, not half) along its axes, m.
        rotation: its orientation, a 3×3 rotation matrix (the box's axes as columns).
    """

    kind = "box"
    per_point = False

    def __init__(
        self,
        name: str,
        center: np.ndarray,
        size: np.ndarray,
        rotation: np.ndarray,
        kappa: float,
        delta: float,
        zeta: float,
        eta: float = 1e-3,
        dsm: bool = True,
        body=None,
    ) -> None:
        super().__init__(name, kappa, delta, zeta, eta, dsm, body)
        self.center = checks.vector(f"{name}.center", center, 3)
        self.size = checks.positive_vector(f"{name}.size", size, 3)
        self.half = 0.5 * self.size
        self.rotation = check_rotation(f"{name}.rotation", rotation)

    def _nearest(self, points: np.ndarray):
        """(λ, clearance less the capsules' radii, box point, direction) per segment."""
        body = self.body_for(points)
        starts, ends = body.segments(points)
        lam, distance, surface, direction = segment_box(starts, ends, self.center, self.rotation, self.half)
        return lam, distance - body.radii, surface, direction

    def clearances(self, points: np.ndarray) -> np.ndarray:
        return self._nearest(points)[1]

    def repulsion_terms(self, config: Configuration) -> np.ndarray:
        lam, clearance, _, direction = self._nearest(config.points)
        return self._link_repulsion(config, lam, self._amplitude(clearance), direction)

    def closest_points(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        lam, clearance, surface, direction = self._nearest(points)
        body = self.body_for(points)
        i = int(np.argmin(clearance))
        starts, ends = body.segments(points)
        on_segment = starts[i] + lam[i] * (ends[i] - starts[i])
        return on_segment - body.radii[i] * direction[i], surface[i], float(clearance[i])

    # The adapters of the layers below, dispatched on the constraint class: the mesh-clearance
    # world asks an obstacle for its shape, /scene for its drawing (this module's functions).
    def mesh(self) -> MeshShape:
        return mesh(self)

    def draw(self, influence: bool) -> Primitives:
        return draw(self, influence)


@spec
class BoxSpec(Obstacle):
    """An oriented box: ``center`` (m), ``size`` its full edge lengths (m) along its own axes,
    ``rpy_deg`` its orientation (roll, pitch, yaw in degrees, the URDF convention: the box's
    axes are the columns of Rz(yaw) Ry(pitch) Rx(roll)). Tables and shelves are boxes."""

    center: Vec3 = key("m, base frame")
    size: Vector(3, gt=0) = key("m, full edge lengths along the box's x, y, z")
    rpy_deg: Vec3 = key("deg, roll, pitch, yaw of the box's axes in the base frame", (0.0, 0.0, 0.0))


def build(spec: BoxSpec, body=None) -> BoxConstraint:
    rotation = rotation_from_rpy_deg(spec.rpy_deg)
    shape = {"kappa": spec.kappa, "delta": spec.delta, "zeta": spec.zeta, "eta": spec.eta, "dsm": spec.dsm}
    return BoxConstraint(spec.name, spec.center, spec.size, rotation, body=body, **shape)


def mesh(box: BoxConstraint) -> MeshShape:
    half = box.half.tolist()

    def create(pybullet, client: int) -> int:
        return pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half, physicsClientId=client)

    key = ("box", *(round(v, 6) for v in half))
    return MeshShape(key, create, tuple(box.center), quaternion_from_matrix(box.rotation))


def draw(box: BoxConstraint, influence: bool) -> Primitives:
    """The box (and, with ``influence``, the box grown by ζ on every side: the influence zone,
    whose true shape has rounded edges and corners)."""
    quaternion = quaternion_from_matrix(box.rotation)
    cubes = [primitives.cube(box.center, box.size, quaternion, primitives.rgba(COLOR))]
    if influence:
        grown = box.size + 2.0 * box.zeta
        cubes.append(primitives.cube(box.center, grown, quaternion, primitives.rgba(COLOR, INFLUENCE_ALPHA)))
    return Primitives(cubes=cubes)


def sample(rng: np.random.Generator, name: str, placement: Placement) -> dict:
    """A box of 5-30 cm edges, randomly turned, centred near the placement point (κ = 150)."""
    size = rng.uniform(0.05, 0.3, size=3)
    return {
        "name": name,
        "delta": placement.delta,
        "zeta": placement.zeta,
        "center": [round(float(v), 4) for v in placement.point + rng.normal(size=3) * 0.03],
        "size": [round(float(v), 4) for v in size],
        "rpy_deg": [round(float(v), 2) for v in rng.uniform(-180.0, 180.0, size=3)],
        "kappa": 150.0,
    }


KIND = ObstacleKind("box", "boxes", BoxConstraint, BoxSpec, build, mesh, draw, sample)
