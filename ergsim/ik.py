r"""Inverse kinematics: an end-effector pose reference x_{e,r} → a joint reference q_r.

The paper (Sec. IV, Fig. 2) turns a Cartesian end-effector pose reference into the joint
reference q_r of the trajectory-based ERG "by means of an inverse kinematics algorithm based on
Newton-Raphson iterations"; its experiments used the Newton-Raphson solver of the Orocos
Kinematics and Dynamics Library (KDL, ref. [45], Sec. V-A). :class:`IKSolver` is the same family
of solver, written on Pinocchio: damped least-squares (Levenberg-Marquardt) Newton steps on the
full 6-D pose error, projected onto the joint range.

Equations (SE(3) poses as 4×4 homogeneous transforms of the end-effector frame in the base frame;
positions in m, angles in rad, twists [v (m), ω (rad)] in the end-effector frame):

* error twist  e(q) = log6(T(q)⁻¹ T_target) ∈ ℝ⁶, which is 0 iff T(q) = T_target;
* Jacobian     J(q) = Jlog6(T_target⁻¹ T(q)) · J_b(q) ∈ ℝ^{6×7}, J_b the body (LOCAL) frame
  Jacobian of the end-effector, so that a joint step Δq changes the error by −J Δq (first order);
* step         Δq = Jᵀ (J Jᵀ + λ I₆)⁻¹ e, rad, with the adaptive damping λ = min(λ₀, ‖e‖²)
  (λ₀ = ``damping``, in m²; ‖e‖² adds m² and rad², i.e. 1 m ≙ 1 rad; floored at 1e-12 m²). The damping grows with the
  error up to λ₀: far from the target (or for an unreachable one) it is λ₀ and keeps the step
  bounded near singularities; close to the target λ = ‖e‖² → 0, the Levenberg-Marquardt rule of
  Yamashita & Fukushima ("On the rate of convergence of the Levenberg-Marquardt method",
  Computing Suppl. 15, 2001), which keeps Newton's quadratic convergence where J Jᵀ is
  ill-conditioned (with a fixed λ₀, targets with the arm nearly stretched, q₄ near its −0.07 rad
  limit, converged only linearly);
* joint-range awareness: a joint resting on a limit whose step points outwards is frozen for the
  step (its column of J zeroed and the step recomputed, an active set), so the other joints take
  over its share; then the step's Euclidean norm is capped at ``max_step`` rad and
  q ← clip(q + Δq, q_min, q_max), so the iterate never leaves the joint range.

Jlog6 is evaluated at M⁻¹ = T_target⁻¹ T(q), not at M = T(q)⁻¹ T_target: since e = −log6(M⁻¹) and
a joint motion perturbs T(q), hence M⁻¹, on the right by exp(J_b δq), −∂e/∂q = Jlog6(M⁻¹) J_b exactly;
Jlog6(M) J_b is exact only at M = I. Both tend to J_b at the solution.

Per iteration the solver makes one Pinocchio pass for the kinematics and all joint Jacobians
(``computeJointJacobians``), then reads the frame pose and Jacobian from it, one ``log6`` and one
``Jlog6``, and solves one 6×6 system (two when a joint limit is active).

Converged means ‖p(q) − p_target‖ ≤ ``position_tolerance`` (m) and
∠(R(q)ᵀ R_target) ≤ ``rotation_tolerance`` (rad). A call never raises on an unreachable pose:
when the budget runs out it returns the best iterate seen, ranked by the weighted error
‖p(q) − p_target‖ + 0.1 m/rad · ∠(R(q)ᵀ R_target) (10 cm of position weigh as much as 1 rad of
orientation), with ``converged=False``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ergsim import checks
from ergsim.errors import ParameterError
from ergsim.pose import check_pose
from ergsim.robot.model import RobotModel

#: Weight of the rotation error in the ranking of iterates (m/rad): ‖Δp‖ + ROTATION_WEIGHT · θ.
ROTATION_WEIGHT = 0.1

#: Lower bound on the adaptive damping (m²), so J Jᵀ + λ I stays invertible when an active joint limit
#: or a singularity makes J rank-deficient and the error is already tiny.
DAMPING_FLOOR = 1e-12

_LOCAL = pin.ReferenceFrame.LOCAL


@dataclass(frozen=True)
class IKResult:
    """The outcome of one :meth:`IKSolver.solve` call.

    Attributes:
        q: joint positions (7,), rad, within [q_min, q_max].
        position_error: ‖p(q) − p_target‖, m.
        rotation_error: angle of R(q)ᵀ R_target, rad, in [0, π].
        converged: both errors within the solver's tolerances.
        iterations: Newton steps taken (0 if ``q_start`` already met the tolerances).
    """

    q: np.ndarray
    position_error: float
    rotation_error: float
    converged: bool
    iterations: int


def _iterations(name: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ParameterError(name, f"expected a positive integer, got {value!r}")
    return int(value)


class IKSolver:
    """Damped least-squares Newton-Raphson IK on the full 6-D end-effector pose (see the module docstring).

    Args:
        robot: the robot; its end-effector frame ``robot.ee_frame_id`` is the one placed at the target.
        q_min, q_max: joint range (rad); every iterate is clipped into it.
        iterations: default Newton-step budget per :meth:`solve` call (stops earlier on convergence).
        damping: λ₀ > 0, the cap of the adaptive damping λ = min(λ₀, ‖e‖²) (m², with 1 m ≙ 1 rad).
        position_tolerance: convergence threshold on ‖p(q) − p_target‖, m.
        rotation_tolerance: convergence threshold on ∠(R(q)ᵀ R_target), rad.
        max_step: cap on ‖Δq‖ per iteration, rad.

    The solver owns its own Pinocchio ``Data``, so it does not disturb ``robot.data``. It is not
    thread-safe (one solver per thread). Warm-starting from the previous tick's solution is the
    caller's job: pass it as ``q_start``.
    """

    def __init__(
        self,
        robot: RobotModel,
        q_min: np.ndarray,
        q_max: np.ndarray,
        iterations: int = 20,
        damping: float = 1e-3,
        position_tolerance: float = 1e-4,
        rotation_tolerance: float = 1e-3,
        max_step: float = 0.2,
    ) -> None:
        self.robot = robot
        self.nq = robot.model.nq
        self.q_min = checks.vector("q_min", q_min, self.nq)
        self.q_max = checks.vector("q_max", q_max, self.nq)
        if np.any(self.q_min >= self.q_max):
            raise ParameterError("q_min", f"must be below q_max joint by joint, got {self.q_min} and {self.q_max}")
        self.iterations = _iterations("iterations", iterations)
        self.damping = checks.positive("damping", damping)
        self.position_tolerance = checks.positive("position_tolerance", position_tolerance)
        self.rotation_tolerance = checks.positive("rotation_tolerance", rotation_tolerance)
        self.max_step = checks.positive("max_step", max_step)
        self._model = robot.model
        self._data = robot.model.createData()
        self._frame_id = robot.ee_frame_id
        self._eye6 = np.eye(6)

    def solve(self, target: np.ndarray, q_start: np.ndarray, iterations: int | None = None) -> IKResult:
        """Joint positions placing the end-effector frame at ``target``.

        Args:
            target: 4×4 homogeneous pose of the end-effector frame in the base frame (m).
            q_start: initial guess (7,), rad; clipped into [q_min, q_max] first.
            iterations: Newton-step budget for this call; defaults to the constructor's.

        Returns:
            The first iterate meeting both tolerances (``converged=True``), or else the best iterate
            seen by the weighted error ‖Δp‖ + 0.1 m/rad · θ (``converged=False``).

        Raises:
            ParameterError: ``target`` is not a 4×4 homogeneous transform with a rotation block, or
                ``q_start`` has the wrong length or non-finite values, or ``iterations`` is not a
                positive integer. An unreachable target never raises.
        """
        target_se3 = pin.SE3(check_pose("target", target))
        target_inverse = target_se3.inverse()
        p_target = target_se3.translation
        q = np.clip(checks.vector("q_start", q_start, self.nq), self.q_min, self.q_max)
        budget = self.iterations if iterations is None else _iterations("iterations", iterations)

        model, data, frame_id = self._model, self._data, self._frame_id
        q_min, q_max, max_step, damping, eye6 = self.q_min, self.q_max, self.max_step, self.damping, self._eye6
        position_tolerance, rotation_tolerance = self.position_tolerance, self.rotation_tolerance

        best_q, best_score, best_errors = q, math.inf, (math.inf, math.inf)
        steps = 0
        while True:
            # One pass gives the forward kinematics (data.oMi) and every joint Jacobian.
            pin.computeJointJacobians(model, data, q)
            pose = pin.updateFramePlacement(model, data, frame_id)
            error = pin.log6(pose.actInv(target_se3)).vector
            offset = pose.translation - p_target
            position_error = math.sqrt(float(offset @ offset))
            rotation = error[3:]  # the angular part of log6 is log3(R(q)ᵀ R_target)
            rotation_error = math.sqrt(float(rotation @ rotation))
            score = position_error + ROTATION_WEIGHT * rotation_error
            if score < best_score:
                best_q, best_score, best_errors = q, score, (position_error, rotation_error)
            if position_error <= position_tolerance and rotation_error <= rotation_tolerance:
                return IKResult(q, position_error, rotation_error, True, steps)
            if steps >= budget:
                break
            jacobian = pin.Jlog6(target_inverse.act(pose)) @ pin.getFrameJacobian(model, data, frame_id, _LOCAL)
            # Adaptive damping λ = min(λ₀, max(‖e‖², λ_floor)) (m², 1 m ≙ 1 rad).
            damping_k = min(damping, max(float(error @ error), DAMPING_FLOOR))
            lhs = jacobian @ jacobian.T
            lhs += damping_k * eye6
            step = jacobian.T @ np.linalg.solve(lhs, error)
            # Active set: a joint resting on a limit and stepping outwards is frozen for this step
            # (its column dropped), so the other joints take up its share of the task.
            blocked = ((q <= q_min) & (step < 0.0)) | ((q >= q_max) & (step > 0.0))
            if blocked.any():
                jacobian[:, blocked] = 0.0
                lhs = jacobian @ jacobian.T
                lhs += damping_k * eye6
                step = jacobian.T @ np.linalg.solve(lhs, error)
            step_norm = math.sqrt(float(step @ step))
            if step_norm > max_step:
                step *= max_step / step_norm
            q = np.clip(q + step, q_min, q_max)
            steps += 1
        return IKResult(best_q, best_errors[0], best_errors[1], False, steps)
