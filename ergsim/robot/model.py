"""The ERG's model of the Panda, computed with Pinocchio.

Points follow the paper's notation (Sec. III-A): p_i = k_i(q) is the origin of joint i for
i = 1…n and p_{n+1} the end-effector point, so a Panda has n + 1 = 8 points and 7 segments
p_i → p_{i+1}. Several Panda joint origins coincide (p_1 = p_2, p_5 = p_6): those segments
have zero length, and every geometric routine of ergsim handles them.

The ERG's body (:class:`ergsim.robot.body.Body`) is those segments with a radius each (the
capsules; zero in the paper's model) and, when the payload has a size, its centre as one more
body point: :meth:`RobotData.body_points` are p_1 … p_{n+1} then those extra points.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numpy as np
import pinocchio as pin

from ergsim import checks
from ergsim.robot.body import Body, panda_body
from ergsim.robot.description import FLANGE_FRAME, PandaDescription

LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotModel:
    """The Panda of a :class:`PandaDescription` as Pinocchio sees it: an immutable model.

    Like Pinocchio's own Model/Data split, the model holds no computation state: every
    quantity is computed in a :class:`RobotData` (:meth:`create_data`) that its user owns, so
    one model can serve many users (the governor, the controller, the recorder, several runs)
    without one's computation overwriting another's.
    """

    def __init__(self, description: PandaDescription | None = None, link_radii: Sequence[float] | None = None) -> None:
        """``link_radii``: the capsule radius of each segment p_i → p_{i+1} (m), or None for the
        paper's segment model (:attr:`body`)."""
        self.description = description if description is not None else PandaDescription()
        self.model = pin.buildModelFromXML(self.description.urdf)
        self.nq = self.model.nq
        self.n_points = self.nq + 1
        self.ee_frame_id = self.model.getFrameId(self.description.ee_frame)
        ee_frame = self.model.frames[self.ee_frame_id]
        if ee_frame.parentJoint != self.nq:
            raise RuntimeError(f"end-effector frame {ee_frame.name} is not attached to the last joint")
        #: End-effector placement in the frame of joint n (a constant rigid offset).
        self.ee_offset = np.array(ee_frame.placement.homogeneous)
        self.ee_offset.setflags(write=False)
        payload = self.description.payload
        payload_center = None
        if payload is not None and payload.mass > 0:  # the payload's centre in the frame of joint n
            flange = self.model.frames[self.model.getFrameId(FLANGE_FRAME)]
            payload_center = flange.placement.act(np.asarray(payload.com, dtype=float))
        #: The ERG's body: capsules around the segments and the payload (:mod:`ergsim.robot.body`).
        self.body: Body = panda_body(
            self.n_points, link_radii, payload_center, payload.radius if payload is not None else 0.0
        )

    def create_data(self) -> RobotData:
        """A new :class:`RobotData`: the workspace in which this model's quantities are computed."""
        return RobotData(self)

    def configuration(self, q: np.ndarray, data: RobotData | None = None) -> Configuration:
        """A :class:`Configuration` at ``q``: quantities computed once, on first use, in ``data``
        (a new one if None)."""
        return Configuration(self, checks.vector("q", q, self.nq), data)


