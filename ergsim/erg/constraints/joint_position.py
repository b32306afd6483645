"""Operating region (joint range), constraint (3): repulsion (16)-(17), DSM term (35)."""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import InfluenceConstraint
from ergsim.erg.prediction import Prediction
from ergsim.robot.model import Configuration


class JointPositionConstraint(InfluenceConstraint):
    """q_min ≤ q ≤ q_max.

    Repulsion, eq. (16), for each joint i:
        ρ^q_i = max((ζ − |q_v,i − q_min,i|)/(ζ − δ), 0) − max((ζ − |q_v,i − q_max,i|)/(ζ − δ), 0)
    Margin, eq. (35): min over the horizon and joints of min(q̂ − q_min, q_max − q̂), rad.
    Steady state: q_v within [q_min + δ, q_max − δ].

    Args:
        q_min, q_max: joint range, rad.
        delta: static safety margin δ^q, rad.
        zeta: influence margin ζ^q > δ^q, rad.
    """

    kind = "joint_position"
    unit = "rad"

    def __init__(
        self,
        q_min: np.ndarray,
        q_max: np.ndarray,
        kappa: float,
        delta: float,
        zeta: float,
        name: str = "joint_position",
        dsm: bool = True,
    ) -> None:
        super().__init__(name, kappa, delta, zeta, dsm)
        self.q_min = checks.vector(f"{name}.q_min", q_min)
        self.q_max = checks.vector(f"{name}.q_max", q_max, self.q_min.shape[0])

    def repulsion(self, config: Configuration) -> np.ndarray:
        q_v = config.q
        return self._amplitude(np.abs(q_v - self.q_min)) - self._amplitude(np.abs(q_v - self.q_max))

    def margin(self, prediction: Prediction) -> float:
        q = prediction.q
        return float(np.minimum(q - self.q_min, self.q_max - q).min())

    def steady_state_margin(self, config: Configuration) -> float:
        q = config.q
        return float(np.minimum(q - self.q_min, self.q_max - q).min()) - self.delta
