"""The terminal energy constraint, eqs. (41)-(42)."""

from __future__ import annotations

from ergsim import checks
from ergsim.erg.constraints.base import Constraint
from ergsim.erg.prediction import Prediction
from ergsim.robot.model import Configuration


class TerminalEnergyConstraint(Constraint):
    """V(q̂_T, q̂̇_T, q_v) ≤ E_term at the end of the horizon.

    Δ_V = κ^E (E_term − V(q̂_{t+T}, q̂̇_{t+T}, q_v)), eq. (41), with the closed-loop energy
    V = ½ q̂̇ᵀ M(q̂) q̂̇ + ½ (q_v − q̂)ᵀ K_P (q_v − q̂), eq. (42). Because V never increases
    under (10) with q_v held, the bound extends the finite-horizon guarantees to t → ∞
    as far as E_term was tuned to do so (Sec. V-B, guideline 6).
    Combining Δ = max(min(Δ_T, Δ_V), 0), eq. (43), is the same as taking it as one more
    term of the minimum (33), which is how the governor treats it.

    Args:
        e_term: E_term, J (paper: 12 J).
    """

    kind = "terminal_energy"

    def __init__(self, e_term: float, kappa: float, name: str = "terminal_energy", dsm: bool = True) -> None:
        super().__init__(name, kappa, dsm)
        self.e_term = checks.positive(f"{name}.e_term", e_term)

    def margin(self, prediction: Prediction) -> float:
        return self.e_term - prediction.terminal_energy

    def steady_state_margin(self, config: Configuration) -> float:
        return self.e_term
