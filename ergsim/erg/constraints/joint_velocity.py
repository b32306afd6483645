"""Joint speed limits, constraint (4), DSM term (36)."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import Constraint
from ergsim.erg.prediction import Prediction
from ergsim.robot.model import Configuration


class JointVelocityConstraint(Constraint):
    """−q̇_max ≤ q̇ ≤ q̇_max.

    Margin, eq. (36): min over the horizon and joints of min(q̂̇ + q̇_max, q̇_max − q̂̇), rad/s.
    Steady state: the robot is at rest, always admissible (margin min q̇_max).
    """

    kind = "joint_velocity"

    def __init__(self, dq_max: np.ndarray, kappa: float, name: str = "joint_velocity", dsm: bool = True) -> None:
        super().__init__(name, kappa, dsm)
        self.dq_max = checks.positive_vector(f"{name}.dq_max", dq_max)

    def margin(self, prediction: Prediction) -> float:
        return float((self.dq_max - np.abs(prediction.dq)).min())

    def steady_state_margin(self, config: Configuration) -> float:
        return float(self.dq_max.min())
