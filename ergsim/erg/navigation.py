"""The navigation field ρ(q_v, q_r) of eq. (13): attraction (14) plus repulsion (15)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import Constraint
from ergsim.robot.model import Configuration


def attraction(q_r: np.ndarray, q_v: np.ndarray, eta: float) -> np.ndarray:
    """ρ^att = (q_r − q_v) / max(‖q_r − q_v‖, η), eq. (14): a unit vector towards q_r,
    shrinking linearly within η (rad) of it."""
    error = q_r - q_v
    return error / max(float(np.linalg.norm(error)), eta)


def field_step(q_v: np.ndarray, q_r: np.ndarray, reach: float, rho_rep: np.ndarray, eta: float) -> np.ndarray:
    """One discrete step T_s Δ ρ of q̇_v = ρ Δ, eq. (12), of length ``reach`` = T_s Δ (rad) along
    ρ^att + ρ^rep, with the attraction part capped at q_r − q_v so that q_v never passes q_r
    (the governor's, with its DSM Δ; the navigation field alone's, with a constant Δ_0)."""
    error = q_r - q_v
    distance = float(np.linalg.norm(error))
    attraction_step = error * min(1.0, reach / max(distance, eta)) if distance > 0 else 0.0 * error
    return attraction_step + reach * rho_rep


def lands_on_target(q_v: np.ndarray, q_r: np.ndarray, reach: float, eta: float) -> bool:
    """Whether :func:`field_step`'s attraction part of length ``reach`` reaches q_r (its cap of
    1 applies), or q_v is at q_r already."""
    distance = float(np.linalg.norm(q_r - q_v))
    return distance == 0.0 or reach / max(distance, eta) >= 1.0


class NavigationField:
    """ρ = ρ^att + Σ_k ρ^rep_k over the constraints that have a repulsion term, eq. (13).

    Args:
        eta: attraction smoothing parameter η, rad (paper: 0.05).
        constraints: every constraint of the ERG; those without repulsion contribute nothing.
    """

    def __init__(self, eta: float, constraints: Sequence[Constraint]) -> None:
        self.eta = checks.positive("erg.eta", eta)
        self.constraints = list(constraints)

    def repulsion(self, config: Configuration) -> np.ndarray:
        """ρ^rep at the applied reference, eq. (15)."""
        total = np.zeros(config.q.shape[0])
        for constraint in self.constraints:
            term = constraint.repulsion(config)
            if term is not None:
                total += term
        return total

    def __call__(self, config: Configuration, q_r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ρ^att, ρ^rep) at q_v = ``config.q`` towards ``q_r``."""
        return attraction(q_r, config.q, self.eta), self.repulsion(config)
