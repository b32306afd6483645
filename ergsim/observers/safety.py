"""The run's safety and tracking metrics: violations, clearances, reference errors, Δ, windows."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ergsim.erg.governor import GovernorStep
from ergsim.observers.causes import ReferenceMoves
from ergsim.observers.measure import Measure
from ergsim.sim.loop import ControlTick
from ergsim.summary import FinalError, MaxError, MinError, TickStats, WindowSummary

#: "Reached": q within this of where q_v ends (rad), for ``time_to_reach_s``.
REACHED_WITHIN = 0.02
#: The period at which q is kept for ``time_to_reach_s`` (s).
REACH_SAMPLE_PERIOD = 0.01


#: The end-effector speed below which a robot with q_v held counts as standing still (m/s),
#: for a window's ``standstill_s``.
STANDSTILL_SPEED = 0.01


def _greatest(current: float, values: np.ndarray) -> float:
    """``max(current, v)`` over ``values`` in turn, as Python's ``max`` takes them: a NaN value
    never wins (``v > current`` is false)."""
    values = values[values > current]
    return float(values.max()) if values.size else current


class _Window:
    """Metrics between two times of ``expect: windows:`` (:class:`ergsim.summary.WindowSummary`).

    Args:
        start, stop: the window's times, s.
        obstacles: the true obstacles' names.
        dt: the control period, s.
    """

    def __init__(self, start: float, stop: float, obstacles: Sequence[str], dt: float) -> None:
        self.start, self.stop = start, stop
        self.dt = dt
        self.max_error = {"qr_q": 0.0, "qr_qv": 0.0}
        self.min_error = {"qr_q": math.inf, "qr_qv": math.inf}
        self.min_clearance = dict.fromkeys(obstacles, math.inf)
        self.max_ee_speed = 0.0
        self.ee_start: np.ndarray | None = None
        self.max_ee_displacement = 0.0
        self.min_dsm = math.inf
        self.qv_start: np.ndarray | None = None
        self.max_qv_drift = 0.0
        self.min_reference_clearance = math.inf
        self.held_ticks = 0
        self.hold_run = self.longest_hold = 0  # ticks
        self.still_run = self.longest_still = 0  # ticks
        self.violated_ticks = 0
        self.first_violation: float | None = None
        self.hold_delay: float | None = None
        self.max_ee_speed_violated: float | None = None

    def contains(self, t: float) -> bool:
        return self.start <= t <= self.stop

    def on_erg(self, delta: float) -> None:
        self.min_dsm = min(self.min_dsm, delta)

    def on_reference_clearance(self, clearance: float) -> None:
        self.min_reference_clearance = min(self.min_reference_clearance, clearance)

    def on_control(
        self,
        t: float,
        errors: tuple[float, float],
        q_v: np.ndarray,
        ee_position: np.ndarray,
        ee_speed: float,
        clearances: dict[str, float],
        held: bool,
    ) -> None:
        error_q, error_qv = errors
        self.max_error["qr_q"] = max(self.max_error["qr_q"], error_q)
        self.max_error["qr_qv"] = max(self.max_error["qr_qv"], error_qv)
        self.min_error["qr_q"] = min(self.min_error["qr_q"], error_q)
        self.min_error["qr_qv"] = min(self.min_error["qr_qv"], error_qv)
        self.max_ee_speed = max(self.max_ee_speed, ee_speed)
        if self.ee_start is None:
            self.ee_start, self.qv_start = ee_position.copy(), q_v.copy()
        self.max_qv_drift = max(self.max_qv_drift, float(np.linalg.norm(q_v - self.qv_start)))
        self.max_ee_displacement = max(self.max_ee_displacement, float(np.linalg.norm(ee_position - self.ee_start)))
        for name, value in clearances.items():
            self.min_clearance[name] = min(self.min_clearance[name], value)
        self.held_ticks += held
        self.hold_run = self.hold_run + 1 if held else 0
        self.longest_hold = max(self.longest_hold, self.hold_run)
        self.still_run = self.still_run + 1 if held and ee_speed < STANDSTILL_SPEED else 0
        self.longest_still = max(self.longest_still, self.still_run)
        if any(value < 0.0 for value in clearances.values()):
            self.violated_ticks += 1
            if self.first_violation is None:
                self.first_violation = t
            self.max_ee_speed_violated = max(self.max_ee_speed_violated or 0.0, ee_speed)
        if held and self.first_violation is not None and self.hold_delay is None:
            self.hold_delay = t - self.first_violation

    def result(self) -> WindowSummary:
        return WindowSummary(
            self.start,
            self.stop,
            MaxError(**self.max_error),
            dict(self.min_clearance),
            self.max_ee_speed,
            min_error=MinError(**self.min_error),
            max_ee_displacement=self.max_ee_displacement,
            min_dsm=self.min_dsm if math.isfinite(self.min_dsm) else None,
            max_qv_drift=self.max_qv_drift,
            min_reference_clearance=(
                self.min_reference_clearance if math.isfinite(self.min_reference_clearance) else None
            ),
            delta_zero_time_s=self.held_ticks * self.dt,
            longest_hold_s=self.longest_hold * self.dt,
            standstill_s=self.longest_still * self.dt,
            violation_time_s=self.violated_ticks * self.dt,
            hold_delay_s=self.hold_delay,
            max_ee_speed_violated=self.max_ee_speed_violated,
        )


#: Control ticks whose state :class:`SafetyMetrics` keeps before it reduces them at once.
BLOCK_TICKS = 1000


class SafetyMetrics:
    """Accumulates summary.json's run-wide metrics, on the true state.

    Every control tick: the segment-model clearance and violation depth of each true obstacle,
    the reference errors ‖q_r − q‖ and ‖q_r − q_v‖, the end-effector speed (and while Δ = 0),
    whether a static obstacle is violated,
    the windows' metrics. Every ``clearance_every`` ticks: the mesh and perceived clearances.
    Every ERG tick: Δ and the tick's compute time.

    The per-tick figures are kept in preallocated arrays, a row per tick, and reduced a block
    of :data:`BLOCK_TICKS` ticks at a time (vectorised; the same values as one tick at a time:
    norms of rows, least and greatest values, counts); reading a figure reduces what is kept.
    The windows' metrics, which follow the ticks in order, are taken tick by tick.

    Args:
        measure: the tick's shared measurements.
        windows: (from, to) times of ``expect: windows``, s.
        clearance_every: control ticks between mesh and perceived clearances (the ERG's period).
        reach_every: control ticks between the samples of q kept for the time to reach
            (:data:`REACH_SAMPLE_PERIOD`).
        dt: the control period, s.
    """

    def __init__(
        self,
        measure: Measure,
        windows: Sequence[tuple[float, float]],
        clearance_every: int,
        reach_every: int = 10,
        dt: float = 0.001,
    ) -> None:
        self.measure = measure
        self.clearance_every = clearance_every
        self.reach_every = reach_every
        self._reach_t: list[float] = []
        self._reach_q: list[np.ndarray] = []
        self._reference_changed_at = 0.0  # s: the last tick at which q_r changed
        self._last_q_r: np.ndarray | None = None
        names = [o.name for o in measure.true_obstacles]
        self.names = names
        self._violation = np.zeros(len(names))
        self.static_names = [name for name in names if name not in measure.perceived_obstacles]
        self._static = np.array([name not in measure.perceived_obstacles for name in names], dtype=bool)
        self._static_violation_ticks = 0
        self._min_clearance = np.full(len(names), math.inf)
        self.min_mesh_clearance = dict.fromkeys(names, math.inf)
        self.min_perceived_clearance = dict.fromkeys(measure.perceived_obstacles, math.inf)
        self.windows = [_Window(start, stop, names, dt) for start, stop in windows]
        self._inside: list[_Window] = []  # the windows that hold the current tick
        self._next_open = self._next_close = -math.inf  # look them up at the first tick
        self._inside_since = math.inf
        self._reference_data = measure.data.robot.create_data() if self.windows else None  # the body at q_r
        self._reference_k: int | None = None  # the tick of the cached clearance at q_r
        self._reference_value = math.inf
        self._max_error = {"qr_q": 0.0, "qr_qv": 0.0}
        self._max_ee_speed = 0.0
        self.deltas: list[float] = []
        self.compute_ms: list[float] = []
        self.delta = math.inf  # the latest Δ: q_v is held while it is 0
        self.last_step: GovernorStep | None = None  # the latest ERG tick (its DSM terms, for end_short)
        self._delta_zero_ticks = 0
        self._max_speed_when_delta_zero = 0.0
        self.moves = ReferenceMoves()  # when q_v moved, for the reflexes' causes
        self._moved_q_v: np.ndarray | None = None
        # The block being filled: one row per control tick.
        n = measure.data.nq
        self._rows = 0
        self._k = np.zeros(BLOCK_TICKS, dtype=np.int64)
        self._t = np.zeros(BLOCK_TICKS)
        self._q = np.zeros((BLOCK_TICKS, n))
        self._q_r = np.zeros((BLOCK_TICKS, n))
        self._q_v = np.zeros((BLOCK_TICKS, n))
        self._v = np.zeros((BLOCK_TICKS, 3))
        self._delta = np.zeros(BLOCK_TICKS)
        self._clearance = np.zeros((BLOCK_TICKS, len(names)))

    def on_erg(self, t: float, step: GovernorStep) -> None:
        if self._moved_q_v is None or not np.array_equal(step.q_v, self._moved_q_v):
            self.moves.moved(t)
            self._moved_q_v = np.array(step.q_v, dtype=float)
        self.delta = step.delta
        self.last_step = step
        self.deltas.append(step.delta)
        self.compute_ms.append(step.compute_ms["total"])
        for window in self.windows:
            if window.contains(t):
                window.on_erg(step.delta)

    def on_control(self, tick: ControlTick) -> None:
        row = self._rows
        self._k[row] = tick.k
        self._t[row] = tick.t
        self._q[row] = tick.q
        self._q_r[row] = tick.q_r
        self._q_v[row] = tick.q_v
        self._v[row] = tick.ee_twist[:3]
        self._delta[row] = self.delta
        measure = self.measure
        if self.names:
            self._clearance[row] = measure.clearance_values(tick)
        self._rows = row + 1
        if self.windows:
            self._windows(tick)
        if tick.k % self.clearance_every == 0:
            for name, value in measure.mesh_clearances(tick).items():
                self.min_mesh_clearance[name] = min(self.min_mesh_clearance[name], value)
            for name, value in measure.perceived_clearances(tick).items():
                self.min_perceived_clearance[name] = min(self.min_perceived_clearance[name], value)
        if self._rows == BLOCK_TICKS:
            self.flush()

    def _windows(self, tick: ControlTick) -> None:
        """The windows' metrics of this tick (they follow the ticks in order). Which windows hold
        the tick is looked up again only when a window may open or close (time only grows)."""
        t = tick.t
        if t >= self._next_open or t > self._next_close or t < self._inside_since:
            self._inside = [window for window in self.windows if window.contains(t)]
            self._next_open = min((w.start for w in self.windows if t < w.start), default=math.inf)
            self._next_close = min((w.stop for w in self._inside), default=math.inf)
            self._inside_since = t
        inside = self._inside
        if not inside:
            return
        ee_speed = float(np.linalg.norm(tick.ee_twist[:3]))
        errors = (float(np.linalg.norm(tick.q_r - tick.q)), float(np.linalg.norm(tick.q_r - tick.q_v)))
        clearances = self.measure.clearances(tick)
        ee_position = self.measure.points(tick)[self.measure.data.nq]
        for window in inside:
            window.on_control(tick.t, errors, tick.q_v, ee_position, ee_speed, clearances, self.delta <= 0.0)
            if tick.k % self.clearance_every == 0 and self.measure.true_obstacles:
                window.on_reference_clearance(self._reference_clearance(tick))

    def flush(self) -> None:
        """Reduce the kept ticks into the run's figures (the same as taking them one at a time)."""
        n = self._rows
        if n == 0:
            return
        self._rows = 0
        q, q_r, q_v, t = self._q[:n], self._q_r[:n], self._q_v[:n], self._t[:n]
        previous = np.empty_like(q_r)
        previous[1:] = q_r[:-1]
        if self._last_q_r is None:
            changed = np.ones(n, dtype=bool)
            changed[1:] = (q_r[1:] != previous[1:]).any(axis=1)
        else:
            previous[0] = self._last_q_r
            changed = (q_r != previous).any(axis=1)
        if changed.any():
            last = int(np.flatnonzero(changed)[-1])
            self._reference_changed_at = float(t[last])
        self._last_q_r = q_r[n - 1].copy()
        sampled = np.flatnonzero(self._k[:n] % self.reach_every == 0)
        self._reach_t.extend(t[sampled].tolist())
        self._reach_q.extend(q[sampled].copy())
        ee_speed = np.linalg.norm(self._v[:n], axis=1)
        self._max_ee_speed = _greatest(self._max_ee_speed, ee_speed)
        self._max_error["qr_q"] = _greatest(self._max_error["qr_q"], np.linalg.norm(q_r - q, axis=1))
        self._max_error["qr_qv"] = _greatest(self._max_error["qr_qv"], np.linalg.norm(q_r - q_v, axis=1))
        zero = self._delta[:n] <= 0.0
        self._delta_zero_ticks += int(np.count_nonzero(zero))
        self._max_speed_when_delta_zero = _greatest(self._max_speed_when_delta_zero, ee_speed[zero])
        if self.names:
            clearance = self._clearance[:n]
            self._static_violation_ticks += int(np.count_nonzero((clearance[:, self._static] < 0.0).any(axis=1)))
            for i in range(len(self.names)):
                column = clearance[:, i]
                self._min_clearance[i] = -_greatest(-self._min_clearance[i], -column)
                self._violation[i] = _greatest(self._violation[i], -column)

    # -- the figures (each reduces the kept ticks first) ---------------------------------------
    @property
    def reference_changed_at(self) -> float:
        self.flush()
        return self._reference_changed_at

    @property
    def reach_t(self) -> list[float]:
        self.flush()
        return self._reach_t

    @property
    def reach_q(self) -> list[np.ndarray]:
        self.flush()
        return self._reach_q

    @property
    def obstacle_violation(self) -> dict[str, float]:
        self.flush()
        return dict(zip(self.names, self._violation.tolist(), strict=True))

    @property
    def static_violation_ticks(self) -> int:
        self.flush()
        return self._static_violation_ticks

    @property
    def min_clearance(self) -> dict[str, float]:
        self.flush()
        return dict(zip(self.names, self._min_clearance.tolist(), strict=True))

    @property
    def max_error(self) -> dict[str, float]:
        self.flush()
        return dict(self._max_error)

    @property
    def max_ee_speed(self) -> float:
        self.flush()
        return self._max_ee_speed

    @property
    def delta_zero_ticks(self) -> int:
        self.flush()
        return self._delta_zero_ticks

    @property
    def max_speed_when_delta_zero(self) -> float:
        self.flush()
        return self._max_speed_when_delta_zero

    def _reference_clearance(self, tick: ControlTick) -> float:
        """The least clearance of the body at q_r to the true obstacles, m (for the windows)."""
        if self._reference_k != tick.k:
            points = self._reference_data.body_points(tick.q_r)
            self._reference_k = tick.k
            self._reference_value = min(float(o.clearance(points)) for o in self.measure.true_obstacles)
        return self._reference_value

    # -- results ---------------------------------------------------------------------------
    def final_error(self, q_r: np.ndarray, q_v: np.ndarray, q: np.ndarray) -> FinalError:
        """The reference errors of the final state (rad)."""
        return FinalError(
            qr_qv=float(np.linalg.norm(q_r - q_v)),
            qr_q=float(np.linalg.norm(q_r - q)),
            qv_q=float(np.linalg.norm(q_v - q)),
        )

    def final_clearance(self, q: np.ndarray) -> dict[str, float]:
        """Segment-model clearance of each true obstacle in the final state ``q``, m."""
        obstacles = self.measure.true_obstacles
        if not obstacles:
            return {}
        points = self.measure.data.body_points(q)
        return {o.name: float(o.clearance(points)) for o in obstacles}

    def time_to_reach(self, q_v: np.ndarray) -> float | None:
        """Time (s) from the reference's last change until q comes, and stays, within
        :data:`REACHED_WITHIN` of ``q_v`` (where q_v ends: the reference, or the admissible
        approximation the ERG stopped at), on q sampled every :data:`REACH_SAMPLE_PERIOD`;
        None if q is still outside at the last sample (not settled, or the reference kept
        moving to the end)."""
        times = np.array(self.reach_t)
        after = times >= self.reference_changed_at
        if not after.any():
            return None
        errors = np.linalg.norm(np.array(self.reach_q)[after] - q_v, axis=1)
        outside = np.flatnonzero(errors >= REACHED_WITHIN)
        if outside.size == 0:
            return 0.0
        if outside[-1] == errors.size - 1:
            return None
        return max(float(times[after][outside[-1] + 1]) - self.reference_changed_at, 0.0)

    def max_error_summary(self) -> MaxError:
        return MaxError(**self.max_error)

    def delta_stats(self) -> tuple[float | None, float | None]:
        """(least Δ, share of ERG ticks with Δ = 0); None without ERG ticks."""
        deltas = np.array(self.deltas)
        if not deltas.size:
            return None, None
        return float(deltas.min()), float(np.mean(deltas <= 0.0))

    def compute_stats(self) -> TickStats | None:
        return TickStats.of(self.compute_ms)

    def window_results(self) -> list[WindowSummary]:
        return [window.result() for window in self.windows]
