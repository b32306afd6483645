"""Simulating one run of a :class:`~ergsim.build.World`: the loop, its observers, its summary.

:func:`run_episode` is what every command runs (``run``, ``bench``, ``replay``, ``campaign``):
the closed loop of :func:`ergsim.build.closed_loop` with the metrics observers, and the log's
observers when a log is given. :func:`simulate` does the same without writing anything.
"""

from __future__ import annotations

import dataclasses
import math
import signal
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ergsim.build import Episode, World, build_world, closed_loop, plant_for
from ergsim.expectations import evaluate
from ergsim.observers import HumanMetrics, LogWriter, Measure, ModelErrorMetrics, Progress, SafetyMetrics, SceneSampler
from ergsim.observers.causes import end_short, explain
from ergsim.observers.safety import REACH_SAMPLE_PERIOD
from ergsim.observers.scene import SCENE_RATE
from ergsim.obstacles import KINDS
from ergsim.robot.model import Configuration
from ergsim.scenario import Scenario
from ergsim.sim.loop import ClosedLoop, Observer
from ergsim.sim.mesh_clearance import MeshClearance
from ergsim.sim.plant import PyBulletPlant
from ergsim.sim.status import COMPLETED, FAILED, HALTED_BY_REFLEX, INTERRUPTED, REFLEX_KINDS, TIMED_OUT
from ergsim.summary import EndShort, FinalError, IKSummary, ModelErrorSummary, Summary, _Part, info


@dataclass
class BareSummary(_Part):
    """The summary of a run whose metrics could not be computed: its status, time and error."""

    scenario: str = info("the scenario's name")
    status: str = info("how the run ended")
    sim_time_s: float = info("simulated time", "s")
    error: str | None = info("what went wrong")
    expectations: list[dict[str, Any]] = info("none are checked")
    reflexes: list[dict[str, Any]] = info("none are reported")
    log: str | None = info("the run log's file name", default=None)

    _optional = ("error", "log")


#: Below this joint speed (‖q̇‖, rad/s) a torque-filtered robot is at rest at the end of a run.
REST_SPEED = 0.05

