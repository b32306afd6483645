"""Terminal sets that hold the robot's own limits after the prediction horizon.

The paper's DSM checks the predicted trajectory over [t, t + T] and bounds what follows by the
terminal energy V(x̂(t + T), q_v) ≤ E_term, eq. (41), with E_term = 12 J tuned on the robot.
That bound does not know the limits: 12 J lets joint 4 (k_P = 100 Nm/rad) travel
√(2 · 12 / 100) = 0.49 rad past q_v after the horizon while the joint range's static margin δ
keeps q_v only 0.1 rad from the limit, and the paper's lightly damped gains put the heavy
joints' speed peak at about a quarter period, ≈ 0.22 s after a step, just beyond a 0.2 s
horizon (docs/terminal-limits.md shows both on logged runs). The two constraints here close
those holes, with q_v held constant after t + T (as it is whenever Δ = 0):

:class:`TerminalJointRangeConstraint` — the joint range, from the Lyapunov function alone
(exact for the nonlinear closed loop):

1. With exact gravity compensation the closed loop (10) has V = ½q̇ᵀMq̇ + ½eᵀK_P e,
   e = q_v − q, and V̇ = −q̇ᵀK_D q̇ ≤ 0, so ½ k_j e_j² ≤ ½eᵀK_P e ≤ V(t + T) for every later t
   and joint j: |q_j − q_v,j| ≤ √(2 V(t + T) / k_j).
2. So if V(t + T) ≤ Γ_q(q_v) = min_j ½ k_j s_j², s_j = min(q_v,j − q_min,j, q_max,j − q_v,j)
   the distance of q_v to the nearer end of joint j's range, no joint leaves its range, ever.

The DSM term is κ (Γ_q(q_v) − V(q̂_{t+T}, q̂̇_{t+T}, q_v)), J, beside (41).

:class:`TerminalSpeedConstraint` — the joint speeds (4) and the end-effector speeds (5). The
same energy argument bounds them too, |q̇_j| ≤ √(2V (M⁻¹)_jj), but uselessly: joint 7 spins
the flange alone ((M⁻¹)_77 ≈ 200-270 kg⁻¹m⁻² over the range), so V would have to stay below
2.61² / (2 · 270) ≈ 0.013 J for its speed limit, and every motion would crawl (measured in
docs/terminal-limits.md). Energy does not in fact flow freely between the joints' modes, and
this set bounds the speeds on the closed loop linearised at q_v instead:

1. After the horizon, with x = [q − q_v, q̇], the closed loop (10) linearised about its
   equilibrium (M̄ = M(q_v); the Coriolis terms are second order in q̇ and drop out; gravity is
   compensated exactly) is ẋ = A x, A = [[0, I], [−M̄⁻¹K_P, −M̄⁻¹K_D]], stable since M̄, K_P and
   K_D are positive definite.
2. With A = W Λ W⁻¹ and c = W⁻¹ x(t + T), every output y = C x after the horizon is
   y(t + T + s) = Σ_m (C w_m) c_m e^{λ_m s}, and Re λ_m < 0 gives, for every s ≥ 0,
   ‖y‖ ≤ Σ_m |c_m| ‖C w_m‖: the peak bound of the modes, a bound of the linear response's
   whole future from the horizon's end state.
3. The outputs are the joint speeds (C = [0, I], each row), the end-effector linear and
   angular speeds (C = [0, J_v(q_v)] and [0, J_ω(q_v)], as norms).

The DSM term is κ min(min_j (q̇_max,j − b_j), v_max − b_v, ω_max − b_ω), rad/s and m/s
together, as eqs. (36)-(37) combine them.

:class:`TerminalTorqueConstraint` — the torques (2), on the same linearised tail. After the
horizon PD + g commands τ = K_P(q_v − q) − K_D q̇ + g(q), eq. (10); linearised about q_v,
g(q) ≈ g(q_v) + G (q − q_v) with G = ∂g/∂q at q_v, so τ − g(q_v) = C_τ x with
C_τ = [G − K_P, −K_D] is one more output of the modes, and
|τ_j| ≤ |g_j(q_v)| + Σ_m |c_m| |(C_τ w_m)_j| = b_τ,j for every s ≥ 0. The DSM term is
κ min_j (τ_max,j − b_τ,j), Nm, as eq. (34)'s. At rest b_τ = |g(q_v)|: its steady state is the
torque constraint's.

Assumptions: the ideal plant (the prediction's model is the plant's), exact gravity
compensation, q_v constant after t + T, no torque saturation after T, and, for the speeds and
the torques, that
the motion after the horizon is close enough to its linearisation about q_v (the Coriolis
terms and the change of M over the remaining motion are neglected): the limits campaign
(``ergsim campaign --kind limits``) measures what that leaves; docs/terminal-limits.md
compares the bound with the peaks that follow it.
"""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import Constraint
from ergsim.erg.prediction import Prediction
from ergsim.errors import ParameterError
from ergsim.robot.model import Configuration, RobotModel


