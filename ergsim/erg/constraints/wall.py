"""Planar walls, constraint (6): repulsion (19)-(22), DSM term (38)."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import ObstacleConstraint
from ergsim.robot.model import Configuration


class WallConstraint(ObstacleConstraint):
    """c^w · p_i ≤ d^w for every robot point p_1…p_{n+1}.

    Clearance of point i: d^w − c^w · p_i (m), positive on the admissible side. For a
    segment the least clearance is at an end point, so the points suffice.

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
    ) -> None:
        super().__init__(name, kappa, delta, zeta, eta, dsm)
        self.set_plane(normal, offset)

    def set_plane(self, normal: np.ndarray, offset: float) -> None:
        """Move the wall (dynamic obstacles): new unit normal and offset (m)."""
        self.normal = checks.unit_vector(f"{self.name}.normal", normal)
        self.offset = checks.scalar(f"{self.name}.d", offset)

    def clearances(self, points: np.ndarray) -> np.ndarray:
        return self.offset - points @ self.normal

    def repulsion_terms(self, config: Configuration) -> np.ndarray:
        amplitude = self._amplitude(self.clearances(config.points))
        amplitude[0] = 0.0  # the base joint p_1 is left out, eq. (22)
        if not np.any(amplitude):  # out of the influence margin: no Jacobians needed
            return np.zeros((amplitude.shape[0], config.q.shape[0]))
        pinvs = config.jacobian_pinvs
        directions = np.broadcast_to(-self.normal, (pinvs.shape[0], 3))
        return amplitude[:, None] * self._unit_joint_direction(pinvs, directions)