#: Signals that stop a run as Ctrl-C does: SIGINT, and SIGTERM (what `kill`, a job scheduler or
#: a container runtime sends first).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """While active (main thread only), the first Ctrl-C (or SIGTERM) asks the loop to stop at
    the end of the current control tick, so the log is never cut mid-message; a second one
    interrupts at once. A request the loop did not see (it came after the last tick, while the
    summary was made) is passed on when the request ends, unless ``pass_on`` is False (the caller
    reads :attr:`requested` itself): the signal is raised again for the handler that was there
    before, so the command (or a pool worker) stops as it would have."""

    def __init__(self, pass_on: bool = True) -> None:
        self.pass_on = pass_on
        self.requested = False
        self._seen = False
        self._signal: int | None = None
        self._previous: dict[int, Any] = {}

    def __call__(self) -> bool:
        if self.requested:
            self._seen = True
        return self.requested

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested, self._signal = True, signum

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread():
            self._previous = {number: signal.signal(number, self._handle) for number in STOP_SIGNALS}
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        for number, previous in self._previous.items():
            signal.signal(number, previous)
        self._previous = {}
        if self.pass_on and self.requested and not self._seen and exc_type is None and self._signal is not None:
            signal.raise_signal(self._signal)


class NullLog:
    """Stands in for :class:`ergsim.log.RunLog` when nothing is written (campaigns, benchmarks)."""

    def _ignore(self, *args: object, **kwargs: object) -> None:
        return None

    joint_state = erg_state = clearance = event = scene = robot = body = transforms = close = _ignore


@dataclass
class _Observers:
    """The observers of one run and the ones the summary reads."""

    all: tuple[Observer, ...]
    safety: SafetyMetrics
    human: HumanMetrics | None
    model_error: ModelErrorMetrics | None = None


def _observers(
    episode: Episode,
    plant: PyBulletPlant,
    mesh: MeshClearance | None,
    log,
    progress: Callable[[float], None] | None,
    extra: Sequence[Observer],
) -> _Observers:
    world = episode.world
    scenario = world.scenario
    compiled = episode.governor is not None and episode.governor.kernel_name == "native"
    kernel = episode.governor.kernel if compiled else None
    measure = Measure(world.robot, episode.true_obstacles, episode.perceived, mesh, compiled=compiled, kernel=kernel)
    safety = SafetyMetrics(
        measure, scenario.windows, world.erg_every, max(1, round(REACH_SAMPLE_PERIOD / plant.dt)), plant.dt
    )
    people = episode.environment.people if episode.environment is not None else []
    human = HumanMetrics(measure, people, plant.dt) if episode.perceived else None
    observers: list[Observer] = [safety]
    if human is not None:
        observers.append(human)
    model_error = None
    if scenario.plant is not None:
        model_error = ModelErrorMetrics(world.robot, plant.dt, scenario.plant.effects)
        observers.append(model_error)
    scene_every = max(1, round(1.0 / (SCENE_RATE * plant.dt)))
    if log is not None:
        observers.append(LogWriter(log, measure, world.limits, episode.reference, episode.environment, world.erg_every))
        observers.append(SceneSampler(log, measure, episode.true_obstacles, scene_every, world.erg_every))
    if progress is not None:
        observers.append(Progress(progress, scene_every, plant.dt))
    observers.extend(extra)
    return _Observers(tuple(observers), safety, human, model_error)


def _ik_summary(episode: Episode) -> IKSummary | None:
    environment = episode.environment
    if environment is None or environment.target is None:
        return None
    errors = environment.ik_errors
    return IKSummary(
        max_position_error=max((e[0] for e in errors), default=None),
        max_rotation_error=max((e[1] for e in errors), default=None),
        unreachable_events=environment.ik_unreachable,
    )


def _model_error_summary(observers: _Observers, plant: PyBulletPlant) -> ModelErrorSummary | None:
    if observers.model_error is None:
        return None
    return observers.model_error.result(plant.interface.lost_total if plant.interface is not None else 0)


def _explained_reflexes(scenario: Scenario, plant: PyBulletPlant, safety: SafetyMetrics) -> list[dict[str, Any]]:
    """Each reflex of the run with its ``cause`` (:func:`ergsim.observers.causes.explain`)."""
    erg = scenario.erg
    effects = scenario.plant.effects if scenario.plant is not None else ()
    dt = erg.prediction.dt if erg.enabled else 0.0
    horizon = dt * erg.prediction.steps if erg.enabled else 0.0
    return [
        {
            **reflex.as_dict(),
            "cause": explain(reflex.as_dict(), scenario.safety_method, erg, effects, safety.moves, horizon, dt),
        }
        for reflex in plant.monitor.reflexes
    ]


def _summary(
    episode: Episode, plant: PyBulletPlant, loop: ClosedLoop, observers: _Observers, status: str, wall: float, error
) -> Summary:
    scenario = episode.world.scenario
    safety = observers.safety
    sim_time = plant.t
    max_violation = {kind: plant.monitor.max_violation[kind] for kind in REFLEX_KINDS}
    # Per obstacle kind: the scenario's static obstacles of that kind only. People's parts are
    # modelled as spheres and cylinders but are reported under their own names (below), never
    # as a kind the scenario may not have.
    for kind in KINDS.values():
        max_violation[kind.name] = max(
            (
                safety.obstacle_violation[o.name]
                for o in episode.world.static_obstacles
                if isinstance(o, kind.constraint)
            ),
            default=0.0,
        )
    max_violation.update(safety.obstacle_violation)
    end = max(sim_time - plant.dt, 0.0)
    q_r = episode.reference(end)
    q_v = loop.q_v if episode.governor is not None else q_r
    # Where the robot should settle: where q_v ends; the torque filter has no q_v (q_v = q_r), and
    # holds the arm where its barriers stop it: where q ends, if at rest (else not settled).
    settle_at: np.ndarray | None = q_v
    if episode.torque_filter is not None:
        settle_at = plant.q if float(np.linalg.norm(plant.dq)) < REST_SPEED else None
    min_dsm, zero_fraction = safety.delta_stats()
    time_to_reach = safety.time_to_reach(q_r)
    summary = Summary(
        scenario=scenario.name,
        status=status,
        sim_time_s=sim_time,
        wall_time_s=wall,
        realtime_factor=sim_time / wall if wall > 0 else None,
        max_violation=max_violation,
        static_violation_time_s=safety.static_violation_ticks * plant.dt,
        min_clearance=dict(safety.min_clearance),
        min_mesh_clearance=dict(safety.min_mesh_clearance),
        min_perceived_clearance=dict(safety.min_perceived_clearance),
        min_dsm=min_dsm,
        dsm_zero_fraction=zero_fraction,
        delta_zero_time_s=safety.delta_zero_ticks * plant.dt,
        max_speed_when_delta_zero=safety.max_speed_when_delta_zero,
        final_error=_final_error(episode, safety, q_r, q_v, plant.q, end),
        max_error=safety.max_error_summary(),
        time_to_reach_s=time_to_reach,
        reached=time_to_reach is not None,
        time_to_settle_s=safety.time_to_reach(settle_at) if settle_at is not None else None,
        end_short=_end_short(episode, safety, q_v) if status == COMPLETED and time_to_reach is None else None,
        max_ee_speed=safety.max_ee_speed,
        final_clearance=safety.final_clearance(plant.q),
        erg_compute_ms=safety.compute_stats(),
        kernel=episode.governor.kernel_name if episode.governor is not None else None,
        reflexes=_explained_reflexes(scenario, plant, safety),
        human=observers.human.result(sim_time) if observers.human is not None else None,
        ik=_ik_summary(episode),
        model_error=_model_error_summary(observers, plant),
        windows=safety.window_results() or None,
        error=error,
        expectations=[],
    )
    summary.expectations = evaluate(scenario.expect, summary.to_json())
    return summary


def _final_error(
    episode: Episode, safety: SafetyMetrics, q_r: np.ndarray, q_v: np.ndarray, q: np.ndarray, end: float
) -> FinalError:
    """The final reference errors (rad) and, for a pose reference, the end effector's position
    (m) and orientation (rad) error to the target's true pose at the end."""
    final = safety.final_error(q_r, q_v, q)
    target = episode.environment.target if episode.environment is not None else None
    pose = target.true_pose(end) if target is not None else None
    if pose is None:
        return final
    reached = episode.world.robot.create_data().ee_pose(q)
    rotation = pose[:3, :3].T @ reached[:3, :3]
    angle = math.acos(min(1.0, max(-1.0, (float(np.trace(rotation)) - 1.0) / 2.0)))
    position = float(np.linalg.norm(pose[:3, 3] - reached[:3, 3]))
    return dataclasses.replace(final, pose_position_m=position, pose_rotation_rad=angle)


