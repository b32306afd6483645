"""A torque-level control-barrier-function safety filter between PD + g and the robot.

Unlike the other layers, which shape the applied reference q_v at the ERG rate, this one
filters the torque itself, at the control rate (1 kHz): there is no governor (q_v = q_r, kept
for the log), the nominal torque is PD + g towards q_r, eq. (9),

    τ_nom = K_P (q_r − q) − K_D q̇ + g(q),

and the torque sent to the robot is the solution of a QP over τ whose constraints are barrier
conditions on the robot's state z = [q, q̇] through its dynamics, eq. (1),

    q̈ = M(q)⁻¹ (τ − n(q, q̇)),   n = C(q, q̇) q̇ + g(q)    (Pinocchio: computeMinverse, nonLinearEffects)

on the ERG's model. This is the safety filter that the control-barrier-function literature
deploys on a torque-controlled arm; the anchor is OSCBF (D. Morton and M. Pavone, "Safe,
Task-Consistent Manipulation with Operational Space Control Barrier Functions", 2025; public
code StanfordASL/oscbf), which runs such a QP at kilohertz rates on a Panda with collision,
joint-range and speed barriers. Its task-consistent objective is for operational-space
nominal controllers; ours is joint space, so the objective is Gauss's principle of least
constraint (the filtered motion closest to the nominal one in the kinetic-energy metric):

    min_τ  ½ (τ − τ_nom)ᵀ M⁻¹ (τ − τ_nom)  =  ½ (q̈ − q̈_nom)ᵀ M (q̈ − q̈_nom)
    s.t.   ∇h_k M⁻¹ τ ≥ ∇h_k M⁻¹ n − d_k − α₁ ḣ_k − α₀ h_k        every pair k   (1)
           l_j ≤ (M⁻¹ (τ − n))_j ≤ u_j                             every joint j  (2)
           −v̄ᵀ J_v M⁻¹ τ ≥ ... (end-effector speeds, see (3))
           −τ_max ≤ τ ≤ τ_max                                      (proxsuite's box)

**Collision barriers (1), relative degree 2.** For pair k (obstacle j, segment or point i of
the robot's body: the pairs of :mod:`ergsim.safety.pairs`, which SSM and the velocity CBF
watch), h_k = D_k(q, t) − δ_j, the clearance less the obstacle's static margin. Its time
derivatives along the dynamics are

    ḣ_k = ∇h_k q̇ − w_k,        ḧ_k = ∇h_k q̈ + d_k,   d_k = q̇ᵀ ∇²h_k q̇

with w_k the obstacle's closing speed (below) and d_k the drift: the clearance's curvature
along the motion, which holds both the points' J̇ q̇ and the change of the pair's normal. The
high-order (exponential) barrier condition ḧ + α₁ ḣ + α₀ h ≥ 0 (Nguyen and Sreenath,
"Exponential Control Barrier Functions for Enforcing High Relative-Degree Safety-Critical
Constraints", ACC 2016; Xiao and Belta, "Control Barrier Functions for Systems with High
Relative Degree", CDC 2019) keeps h ≥ 0 when s² + α₁ s + α₀ has real negative roots −λ₁, −λ₂
(α₁ = λ₁ + λ₂, α₀ = λ₁λ₂: h₁ = ḣ + λ₁ h and h₁' + λ₂ h₁ ≥ 0 are two nested first-order
barriers, cbfpy's h_2 / alpha / alpha_2 as OSCBF uses it) and the state starts inside
(h ≥ 0, ḣ + λ₁ h ≥ 0); ``alpha1² ≥ 4 alpha0`` is checked. Substituting q̈ gives row (1).

How ∇h, d and the body's motion are computed: one Pinocchio pass at (q, q̇) gives every body
point p_i (joint origins, the end-effector point, the payload's centre: the ERG's body), its
Jacobian J_i and its drift acceleration a_i = J̇_i q̇ (``getClassicalAcceleration`` with q̈ = 0;
the points rigid on the last link from its twist, a + α × r + ω × (ω × r)). The obstacles'
own clearance functions (every kind of :mod:`ergsim.obstacles`, no normal of its own needed,
as in :mod:`ergsim.safety.pairs`) are then evaluated at point sets built from them: at p (D),
at p + ε J_i e_j for each joint j (the forward-difference gradient, ε =
:data:`ergsim.safety.pairs.GRADIENT_STEP`), at p + s_a a (the drift's J̇q̇ part, ∇_p D · a, by a
forward difference) and at p ± s v, v_i = J_i q̇ (its curvature part vᵀ ∇²_p D v, by the second
difference (D₊ − 2D + D₋)/s²); s and s_a move no point more than :data:`CURVE_STEP`, so the
error is of order (CURVE_STEP / curvature radius) and the rounding 10⁻¹⁶ m / CURVE_STEP². The
curvature part is kept within ±‖v‖²_max / :data:`CURVATURE_RADIUS`: a clearance of the capsule
model has a kink where its closest points jump (a capsule parallel to a cylinder's axis), and
there the second difference is a spike of thousands of m/s² that no torque can meet.

**People.** Their perceived parts move at the perception rate (100 Hz) while the filter runs
at 1 kHz, so their closing speed is measured between perception samples: per moving obstacle
the filter keeps the body points, clearances and time of the tick it last saw the obstacle
move; when its clearances at those points change, w_k = −ΔD_k / Δt over that interval (a
dropped sample makes the interval longer, not the speed larger), and it is held until the
next move (0 before the first). The condition assumes the part moves at that constant speed
(ẇ = 0, and no change of w with the robot's motion): the filter knows no more of a person.

**Joint range and speed (2).** The range barriers q − q_min − δ_q and q_max − δ_q − q are of
relative degree 2 (the same α₁, α₀); the speed barriers q̄̇ ∓ q̇, q̄̇ = (1 − margin) q̇_max,
of relative degree 1, q̈ ≤ γ_v (q̄̇ − q̇) and q̈ ≥ −γ_v (q̄̇ + q̇). Per joint they bound q̈_j:

    l_j = max(−α₁ q̇_j − α₀ (q_j − q_min,j − δ_q),  −γ_v (q̄̇_j + q̇_j),  −a_j)
    u_j = min(−α₁ q̇_j + α₀ (q_max,j − δ_q − q_j),   γ_v (q̄̇_j − q̇_j),   a_j)

with a = ``acceleration_scale`` · q̈_max, Franka's published joint acceleration limits
(:data:`ergsim.robot.limits.DDQ_MAX`). Without them the filter passes PD + g's torque steps
whole, and on a robot whose torque changes at most 1 Nm per tick (libfranka's rate limiter, the
identified plant's) the torque that set a joint going cannot be taken back before the joint has
run far past its speed limit (measured on Exp. 3's step to qB on the identified plant: joint 1
at 13 rad/s; with them, 0.02 rad/s over joint 6's limit at worst).

**End-effector speeds (3)**, Franka's other two reflexes: h_v = ½ (v̄² − ‖v_e‖²) with v_e =
J_e q̇ and v̄ = (1 − margin) · 1.7 m/s, ḣ_v = −v_eᵀ (J_e q̈ + J̇_e q̇) ≥ −γ_v h_v, and the same
for the angular speed ω_e (2.5 rad/s). Relative degree 1; on by default (``ee_speed``).

**The torque limits** are proxsuite's box constraints: the filtered torque never exceeds
τ_max, so Franka's torque reflex (on the command) cannot fire, and it changes by at most
``torque_rate`` · T_s per tick (libfranka's rate limiter, 1000 Nm/s: a command that changes
faster is cut by the robot's interface, and the barrier conditions the QP met would not be the
ones the joints see). What the interface's low-pass filter and delay then do to it (the
identified plant's), the filter does not know.

**The QP** (7 variables, one row per pair, 7 joint rows, 2 speed rows; rows in acceleration
units mapped to τ by M⁻¹) is solved by proxsuite's dense ProxQP (Bambade et al., RSS 2022),
warm-started from the previous tick's solution, as :mod:`ergsim.safety.cbf` does (a tick where
τ_nom is within the torque limits and meets every row is its own solution: the QP is not
called, and the next one starts cold; a warm start that does not solve in
:data:`WARM_ITERATIONS` is retried cold, which measured faster than letting proxsuite go on
from a far start: seconds, at its default inner limit, on a tick after a reference step). Rows whose
gradient is zero (a segment the joints cannot move, the base's) are kept with no lower bound,
so that the QP's size never changes. **Infeasible ticks**: when the QP is not solved (the
torque limits cannot meet every barrier: a person closing faster than the arm can brake, or
a state already past a barrier), the filter seeks the least slack s ≥ 0 by which every row
must be relaxed (in the rows' acceleration units) for the torque limits to meet them, then
solves the QP with every row relaxed by s and applies its torque; such a tick has Δ = 0 in
/erg/state (counted as the summary's ``delta_zero_time_s``, as the velocity CBF's held ticks
are) and its first of a stretch is a ``cbf_torque_infeasible`` event in /events (with the
slack and the least barrier), ``cbf_torque_feasible`` when the QP is solved again.

In the log's /erg/state (one message per control tick), q_v = q_r, Δ is 1 on a solved tick and
0 on a relaxed one, the terms are the least collision barrier h (m) per obstacle and
``compute_ms.total`` the filter's wall time.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from ergsim import checks
from ergsim.erg.constraints import ObstacleConstraint
from ergsim.erg.governor import GovernorStep, SafetyEvent
from ergsim.errors import ParameterError
from ergsim.robot.limits import DDQ_MAX, PandaLimits
from ergsim.robot.model import RobotModel
from ergsim.safety.pairs import GRADIENT_STEP

LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: The largest displacement of a body point in the drift's differences, m.
CURVE_STEP = 1e-4
#: The smallest radius of curvature of a clearance along the body's motion, m: the curvature
#: term vᵀ ∇²_p D v of the drift is kept within ±‖v‖²_max / CURVATURE_RADIUS. A smooth pair of
#: the capsule model (core distance ≥ a sphere's, a cylinder's or a capsule's radius, ≥ 5 cm;
#: walls have none) stays within it; where a pair's closest points jump (a capsule parallel to
#: a cylinder's axis or a box's face: the clearance has a kink) the second difference would be
#: of order Δḣ / s, thousands of m/s², and no torque could meet the row.
CURVATURE_RADIUS = 0.05
#: The weight of ½ (τ − τ_nom)ᵀ M⁻¹ (τ − τ_nom) against ½ s² when an infeasible tick's least
#: slack s is sought: small, so s is (nearly) the least, but not 0, so the solution is unique.
RELAXATION_PULL = 1e-3
#: proxsuite's absolute tolerance (its eps_abs; the rows reach several hundred in their units,
#: so 1e-9 is below what double precision gives and the solver would run to its limit).
SOLVER_TOLERANCE = 1e-7
#: proxsuite's outer iterations for a warm start (a feasible QP of this size takes under 10;
#: one that is not solved in these is solved cold, with ``max_iterations``).
WARM_ITERATIONS = 20
#: proxsuite's limit on inner iterations per outer one.
INNER_ITERATIONS = 50
#: What counts as a row met by proxsuite's solution, in the rows' units (m/s², rad/s²).
FEASIBILITY_TOLERANCE = 1e-5
#: proxsuite's "no bound".
UNBOUNDED = 1e20
#: A pair's gradient below this (m/rad) cannot be moved by the joints: its row is not bounded.
ZERO_GRADIENT = 1e-9


@dataclass(frozen=True)
class TorqueBarrierParameters:
    """The filter's parameters (``safety.cbf_torque``; immutable).

    Attributes:
        alpha1: α₁ of ḧ + α₁ ḣ + α₀ h ≥ 0, 1/s.
        alpha0: α₀, 1/s² (α₁² ≥ 4 α₀: real roots).
        velocity_rate: γ_v of the first-order speed barriers, 1/s.
        joint_margin: δ_q of the joint-range barriers, rad.
        speed_margin: the share of Franka's joint and end-effector speed limits kept free.
        ee_speed: whether the end-effector speed barriers are on.
        acceleration_scale: the share of Franka's joint acceleration limits q̈_max kept (None:
            no acceleration bound).
        torque_rate: Nm/s, the most the torque may change per second (libfranka's 1000: its
            rate limiter's), a box on τ around the last tick's; None: no such bound.
        max_iterations: proxsuite's iteration limit per QP.
    """

    alpha1: float = 20.0
    alpha0: float = 100.0
    velocity_rate: float = 50.0
    joint_margin: float = 0.05
    speed_margin: float = 0.05
    ee_speed: bool = True
    acceleration_scale: float | None = 1.0
    torque_rate: float | None = 1000.0
    max_iterations: int = 100

    def __post_init__(self) -> None:
        if self.torque_rate is not None:
            checks.positive("safety.cbf_torque.torque_rate", self.torque_rate)
        if self.acceleration_scale is not None:
            checks.positive("safety.cbf_torque.acceleration_scale", self.acceleration_scale)
        checks.positive("safety.cbf_torque.alpha1", self.alpha1)
        checks.positive("safety.cbf_torque.alpha0", self.alpha0)
        checks.positive("safety.cbf_torque.velocity_rate", self.velocity_rate)
        checks.nonnegative("safety.cbf_torque.joint_margin", self.joint_margin)
        checks.nonnegative("safety.cbf_torque.speed_margin", self.speed_margin)
        if self.speed_margin >= 1.0:
            raise ParameterError("safety.cbf_torque.speed_margin", f"must be below 1, got {self.speed_margin:g}")
        if self.alpha1**2 < 4.0 * self.alpha0:
            raise ParameterError(
                "safety.cbf_torque",
                f"alpha1² = {self.alpha1**2:g} must be at least 4 alpha0 = {4 * self.alpha0:g}: with complex roots "
                "the barrier h overshoots below 0",
            )
        if int(self.max_iterations) < 1:
            raise ParameterError("safety.cbf_torque.max_iterations", "must be at least 1")


#: The Levi-Civita symbol: (a × b)_i = ε_ijk a_j b_k (one einsum per batch of cross products;
#: numpy's ``cross`` costs several times more on arrays this small).
LEVI_CIVITA = np.zeros((3, 3, 3))
LEVI_CIVITA[0, 1, 2] = LEVI_CIVITA[1, 2, 0] = LEVI_CIVITA[2, 0, 1] = 1.0
LEVI_CIVITA[0, 2, 1] = LEVI_CIVITA[2, 1, 0] = LEVI_CIVITA[1, 0, 2] = -1.0


class BodyMotion:
    """The body points' positions, Jacobians and drift accelerations at (q, q̇), and the robot's
    M⁻¹ and n = C q̇ + g there, from one Pinocchio data of its own (one run's workspace).

    One call of ``computeJointJacobiansTimeVariation`` gives the joints' placements and their
    Jacobians J and J̇ in the base frame (spatial: the velocity of the point at the base's
    origin, v_o, and ω); the Panda is a chain, so point i of link k moves with the joints up to
    k: with q̇_k = q̇ masked to those joints, ṗ = v_o + ω × p (v_o = J_v q̇_k, ω = J_ω q̇_k) and,
    with q̈ = 0, p̈ = J̇_v q̇_k + (J̇_ω q̇_k) × p + ω × ṗ.

    After :meth:`compute`: ``points`` (P, 3) m, ``jacobians`` (P, 3, n) m/rad, ``velocities``
    (P, 3) m/s, ``drifts`` (P, 3) m/s² (J̇ q̇), ``angular_jacobian`` (3, n), ``angular_velocity``
    (3,) rad/s and ``angular_drift`` (3,) rad/s² of the last link, ``minv`` (n, n) 1/(kg m²) and
    ``nle`` (n,) Nm. The end-effector point is ``points[n]``.
    """

    def __init__(self, robot: RobotModel) -> None:
        self.model = robot.model
        self.data = robot.model.createData()
        self.n = n = robot.nq
        # The points rigid on the last link, in its frame: the end-effector point, then the body's extras.
        self.rigid = np.vstack([robot.ee_offset[:3, 3][None], robot.body.extra_offsets.reshape(-1, 3)])
        count = n + len(self.rigid)
        # Which joints move each point: p_i (the origin of joint i) those up to i, the rigid ones all.
        self.masks = np.tril(np.ones((count, n)))
        self.points = np.zeros((count, 3))
        self.jacobians = np.zeros((count, 3, n))
        self.velocities = np.zeros((count, 3))
        self.drifts = np.zeros((count, 3))
        self.angular_jacobian = np.zeros((3, n))
        self.angular_velocity = np.zeros(3)
        self.angular_drift = np.zeros(3)
        self.minv = np.zeros((n, n))
        self.nle = np.zeros(n)
        self._left = np.zeros((2, count, 3))
        self._right = np.zeros((2, count, 3))

    def compute(self, q: np.ndarray, dq: np.ndarray) -> None:
        model, data, n = self.model, self.data, self.n
        pin.computeJointJacobiansTimeVariation(model, data, q, dq)
        jacobian, rate = np.array(data.J), np.array(data.dJ)
        points = self.points
        placements = data.oMi
        for i in range(1, n + 1):
            points[i - 1] = placements[i].translation
        last = placements[n]
        points[n:] = last.translation + self.rigid @ np.asarray(last.rotation).T
        linear, angular = jacobian[:3], jacobian[3:]
        masked = self.masks * dq
        omega = masked @ angular.T  # (P, 3): the angular velocity of each point's link
        velocities = masked @ linear.T + np.einsum("ijk,pj,pk->pi", LEVI_CIVITA, omega, points)
        self.velocities[:] = velocities
        # p̈ = J̇_v q̇ + ω̇ × p + ω × ṗ (q̈ = 0), both cross products in one einsum.
        self._left[0], self._left[1] = masked @ rate[3:].T, omega
        self._right[0], self._right[1] = points, velocities
        turned = np.einsum("ijk,spj,spk->pi", LEVI_CIVITA, self._left, self._right)
        self.drifts[:] = masked @ rate[:3].T + turned
        # Column j of J_p: J_v e_j + (J_ω e_j) × p, for the joints that move p.
        crossed = np.einsum("ijk,jn,pk->pin", LEVI_CIVITA, angular, points)
        np.multiply(linear[None] + crossed, self.masks[:, None, :], out=self.jacobians)
        self.angular_jacobian[:] = angular
        self.angular_velocity[:] = omega[n]
        self.angular_drift[:] = rate[3:] @ dq
        self.nle[:] = pin.nonLinearEffects(model, data, q, dq)
        self.minv[:] = pin.computeMinverse(model, data, q)


class TorqueBarriers:
    """The collision barriers of every robot-obstacle pair at (q, q̇, t): h, ∇h, ḣ and the drift
    d = q̇ᵀ ∇²h q̇, with the people's closing speeds measured between perception samples (see
    the module docstring). Holds one run's state (the moving obstacles' last samples).

    Args:
        robot: the robot model (its body).
        obstacles: the static obstacles, then the people's perceived parts.
        moving: per obstacle, whether it can move.
    """

    def __init__(self, robot: RobotModel, obstacles: Sequence[ObstacleConstraint], moving: Sequence[bool]) -> None:
        self.motion = BodyMotion(robot)
        self.obstacles = tuple(obstacles)
        self.moving = tuple(bool(m) for m in moving)
        self.n = n = robot.nq
        count = len(self.motion.points)
        self._sets = np.zeros((n + 4, count, 3))
        sizes = [o.clearances(self.motion.points).shape[-1] for o in self.obstacles]
        ends = np.cumsum([0, *sizes])
        self.slices = tuple(slice(int(a), int(b)) for a, b in itertools.pairwise(ends))
        self.size = int(ends[-1])
        self.deltas = np.concatenate(
            [np.full(s, o.delta) for s, o in zip(sizes, self.obstacles, strict=True)] or [np.zeros(0)]
        )
        self.closing = np.zeros(self.size)
        self._values = np.zeros((n + 4, self.size))
        # Per moving obstacle: (t, body points, clearances) of the tick it was last seen to move.
        self._seen: dict[int, tuple[float, np.ndarray, np.ndarray]] = {}

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.obstacles)

    def evaluate(
        self, q: np.ndarray, dq: np.ndarray, t: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(h m, ∇h m/rad (m, n), ḣ m/s, d m/s²) of every pair at ``q`` rad, ``dq`` rad/s, ``t`` s;
        :attr:`motion` holds the body's motion and dynamics there."""
        motion = self.motion
        motion.compute(q, dq)
        n, sets = self.n, self._sets
        points, velocities, drifts = motion.points, motion.velocities, motion.drifts
        sets[0] = points
        np.add(points[None], GRADIENT_STEP * motion.jacobians.transpose(2, 0, 1), out=sets[1 : n + 1])
        speed_sq = float((velocities**2).sum(axis=1).max())
        s = CURVE_STEP / max(np.sqrt(speed_sq), 1e-2)  # s: no point moves more than CURVE_STEP
        s_a = CURVE_STEP / max(float(np.sqrt((drifts**2).sum(axis=1).max())), 1e-2)
        np.add(points, s_a * drifts, out=sets[n + 1])
        np.add(points, s * velocities, out=sets[n + 2])
        np.subtract(points, s * velocities, out=sets[n + 3])
        values = self._values
        for obstacle, part in zip(self.obstacles, self.slices, strict=True):
            values[:, part] = obstacle.clearances(sets)
        clearance = values[0]
        gradient = (values[1 : n + 1] - clearance).T / GRADIENT_STEP
        # d = ∇_p D · J̇q̇ (forward difference along the drifts) + vᵀ ∇²_p D v (second difference
        # along the velocities), the latter within ±κ v² (see CURVATURE_RADIUS).
        bound = speed_sq / CURVATURE_RADIUS
        curvature = np.clip((values[n + 2] - 2.0 * clearance + values[n + 3]) / (s * s), -bound, bound)
        drift = (values[n + 1] - clearance) / s_a + curvature
        for j, moving in enumerate(self.moving):
            if moving:
                self._closing_speed(j, t, points, clearance)
        h = clearance - self.deltas
        return h, gradient, gradient @ dq - self.closing, drift

    def _closing_speed(self, j: int, t: float, points: np.ndarray, clearance: np.ndarray) -> None:
        part = self.slices[j]
        seen = self._seen.get(j)
        if seen is not None:
            t_seen, points_seen, clearance_seen = seen
            now = self.obstacles[j].clearances(points_seen)
            if np.array_equal(now, clearance_seen):
                return  # not moved since: the speed measured then holds
            if t > t_seen:
                self.closing[part] = -(now - clearance_seen) / (t - t_seen)
        self._seen[j] = (t, points.copy(), clearance[part].copy())


