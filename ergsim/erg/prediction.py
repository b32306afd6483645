"""The trajectory prediction of the DSM, eqs. (31)-(32).

From the current state (q, q̇), the pre-stabilised system (10) is simulated with the applied
reference q_v held constant, by symplectic Euler with step dt over N steps (T = N dt):

    τ̂_{k+1} = K_P (q_v − q̂_k) − K_D q̂̇_k + g(q̂_k)
    q̂̈_{k+1} = M⁻¹(q̂_k) (τ̂_{k+1} − C(q̂_k, q̂̇_k) q̂̇_k − g(q̂_k))
    q̂̇_{k+1} = q̂̇_k + q̂̈_{k+1} dt
    q̂_{k+1} = q̂_k + q̂̇_{k+1} dt

Per step Pinocchio is called twice: once for g (which τ̂ needs) and once for the
articulated-body algorithm in the WORLD convention, which returns q̂̈ and, as by-products,
the joint placements and spatial velocities of state k, from which the joint points and the
end-effector twist are taken. Everything the margins read is stored as arrays over the
horizon, so no constraint loops over steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ergsim import checks
from ergsim.errors import ParameterError
from ergsim.robot.model import RobotModel

#: Predicted joint speeds beyond this (rad/s) count as a diverged prediction.
DIVERGENCE_SPEED = 1e3


@dataclass(frozen=True)
class Prediction:
    """One predicted trajectory over t' ∈ [t, t + T] for a constant q_v.

    Index k = 0 is the current state (eq. 31), k = N the end of the horizon.

    Attributes:
        q_v: the applied reference held over the horizon, (n,), rad.
        dt: prediction step, s.
        q, dq: q̂_k and q̂̇_k, (N+1, n), rad and rad/s.
        tau: τ̂_{k+1} for k = 0…N−1, (N, n), Nm.
        points: the body points p̂_{k,i} = k_i(q̂_k) (p_1…p_{n+1}, then the extra points of the
            robot's body, :mod:`ergsim.robot.body`), (N+1, P, 3), m.
        ee_twist: [ṗ_e, ω_e] at each step, (N+1, 6), m/s and rad/s.
        terminal_energy: V(q̂_N, q̂̇_N, q_v) of eq. (42), J.
        valid: False if the rollout produced non-finite numbers or diverged; the DSM is then 0.
    """

    q_v: np.ndarray
    dt: float
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    points: np.ndarray
    ee_twist: np.ndarray
    terminal_energy: float
    valid: bool = True

    @property
    def steps(self) -> int:
        return self.tau.shape[0]


class Predictor:
    """Rolls out eq. (32) for a robot model and PD gains.

    Args:
        robot: the ERG's model.
        kp, kd: PD gains (diagonals), as in eq. (9).
        dt: prediction step, s (paper: 2 ms).
        steps: number of steps N (paper: 100, so T = 200 ms).
    """

    def __init__(self, robot: RobotModel, kp: np.ndarray, kd: np.ndarray, dt: float = 0.002, steps: int = 100) -> None:
        self.robot = robot
        self.kp = checks.positive_vector("kp", kp, robot.nq)
        self.kd = checks.positive_vector("kd", kd, robot.nq)
        self.dt = checks.positive("prediction.dt", dt)
        if isinstance(steps, bool) or int(steps) != steps or steps < 1:
            raise ParameterError("prediction.steps", f"must be a whole number >= 1, got {steps!r}")
        self.steps = int(steps)
        self.horizon = self.dt * self.steps
        self._model = robot.model
        self._data = robot.model.createData()
        self._ee_offset = robot.ee_offset[:3, 3].copy()
        self._extra_offsets = robot.body.extra_offsets
        self._n_body = robot.body.n_points

    def predict(self, q: np.ndarray, dq: np.ndarray, q_v: np.ndarray) -> Prediction:
        """Predict from state (``q`` rad, ``dq`` rad/s) with ``q_v`` (rad) held."""
        n, steps, dt = self.robot.nq, self.steps, self.dt
        model, data = self._model, self._data
        kp, kd = self.kp, self.kd
        q_hat = np.empty((steps + 1, n))
        dq_hat = np.empty((steps + 1, n))
        tau_hat = np.empty((steps, n))
        placements = np.empty((steps + 1, n, 4, 4))
        spatial_velocity = np.empty((steps + 1, 6))
        q_hat[0] = q
        dq_hat[0] = dq
        q_v = np.array(q_v, dtype=float)
        # References into Pinocchio's data, refreshed in place by every aba call.
        joints = list(data.oMi)[1:]
        last_velocity = data.ov[n]
        world = pin.Convention.WORLD
        aba = pin.aba
        gravity = pin.computeGeneralizedGravity
        with np.errstate(all="ignore"):
            for k in range(steps):
                qk = q_hat[k]
                dqk = dq_hat[k]
                tau = kp * (q_v - qk) - kd * dqk + gravity(model, data, qk)
                tau_hat[k] = tau
                ddq = aba(model, data, qk, dqk, tau, world)
                placement = placements[k]
                for i, joint in enumerate(joints):
                    placement[i] = joint.homogeneous
                spatial_velocity[k] = last_velocity.vector
                next_dq = dq_hat[k + 1]
                np.multiply(ddq, dt, out=next_dq)
                next_dq += dqk
                np.multiply(next_dq, dt, out=q_hat[k + 1])
                q_hat[k + 1] += qk
            aba(model, data, q_hat[steps], dq_hat[steps], tau, world)  # kinematics of the last state
            placement = placements[steps]
            for i, joint in enumerate(joints):
                placement[i] = joint.homogeneous
            spatial_velocity[steps] = last_velocity.vector
        speed = np.abs(dq_hat).max()
        if not (speed < DIVERGENCE_SPEED and np.isfinite(q_hat).all() and np.isfinite(tau_hat).all()):
            nan = np.full((steps + 1, self._n_body, 3), np.nan)
            return Prediction(q_v, dt, q_hat, dq_hat, tau_hat, nan, np.full((steps + 1, 6), np.nan), np.inf, False)

        points = np.empty((steps + 1, self._n_body, 3))
        points[:, :n] = placements[:, :, :3, 3]
        last = placements[:, n - 1]
        ee_point = np.einsum("kij,j->ki", last[:, :3, :3], self._ee_offset) + last[:, :3, 3]
        points[:, n] = ee_point
        if self._extra_offsets.size:  # the body's points on the last link (the payload's centre)
            points[:, n + 1 :] = np.einsum("kij,ej->kei", last[:, :3, :3], self._extra_offsets) + last[:, None, :3, 3]
        # ov is the world-frame spatial velocity at the world origin: v_p = v_o + ω × p.
        angular = spatial_velocity[:, 3:]
        linear = spatial_velocity[:, :3] + np.cross(angular, ee_point)
        ee_twist = np.concatenate([linear, angular], axis=1)
        kinetic = pin.computeKineticEnergy(model, data, q_hat[steps], dq_hat[steps])
        error = q_v - q_hat[steps]
        terminal_energy = float(kinetic + 0.5 * error @ (kp * error))
        return Prediction(q_v, dt, q_hat, dq_hat, tau_hat, points, ee_twist, terminal_energy, True)