class RobotData:
    """Where a :class:`RobotModel`'s quantities are computed: one Pinocchio Data.

    Every method takes joint positions ``q`` (rad) and, where needed, velocities ``dq``
    (rad/s) and torques ``tau`` (Nm), calls Pinocchio once for its quantity and returns a
    new array. A RobotData belongs to one user at a time (it is overwritten by every call).
    """

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.nq = robot.nq

    def _q(self, q: np.ndarray) -> np.ndarray:
        return checks.vector("q", q, self.nq)

    def joint_points(self, q: np.ndarray) -> np.ndarray:
        """p_1…p_{n+1} = k_i(q) in the base frame, shape (n+1, 3), m."""
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return self._points_from_data()

    def _points_from_data(self) -> np.ndarray:
        robot = self.robot
        points = np.empty((robot.n_points, 3))
        oMi = self.data.oMi
        for i in range(1, self.nq + 1):
            points[i - 1] = oMi[i].translation
        last = oMi[self.nq].homogeneous
        points[self.nq] = last[:3, :3] @ robot.ee_offset[:3, 3] + last[:3, 3]
        return points

    def body_points(self, q: np.ndarray) -> np.ndarray:
        """The body points (p_1…p_{n+1}, then the extra points of :attr:`RobotModel.body`),
        shape (P, 3), m."""
        points = self.joint_points(q)
        extra = self.robot.body.extra_offsets
        if not extra.size:
            return points
        last = self.data.oMi[self.nq]
        return np.vstack([points, extra @ np.asarray(last.rotation).T + last.translation])

    def body_jacobians(self, q: np.ndarray) -> np.ndarray:
        """Translational Jacobians of the body points, shape (P, 3, n): those of
        :meth:`point_jacobians`, then the extra points' (rigid on the last link)."""
        jacobians = self.point_jacobians(q)
        extra = self.robot.body.extra_offsets
        if not extra.size:
            return jacobians
        spatial = pin.getJointJacobian(self.model, self.data, self.nq, LOCAL_WORLD_ALIGNED)  # at joint n's origin
        last = self.data.oMi[self.nq]
        offsets = extra @ np.asarray(last.rotation).T  # from joint n's origin, base frame
        # v_p = v_o + ω × r = J_v q̇ − r × (J_ω q̇)
        crossed = np.stack([-np.cross(offset[None, :], spatial[3:].T).T for offset in offsets])
        return np.concatenate([jacobians, spatial[:3][None] + crossed], axis=0)

    def point_jacobians(self, q: np.ndarray) -> np.ndarray:
        """Translational Jacobians J_i(q) with ṗ_i = J_i q̇, shape (n+1, 3, n), in the base frame."""
        q = self._q(q)
        pin.computeJointJacobians(self.model, self.data, q)
        jacobians = np.empty((self.robot.n_points, 3, self.nq))
        for i in range(1, self.nq + 1):
            jacobians[i - 1] = pin.getJointJacobian(self.model, self.data, i, LOCAL_WORLD_ALIGNED)[:3]
        jacobians[self.nq] = pin.getFrameJacobian(self.model, self.data, self.robot.ee_frame_id, LOCAL_WORLD_ALIGNED)[
            :3
        ]
        return jacobians

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) of eq. (1), symmetric, kg m²."""
        upper = pin.crba(self.model, self.data, self._q(q))
        return np.triu(upper) + np.triu(upper, 1).T

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """g(q) of eq. (1), Nm."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, self._q(q)))

    def gravity_derivative(self, q: np.ndarray) -> np.ndarray:
        """∂g/∂q at ``q``, shape (n, n), Nm/rad."""
        return np.array(pin.computeGeneralizedGravityDerivatives(self.model, self.data, self._q(q)))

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
        velocity = pin.getFrameVelocity(self.model, self.data, self.robot.ee_frame_id, LOCAL_WORLD_ALIGNED)
        return np.array(velocity.vector)

    def ee_jacobian(self, q: np.ndarray) -> np.ndarray:
        """End-effector Jacobian [J_v; J_ω] with ẋ_e = J q̇ in the base frame (the frame's
        LOCAL_WORLD_ALIGNED Jacobian, as :meth:`ee_twist`), shape (6, n)."""
        q = self._q(q)
        pin.computeJointJacobians(self.model, self.data, q)
        return np.array(pin.getFrameJacobian(self.model, self.data, self.robot.ee_frame_id, LOCAL_WORLD_ALIGNED))

    def ee_pose(self, q: np.ndarray) -> np.ndarray:
        """End-effector pose as a 4×4 homogeneous transform in the base frame."""
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return np.array(self.data.oMi[self.nq].homogeneous) @ self.robot.ee_offset

    def kinetic_energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        """½ q̇ᵀ M(q) q̇, J."""
        return float(pin.computeKineticEnergy(self.model, self.data, self._q(q), checks.vector("dq", dq, self.nq)))

    def link_placements(self, q: np.ndarray) -> list[tuple[str, np.ndarray]]:
        """The pose (4×4, base frame, m) of every body frame of the model at ``q`` (rad), in model
        order: for the Panda panda_link0 … panda_link8 and the payload or hand links."""
        pin.forwardKinematics(self.model, self.data, self._q(q))
        pin.updateFramePlacements(self.model, self.data)
        return [
            (frame.name, np.array(self.data.oMf[i].homogeneous))
            for i, frame in enumerate(self.model.frames)
            if frame.type == pin.FrameType.BODY
        ]


class Configuration:
    """One joint vector and its quantities, each computed lazily and at most once.

    Constraints of the navigation field ask it for points, Jacobians and their
    pseudo-inverses; whichever asks first pays, the others read the cache (the way pink's
    and mink's ``Configuration`` do). They are computed in ``data``, a :class:`RobotData`
    that the caller lends (a new one if not given).
    """

    def __init__(self, robot: RobotModel, q: np.ndarray, data: RobotData | None = None) -> None:
        self.robot = robot
        self.data = data if data is not None else robot.create_data()
        self.q = np.array(q, dtype=float)
        self.q.setflags(write=False)

    @cached_property
    def points(self) -> np.ndarray:
        """The body points: p_1…p_{n+1} (eq. 18) and the extra ones, shape (P, 3), m."""
        return self.data.body_points(self.q)

    @cached_property
    def jacobians(self) -> np.ndarray:
        """Their translational Jacobians J_1…J_P, shape (P, 3, n)."""
        return self.data.body_jacobians(self.q)

    @cached_property
    def jacobian_pinvs(self) -> np.ndarray:
        """Moore-Penrose pseudo-inverses J_i†, shape (P, n, 3) (eqs. 20, 24, 28).

        Singular values below 1e-9 m/rad are treated as zero, so the fixed base point has a
        zero pseudo-inverse rather than an infinite one.
        """
        return np.linalg.pinv(self.jacobians, rcond=1e-9)

    @cached_property
    def gravity(self) -> np.ndarray:
        """g(q), Nm."""
        return self.data.gravity(self.q)
