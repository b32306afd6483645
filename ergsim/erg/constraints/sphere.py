"""Spherical obstacles, constraint (7): repulsion (23)-(26), DSM term (39)."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import ObstacleConstraint
from ergsim.erg.geometry import point_segment, segments
from ergsim.robot.model import Configuration


class SphereConstraint(ObstacleConstraint):
    """‖p^s_ij − c^s_j‖ ≥ r^s_j for every link i, with p^s_ij the point of link i closest to
    the centre (Appendix A, eqs. 44-47).

    Clearance of link i: ‖p^s_ij − c^s‖ − r^s, m.

    Repulsion, eqs. (23)-(26), with footnote 2's interpolated pseudo-inverse:
        v = p^s_ij − c^s,  J† = (1 − λ) J_i† + λ J_{i+1}†,
        ρ^s = Σ_i max((ζ − (‖p^s_ij − c^s‖ − r))/(ζ − δ), 0) · J† v / max(‖J† v‖, η)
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
    ) -> None:
        super().__init__(name, kappa, delta, zeta, eta, dsm)
        self.move(center, radius)

    def move(self, center: np.ndarray, radius: float | None = None) -> None:
        """Move the sphere (dynamic obstacles): new centre (m) and optionally radius (m)."""
        self.center = checks.vector(f"{self.name}.center", center, 3)
        if radius is not None:
            self.radius = checks.positive(f"{self.name}.radius", radius)

    def clearances(self, points: np.ndarray) -> np.ndarray:
        starts, ends = segments(points)
        _, closest = point_segment(starts, ends, self.center)
        return np.linalg.norm(closest - self.center, axis=-1) - self.radius

    def repulsion_terms(self, config: Configuration) -> np.ndarray:
        starts, ends = segments(config.points)
        lam, closest = point_segment(starts, ends, self.center)
        directions = closest - self.center
        clearances = np.linalg.norm(directions, axis=-1) - self.radius
        return self._link_repulsion_terms(config, lam, directions, clearances)
