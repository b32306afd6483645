"""The explicit reference governor: q̇_v = ρ(q_v, q_r) Δ(q, q̇, q_v), eq. (12), in discrete time.

The paper's law is continuous. At an ERG period T_s (10 ms at 100 Hz) the update

    q_v ← q_v + T_s Δ ρ

moves q_v by up to T_s Δ: with the paper's gains Δ ≈ 80 at rest, i.e. ~0.8 rad in one tick,
and the first step of Exp 1 then commands torques beyond τ_max (README, "The discrete
update"). Two update modes are offered:

``literal``
    the law as written (with the attraction step capped so that q_v never passes q_r).
``safeguarded`` (default)
    the same step, accepted only if the new q_v is steady-state admissible with every DSM
    constraint's static margin δ (or no less admissible than the current q_v) and its DSM
    from the current state is positive; otherwise the step is halved along the same ρ
    until it is accepted, or q_v is held. This restores, at a finite rate, the property the
    continuous law has: q_v only moves where the predicted trajectory stays admissible.

    The acceptance test predicts with step ``safeguard_dt`` (default 1 ms, the control
    period) over the same horizon T. At the paper's 2 ms the symplectic Euler prediction
    misjudges the 1 kHz plant's speed peaks by up to a few per cent, and a governor that
    rides a constraint boundary then crosses it by that much (measured on Exp 1: the
    end-effector angular speed 0.0015 rad/s over 2.5 rad/s). At the control period the
    prediction is the plant's own discretisation, so an accepted q_v keeps the plant
    admissible over the horizon. Δ itself, which sets the step, keeps the paper's step.

In both modes q_v does not move while Δ = 0.

The governor holds parameters and constraints only: the applied reference q_v is the caller's
state (:meth:`Governor.update` takes the current q_v and returns the next one in its
:class:`GovernorStep`), so one governor can serve any number of runs.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ergsim import checks
from ergsim.erg.constraints.base import Constraint
from ergsim.erg.navigation import NavigationField, field_step, lands_on_target
from ergsim.erg.prediction import Prediction, Predictor
from ergsim.errors import ParameterError
from ergsim.robot.model import Configuration, RobotModel

UPDATE_MODES = ("safeguarded", "literal")


@dataclass
class GovernorStep:
    """What one ERG tick computed.

    Attributes:
        q_v: the applied reference after the update, rad.
        delta: Δ(q, q̇, q_v) of eq. (43) for the q_v held before the update.
        terms: κ_k · margin_k of each DSM constraint (before the max with 0), by name.
        rho_att, rho_rep: the navigation field terms at the previous q_v.
        step_fraction: the fraction of the full step T_s Δ ρ that was applied (0…1).
        predictions: trajectory predictions run in this tick.
        compute_ms: wall time of the navigation field (``nf``), the DSM (``dsm``: its
            ``prediction`` and ``margins``), the safeguard's extra predictions
            (``safeguard``) and the whole tick (``total``), ms.
        prediction: the prediction for the previous q_v (the one Δ comes from), or None where
            the kernel keeps no trajectory (the compiled one, :mod:`ergsim.erg.native`).
        prediction_valid: whether that prediction was valid (finite, not diverged); from
            ``prediction`` when not given.
        events: what the tick reports to /events (none for the ERG).

    The other safety layers (:mod:`ergsim.safety`) return the same record: ``delta`` is then
    their rate (0 while q_v is held), ``terms`` their own named quantities.
    """

    q_v: np.ndarray
    delta: float
    terms: dict[str, float]
    rho_att: np.ndarray
    rho_rep: np.ndarray
    step_fraction: float
    predictions: int
    compute_ms: dict[str, float] = field(default_factory=dict)
    prediction: Prediction | None = None
    prediction_valid: bool | None = None
    events: list[SafetyEvent] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.prediction_valid is None:
            self.prediction_valid = self.prediction is not None and self.prediction.valid


@dataclass(frozen=True)
class SafetyEvent:
    """Something a safety layer's tick reports to the log's /events (a CBF's infeasible QP):
    its ``kind``, a message, a level (info, warning, error) and structured data."""

    kind: str
    message: str
    level: str = "warning"
    data: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class _Target:
    """Where a step of the update goes: towards ``q_r`` (rad) with reach T_s Δ (rad) and the
    repulsion ρ^rep at q_v; ``lands`` if the full step's attraction part reaches q_r."""

    q_r: np.ndarray
    reach: float
    rho_rep: np.ndarray
    lands: bool

    def candidate(self, q_v: np.ndarray, step: np.ndarray, fraction: float) -> np.ndarray:
        """q_v + fraction · step; for a full step that lands on q_r, exactly q_r + T_s Δ ρ^rep
        (the same point, without the rounding of q_v + (q_r − q_v))."""
        if self.lands and fraction == 1.0:
            return self.q_r + self.reach * self.rho_rep
        return q_v + fraction * step


class Governor:
    """The trajectory-based ERG of Sec. IV-B.

    Args:
        robot: the ERG's model.
        kp, kd: PD gains of the pre-stabilising controller (eq. 9), which the prediction uses.
        constraints: the constraints, each with a unique name.
        eta: attraction smoothing η, rad.
        rate: ERG update rate, Hz (the update period is 1 / rate).
        prediction_dt, prediction_steps: the prediction's step (s) and number of steps.
        safeguard_dt: prediction step of the safeguard's acceptance test, s (the control
            period; the horizon stays prediction_dt × prediction_steps).
        update: ``"safeguarded"`` or ``"literal"`` (see the module docstring).
        max_halvings: how many times the safeguard may halve a rejected step.
    """

    #: Which ERG kernel this is (the compiled one, :mod:`ergsim.erg.native`, says ``native``).
    kernel_name = "python"

    def __init__(
        self,
        robot: RobotModel,
        kp: np.ndarray,
        kd: np.ndarray,
        constraints: Sequence[Constraint],
        eta: float = 0.05,
        rate: float = 100.0,
        prediction_dt: float = 0.002,
        prediction_steps: int = 100,
        update: str = "safeguarded",
        max_halvings: int = 10,
        safeguard_dt: float = 0.001,
    ) -> None:
        if update not in UPDATE_MODES:
            raise ParameterError("erg.update", f"must be one of {', '.join(UPDATE_MODES)}, got {update!r}")
        names = [c.name for c in constraints]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ParameterError("erg.constraints", f"names must be unique, repeated: {', '.join(duplicates)}")
        if not any(c.dsm for c in constraints):
            raise ParameterError("erg", "at least one constraint must take part in the DSM")
        self.robot = robot
        self.constraints = list(constraints)
        #: The constraints whose margins make up Δ (eq. 33), in order; fixed at construction.
        self.dsm_constraints = tuple(c for c in self.constraints if c.dsm)
        self.navigation = NavigationField(eta, self.constraints)
        self.predictor = Predictor(robot, kp, kd, prediction_dt, prediction_steps)
        safeguard_dt = checks.positive("erg.safeguard_dt", safeguard_dt)
        safeguard_steps = max(1, round(self.predictor.horizon / safeguard_dt))
        self.safeguard_predictor = Predictor(robot, kp, kd, safeguard_dt, safeguard_steps)
        self.period = 1.0 / checks.positive("rates.erg", rate)
        self.update_mode = update
        if isinstance(max_halvings, bool) or int(max_halvings) != max_halvings or max_halvings < 0:
            raise ParameterError("erg.max_halvings", f"must be a whole number >= 0, got {max_halvings!r}")
        self.max_halvings = int(max_halvings)
        self._data = robot.create_data()  # scratch space of the navigation field's configurations

    @property
    def term_names(self) -> tuple[str, ...]:
        """The names of :attr:`GovernorStep.terms` (the DSM constraints), as every safety layer has."""
        return tuple(c.name for c in self.dsm_constraints)

    def configuration(self, q_v: np.ndarray) -> Configuration:
        """The quantities at ``q_v`` that the navigation field and the steady-state tests read."""
        return Configuration(self.robot, q_v, self._data)

    def dsm(self, prediction: Prediction) -> tuple[float, dict[str, float]]:
        """Δ = max(min_k κ_k · margin_k, 0), eqs. (33), (41), (43), and the scaled terms.

        A prediction that diverged or produced NaN gives Δ = 0 (and −inf terms).
        """
        constraints = self.dsm_constraints
        if not prediction.valid:
            return 0.0, {c.name: -np.inf for c in constraints}
        terms = {c.name: c.kappa * c.margin(prediction) for c in constraints}
        lowest = min(terms.values())
        if not lowest > 0.0:  # negative, zero or NaN
            return 0.0, terms
        return lowest, terms

    def update(self, q: np.ndarray, dq: np.ndarray, q_v: np.ndarray, q_r: np.ndarray) -> GovernorStep:
        """One ERG tick from the measured state (``q`` rad, ``dq`` rad/s) and the applied
        reference ``q_v`` (rad) held until now, towards ``q_r`` (rad); the step's ``q_v`` is the
        applied reference from now on."""
        start = time.perf_counter()
        q_r = np.asarray(q_r, dtype=float)
        q_v = np.array(q_v, dtype=float)
        config = self.configuration(q_v)
        rho_att, rho_rep = self.navigation(config, q_r)
        after_nf = time.perf_counter()
        prediction = self.predictor.predict(q, dq, q_v)
        after_prediction = time.perf_counter()
        delta, terms = self.dsm(prediction)
        after_dsm = time.perf_counter()

        fraction = 0.0
        predictions = 1
        if delta > 0.0:
            step = self._full_step(q_v, q_r, delta, rho_att, rho_rep)
            target = _Target(
                q_r, self.period * delta, rho_rep, lands_on_target(q_v, q_r, self.period * delta, self.navigation.eta)
            )
            if self.update_mode == "literal" or not np.any(step):  # (a zero step needs no check)
                fraction = 1.0
            else:
                fraction, extra = self._safeguard(q, dq, q_v, q_r, config, step, target)
                predictions += extra
            if fraction > 0.0:
                q_v = target.candidate(q_v, step, fraction)
        end = time.perf_counter()
        return GovernorStep(
            q_v=q_v,
            delta=float(delta),
            terms=terms,
            rho_att=rho_att,
            rho_rep=rho_rep,
            step_fraction=fraction,
            predictions=predictions,
            compute_ms={
                "nf": (after_nf - start) * 1e3,
                "prediction": (after_prediction - after_nf) * 1e3,
                "margins": (after_dsm - after_prediction) * 1e3,
                "dsm": (after_dsm - after_nf) * 1e3,
                "safeguard": (end - after_dsm) * 1e3,
                "total": (end - start) * 1e3,
            },
            prediction=prediction,
        )

    def _field_points_on(self, config: Configuration, q_r: np.ndarray, step: np.ndarray) -> bool:
        """ρ(q_v⁺)·step ≥ 0: the navigation field at the candidate does not point back."""
        rho_att, rho_rep = self.navigation(config, q_r)
        return float((rho_att + rho_rep) @ step) >= 0.0

    def _full_step(
        self, q_v: np.ndarray, q_r: np.ndarray, delta: float, rho_att: np.ndarray, rho_rep: np.ndarray
    ) -> np.ndarray:
        """T_s Δ ρ, with the attraction part capped at q_r − q_v so q_v never passes q_r."""
        return field_step(q_v, q_r, self.period * delta, rho_rep, self.navigation.eta)

    def _safeguard(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_v: np.ndarray,
        q_r: np.ndarray,
        config: Configuration,
        step: np.ndarray,
        target: _Target,
    ) -> tuple[float, int]:
        """Largest fraction in {1, ½, ¼, …} of ``step`` that keeps q_v admissible; (0, n) if none.

        A candidate q_v⁺ = q_v + s·step is accepted when, in this order (cheapest first):

        1. every DSM constraint is steady-state admissible at q_v⁺ with its δ (or no less
           admissible than at q_v);
        2. the navigation field at q_v⁺ still points along the step, ρ(q_v⁺)·step ≥ 0: the
           step has not passed a point where the field turns back. The continuous flow
           q̇_v = ρΔ never crosses such a point; a finite step that does makes q_v chatter
           around the field's equilibrium between attraction and repulsion (seen with a
           person's arm between the robot and its reference, at 0.4 rad per 10 ms tick).
           A full step whose attraction reaches q_r lands on q_r exactly (:class:`_Target`),
           so that there ρ^att is exactly 0 and the test is decided by the repulsion alone,
           not by the rounding of q_v + (q_r − q_v) (which left ρ·step at ±1e-19);
        3. Δ(q, q̇, q_v⁺) > 0, predicted at ``safeguard_dt`` from the current state.
        """
        constraints = self.dsm_constraints
        current = [c.steady_state_margin(config) for c in constraints]
        smallest = 0.5**self.max_halvings
        if not self._field_points_on(self.configuration(q_v + smallest * step), q_r, step):
            # The field turns back within the smallest step: q_v sits at its balance point in this
            # direction, and no fraction can pass condition 2 without jumping over it.
            return 0.0, 0
        fraction = 1.0
        predictions = 0
        for _ in range(self.max_halvings + 1):
            candidate = target.candidate(q_v, step, fraction)
            candidate_config = self.configuration(candidate)
            if all(
                (margin := c.steady_state_margin(candidate_config)) >= 0.0 or margin >= now
                for c, now in zip(constraints, current, strict=True)
            ) and self._field_points_on(candidate_config, q_r, step):
                predictions += 1
                delta, _ = self.dsm(self.safeguard_predictor.predict(q, dq, candidate))
                if delta > 0.0:
                    return fraction, predictions
            fraction *= 0.5
        return 0.0, predictions
