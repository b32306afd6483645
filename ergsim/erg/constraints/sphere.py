"""Spherical obstacles, constraint (7): repulsion (23)-(26), DSM term (39)."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import SegmentObstacleConstraint
from ergsim.erg.geometry import point_segment, segments


class SphereConstraint(SegmentObstacleConstraint):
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

    def move(self, center: np.ndarray, radius: float | None = None, *, checked: bool = False) -> None:
        """Move the sphere (dynamic obstacles): new centre (m) and optionally radius (m).

        ``checked=True`` takes ``center`` as it is, for a caller that has already made it a
        finite float array of shape (3,) (the body-part geometry, every control tick)."""
        self.center = center if checked else checks.vector(f"{self.name}.center", center, 3)
        if radius is not None:
            self.radius = checks.positive(f"{self.name}.radius", radius)

    def _closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        starts, ends = segments(points)
        lam, closest = point_segment(starts, ends, self.center)
        return lam, closest - self.center