def _end_short(episode: Episode, safety: SafetyMetrics, q_v: np.ndarray) -> EndShort:
    """Why the run ended short of q_r: the last ERG tick's DSM terms and the navigation field's
    repulsions at the final q_v (:func:`ergsim.observers.causes.end_short`)."""
    method = episode.world.scenario.safety_method
    governor = episode.governor
    constraints = getattr(governor, "constraints", None) or getattr(
        getattr(governor, "reference", None), "constraints", []
    )
    repulsions: dict[str, float] = {}
    if method == "erg" and constraints:
        config = Configuration(episode.world.robot, q_v)
        for constraint in constraints:
            term = constraint.repulsion(config)
            repulsions[constraint.name] = float(np.linalg.norm(term)) if term is not None else 0.0
    step = safety.last_step
    terms = dict(step.terms) if step is not None and method == "erg" else None
    return EndShort(**end_short(method, terms, step.delta if step is not None else None, repulsions))


class _TimeLimit:
    """A loop's ``stop``: the caller's, or the wall time since ``start`` passing ``limit_s``."""

    def __init__(self, start: float, limit_s: float | None, stop: Callable[[], bool] | None) -> None:
        self.deadline = None if limit_s is None else start + limit_s
        self.stop = stop
        self.reached = False

    def __call__(self) -> bool:
        if self.stop is not None and self.stop():
            return True
        if self.deadline is not None and time.perf_counter() > self.deadline:
            self.reached = True
        return self.reached


