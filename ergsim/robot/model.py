"""The ERG's model of the Panda, computed with Pinocchio.

Points follow the paper's notation (Sec. III-A): p_i = k_i(q) is the origin of joint i for
i = 1…n and p_{n+1} the end-effector point, so a Panda has n + 1 = 8 points and 7 segments
p_i → p_{i+1}. Several Panda joint origins coincide (p_1 = p_2, p_5 = p_6): those segments
have zero length, and every geometric routine of ergsim handles them.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import pinocchio as pin

from ergsim import checks
from ergsim.robot.description import PandaDescription

LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotModel:
    """Kinematics and dynamics of a :class:`PandaDescription`, from Pinocchio.

    Every method takes joint positions ``q`` (rad) and, where needed, velocities ``dq``
    (rad/s) and torques ``tau`` (Nm), and calls Pinocchio once for its quantity. Use
    :meth:`configuration` to share one configuration's quantities between several users.
    """

    def __init__(self, description: PandaDescription | None = None) -> None:
        self.description = description if description is not None else PandaDescription()
        self.model = pin.buildModelFromXML(self.description.urdf)
        self.data = self.model.createData()
        self.nq = self.model.nq
        self.n_points = self.nq + 1
        self.ee_frame_id = self.model.getFrameId(self.description.ee_frame)
        ee_frame = self.model.frames[self.ee_frame_id]
        if ee_frame.parentJoint != self.nq:
            raise RuntimeError(f"end-effector frame {ee_frame.name} is not attached to the last joint")
        #: End-effector placement in the frame of joint n (a constant rigid offset).
        self.ee_offset = np.array(ee_frame.placement.homogeneous)

    # -- single quantities -------------------------------------------------------------
    def _q(self, q: np.ndarray) -> np.ndarray:
        return checks.vector("q", q, self.nq)

    def joint_points(self, q: np.ndarray) -> np.ndarray:
        """p_1…p_{n+1} = k_i(q) in the base frame, shape (n+1, 3), m."""
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return self._points_from_data()

    def _points_from_data(self) -> np.ndarray:
        points = np.empty((self.n_points, 3))
        oMi = self.data.oMi
        for i in range(1, self.nq + 1):
            points[i - 1] = oMi[i].translation
        last = oMi[self.nq].homogeneous
        points[self.nq] = last[:3, :3] @ self.ee_offset[:3, 3] + last[:3, 3]
        return points

    def point_jacobians(self, q: np.ndarray) -> np.ndarray:
        """Translational Jacobians J_i(q) with ṗ_i = J_i q̇, shape (n+1, 3, n), in the base frame."""
        q = self._q(q)
        pin.computeJointJacobians(self.model, self.data, q)
        jacobians = np.empty((self.n_points, 3, self.nq))
        for i in range(1, self.nq + 1):
            jacobians[i - 1] = pin.getJointJacobian(self.model, self.data, i, LOCAL_WORLD_ALIGNED)[:3]
        jacobians[self.nq] = pin.getFrameJacobian(self.model, self.data, self.ee_frame_id, LOCAL_WORLD_ALIGNED)[:3]
        return jacobians

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) of eq. (1), symmetric, kg m²."""
        upper = pin.crba(self.model, self.data, self._q(q))
        return np.triu(upper) + np.triu(upper, 1).T

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """g(q) of eq. (1), Nm."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, self._q(q)))

    def nonlinear_effects(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, q̇) q̇ + g(q), Nm."""
        return np.array(pin.nonLinearEffects(self.model, self.data, self._q(q), checks.vector("dq", dq, self.nq)))

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ = M⁻¹(τ − C q̇ − g) from eq. (1), rad/s² (articulated-body algorithm)."""
        return np.array(
            pin.aba(
                self.model,
                self.data,
                self._q(q),
                checks.vector("dq", dq, self.nq),
                checks.vector("tau", tau, self.nq),
            )
        )

    def ee_twist(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """End-effector twist ẋ_e = [ṗ_e, ω_e] in the base frame, shape (6,), m/s and rad/s."""
        pin.forwardKinematics(self.model, self.data, self._q(q), checks.vector("dq", dq, self.nq))
        velocity = pin.getFrameVelocity(self.model, self.data, self.ee_frame_id, LOCAL_WORLD_ALIGNED)
        return np.array(velocity.vector)

    def ee_pose(self, q: np.ndarray) -> np.ndarray:
        """End-effector pose as a 4×4 homogeneous transform in the base frame."""
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return np.array(self.data.oMi[self.nq].homogeneous) @ self.ee_offset

    def kinetic_energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        """½ q̇ᵀ M(q) q̇, J."""
        return float(pin.computeKineticEnergy(self.model, self.data, self._q(q), checks.vector("dq", dq, self.nq)))

    def configuration(self, q: np.ndarray) -> Configuration:
        """A :class:`Configuration` at ``q``: quantities computed once, on first use."""
        return Configuration(self, self._q(q))


class Configuration:
    """One joint vector and its quantities, each computed lazily and at most once.

    Constraints of the navigation field ask it for points, Jacobians and their
    pseudo-inverses; whichever asks first pays, the others read the cache (the way pink's
    and mink's ``Configuration`` do).
    """

    def __init__(self, robot: RobotModel, q: np.ndarray) -> None:
        self.robot = robot
        self.q = np.array(q, dtype=float)
        self.q.setflags(write=False)

    @cached_property
    def points(self) -> np.ndarray:
        """p_1…p_{n+1}, shape (n+1, 3), m (eq. 18)."""
        return self.robot.joint_points(self.q)

    @cached_property
    def jacobians(self) -> np.ndarray:
        """J_1…J_{n+1}, shape (n+1, 3, n)."""
        return self.robot.point_jacobians(self.q)

    @cached_property
    def jacobian_pinvs(self) -> np.ndarray:
        """Moore-Penrose pseudo-inverses J_i†, shape (n+1, n, 3) (eqs. 20, 24, 28).

        Singular values below 1e-9 m/rad are treated as zero, so the fixed base point has a
        zero pseudo-inverse rather than an infinite one.
        """
        return np.linalg.pinv(self.jacobians, rcond=1e-9)

    @cached_property
    def gravity(self) -> np.ndarray:
        """g(q), Nm."""
        return self.robot.gravity(self.q)