def joint_range_gamma(q_v: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, kp: np.ndarray) -> float:
    """Γ_q(q_v) = min_j ½ k_j s_j², s_j = max(min(q_v,j − q_min,j, q_max,j − q_v,j), 0), J."""
    slack = np.maximum(np.minimum(q_v - q_min, q_max - q_v), 0.0)
    return float((0.5 * kp * slack**2).min())


class TerminalJointRangeConstraint(Constraint):
    """V(x̂(t + T), q_v) ≤ Γ_q(q_v): no joint can leave its range after the horizon.

    Args:
        q_min, q_max: the joint range, rad.
        kp: the diagonal of K_P, Nm/rad.
        kappa: κ of its DSM term (as κ^E of the terminal energy, it scales joules).
    """

    kind = "terminal_joint_range"

    def __init__(
        self,
        q_min: np.ndarray,
        q_max: np.ndarray,
        kp: np.ndarray,
        kappa: float,
        name: str = "terminal_joint_range",
        dsm: bool = True,
    ) -> None:
        super().__init__(name, kappa, dsm)
        self.q_min = checks.vector(f"{name}.q_min", q_min)
        self.q_max = checks.vector(f"{name}.q_max", q_max, self.q_min.shape[0])
        self.kp = checks.positive_vector("kp", kp, self.q_min.shape[0])

    def gamma(self, q_v: np.ndarray) -> float:
        """Γ_q(q_v), J."""
        return joint_range_gamma(np.asarray(q_v, dtype=float), self.q_min, self.q_max, self.kp)

    def margin(self, prediction: Prediction) -> float:
        return self.gamma(prediction.q_v) - prediction.terminal_energy

    def steady_state_margin(self, config: Configuration) -> float:
        """At rest V = 0 ≤ Γ_q: never binding (the joint-range constraint tests δ itself)."""
        return np.inf


