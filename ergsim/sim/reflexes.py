"""Franka's safety reflexes, as the robot's own controller would raise them.

The real Panda stops ("reflex") when the commanded torque, a joint speed, the end-effector
speed or a joint position goes beyond its limit. :class:`ReflexMonitor` checks the plant's
true state at every control tick, records each onset as a :class:`Reflex` and keeps the
largest violation of each kind (the ``max_violation`` of summary.json).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ergsim.robot.limits import PandaLimits
from ergsim.sim.status import EVERY_REFLEX_UNIT, REFLEX_KINDS


@dataclass(frozen=True)
class Reflex:
    """One limit crossed: ``value`` went beyond ``limit`` at time ``t`` (s), in the units of
    :data:`~ergsim.sim.status.EVERY_REFLEX_UNIT`.

    ``joint`` is the 1-based joint number, or ``None`` for end-effector limits.
    """

    kind: str
    t: float
    value: float
    limit: float
    joint: int | None = None

    def as_dict(self) -> dict:
        return asdict(self)

    def __str__(self) -> str:
        where = f" joint {self.joint}" if self.joint is not None else ""
        unit = EVERY_REFLEX_UNIT[self.kind]
        return f"{self.kind}{where}: {self.value:.4g} beyond {self.limit:.4g} {unit} at t={self.t:.3f} s"


#: How far inside the end-effector speed limits (relative) the fast test of
#: :meth:`ReflexMonitor.check` passes a tick without the full check (its squared sums round
#: differently from the norms the full check compares).
FAST_TEST_MARGIN = 1e-9


class ReflexMonitor:
    """Watches the limits of a :class:`PandaLimits` on the true state.

    Attributes:
        reflexes: every onset, in time order (a limit that stays crossed is reported once,
            and again only after it has been respected in between).
        max_violation: per kind, the largest amount by which the limit was exceeded (≥ 0).
    """

    def __init__(self, limits: PandaLimits) -> None:
        self.limits = limits
        self.reflexes: list[Reflex] = []
        self.max_violation = dict.fromkeys(REFLEX_KINDS, 0.0)
        self._active = dict.fromkeys(REFLEX_KINDS, False)
        self._any_active = False
        # The fast test of a tick with every limit respected: [τ, q, q̇] within these bounds, and
        # the squared end-effector speeds below these (a hair inside the limits, so that a tick
        # the test passes is one the full check would find within every limit).
        self._low = np.concatenate([-limits.tau_max, limits.q_min, -limits.dq_max])
        self._high = np.concatenate([limits.tau_max, limits.q_max, limits.dq_max])
        self._state = np.empty(21)
        self._inside = np.empty(21, dtype=bool)
        self._linear_sq = (limits.ee_linear_speed_max * (1.0 - FAST_TEST_MARGIN)) ** 2
        self._angular_sq = (limits.ee_angular_speed_max * (1.0 - FAST_TEST_MARGIN)) ** 2

    def check(self, t: float, q: np.ndarray, dq: np.ndarray, tau_cmd: np.ndarray, ee_twist: np.ndarray) -> list[Reflex]:
        """Check one control tick; return the reflexes that start at this tick.

        A tick with every limit plainly respected and no reflex active (nearly every tick) is
        decided by one vectorised comparison; any other tick by the full check of each kind."""
        if not self._any_active:
            state = self._state
            state[:7] = tau_cmd
            state[7:14] = q
            state[14:] = dq
            inside = np.less_equal(self._low, state, out=self._inside)
            if inside.all() and np.less_equal(state, self._high, out=self._inside).all():
                vx, vy, vz, wx, wy, wz = ee_twist.tolist()
                if vx * vx + vy * vy + vz * vz < self._linear_sq and wx * wx + wy * wy + wz * wz < self._angular_sq:
                    return []
        return self._check(t, q, dq, tau_cmd, ee_twist)

    def _check(
        self, t: float, q: np.ndarray, dq: np.ndarray, tau_cmd: np.ndarray, ee_twist: np.ndarray
    ) -> list[Reflex]:
        lim = self.limits
        excess_by_kind = {
            "torque": (np.abs(tau_cmd) - lim.tau_max, np.abs(tau_cmd), lim.tau_max),
            "joint_position": (
                np.maximum(lim.q_min - q, q - lim.q_max),
                q,
                np.where(q < lim.q_min, lim.q_min, lim.q_max),
            ),
            "joint_velocity": (np.abs(dq) - lim.dq_max, np.abs(dq), lim.dq_max),
        }
        linear = float(np.linalg.norm(ee_twist[:3]))
        angular = float(np.linalg.norm(ee_twist[3:]))
        started: list[Reflex] = []
        for kind, (excess, value, limit) in excess_by_kind.items():
            worst = int(np.argmax(excess))
            self._update(kind, t, float(excess[worst]), float(value[worst]), float(limit[worst]), worst + 1, started)
        self._update(
            "ee_linear_velocity", t, linear - lim.ee_linear_speed_max, linear, lim.ee_linear_speed_max, None, started
        )
        self._update(
            "ee_angular_velocity",
            t,
            angular - lim.ee_angular_speed_max,
            angular,
            lim.ee_angular_speed_max,
            None,
            started,
        )
        return started

    def record(self, reflex: Reflex) -> None:
        """Add a reflex raised elsewhere (the torque interface's communication reflex)."""
        self.reflexes.append(reflex)

    def _update(
        self, kind: str, t: float, excess: float, value: float, limit: float, joint: int | None, started: list[Reflex]
    ) -> None:
        if excess > 0.0:
            if excess > self.max_violation[kind]:
                self.max_violation[kind] = excess
            if not self._active[kind]:
                reflex = Reflex(kind, t, value, limit, joint)
                self.reflexes.append(reflex)
                started.append(reflex)
            self._active[kind] = self._any_active = True
        else:
            self._active[kind] = False
            self._any_active = any(self._active.values())
