"""The run log's channels: /robot/joint_state, /erg/state, /constraints/clearance, /events."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ergsim.erg.governor import GovernorStep
from ergsim.observers.measure import Measure
from ergsim.robot.limits import PandaLimits
from ergsim.sim.loop import ControlTick


def limit_margins(limits: PandaLimits, tick: ControlTick) -> dict[str, float]:
    """The least distance to each limit of /constraints/clearance ``limits``: joint range
    (rad), joint speed (rad/s) and commanded torque (Nm)."""
    q = tick.q
    return {
        "joint_position": float(np.minimum(q - limits.q_min, limits.q_max - q).min()),
        "joint_velocity": float((limits.dq_max - np.abs(tick.dq)).min()),
        "torque": float((limits.tau_max - np.abs(tick.tau_cmd)).min()),
    }


class LogWriter:
    """Writes the run's channels to its :class:`ergsim.log.RunLog`.

    - every control tick: the joint state (true, and measured when the plant measures with
      error), queued and written with the next ERG-rate message; the environment's events (lost markers, dropouts,
      IK); reference changes (joint-step references); reflexes;
    - every ERG tick: the ERG state (q_r, q_v, Δ and its terms, ρ, compute times), the events
      the tick reports (a CBF's infeasible QP) and an event when Δ reaches 0 and when it leaves 0;
    - every ``clearance_every`` control ticks: the segment, mesh and perceived clearance of
      every obstacle, its δ, and the limit margins.

    Args:
        log: the run log.
        measure: the tick's shared measurements.
        limits: Franka's limits (for the margins).
        reference: q_r(t), rad (logged with the ERG state).
        environment: the run's :class:`ergsim.sim.environment.Environment`, or None.
        clearance_every: control ticks between clearance messages (the ERG's period).
    """

    def __init__(
        self,
        log,
        measure: Measure,
        limits: PandaLimits,
        reference: Callable[[float], np.ndarray],
        environment,
        clearance_every: int,
    ) -> None:
        self.log = log
        self.measure = measure
        self.limits = limits
        self.reference = reference
        self.environment = environment
        self.clearance_every = clearance_every
        self._previous_q_r: np.ndarray | None = None
        #: Each true obstacle's δ, m (logged beside its clearances, for plots).
        self._deltas = {o.name: float(o.delta) for o in measure.true_obstacles}
        self._delta_was_zero = False

    def on_erg(self, t: float, step: GovernorStep) -> None:
        self.log.erg_state(
            t,
            q_r=self.reference(t),
            q_v=step.q_v,
            delta=step.delta,
            delta_terms=step.terms,
            rho_att=step.rho_att,
            rho_rep=step.rho_rep,
            compute_ms=step.compute_ms,
            step_fraction=step.step_fraction,
            predictions=step.predictions,
        )
        for event in step.events:
            self.log.event(t, event.kind, event.message, event.level, event.data)
        zero = step.delta <= 0.0
        if zero and not self._delta_was_zero:
            crossing = sorted(name for name, value in step.terms.items() if not value > 0)
            self.log.event(t, "delta_zero", f"Δ = 0: q_v held ({', '.join(crossing)})", "warning", {"terms": crossing})
        elif self._delta_was_zero and not zero:
            self.log.event(t, "delta_positive", f"Δ = {step.delta:.3g}: q_v moves again")
        self._delta_was_zero = zero

    def on_control(self, tick: ControlTick) -> None:
        log, t = self.log, tick.t
        # queued: written as a block at the ERG tick (the tick's arrays are its own)
        log.queue_joint_state(t, tick.q, tick.dq, tick.tau_cmd, tick.tau_applied, tick.q_measured, tick.dq_measured)
        if self.environment is not None:
            for event in self.environment.drain_events():
                log.event(event.t, event.kind, event.message, event.level, event.data)
        # q_r is the same array while it holds (the references return theirs, never changed in place)
        if tick.q_r is not self._previous_q_r and (
            self._previous_q_r is None or not np.array_equal(tick.q_r, self._previous_q_r)
        ):
            if self._previous_q_r is not None and self.environment is None:
                log.event(
                    t,
                    "reference_change",
                    f"q_r = {np.round(tick.q_r, 4).tolist()} rad",
                    "info",
                    {"q_r": tick.q_r.tolist()},
                )
            self._previous_q_r = tick.q_r
        for reflex in tick.reflexes:
            log.event(t, "reflex", str(reflex), "warning", reflex.as_dict())
        if tick.k % self.clearance_every == 0:
            self._clearances(tick)

    def _clearances(self, tick: ControlTick) -> None:
        measure = self.measure
        mesh = measure.mesh_clearances(tick)
        entries = {
            name: {"clearance": value, "mesh_clearance": mesh.get(name), "delta": self._deltas.get(name)}
            for name, value in measure.clearances(tick).items()
        }
        for name, value in measure.perceived_clearances(tick).items():
            entries[name]["perceived_clearance"] = value
        self.log.clearance(tick.t, obstacles=entries, limits=limit_margins(self.limits, tick))