class LinearisedTail:
    """The closed loop (10) linearised about q_v, for bounding the motion after the horizon.

    Per applied reference q_v (the last one is cached: q_v is held for many ticks): the modes
    W, Λ of A = [[0, I], [−M̄⁻¹K_P, −M̄⁻¹K_D]], M̄ = M(q_v), the end-effector Jacobian, g and
    ∂g/∂q at q_v; :meth:`bounds` then bounds every future joint and end-effector speed and every
    joint torque from a state at the horizon's end.

    Args:
        robot: the ERG's model.
        kp, kd: the diagonals of K_P (Nm/rad) and K_D (Nm s/rad).
    """

    def __init__(self, robot: RobotModel, kp: np.ndarray, kd: np.ndarray) -> None:
        self.robot = robot
        n = robot.nq
        self.kp = checks.positive_vector("kp", kp, n)
        self.kd = checks.positive_vector("kd", kd, n)
        self._data = robot.create_data()
        self._cache: tuple[bytes, tuple[np.ndarray, np.ndarray, np.ndarray] | None] | None = None
        # The bounds of the last state asked (the speed and torque sets ask for the same one).
        self._last_bounds: tuple[bytes, np.ndarray] | None = None

    def modes(self, q_v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(W⁻¹, the outputs of each mode, |g(q_v)|) at ``q_v``: the inverse of the modes W (2n,
        2n, complex), the (2n + 2, 2n) magnitudes |q̇_j| (rows 0…n−1), ‖J_v ẇ‖ and ‖J_ω ẇ‖ of
        each mode's velocity part ẇ (rows n, n + 1) and |(C_τ w)_j| (rows n + 2…2n + 1) of each
        mode w (columns), and the gravity torques' magnitudes (n, Nm); None if the modes cannot be
        computed."""
        q_v = np.asarray(q_v, dtype=float)
        key = q_v.tobytes()
        if self._cache is None or self._cache[0] != key:
            self._cache = (key, self._modes(q_v))
        return self._cache[1]

    def _modes(self, q_v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        n = self.robot.nq
        try:
            mass = self._data.mass_matrix(q_v)
            a = np.zeros((2 * n, 2 * n))
            a[:n, n:] = np.eye(n)
            a[n:, :n] = -np.linalg.solve(mass, np.diag(self.kp))
            a[n:, n:] = -np.linalg.solve(mass, np.diag(self.kd))
            _, w = np.linalg.eig(a)
            inverse = np.linalg.inv(w)
        except np.linalg.LinAlgError:
            return None
        position, velocity = w[:n], w[n:]
        jacobian = self._data.ee_jacobian(q_v)
        stiffness = self._data.gravity_derivative(q_v) - np.diag(self.kp)  # G − K_P
        outputs = np.empty((2 * n + 2, 2 * n))
        outputs[:n] = np.abs(velocity)
        outputs[n] = np.linalg.norm(jacobian[:3] @ velocity, axis=0)
        outputs[n + 1] = np.linalg.norm(jacobian[3:] @ velocity, axis=0)
        outputs[n + 2 :] = np.abs(stiffness @ position - self.kd[:, None] * velocity)  # C_τ w
        return inverse, outputs, np.abs(self._data.gravity(q_v))

    def bounds(self, q_v: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Bounds over the whole linearised motion from the state (``q`` rad, ``dq`` rad/s) with
        ``q_v`` (rad) held, 2n + 2 entries: |q̇_j| (rad/s), ‖ṗ_e‖ (m/s), ‖ω_e‖ (rad/s), then
        |τ_j| (Nm). Σ_m |c_m| ‖C w_m‖ with c = W⁻¹ [q − q_v, q̇], plus |g_j(q_v)| for the
        torques; infinite where the modes cannot be computed."""
        key = b"".join(np.asarray(v, dtype=float).tobytes() for v in (q_v, q, dq))
        if self._last_bounds is None or self._last_bounds[0] != key:
            self._last_bounds = (key, self._bounds(q_v, q, dq))
        return self._last_bounds[1].copy()

    def _bounds(self, q_v: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        n = self.robot.nq
        modes = self.modes(q_v)
        if modes is None:
            return np.full(2 * n + 2, np.inf)
        inverse, outputs, gravity = modes
        coefficients = np.abs(inverse @ np.concatenate([q - q_v, dq]))
        bounds = outputs @ coefficients
        bounds[n + 2 :] += gravity
        return bounds if np.all(np.isfinite(bounds)) else np.full(2 * n + 2, np.inf)

    def speed_bounds(self, q_v: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The speeds' entries of :meth:`bounds`: |q̇_j| (n, rad/s), ‖ṗ_e‖ (m/s), ‖ω_e‖ (rad/s)."""
        return self.bounds(q_v, q, dq)[: self.robot.nq + 2]

    def torque_bounds(self, q_v: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The torques' entries of :meth:`bounds`: |τ_j| (n, Nm)."""
        return self.bounds(q_v, q, dq)[self.robot.nq + 2 :]


class TerminalSpeedConstraint(Constraint):
    """The joint and end-effector speeds stay within their limits after the horizon, on the
    closed loop linearised at q_v (module docstring).

    It extends the DSM terms of those speeds past the horizon, so it watches only the speeds
    whose terms the ERG has: ``joints`` (eq. 36) and ``end_effector`` (eq. 37); a speed not
    watched has an infinite limit here (the paper's Exp. 3 leaves the end-effector speeds out
    on purpose).

    Args:
        tail: the linearised closed loop (the ERG's model and gains).
        dq_max: joint speed limits, rad/s.
        linear_max, angular_max: end-effector speed limits, m/s and rad/s.
        kappa: κ of its DSM term (as κ^q̇ of the joint speeds, eq. 36).
        joints, end_effector: which speeds it watches.
    """

    kind = "terminal_speed"

    def __init__(
        self,
        tail: LinearisedTail,
        dq_max: np.ndarray,
        linear_max: float,
        angular_max: float,
        kappa: float,
        name: str = "terminal_speed",
        dsm: bool = True,
        joints: bool = True,
        end_effector: bool = True,
    ) -> None:
        super().__init__(name, kappa, dsm)
        if not (joints or end_effector):
            raise ParameterError(name, "must watch the joint speeds, the end-effector speeds or both")
        self.tail = tail
        n = tail.robot.nq
        dq_max = checks.positive_vector(f"{name}.dq_max", dq_max, n)
        linear_max = checks.positive(f"{name}.linear_max", linear_max)
        angular_max = checks.positive(f"{name}.angular_max", angular_max)
        #: The limits watched (rad/s, m/s, rad/s), infinite for the speeds not watched.
        self.dq_max = dq_max if joints else np.full(n, np.inf)
        self.linear_max = linear_max if end_effector else np.inf
        self.angular_max = angular_max if end_effector else np.inf
        self._limits = np.concatenate([self.dq_max, [self.linear_max, self.angular_max]])

    def bounds(self, prediction: Prediction) -> np.ndarray:
        """The bounds of :meth:`LinearisedTail.speed_bounds` from the horizon's end state."""
        return self.tail.speed_bounds(prediction.q_v, prediction.q[-1], prediction.dq[-1])

    def margin(self, prediction: Prediction) -> float:
        return float((self._limits - self.bounds(prediction)).min())

    def steady_state_margin(self, config: Configuration) -> float:
        """At rest the tail is still: the margin is the smallest limit, always admissible."""
        return float(self._limits.min())


class TerminalTorqueConstraint(Constraint):
    """Every joint torque stays within its limit after the horizon, on the closed loop
    linearised at q_v (module docstring): it extends the torque term (34) past the horizon.

    Args:
        tail: the linearised closed loop (the ERG's model and gains).
        tau_max: torque limits, Nm (τ_min = −τ_max).
        kappa: κ of its DSM term (as κ^τ of the torques, eq. 34).
    """

    kind = "terminal_torque"

    def __init__(
        self, tail: LinearisedTail, tau_max: np.ndarray, kappa: float, name: str = "terminal_torque", dsm: bool = True
    ) -> None:
        super().__init__(name, kappa, dsm)
        self.tail = tail
        self.tau_max = checks.positive_vector(f"{name}.tau_max", tau_max, tail.robot.nq)

    def bounds(self, prediction: Prediction) -> np.ndarray:
        """The bounds of :meth:`LinearisedTail.torque_bounds` from the horizon's end state, Nm."""
        return self.tail.torque_bounds(prediction.q_v, prediction.q[-1], prediction.dq[-1])

    def margin(self, prediction: Prediction) -> float:
        return float((self.tau_max - self.bounds(prediction)).min())

    def steady_state_margin(self, config: Configuration) -> float:
        """At rest the tail is still and τ = g(q_v): the torque constraint's steady state."""
        return float((self.tau_max - np.abs(config.gravity)).min())
