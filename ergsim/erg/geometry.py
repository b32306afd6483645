"""Closest points between the robot's segments and obstacles (paper Appendices A and B).

All functions are vectorised: every argument may carry leading batch dimensions (prediction
steps, segments, obstacles) that broadcast against each other; the last axis is x, y, z (m).
Zero-length segments (coincident Panda joint origins) are handled: their closest point is
their start point, distances stay finite and no NaN is produced.
"""

from __future__ import annotations

import numpy as np

#: Squared lengths below this (m²) count as zero-length segments.
DEGENERATE_SQ = 1e-18


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", u, v)


def _unit_interval(x: np.ndarray) -> np.ndarray:
    """x clamped to [0, 1] (np.clip's dispatch costs more than the arithmetic here)."""
    return np.minimum(np.maximum(x, 0.0), 1.0)


def point_segment(start: np.ndarray, end: np.ndarray, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The point of segment [start, end] closest to ``point``, eqs. (44)-(47).

    λ = (p_{i+1} − p_i)ᵀ(c − p_i) / ‖p_{i+1} − p_i‖², clamped to [0, 1], and the closest
    point is p_i + λ (p_{i+1} − p_i).

    Returns:
        (λ, closest point): shapes (...) and (..., 3).
    """
    direction = end - start
    length_sq = _dot(direction, direction)
    degenerate = length_sq <= DEGENERATE_SQ
    safe = np.where(degenerate, 1.0, length_sq)
    lam = np.where(degenerate, 0.0, _unit_interval(_dot(direction, point - start) / safe))
    return lam, start + lam[..., None] * direction


def segment_segment(
    p_start: np.ndarray, p_end: np.ndarray, t_start: np.ndarray, t_end: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closest points between segment p (a robot link) and segment t (a cylinder axis).

    Solves (48)-(52) of Appendix B: λ and μ such that p_ij = p_i + λ a and t_ij = c0 + μ b
    minimise ‖p_ij − t_ij‖ with λ, μ ∈ [0, 1], a = p_{i+1} − p_i, b = c1 − c0.

    The unconstrained skew solution (50) is clamped and the other parameter re-projected
    and clamped, as in Algorithm 2's first three cases. Where Algorithm 2 (both parameters
    outside [0, 1]) compares only the link's end points, and Algorithm 1 (parallel) takes
    the link's middle, this routine returns the exact minimum over both segments (the
    clamped re-projection covers every case), so distances are exact. For parallel
    segments the closest pair is not unique; the one returned starts from λ = 0.

    Returns:
        (λ, μ, point on p, point on t): shapes (...), (...), (..., 3), (..., 3).
    """
    a = p_end - p_start
    b = t_end - t_start
    r = p_start - t_start
    aa = _dot(a, a)
    bb = _dot(b, b)
    br = _dot(b, r)
    ar = _dot(a, r)
    ab = _dot(a, b)
    a_point = aa <= DEGENERATE_SQ
    b_point = bb <= DEGENERATE_SQ
    safe_aa = np.where(a_point, 1.0, aa)
    safe_bb = np.where(b_point, 1.0, bb)

    denom = aa * bb - ab * ab
    skew = denom > 1e-12 * np.maximum(aa * bb, DEGENERATE_SQ)
    lam = np.where(skew, _unit_interval((ab * br - ar * bb) / np.where(skew, denom, 1.0)), 0.0)
    mu = (ab * lam + br) / safe_bb
    # Re-project onto p where μ left [0, 1].
    below = mu < 0.0
    above = mu > 1.0
    lam = np.where(below, _unit_interval(-ar / safe_aa), lam)
    lam = np.where(above, _unit_interval((ab - ar) / safe_aa), lam)
    mu = _unit_interval(mu)

    # Degenerate segments: a point against a segment, or two points.
    lam = np.where(b_point, _unit_interval(-ar / safe_aa), lam)
    mu = np.where(b_point, 0.0, mu)
    mu = np.where(a_point, _unit_interval(br / safe_bb), mu)
    lam = np.where(a_point, 0.0, lam)
    mu = np.where(a_point & b_point, 0.0, mu)

    return lam, mu, p_start + lam[..., None] * a, t_start + mu[..., None] * b


def segments(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The links p_i → p_{i+1} of a chain of points (..., n+1, 3): starts and ends, (..., n, 3)."""
    return points[..., :-1, :], points[..., 1:, :]
