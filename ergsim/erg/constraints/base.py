"""The one interface every constraint of the paper implements."""

from __future__ import annotations

import abc

import numpy as np

from ergsim import checks
from ergsim.erg.prediction import Prediction
from ergsim.errors import ParameterError
from ergsim.robot.body import Body
from ergsim.robot.model import Configuration


class Constraint(abc.ABC):
    """A constraint of Sec. III-B: a repulsion term of the navigation field and a dynamic
    safety margin term.

    Attributes:
        name: unique label, used in logs (``delta_terms``) and summaries.
        kappa: the positive scaling factor κ of its DSM term in eq. (33).
        dsm: whether its margin takes part in the DSM (a scenario switch; the repulsion is
            kept either way).
    """

    kind: str = "constraint"

    def __init__(self, name: str, kappa: float, dsm: bool = True) -> None:
        self.name = name
        self.kappa = checks.positive(f"{name}.kappa", kappa)
        self.dsm = bool(dsm)

    def repulsion(self, config: Configuration) -> np.ndarray | None:
        """Its term of ρ_rep (eq. 15) at the applied reference ``config``; ``None`` if it has none."""
        return None

    @abc.abstractmethod
    def margin(self, prediction: Prediction) -> float:
        """Its DSM term before scaling: the least distance of the predicted trajectory to the
        constraint boundary over the horizon (negative when the prediction crosses it)."""

    @abc.abstractmethod
    def steady_state_margin(self, config: Configuration) -> float:
        """Distance of the equilibrium q = q_v, q̇ = 0 to the boundary shrunk by the static
        safety margin δ; ≥ 0 when ``config`` is steady-state admissible."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, kappa={self.kappa})"


class InfluenceConstraint(Constraint):
    """A constraint whose repulsion acts within an influence margin ζ of its boundary, at
    full strength at its static safety margin δ: the joint range and the obstacles.

    Attributes:
        delta: static safety margin δ ≥ 0, in :attr:`unit`.
        zeta: influence margin ζ > δ, in :attr:`unit`.
    """

    #: Unit of δ, ζ and the distances (in error messages).
    unit: str = "m"

    def __init__(self, name: str, kappa: float, delta: float, zeta: float, dsm: bool = True) -> None:
        super().__init__(name, kappa, dsm)
        self.delta = checks.nonnegative(f"{name}.delta", delta)
        self.zeta = checks.positive(f"{name}.zeta", zeta)
        check_margins(name, self.delta, self.zeta, self.unit)

    def _amplitude(self, distance: np.ndarray) -> np.ndarray:
        """max((ζ − distance) / (ζ − δ), 0) of eqs. (16), (21), (25), (29): 1 at δ, 0 from ζ on."""
        return np.maximum((self.zeta - distance) / (self.zeta - self.delta), 0.0)


def check_margins(name: str, delta: float, zeta: float, unit: str) -> None:
    """The rule of every influence margin: ζ > δ (in ``unit``); raises ParameterError naming ``<name>.zeta``.
    The scenario's validation asks it too, of each obstacle, body part and the joint range."""
    if not zeta > delta:
        raise ParameterError(f"{name}.zeta", f"must exceed delta ({delta:g} {unit}), got {zeta:g}")


