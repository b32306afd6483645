"""The multi-rate closed loop: PD+g and the plant at the control rate, the ERG at its rate.

One control tick at t_k = k / f_control:
    1. read the plant's state (q, q̇: true, and as measured); update the environment (moving
       obstacles, perception, IK), if any;
    2. on ERG ticks (every f_control / f_erg control ticks) update q_v from q_r(t_k) and the
       measured state; without an ERG, q_v = q_r(t_k);
    3. τ = PD+g(q, q̇, q_v), eq. (9), on the measured state; with a torque filter (the
       torque-level CBF, :mod:`ergsim.safety.cbf_torque`) τ is filtered on the measured state
       every control tick, and its record goes to the observers as an ERG tick's does;
    4. step the plant with τ (its torque interface, saturation at τ_max and friction there).
Observers see every control tick and every ERG tick; the loop itself keeps nothing but the
current state (the plant's, and the applied reference q_v it holds between ERG ticks), so long
runs cost no memory.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ergsim import checks
from ergsim.control.pd_gravity import PDGravity
from ergsim.erg.governor import Governor, GovernorStep
from ergsim.errors import ParameterError
from ergsim.sim.plant import PyBulletPlant
from ergsim.sim.reflexes import Reflex
from ergsim.sim.status import COMPLETED, HALTED_BY_REFLEX, INTERRUPTED


@dataclass
class ControlTick:
    """The state at the start of control tick k and what was applied during it: the true
    joint state (q rad, dq rad/s) and end-effector twist ``ee_twist`` ([ṗ_e m/s, ω_e rad/s]),
    the references q_r and q_v (rad), the commanded and applied torques (Nm) and the reflexes
    that started; ``q_measured``, ``dq_measured``: what PD+g and the ERG read (the same arrays
    as q, dq when the plant measures exactly).

    A tick's arrays are its own: the loop never changes them once the tick is handed to the
    observers, which may keep them (the log queues the joint states without a copy)."""

    k: int
    t: float
    q: np.ndarray
    dq: np.ndarray
    q_r: np.ndarray
    q_v: np.ndarray
    tau_cmd: np.ndarray
    tau_applied: np.ndarray
    reflexes: list[Reflex] = field(default_factory=list)
    ee_twist: np.ndarray | None = None
    q_measured: np.ndarray | None = None
    dq_measured: np.ndarray | None = None


class Environment(Protocol):
    """What moves around the robot (people, perception, pose references): updated at the
    start of every control tick, before the ERG."""

    def update(self, k: int, t: float) -> None: ...


class TorqueFilter(Protocol):
    """A safety layer between PD+g and the plant: every control tick, the torque to send for the
    nominal one, and the tick's record for the observers (its ``q_v`` is q_r: no governor)."""

    def filter(
        self, t: float, q: np.ndarray, dq: np.ndarray, q_r: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, GovernorStep]: ...


class Observer(Protocol):
    def on_control(self, tick: ControlTick) -> None: ...
    def on_erg(self, t: float, step: GovernorStep) -> None: ...


class ClosedLoop:
    """Runs the plant, the controller and (optionally) the governor together.

    Args:
        plant: the PyBullet plant (its ``dt`` is the control period).
        controller: PD+g.
        reference: q_r(t), rad.
        governor: the safety layer (the ERG or an alternative of :mod:`ergsim.safety`: anything
            with ``period`` and ``update``), or ``None`` to feed q_r straight to PD+g.
        halt_on_reflex: stop at the first reflex, as the real robot does.
        environment: updated at the start of every tick (moving obstacles, perception, IK).
        q_v0: the applied reference at the start (rad; default the plant's initial q).
        torque_filter: filters PD+g's torque every control tick (None: sent as it is).

    Attributes:
        q_v: the applied reference now held (rad): the loop's own state besides the plant's.
    """

    def __init__(
        self,
        plant: PyBulletPlant,
        controller: PDGravity,
        reference: Callable[[float], np.ndarray],
        governor: Governor | None = None,
        halt_on_reflex: bool = False,
        environment: Environment | None = None,
        q_v0: np.ndarray | None = None,
        torque_filter: TorqueFilter | None = None,
    ) -> None:
        self.plant = plant
        self.environment = environment
        self.controller = controller
        self.reference = reference
        self.governor = governor
        self.torque_filter = torque_filter
        self.halt_on_reflex = halt_on_reflex
        self.erg_every = 1
        if governor is not None:
            erg_every = checks.ticks_per(1.0 / plant.dt, 1.0 / governor.period)
            if erg_every is None:
                raise ParameterError(
                    "rates",
                    f"the control rate ({1 / plant.dt:g} Hz) must be a whole multiple of the ERG rate "
                    f"({1 / governor.period:g} Hz)",
                )
            self.erg_every = erg_every
        self.k = 0
        self.halted_by: Reflex | None = None
        self.q_v = np.array(plant.q if q_v0 is None else q_v0, dtype=float)

    def run(self, duration: float, observers: tuple[Observer, ...] = (), stop: Callable[[], bool] | None = None) -> str:
        """Simulate ``duration`` seconds; return ``"completed"`` or ``"halted_by_reflex"``.

        ``stop`` is polled every control tick; when it returns True the run ends early with
        status ``"interrupted"``.
        """
        duration = checks.positive("duration", duration)
        plant = self.plant
        n_ticks = round(duration / plant.dt)
        governor = self.governor
        torque_filter = self.torque_filter
        q_v = self.q_v
        for _ in range(n_ticks):
            k = self.k
            t = k * plant.dt
            q, dq = plant.q, plant.dq
            q_m, dq_m = plant.q_measured, plant.dq_measured
            if self.environment is not None:
                self.environment.update(k, t)
            q_r = self.reference(t)
            if governor is None:
                q_v = self.q_v = q_r
            elif k % self.erg_every == 0:
                step = governor.update(q_m, dq_m, q_v, q_r)
                q_v = self.q_v = step.q_v
                for observer in observers:
                    observer.on_erg(t, step)
            tau_cmd = self.controller.torque(q_m, dq_m, q_v)
            if torque_filter is not None:
                tau_cmd, step = torque_filter.filter(t, q_m, dq_m, q_r, tau_cmd)
                for observer in observers:
                    observer.on_erg(t, step)
            tau_applied, reflexes = plant.step(tau_cmd)
            self.k += 1
            tick = ControlTick(k, t, q, dq, q_r, q_v, tau_cmd, tau_applied, reflexes, plant.last_ee_twist, q_m, dq_m)
            for observer in observers:
                observer.on_control(tick)
            if reflexes and self.halt_on_reflex:
                self.halted_by = reflexes[0]
                return HALTED_BY_REFLEX
            if stop is not None and stop():
                return INTERRUPTED
        return COMPLETED
