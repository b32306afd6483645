"""The safety layers between the reference q_r and PD + g, one module each, one interface.

Every layer has ``period`` (s: it ticks at the ERG rate), ``kernel_name``, ``term_names`` (the names of its
step's ``terms``) and ``update(q, q̇, q_v, q_r) -> GovernorStep``: from the measured state and
the applied reference q_v held until now, towards q_r, the next q_v. The closed loop
(:mod:`ergsim.sim.loop`) runs whichever one the scenario's ``safety.method`` names
(:func:`ergsim.build.build_safety_layer` builds it):

- ``erg``: the trajectory-based ERG, :class:`ergsim.erg.Governor` (the paper's method);
- ``nf_only``: its navigation field with a constant Δ_0, :mod:`ergsim.safety.nf_only`;
- ``ssm``: speed and separation monitoring (ISO/TS 15066), :mod:`ergsim.safety.ssm`;
- ``cbf``: a control-barrier-function QP filter (proxsuite), :mod:`ergsim.safety.cbf`;
- ``none``: no layer, q_v = q_r (what ``erg.enabled: false`` means).

``cbf_torque`` (:mod:`ergsim.safety.cbf_torque`) is not such a layer: no governor runs (q_v =
q_r), and a torque filter between PD + g and the plant changes τ every control tick (the
loop's ``torque_filter``, :func:`ergsim.build.build_torque_filter`); its tick record is the same
:class:`GovernorStep`, so the observers and the log see it as they see a layer's.

SSM and the CBF start from the same nominal motion towards q_r (:mod:`ergsim.safety.nominal`)
and watch the same robot-obstacle pairs (:mod:`ergsim.safety.pairs`; the torque CBF too); unlike the ERG, they
keep state of their own between ticks, so each run builds its own layer (as it does anyway).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ergsim.erg.governor import GovernorStep


class SafetyLayer(Protocol):
    """What the closed loop needs of a safety layer (see the module docstring)."""

    period: float
    #: The ERG kernel that runs (``python`` or ``native`` for the ERG, ``none`` for the others).
    kernel_name: str

    @property
    def term_names(self) -> tuple[str, ...]: ...

    def update(self, q: np.ndarray, dq: np.ndarray, q_v: np.ndarray, q_r: np.ndarray) -> GovernorStep: ...


__all__ = ["SafetyLayer"]
