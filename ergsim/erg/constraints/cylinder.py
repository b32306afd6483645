"""Cylindrical obstacles, constraint (8): repulsion (27)-(30), DSM term (40)."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import SegmentObstacleConstraint
from ergsim.erg.geometry import segment_segment, segments


class CylinderConstraint(SegmentObstacleConstraint):
    """‖p^c_ij − t^c_ij‖ ≥ r^c_j for every link i, with p^c_ij on link i and t^c_ij on the
    cylinder's axis segment c0 → c1 the closest pair (Appendix B, eqs. 48-52).

    As in the paper the cylinder is the set of points within r^c of its axis segment (its
    ends are rounded). Clearance of link i: ‖p^c_ij − t^c_ij‖ − r^c, m.

    Repulsion, eqs. (27)-(30), with footnote 3's interpolated pseudo-inverse:
        v = p^c_ij − t^c_ij,  J† = (1 − λ) J_i† + λ J_{i+1}†,
        ρ^c = Σ_i max((ζ − (‖v‖ − r))/(ζ − δ), 0) · J† v / max(‖J† v‖, η)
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
    ) -> None:
        super().__init__(name, kappa, delta, zeta, eta, dsm)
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
        starts, ends = segments(points)
        lam, _, on_link, on_axis = segment_segment(starts, ends, self.start, self.end)
        return lam, on_link - on_axis
