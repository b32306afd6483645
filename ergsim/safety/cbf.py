"""A control-barrier-function safety filter: a QP at the ERG rate on the applied reference.

The filtered joint velocity of the applied reference, q̇_v, is the solution of

    min ‖q̇ − q̇_nom‖²
    s.t. ∇_q h_k(q_v) · q̇ − w_k ≥ −γ h_k      for every pair k (segment i, obstacle j)
         −γ (q_v − q_min − δ_q) ≤ q̇ ≤ γ (q_max − δ_q − q_v)     joint-range barriers
         |q̇| ≤ q̇_max                                            Franka's joint speed limits
         |q̇ − q̇_prev| ≤ a_max T_s                               the nominal motion's accelerations

with h_k = D_k − δ_j (the pair's clearance less the obstacle's static margin δ, the same δ the
ERG keeps at rest), ∇_q h_k = n_kᵀ J_k the clearance's joint gradient and w_k the obstacle's
closing speed n_kᵀ v_j (:mod:`ergsim.safety.pairs`): the barrier condition ḣ ≥ −γ h of Ames et
al., "Control Barrier Functions: Theory and Applications" (ECC 2019), eq. (13), with the
kinematic model q̇_v = u. q̇_nom is the nominal motion towards q_r (:mod:`ergsim.safety.nominal`),
and q_v ← q_v + T_s q̇ integrates the filtered velocity into the applied reference for PD + g.
The acceleration rows (q̇_prev: the last tick's filtered velocity; a_max the nominal motion's
share of Franka's q̈_max) are dropped on a tick where they make the QP infeasible (the QP is
then the one above without them); they keep the reference one that PD + g can follow: without them the filter
swings q̇_v from 0 to q̇_max in one tick when a person comes close, and the arm overshoots
Franka's joint-range, speed and end-effector limits (measured on Exp. 5: 0.07 rad past the
range, 2.4 m/s at the hand).

The QP is dense (7 variables, one row per pair, the joint bounds as proxsuite's box
constraints) and solved with proxsuite's ProxQP (Bambade et al., RSS 2022), warm-started from
the previous tick's solution (cold again after a tick whose QP was not solved). A QP that is
not solved (infeasible: e.g. a person closing faster than the speed limits let the robot
retreat, or the joint bounds crossing) holds the reference (q̇ = 0) for that tick and is an
event (``cbf_infeasible``) in the log's /events.

The barriers are on the reference q_v, not on the robot: the filter knows nothing of the
plant's dynamics, so the robot's lag behind q_v under PD + g is not accounted for — the very
gap the ERG's trajectory prediction closes.

In the log's /erg/state, Δ is 1 on a tick whose QP was solved and 0 on one that held q_v, and
the terms are the least barrier value h (m) per obstacle.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from proxsuite import proxqp

from ergsim import checks
from ergsim.erg.constraints import ObstacleConstraint
from ergsim.erg.governor import GovernorStep, SafetyEvent
from ergsim.robot.limits import PandaLimits
from ergsim.robot.model import RobotModel
from ergsim.safety.nominal import NominalMotion
from ergsim.safety.pairs import Pairs, PairWatch

#: What counts as a row met by proxsuite's solution (its eps_abs is 1e-9), m/s or rad/s.
FEASIBILITY_TOLERANCE = 1e-6
#: proxsuite's "no bound" (an infinite upper bound of the barrier rows).
UNBOUNDED = 1e20


class BarrierQP:
    """The CBF's quadratic program (immutable limits; proxsuite's solver is its warm state).

    Args:
        limits: Franka's joint range and speed limits.
        gamma: γ, 1/s.
        joint_margin: δ_q, rad.
        max_iterations: proxsuite's iteration limit.
    """

    def __init__(self, limits: PandaLimits, gamma: float, joint_margin: float, max_iterations: int) -> None:
        self.q_min, self.q_max, self.dq_max = limits.q_min, limits.q_max, limits.dq_max
        self.gamma = checks.positive("safety.cbf.gamma", gamma)
        self.joint_margin = checks.nonnegative("safety.cbf.joint_margin", joint_margin)
        self.max_iterations = int(max_iterations)
        self._qp: proxqp.dense.QP | None = None
        self._rows = -1

    def bounds(
        self, q_v: np.ndarray, previous: np.ndarray | None = None, step: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The box of q̇ (rad/s): the joint-range barriers intersected with |q̇| ≤ q̇_max and,
        given the ``previous`` q̇ and the largest change ``step`` (rad/s), |q̇ − q̇_prev| ≤ step."""
        gamma, margin = self.gamma, self.joint_margin
        low = np.maximum(-self.dq_max, -gamma * (q_v - self.q_min - margin))
        high = np.minimum(self.dq_max, gamma * (self.q_max - margin - q_v))
        if previous is not None and step is not None:
            low, high = np.maximum(low, previous - step), np.minimum(high, previous + step)
        return low, high

    def rows(self, pairs: Pairs, deltas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(G, b) of the barrier rows G q̇ ≥ b: G = ∇_q h, b = w − γ h, h = D − δ."""
        h = pairs.clearance - deltas[pairs.obstacle]
        return pairs.gradient, pairs.closing_speed - self.gamma * h

    def solve(
        self,
        q_v: np.ndarray,
        nominal: np.ndarray,
        rows: np.ndarray,
        lower: np.ndarray,
        previous: np.ndarray | None = None,
        step: np.ndarray | None = None,
    ) -> np.ndarray | None:
        """The filtered q̇ (rad/s) at ``q_v`` (rad) for ``nominal`` q̇_nom, the rows ``rows`` q̇ ≥
        ``lower`` and the box of :meth:`bounds`; None if the QP is infeasible (or not solved)."""
        n = q_v.shape[0]
        low, high = self.bounds(q_v, previous, step)
        if np.any(low > high):
            return None
        m = rows.shape[0]
        upper = np.full(m, UNBOUNDED)
        gradient = -np.asarray(nominal, dtype=float)
        if self._qp is None or m != self._rows:
            self._qp = proxqp.dense.QP(n, 0, m, True)
            self._qp.settings.eps_abs = 1e-9
            self._qp.settings.max_iter = self.max_iterations
            self._qp.settings.initial_guess = proxqp.WARM_START_WITH_PREVIOUS_RESULT
            if m:
                self._qp.init(np.eye(n), gradient, None, None, rows, lower, upper, low, high)
            else:
                self._qp.init(np.eye(n), gradient, None, None, None, None, None, low, high)
            self._rows = m
        elif m:
            self._qp.update(g=gradient, C=rows, l=lower, u=upper, l_box=low, u_box=high)
        else:
            self._qp.update(g=gradient, l_box=low, u_box=high)
        self._qp.solve()
        if self._qp.results.info.status != proxqp.PROXQP_SOLVED:
            # Warm-started from an unsolved problem, proxsuite can spend orders of magnitude more
            # iterations on the next one (and call a feasible one infeasible): start cold again.
            self._qp = None
            return None
        solution = np.array(self._qp.results.x)
        tolerance = FEASIBILITY_TOLERANCE
        if (m and np.any(rows @ solution < lower - tolerance)) or np.any(solution < low - tolerance):
            return None
        if np.any(solution > high + tolerance):
            return None
        return np.clip(solution, low, high)


class BarrierFilter:
    """The CBF-QP filter as a safety layer (see the module docstring). Holds one run's state:
    the last filtered velocity (where the nominal motion's acceleration limit starts), the pair
    watch's last points and the QP's warm start (a new filter per run).

    Args:
        robot: the robot model (its body: the pairs' segments).
        limits: Franka's limits.
        obstacles: the static obstacles, then the people's perceived parts.
        moving: per obstacle, whether it is a person's part.
        nominal: the nominal motion's limits.
        qp: the barrier QP.
        rate: update rate, Hz (the ERG's).
    """

    #: No ERG kernel runs (the log's ``erg_kernel``).
    kernel_name = "none"

    def __init__(
        self,
        robot: RobotModel,
        obstacles: Sequence[ObstacleConstraint],
        moving: Sequence[bool],
        nominal: NominalMotion,
        qp: BarrierQP,
        rate: float,
    ) -> None:
        self.watch = PairWatch(robot, obstacles, moving)
        self.deltas = np.array([o.delta for o in obstacles])
        self.nominal = nominal
        self.qp = qp
        self.period = 1.0 / checks.positive("rates.erg", rate)
        self.velocity = np.zeros(robot.nq)
        self.ticks = 0
        self._infeasible = False

    @property
    def term_names(self) -> tuple[str, ...]:
        """Per watched obstacle, the least barrier value h = D − δ over its pairs (m)."""
        return self.watch.names

    def update(self, q: np.ndarray, dq: np.ndarray, q_v: np.ndarray, q_r: np.ndarray) -> GovernorStep:
        """One tick: the barriers at ``q_v`` (rad), the nominal velocity towards ``q_r`` (rad),
        the QP; q_v moved by T_s q̇ (held if the QP is infeasible)."""
        start = time.perf_counter()
        q_v = np.array(q_v, dtype=float)
        t = self.ticks * self.period
        self.ticks += 1
        pairs = self.watch.evaluate(q_v, t)
        nominal = self.nominal.velocity(q_v, self.velocity, np.asarray(q_r, dtype=float), self.period)
        rows, lower = self.qp.rows(pairs, self.deltas)
        step = self.nominal.acceleration * self.period
        solution = self.qp.solve(q_v, nominal, rows, lower, self.velocity, step)
        if solution is None:  # no acceleration-bounded escape: the QP without those rows
            solution = self.qp.solve(q_v, nominal, rows, lower)
        h = pairs.clearance - self.deltas[pairs.obstacle]
        terms = {name: float(h[pairs.obstacle == j].min()) for j, name in enumerate(self.watch.names)}
        events = []
        if solution is None:
            if not self._infeasible:
                worst = min(terms, key=lambda name: terms[name]) if terms else ""
                events.append(
                    SafetyEvent(
                        "cbf_infeasible",
                        "CBF QP infeasible: q_v held"
                        + (f" (least barrier {worst}: {terms[worst]:.4g} m)" if worst else ""),
                        "warning",
                        {"barriers": terms},
                    )
                )
            self._infeasible = True
            self.velocity = np.zeros_like(q_v)
        else:
            if self._infeasible:
                events.append(SafetyEvent("cbf_feasible", "CBF QP feasible again: q_v moves", "info"))
            self._infeasible = False
            self.velocity = solution
            q_v = q_v + self.period * solution
        total = (time.perf_counter() - start) * 1e3
        zeros = np.zeros_like(q_v)
        return GovernorStep(
            q_v=q_v,
            delta=0.0 if solution is None else 1.0,
            terms=terms,
            rho_att=zeros,
            rho_rep=zeros,
            step_fraction=0.0 if solution is None else 1.0,
            predictions=0,
            compute_ms={"total": total},
            events=events,
        )
