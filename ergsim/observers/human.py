"""The people: violations of their body parts' constraints, episode by episode."""

from __future__ import annotations

import numpy as np

from ergsim.erg.governor import GovernorStep
from ergsim.observers.measure import Measure
from ergsim.sim.loop import ControlTick
from ergsim.summary import NEAR_PERSON, HumanEpisode, HumanSummary

#: Sampling period of the traces' marker speeds, s.
MARKER_SPEED_PERIOD = 0.01


class _Episode:
    """A stretch of time with a body part's constraint violated, being recorded."""

    def __init__(self, t: float, ee_speed: float) -> None:
        self.start = self.end = t
        self.obstacles: list[str] = []
        self.max_depth = 0.0
        self.ee_speed_at_start = ee_speed
        self.max_ee_speed = 0.0
        self.ticks = 0
        self.zero_ticks = 0

    def add(self, t: float, violated: list[tuple[str, float]], ee_speed: float, delta_zero: bool) -> None:
        self.end = t
        for name, depth in violated:
            if name not in self.obstacles:
                self.obstacles.append(name)
            self.max_depth = max(self.max_depth, depth)
        self.max_ee_speed = max(self.max_ee_speed, ee_speed)
        self.ticks += 1
        self.zero_ticks += delta_zero

    def result(self) -> HumanEpisode:
        return HumanEpisode(
            self.start,
            self.end,
            list(self.obstacles),
            self.max_depth,
            self.ee_speed_at_start,
            self.max_ee_speed,
            self.zero_ticks / self.ticks,
        )


class HumanMetrics:
    """Violations of the people's body-part constraints, on the true trace, every control tick
    (and the time and end-effector speed within :data:`ergsim.summary.NEAR_PERSON` of them);
    and, at each ERG tick whose prediction is valid, whether the ERG perceived one (and held Δ
    at 0 then).

    Args:
        measure: the tick's shared measurements (its perceived obstacles are the people's parts).
        people: the run's :class:`ergsim.sim.environment.Person` objects (for the marker speeds).
        dt: the control period, s.
    """

    def __init__(self, measure: Measure, people, dt: float) -> None:
        self.measure = measure
        self.people = list(people)
        self.names = set(measure.perceived_obstacles)
        self.dt = dt
        self.delta = np.inf
        self.violation_ticks = 0
        self.violation_delta_zero_ticks = 0
        self.max_ee_speed = 0.0
        self.ee_speed_sum = 0.0
        self.max_joint_speed = 0.0
        self.perceived_violation_ticks = 0
        self.perceived_violation_delta_zero = 0
        self.episodes: list[HumanEpisode] = []
        self._episode: _Episode | None = None
        self.near_ticks = 0
        self.near_ee_speed_sum = 0.0
        self.near_max_ee_speed = 0.0
        # Set by an ERG tick whose prediction is valid: the control tick that follows (the same
        # state, the same perceived obstacles) counts whether the ERG saw a body part violated.
        self._count_perceived = False
        # The true obstacles that are the people's parts (by their index in the measure's order).
        self._parts = np.array([name in self.names for name in measure.true_names], dtype=bool)

    def on_erg(self, t: float, step: GovernorStep) -> None:
        self.delta = step.delta
        self._count_perceived = bool(self.names) and bool(step.prediction_valid)

    def on_control(self, tick: ControlTick) -> None:
        if not self._count_perceived and self._episode is None:
            parts = self.measure.clearance_values(tick)[self._parts]
            if not parts.size or parts.min() >= NEAR_PERSON:  # no one near: nothing to count (most ticks)
                return
        delta_zero = self.delta <= 0.0
        clearances = self.measure.clearances(tick)
        violated = [(name, -value) for name, value in clearances.items() if value < 0.0 and name in self.names]
        if self._count_perceived:
            self._count_perceived = False
            if any(value < 0.0 for value in self.measure.perceived_clearances(tick).values()):
                self.perceived_violation_ticks += 1
                self.perceived_violation_delta_zero += delta_zero
        ee_speed = float(np.linalg.norm(tick.ee_twist[:3]))
        if any(value < NEAR_PERSON for name, value in clearances.items() if name in self.names):
            self.near_ticks += 1
            self.near_ee_speed_sum += ee_speed
            self.near_max_ee_speed = max(self.near_max_ee_speed, ee_speed)
        if violated:
            if self._episode is None:
                self._episode = _Episode(tick.t, ee_speed)
            self._episode.add(tick.t, violated, ee_speed, delta_zero)
            self.violation_ticks += 1
            self.violation_delta_zero_ticks += delta_zero
            self.max_ee_speed = max(self.max_ee_speed, ee_speed)
            self.ee_speed_sum += ee_speed
            self.max_joint_speed = max(self.max_joint_speed, float(np.abs(tick.dq).max()))
        elif self._episode is not None:
            self.episodes.append(self._episode.result())
            self._episode = None

    def max_marker_speed(self, sim_time: float) -> float:
        """The fastest any marker of the people's traces moved over [0, ``sim_time``] (100 Hz
        differences), m/s."""
        fastest = 0.0
        for person in self.people:
            times = np.arange(0.0, sim_time, MARKER_SPEED_PERIOD)
            if times.size < 2:
                continue
            positions = person.trace.sample(times)
            speeds = np.linalg.norm(np.diff(positions, axis=0), axis=2) / MARKER_SPEED_PERIOD
            finite = speeds[np.isfinite(speeds)]
            if finite.size:
                fastest = max(fastest, float(finite.max()))
        return fastest

    def result(self, sim_time: float) -> HumanSummary:
        """The human section of the summary, the run having simulated ``sim_time`` s."""
        if self._episode is not None:
            self.episodes.append(self._episode.result())
            self._episode = None
        ticks = self.violation_ticks
        perceived = self.perceived_violation_ticks
        return HumanSummary(
            violation_time_s=ticks * self.dt,
            delta_zero_fraction=self.violation_delta_zero_ticks / ticks if ticks else None,
            max_ee_speed=self.max_ee_speed if ticks else None,
            mean_ee_speed=self.ee_speed_sum / ticks if ticks else None,
            max_joint_speed=self.max_joint_speed if ticks else None,
            perceived_violation_ticks=perceived,
            delta_zero_fraction_perceived=self.perceived_violation_delta_zero / perceived if perceived else None,
            max_marker_speed=self.max_marker_speed(sim_time),
            near_time_s=self.near_ticks * self.dt,
            near_mean_ee_speed=self.near_ee_speed_sum / self.near_ticks if self.near_ticks else None,
            near_max_ee_speed=self.near_max_ee_speed if self.near_ticks else None,
            episodes=self.episodes,
        )