class TorqueQP:
    """The filter's QP over τ (see the module docstring); proxsuite's solvers are its warm state.

    Args:
        limits: Franka's limits (τ_max, the joint range and speeds, the end-effector speeds).
        parameters: the barriers' parameters.
        rows: the number of collision rows (pairs).
    """

    def __init__(self, limits: PandaLimits, parameters: TorqueBarrierParameters, rows: int) -> None:
        self.parameters = parameters
        self.limits = limits
        self.tau_max = np.array(limits.tau_max, dtype=float)
        self.box_low, self.box_high = -self.tau_max, self.tau_max.copy()
        keep = 1.0 - parameters.speed_margin
        self.dq_bar = keep * np.array(limits.dq_max, dtype=float)
        scale = parameters.acceleration_scale
        self.ddq_max = np.full(len(self.dq_bar), np.inf) if scale is None else scale * np.array(DDQ_MAX)
        self.v_bar = keep * limits.ee_linear_speed_max
        self.w_bar = keep * limits.ee_angular_speed_max
        self.n = n = len(self.tau_max)
        self.pairs = rows
        self.speed_rows = 2 if parameters.ee_speed else 0
        self.one_sided = rows + self.speed_rows  # collision and speed rows: A q̈ ≥ b
        total = self.one_sided + n
        self.rows = total
        self.acceleration_rows = np.zeros((total, n))  # A, acceleration space
        self.acceleration_rows[self.one_sided :] = np.eye(n)
        self.lower = np.zeros(total)
        self.upper = np.full(total, UNBOUNDED)
        self._qp: proxqp.dense.QP | None = None
        self._relaxed: proxqp.dense.QP | None = None

    def _settings(self, qp: proxqp.dense.QP, warm: bool) -> None:
        qp.settings.eps_abs = SOLVER_TOLERANCE
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = int(self.parameters.max_iterations)
        # Its inner loop's default limit (1500 per outer iteration) lets one hard tick take seconds.
        qp.settings.max_iter_in = INNER_ITERATIONS
        # H = M⁻¹ and the rows change every tick: equilibrate each problem, not only the first.
        qp.settings.update_preconditioner = True
        if warm:
            qp.settings.initial_guess = proxqp.WARM_START_WITH_PREVIOUS_RESULT

    def assemble(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        h: np.ndarray,
        gradient: np.ndarray,
        dh: np.ndarray,
        drift: np.ndarray,
        motion: BodyMotion,
    ) -> None:
        """The rows A q̈ ≥ b (collisions, end-effector speeds) and l ≤ q̈ ≤ u (joints) at the state."""
        p = self.parameters
        a1, a0, gv = p.alpha1, p.alpha0, p.velocity_rate
        A, lower, upper = self.acceleration_rows, self.lower, self.upper
        m = self.pairs
        A[:m] = gradient
        lower[:m] = -drift - a1 * dh - a0 * h
        if m:
            idle = np.einsum("ij,ij->i", gradient, gradient) < ZERO_GRADIENT**2
            lower[:m][idle] = -UNBOUNDED
        if self.speed_rows:
            n = self.n
            v = motion.velocities[n]  # the end-effector point
            A[m] = -v @ motion.jacobians[n]
            lower[m] = -gv * 0.5 * (self.v_bar**2 - v @ v) + v @ motion.drifts[n]
            w = motion.angular_velocity
            A[m + 1] = -w @ motion.angular_jacobian
            lower[m + 1] = -gv * 0.5 * (self.w_bar**2 - w @ w) + w @ motion.angular_drift
        limits, margin = self.limits, p.joint_margin
        joints = slice(self.one_sided, None)
        lower[joints] = np.maximum(
            np.maximum(-a1 * dq - a0 * (q - limits.q_min - margin), -gv * (self.dq_bar + dq)), -self.ddq_max
        )
        upper[joints] = np.minimum(
            np.minimum(-a1 * dq + a0 * (limits.q_max - margin - q), gv * (self.dq_bar - dq)), self.ddq_max
        )

    def _rows(self, motion: BodyMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(C, l, u) of l ≤ C τ ≤ u: the assembled rows through q̈ = M⁻¹ (τ − n)."""
        C = self.acceleration_rows @ motion.minv
        shift = C @ motion.nle
        lower = self.lower + shift
        upper = self.upper + shift
        lower[self.lower <= -UNBOUNDED] = -UNBOUNDED
        upper[self.upper >= UNBOUNDED] = UNBOUNDED
        return C, lower, upper

    def set_box(self, previous: np.ndarray | None, period: float) -> None:
        """The box of τ (Nm): ±τ_max, within ``torque_rate`` · ``period`` (s) of the ``previous``
        tick's τ (None: the first tick, nothing sent before)."""
        rate = self.parameters.torque_rate
        if previous is None or rate is None:
            self.box_low, self.box_high = -self.tau_max, self.tau_max
            return
        step = rate * period
        self.box_low = np.maximum(-self.tau_max, previous - step)
        self.box_high = np.minimum(self.tau_max, previous + step)

    def _met(self, C: np.ndarray, lower: np.ndarray, upper: np.ndarray, tau: np.ndarray) -> bool:
        achieved = C @ tau
        tolerance = FEASIBILITY_TOLERANCE
        return bool(
            np.all(achieved >= lower - tolerance)
            and np.all(achieved <= upper + tolerance)
            and np.all(tau >= self.box_low - 1e-9)
            and np.all(tau <= self.box_high + 1e-9)
        )

    def solve(self, tau_nominal: np.ndarray, motion: BodyMotion) -> np.ndarray | None:
        """The filtered τ (Nm) for ``tau_nominal`` under the assembled rows; None if the QP has no
        solution (or proxsuite finds none, warm and then cold)."""
        C, lower, upper = self._rows(motion)
        if np.any(lower > upper):
            return None
        if self._met(C, lower, upper, tau_nominal):
            self._qp = None  # the next QP starts cold: this tick's solution is not proxsuite's
            return np.array(tau_nominal, dtype=float)  # no row binds: the QP's solution, without the QP
        return self._solve(motion.minv, tau_nominal, C, lower, upper)

    def _solve(
        self, minv: np.ndarray, tau_nominal: np.ndarray, C: np.ndarray, lower: np.ndarray, upper: np.ndarray
    ) -> np.ndarray | None:
        gradient = -(minv @ tau_nominal)
        if self._qp is not None:  # warm, from the last tick's solution, with a short leash
            self._qp.settings.max_iter = WARM_ITERATIONS
            self._qp.update(H=minv, g=gradient, C=C, l=lower, u=upper, l_box=self.box_low, u_box=self.box_high)
            self._qp.solve()
            tau = np.array(self._qp.results.x)
            if self._qp.results.info.status == proxqp.PROXQP_SOLVED and self._met(C, lower, upper, tau):
                return np.clip(tau, self.box_low, self.box_high)
        # Cold: proxsuite warm-started from a far or unsolved problem can take far longer.
        self._qp = proxqp.dense.QP(self.n, 0, self.rows, True)
        self._settings(self._qp, warm=True)
        self._qp.init(minv, gradient, None, None, C, lower, upper, self.box_low, self.box_high)
        self._qp.solve()
        tau = np.array(self._qp.results.x)
        if self._qp.results.info.status == proxqp.PROXQP_SOLVED and self._met(C, lower, upper, tau):
            return np.clip(tau, self.box_low, self.box_high)
        self._qp = None
        return None

    def solve_relaxed(self, tau_nominal: np.ndarray, motion: BodyMotion) -> tuple[np.ndarray, float] | None:
        """The least-violation τ (Nm) and the slack s (the rows' units) of an infeasible tick: the
        least s ≥ 0 by which every row must be relaxed for the torque limits to meet them (with
        a small pull towards τ_nom), then the QP with every row relaxed by s; None if even that
        is not solved."""
        n, minv = self.n, motion.minv
        C, lower, upper = self._rows(motion)
        # Every row one-sided with the slack: C τ + s ≥ l, −C τ + s ≥ −u.
        lows, highs = lower > -UNBOUNDED, upper < UNBOUNDED
        rows = np.vstack([C[lows], -C[highs]])
        bounds = np.concatenate([lower[lows], -upper[highs]])
        stacked = np.hstack([rows, np.ones((len(rows), 1))])
        H = np.zeros((n + 1, n + 1))
        H[:n, :n] = RELAXATION_PULL * minv
        H[n, n] = 1.0
        gradient = np.zeros(n + 1)
        gradient[:n] = -RELAXATION_PULL * (minv @ tau_nominal)
        qp = proxqp.dense.QP(n + 1, 0, len(rows), True)
        self._settings(qp, warm=False)
        qp.settings.max_iter = max(1000, int(self.parameters.max_iterations))
        qp.init(
            H,
            gradient,
            None,
            None,
            stacked,
            bounds,
            np.full(len(rows), UNBOUNDED),
            np.concatenate([self.box_low, [0.0]]),
            np.concatenate([self.box_high, [UNBOUNDED]]),
        )
        qp.solve()
        if qp.results.info.status != proxqp.PROXQP_SOLVED:
            return None
        x = np.array(qp.results.x)
        slack = float(max(x[n], 0.0))
        first = np.clip(x[:n], self.box_low, self.box_high)
        # The rows relaxed by that slack (and a little more, for the solver's tolerance).
        relax = slack + 10 * FEASIBILITY_TOLERANCE
        low = np.where(lows, lower - relax, lower)
        high = np.where(highs, upper + relax, upper)
        tau = self._solve(minv, tau_nominal, C, low, high)
        return (first if tau is None else tau), slack


class TorqueBarrierFilter:
    """The torque-level CBF as the loop's torque filter (see the module docstring): one run's
    state (the QP's warm start, the people's last samples, whether the last tick was feasible).

    Args:
        robot: the ERG's model (its dynamics and body).
        limits: Franka's limits.
        obstacles: the static obstacles, then the people's perceived parts.
        moving: per obstacle, whether it is a person's part.
        parameters: the barriers' parameters.
        control_rate: Hz, the rate it filters at (the loop's).
    """

    #: No ERG kernel runs (the log's ``erg_kernel``).
    kernel_name = "none"

    def __init__(
        self,
        robot: RobotModel,
        limits: PandaLimits,
        obstacles: Sequence[ObstacleConstraint],
        moving: Sequence[bool],
        parameters: TorqueBarrierParameters,
        control_rate: float,
    ) -> None:
        self.barriers = TorqueBarriers(robot, obstacles, moving)
        self.qp = TorqueQP(limits, parameters, self.barriers.size)
        self.period = 1.0 / checks.positive("rates.control", control_rate)
        self._zeros = np.zeros(robot.nq)
        self._infeasible = False
        self._last_tau: np.ndarray | None = None
        #: Ticks whose QP was relaxed (infeasible), and all ticks.
        self.infeasible_ticks = 0
        self.ticks = 0

    @property
    def term_names(self) -> tuple[str, ...]:
        """Per watched obstacle, the least barrier value h = D − δ over its pairs (m)."""
        return self.barriers.names

    def filter(
        self, t: float, q: np.ndarray, dq: np.ndarray, q_r: np.ndarray, tau_nominal: np.ndarray
    ) -> tuple[np.ndarray, GovernorStep]:
        """One control tick at ``t`` (s): the torque (Nm) to send for the nominal ``tau_nominal``
        (Nm) at the measured ``q`` (rad), ``dq`` (rad/s), and the tick's record (q_v = ``q_r``)."""
        start = time.perf_counter()
        self.ticks += 1
        h, gradient, dh, drift = self.barriers.evaluate(q, dq, t)
        motion = self.barriers.motion
        qp = self.qp
        qp.set_box(self._last_tau, self.period)
        qp.assemble(q, dq, h, gradient, dh, drift, motion)
        tau = qp.solve(tau_nominal, motion)
        barriers = self.barriers
        terms = {name: float(h[part].min()) for name, part in zip(barriers.names, barriers.slices, strict=True)}
        events = []
        if tau is None:
            self.infeasible_ticks += 1
            relaxed = qp.solve_relaxed(tau_nominal, motion)
            if relaxed is None:
                tau, slack = np.clip(tau_nominal, qp.box_low, qp.box_high), float("inf")
            else:
                tau, slack = relaxed
            if not self._infeasible:
                worst = min(terms, key=lambda name: terms[name]) if terms else ""
                applied = "least-violation torque"
                if relaxed is None:
                    applied = "nominal torque clipped (relaxed QP not solved)"
                events.append(
                    SafetyEvent(
                        "cbf_torque_infeasible",
                        f"torque CBF QP infeasible: {applied}, slack {slack:.3g}"
                        + (f" (least barrier {worst}: {terms[worst]:.4g} m)" if worst else ""),
                        "warning",
                        {"barriers": terms, "slack": slack},
                    )
                )
            self._infeasible = True
        else:
            if self._infeasible:
                events.append(SafetyEvent("cbf_torque_feasible", "torque CBF QP feasible again", "info"))
            self._infeasible = False
        self._last_tau = tau
        total = (time.perf_counter() - start) * 1e3
        feasible = 0.0 if self._infeasible else 1.0
        step = GovernorStep(
            q_v=q_r,
            delta=feasible,
            terms=terms,
            rho_att=self._zeros,
            rho_rep=self._zeros,
            step_fraction=feasible,
            predictions=0,
            compute_ms={"total": total},
            events=events,
        )
        return tau, step
