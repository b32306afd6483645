"""Actuator saturation, constraint (2), DSM term (34)."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import Constraint
from ergsim.erg.prediction import Prediction
from ergsim.robot.model import Configuration


class TorqueConstraint(Constraint):
    """τ_min ≤ τ ≤ τ_max with τ_min = −τ_max.

    Margin, eq. (34): Δ^τ = min over the horizon and joints of min(τ̂ − τ_min, τ_max − τ̂), Nm.
    Steady state: at q = q_v the controller commands τ = g(q_v), which must lie within the limits.
    No repulsion term (the paper's navigation field has none for torques).
    """

    kind = "torque"

    def __init__(self, tau_max: np.ndarray, kappa: float, name: str = "torque", dsm: bool = True) -> None:
        super().__init__(name, kappa, dsm)
        self.tau_max = checks.positive_vector(f"{name}.tau_max", tau_max)

    def margin(self, prediction: Prediction) -> float:
        return float((self.tau_max - np.abs(prediction.tau)).min())

    def steady_state_margin(self, config: Configuration) -> float:
        return float((self.tau_max - np.abs(config.gravity)).min())
