"""PD control with gravity compensation, eq. (9)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ergsim import checks
from ergsim.robot.model import RobotModel


class PDGravity:
    """τ = K_P (q_v − q) − K_D q̇ + g(q)   (eq. 9).

    With a constant applied reference q_v this makes the closed loop (10) globally
    asymptotically stable, with Lyapunov function V of eq. (11).

    Args:
        robot: the model whose g(q) is compensated.
        kp: diagonal of K_P, Nm/rad, > 0.
        kd: diagonal of K_D, Nm s/rad, > 0.
    """

    def __init__(self, robot: RobotModel, kp: np.ndarray, kd: np.ndarray) -> None:
        self.robot = robot
        self.kp = checks.positive_vector("kp", kp, robot.nq)
        self.kd = checks.positive_vector("kd", kd, robot.nq)
        self._data = robot.model.createData()

    def torque(self, q: np.ndarray, dq: np.ndarray, q_v: np.ndarray) -> np.ndarray:
        """The commanded torque (Nm) for joint positions ``q`` (rad), velocities ``dq`` (rad/s)
        and applied reference ``q_v`` (rad)."""
        gravity = pin.computeGeneralizedGravity(self.robot.model, self._data, q)
        return self.kp * (q_v - q) - self.kd * dq + gravity

    def lyapunov(self, q: np.ndarray, dq: np.ndarray, q_v: np.ndarray) -> float:
        """V = ½ q̇ᵀ M(q) q̇ + ½ (q_v − q)ᵀ K_P (q_v − q), eq. (11), J."""
        error = q_v - q
        kinetic = pin.computeKineticEnergy(self.robot.model, self._data, q, dq)
        return float(kinetic + 0.5 * error @ (self.kp * error))