def run_episode(
    episode: Episode,
    plant: PyBulletPlant,
    mesh: MeshClearance | None = None,
    *,
    log=None,
    progress: Callable[[float], None] | None = None,
    stop: Callable[[], bool] | None = None,
    observers: Sequence[Observer] = (),
    duration: float | None = None,
    time_limit_s: float | None = None,
    instrument: Callable[[ClosedLoop, tuple[Observer, ...]], tuple[Observer, ...]] | None = None,
) -> Summary | BareSummary:
    """Run ``episode`` on ``plant`` for the scenario's duration (or ``duration`` s, if
    shorter) and return its summary.

    ``log`` (a :class:`ergsim.log.RunLog`, or None for no log) gets every channel; ``mesh``
    adds PyBullet's mesh clearances; ``observers`` see every tick after the run's own. Never
    raises for a failure building the loop, inside it or in its metrics: it becomes status
    ``failed`` with the error in the summary (a KeyboardInterrupt in the loop, ``interrupted``).
    A run still going after ``time_limit_s`` of wall time ends at that tick as ``timed_out``.
    ``instrument`` (``ergsim bench``'s whole-run mode) gets the built loop and its observers just
    before the loop runs and returns the observers to run (it may wrap the loop's parts to time them).
    """
    scenario = episode.world.scenario
    events = log if log is not None else NullLog()
    built: _Observers | None = None
    loop: ClosedLoop | None = None
    error = None
    start = time.perf_counter()
    limit = _TimeLimit(start, time_limit_s, stop)
    try:
        built = _observers(episode, plant, mesh, log, progress, observers)
        loop = closed_loop(episode, plant)
        running = built.all if instrument is None else instrument(loop, built.all)
        length = scenario.duration if duration is None else min(duration, scenario.duration)
        status = loop.run(length, running, stop=limit if time_limit_s is not None else stop)
        if status == INTERRUPTED and limit.reached:
            status = TIMED_OUT
            events.event(plant.t, "timed_out", f"run cut at its time limit of {time_limit_s:g} s (wall time)", "error")
        if status == INTERRUPTED:
            events.event(plant.t, "interrupted", "run interrupted by the user", "error")
        if status == HALTED_BY_REFLEX:
            events.event(plant.t, "halted", f"halted by reflex: {loop.halted_by}", "error")
    except KeyboardInterrupt:
        status = INTERRUPTED
        events.event(plant.t, "interrupted", "run interrupted by the user", "error")
    except Exception as exc:  # a failed run still leaves a finalised log and a summary
        status, error = FAILED, f"{type(exc).__name__}: {exc}"
        events.event(plant.t, "failed", error, "error")
    wall = time.perf_counter() - start
    if built is None or loop is None:
        return BareSummary(scenario.name, status, plant.t, error, [], [])
    try:
        return _summary(episode, plant, loop, built, status, wall, error)
    except Exception as exc:  # never leave the log unfinished because a metric failed
        error = (f"{error}; " if error else "") + f"summary: {type(exc).__name__}: {exc}"
        return BareSummary(scenario.name, FAILED, plant.t, error, [], [])


def simulate(
    scenario: Scenario | World,
    observers: Sequence[Observer] = (),
    mesh: bool = False,
    time_limit_s: float | None = None,
) -> Summary | BareSummary:
    """Simulate ``scenario`` (or a built world) and return its summary, writing nothing.

    ``observers`` see every tick as the metrics do; ``mesh`` adds PyBullet's mesh clearances;
    ``time_limit_s``: see :func:`run_episode`.
    """
    world = scenario if isinstance(scenario, World) else build_world(scenario)
    episode = world.start()
    with plant_for(episode, mesh) as (plant, meshes), StopRequest() as stop:
        return run_episode(episode, plant, meshes, stop=stop, observers=observers, time_limit_s=time_limit_s)
