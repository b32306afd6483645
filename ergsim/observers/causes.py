"""Why a limit was crossed: each reflex of a run explained where ergsim knows the cause.

The ERG's promise is that the applied reference never takes the robot out of its constraints;
a reflex means one of that promise's conditions did not hold. What the run knows:

- which safety layer ran (none: q_r goes to PD + g as is; another method than the ERG);
- whether the scenario left the limit's DSM term out (``erg.<term>.enabled: false``, as the
  paper's Exp. 3 does for the end-effector speeds) or the terminal set that holds it after the
  horizon (``erg.terminal`` without ``joint_range``, ``speed`` or ``torque``);
- when q_v last moved before the reflex: if longer ago than the prediction horizon T, the
  instant lies beyond every prediction that accepted q_v (what the terminal sets are for);
  within T, the accepting prediction covered it, so the plant did not do what the model
  predicted (a plant that is not the model, or the prediction's discretisation on the ideal one).

:func:`explain` gives one sentence per reflex (the summary's ``reflexes[i].cause``, the console
report's reflex lines).
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from typing import Any

#: The DSM term of the ERG that watches each reflex kind's limit (``erg.<term>``).
TERM_OF_LIMIT = {
    "torque": "torque",
    "joint_position": "joint_position",
    "joint_velocity": "joint_velocity",
    "ee_linear_velocity": "ee_velocity",
    "ee_angular_velocity": "ee_velocity",
}
#: The terminal set that holds each limit after the horizon (``erg.terminal``).
TERMINAL_OF_LIMIT = {
    "joint_position": "joint_range",
    "joint_velocity": "speed",
    "ee_linear_velocity": "speed",
    "ee_angular_velocity": "speed",
    "torque": "torque",
}


class ReferenceMoves:
    """The times at which the applied reference q_v moved (ERG ticks with a step), s."""

    def __init__(self) -> None:
        self.times: list[float] = []

    def moved(self, t: float) -> None:
        self.times.append(t)

    def held_for(self, t: float) -> float | None:
        """How long q_v had been held at time ``t`` (s): since its last move at or before ``t``;
        None if it never moved by then."""
        i = bisect.bisect_right(self.times, t)
        return None if i == 0 else t - self.times[i - 1]


def explain(
    reflex: dict[str, Any],
    method: str,
    erg: Any,
    plant_effects: Sequence[str],
    moves: ReferenceMoves,
    horizon: float,
    prediction_dt: float,
) -> str:
    """One sentence on why ``reflex`` (a :meth:`ergsim.sim.reflexes.Reflex.as_dict`) happened.

    Args:
        method: the safety layer that ran (``erg``, ``none``, ``ssm``, ...).
        erg: the scenario's ``erg`` section (its terms and terminal sets).
        plant_effects: how the plant differs from the model (empty: the ideal plant).
        moves: when q_v moved. horizon: the prediction horizon T, s. prediction_dt: its step, s.
    """
    kind = reflex["kind"]
    if kind not in TERM_OF_LIMIT:
        return "the robot's communication: commands were lost (plant.torque_interface.packet_loss)"
    if method == "none":
        return "no safety layer: the raw reference goes to PD+g (erg.enabled: false)"
    if method != "erg":
        return f"safety.method {method} does not predict the robot's motion"
    term = TERM_OF_LIMIT[kind]
    if not getattr(erg, term).enabled:
        return f"the scenario left this limit out of the ERG (erg.{term}.enabled: false)"
    held = moves.held_for(float(reflex["t"]))
    if held is not None and held > horizon + 1e-9:
        terminal = TERMINAL_OF_LIMIT[kind]
        if terminal not in erg.terminal:
            return (
                f"beyond the prediction horizon: q_v had been held {held:.3f} s (horizon {horizon:.3f} s) and "
                f"erg.terminal has no {terminal} set to hold the limit after it"
            )
        return (
            f"beyond the prediction horizon: q_v had been held {held:.3f} s (horizon {horizon:.3f} s), despite the "
            f"{terminal} terminal set"
        )
    where = "within the prediction horizon that accepted q_v"
    if plant_effects:
        return f"{where}: the plant is not the model ({', '.join(plant_effects)})"
    return f"{where}, on the ideal plant: the prediction's discretisation (dt {prediction_dt:g} s) or its model"


#: A navigation-field repulsion counts as acting when its norm is above this (rad/s per unit Δ).
REPULSION_ACTING = 1e-9


def end_short(
    method: str,
    last_terms: dict[str, float] | None,
    last_delta: float | None,
    repulsions: dict[str, float],
) -> dict[str, Any]:
    """Why a completed run ended short of its reference q_r (the summary's ``end_short``).

    Args:
        method: the safety layer that ran.
        last_terms: κ·margin of each DSM term at the last ERG tick, by name (None: no ERG tick).
        last_delta: Δ at that tick (eq. 43: the least term, clipped at 0).
        repulsions: ‖ρ_rep‖ of each constraint of the navigation field at the final q_v (eq. 15).

    Returns:
        ``reason`` (one sentence), ``holding`` (the terms with κ·margin ≤ 0: they hold Δ at 0),
        ``least_term`` (the term that bounds Δ) and ``repelled_by`` (the constraints whose
        repulsion acts at the final q_v: the navigation field's equilibrium short of q_r).
    """
    holding = sorted(name for name, value in (last_terms or {}).items() if value <= 0.0)
    least = min(last_terms, key=last_terms.__getitem__) if last_terms else None
    repelled = sorted(name for name, norm in repulsions.items() if norm > REPULSION_ACTING)
    if method == "erg":
        parts = []
        if holding:
            parts.append(f"Δ = 0: held by {', '.join(holding)} (κ·margin ≤ 0 at the last ERG tick)")
        elif least is not None:
            parts.append(f"Δ = {last_delta:.3g}, bounded by {least}")
        if repelled:
            parts.append(f"the navigation field's repulsion of {', '.join(repelled)} balances the attraction")
        reason = "; ".join(parts) or "q_v was still moving towards q_r at the end (the run ended first)"
    elif method == "cbf_torque":
        reason = "the torque filter's barriers hold the arm (no q_v: the nominal PD + g is filtered)"
    elif method == "none":
        reason = "no safety layer: the robot had not reached q_r by the end (PD + g's own motion)"
    else:
        reason = f"safety.method {method} held q_v short of q_r at the end"
    return {"reason": reason, "holding": holding, "least_term": least, "repelled_by": repelled}