class ObstacleConstraint(InfluenceConstraint):
    """An obstacle (a kind of :mod:`ergsim.obstacles`): the robot's body must keep a signed
    clearance ≥ 0 from it.

    The body (:class:`ergsim.robot.body.Body`) is capsules around segments between body points:
    a segment's clearance is its distance to the obstacle less its radius. Without a body (the
    default), the segments are p_i → p_{i+1} between consecutive points, of zero radius: the
    paper's model (Sec. III-A).

    Subclasses give :meth:`clearances` (per body point or segment, for any batch of point
    arrays), the repulsion of their equations and :meth:`closest_points`; the margin (38)-(40)
    and the steady-state test follow from the clearances.

    Attributes:
        delta: static safety margin δ, m (δ ≥ 0).
        zeta: influence margin ζ > δ, m: repulsion acts within ζ of the obstacle.
        eta: smoothing parameter η of the repulsion direction (paper: 10⁻³).
        body: the robot's capsules, or None for the paper's segments.
        per_point: class attribute, True if :meth:`clearances` has one entry per body point
            (walls: a capsule's least clearance to a plane is at one of its end points), False if
            one per segment (spheres, cylinders, boxes).
    """

    kind = "obstacle"
    per_point: bool

    def __init__(
        self,
        name: str,
        kappa: float,
        delta: float,
        zeta: float,
        eta: float = 1e-3,
        dsm: bool = True,
        body: Body | None = None,
    ) -> None:
        super().__init__(name, kappa, delta, zeta, dsm)
        self.eta = checks.positive(f"{name}.eta", eta)
        self.body = body
        self._chains: dict[int, Body] = {}

    def body_for(self, points: np.ndarray) -> Body:
        """The body that points (..., P, 3) belong to: :attr:`body`, or the paper's segments
        between consecutive points."""
        if self.body is not None:
            return self.body
        count = points.shape[-2]
        if count not in self._chains:
            self._chains[count] = Body.chain(count)
        return self._chains[count]

    @abc.abstractmethod
    def clearances(self, points: np.ndarray) -> np.ndarray:
        """Signed clearances (m, negative inside) of the body at points (..., P, 3): one per
        body point (walls) or per segment (spheres, cylinders, boxes), shape (..., m), less the
        capsules' radii."""

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """The least clearance of the body at each set of points, shape (...), m."""
        return self.clearances(points).min(axis=-1)

    def margin(self, prediction: Prediction) -> float:
        return float(self.clearance(prediction.points).min())

    def steady_state_margin(self, config: Configuration) -> float:
        return float(self.clearance(config.points)) - self.delta

    def repulsion(self, config: Configuration) -> np.ndarray:
        return self.repulsion_terms(config).sum(axis=0)

    @abc.abstractmethod
    def repulsion_terms(self, config: Configuration) -> np.ndarray:
        """The repulsion of each point (walls) or segment (the others), aligned with
        :meth:`clearances`, shape (m, n); rows of inactive terms are zero."""

    @abc.abstractmethod
    def closest_points(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """For one set of body points (P, 3): the point of the body's surface (a capsule's) and
        the point of the obstacle that realise the least clearance, and that clearance (m), so
        that ‖a − b‖ = |clearance| whether the robot is outside or inside (the distance lines of
        /scene)."""

    def _unit_joint_direction(self, pinvs: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """J† v / max(‖J† v‖, η) of eqs. (20), (24), (28), for stacks (m, n, 3) and (m, 3)."""
        joint = np.einsum("mij,mj->mi", pinvs, directions)
        norms = np.linalg.norm(joint, axis=1)
        return joint / np.maximum(norms, self.eta)[:, None]

    def _link_repulsion(
        self, config: Configuration, lam: np.ndarray, amplitude: np.ndarray, directions: np.ndarray
    ) -> np.ndarray:
        """amplitude_i · J_p† v_i / max(‖J_p† v_i‖, η) for each segment i, eqs. (24)-(25), (28)-(29).

        J_p is the translational Jacobian of the segment's closest point p_a + λ_i (p_b − p_a)
        (a, b its body points). Footnotes 2-3 build it from the joint Jacobians; for a point at
        fixed λ on the segment, J_p = (1 − λ) J_a + λ J_b holds exactly, and its pseudo-inverse
        is used. (The footnotes' printed form interpolates the pseudo-inverses instead, which is
        not a right inverse of J_p and, in about 0.2 % of random cases, lowers the clearance it
        should raise; J_p J_p† is a projector, so this form never does.) A capsule's surface
        point moves as its segment point does (the radius is rigid), so the same J_p serves.

        Args:
            lam: λ_i per segment, (m,); amplitude: per segment, (m,); directions: v_i, (m, 3).
        """
        if not np.any(amplitude):  # out of the influence margin: no Jacobians needed
            return np.zeros((amplitude.shape[0], config.q.shape[0]))
        body = self.body_for(config.points)
        lam = lam[:, None, None]
        jacobians = config.jacobians
        interpolated = (1.0 - lam) * jacobians[body.starts] + lam * jacobians[body.ends]
        pinvs = np.linalg.pinv(interpolated, rcond=1e-9)
        return amplitude[:, None] * self._unit_joint_direction(pinvs, directions)


class SegmentObstacleConstraint(ObstacleConstraint):
    """An obstacle kept off every segment (a sphere, a cylinder): the clearance of segment i is
    ‖v_i‖ − r − r_i, with v_i from the obstacle's closest point (on its core: the centre, the
    axis) to the segment's, r the obstacle's radius and r_i the segment's capsule radius (m).

    Subclasses give :meth:`_closest`, the segment's closest point as λ_i and v_i.
    """

    per_point = False
    radius: float

    @abc.abstractmethod
    def _closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For body points (..., P, 3): λ_i ∈ [0, 1] of each segment's point closest to the
        obstacle's core, p_a + λ_i (p_b − p_a), shape (..., m), and v_i, that point minus the
        core's closest point, shape (..., m, 3), m."""

    def clearances(self, points: np.ndarray) -> np.ndarray:
        _, directions = self._closest(points)
        return np.linalg.norm(directions, axis=-1) - self.radius - self.body_for(points).radii

    def repulsion_terms(self, config: Configuration) -> np.ndarray:
        """Per segment, the amplitude of its clearance times the unit joint direction of v_i
        (:meth:`_link_repulsion`), eqs. (24)-(25), (28)-(29)."""
        lam, directions = self._closest(config.points)
        radii = self.body_for(config.points).radii
        amplitude = self._amplitude(np.linalg.norm(directions, axis=-1) - self.radius - radii)
        return self._link_repulsion(config, lam, amplitude, directions)

    def closest_points(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """The point of the nearest capsule's surface towards the obstacle, and the point of the
        obstacle's surface towards it: core point (centre, axis point) + radius · unit direction.
        On the core (within 1e-12 m) the direction is :meth:`_fallback_direction`."""
        lam, directions = self._closest(points)
        body = self.body_for(points)
        distances = np.linalg.norm(directions, axis=-1)
        i = int(np.argmin(distances - body.radii))
        starts, ends = body.segments(points)
        on_segment = starts[i] + lam[i] * (ends[i] - starts[i])
        return self._surface_pair(on_segment, on_segment - directions[i], directions[i], float(distances[i]), body, i)

    def _surface_pair(
        self, on_segment: np.ndarray, core: np.ndarray, offset: np.ndarray, distance: float, body: Body, segment: int
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """(capsule surface point, obstacle surface point towards it, clearance) from the core
        point and the offset from it to the segment's point."""
        size = float(np.linalg.norm(offset))
        direction = offset / size if size > 1e-12 else self._fallback_direction()
        radius = float(body.radii[segment])
        return on_segment - radius * direction, core + self.radius * direction, distance - self.radius - radius

    def _fallback_direction(self) -> np.ndarray:
        """A unit direction from the core when the robot point lies on it."""
        return np.array([0.0, 0.0, 1.0])
