"""Cartesian end-effector speed limits, constraint (5), DSM term (37)."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import Constraint
from ergsim.erg.prediction import Prediction
from ergsim.robot.model import Configuration


class EEVelocityConstraint(Constraint):
    """‖ṗ_e‖ ≤ v_max and ‖ω_e‖ ≤ ω_max (Franka limits the norms: 1.7 m/s, 2.5 rad/s).

    Margin, eq. (37): min over the horizon of min(v_max − ‖ṗ̂_e‖, ω_max − ‖ω̂_e‖), in m/s
    and rad/s together (as the paper combines them under one κ^ẋ).
    Steady state: at rest, always admissible.
    """

    kind = "ee_velocity"

    def __init__(
        self, linear_max: float, angular_max: float, kappa: float, name: str = "ee_velocity", dsm: bool = True
    ) -> None:
        super().__init__(name, kappa, dsm)
        self.linear_max = checks.positive(f"{name}.linear_max", linear_max)
        self.angular_max = checks.positive(f"{name}.angular_max", angular_max)

    def margin(self, prediction: Prediction) -> float:
        twist = prediction.ee_twist
        linear = self.linear_max - np.linalg.norm(twist[:, :3], axis=1)
        angular = self.angular_max - np.linalg.norm(twist[:, 3:], axis=1)
        return float(min(linear.min(), angular.min()))

    def steady_state_margin(self, config: Configuration) -> float:
        return min(self.linear_max, self.angular_max)
