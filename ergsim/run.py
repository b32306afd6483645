"""Running one scenario: the closed loop, its MCAP log, its summary.json.

The run writes into ``<output root>/<scenario name>/``:

- ``<name>.mcap``: the log (written as ``<name>.mcap.partial`` and renamed when finalised, so
  a run killed outright leaves nothing that looks complete);
- ``summary.json``: the numbers of DESIGN.md's contract and the expectation checks;
- ``.ergsim-run``: a marker saying the folder is ergsim's, so a re-run may replace its files.

An interrupted (Ctrl-C) or failed run still finalises its log and writes its summary, with
``status`` ``interrupted`` or ``failed``.
"""

from __future__ import annotations

import json
import math
import os
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np

import ergsim
from ergsim import checks
from ergsim.build import World, build_world, plant_for
from ergsim.erg.governor import GovernorStep
from ergsim.errors import ErgsimError
from ergsim.expectations import evaluate
from ergsim.log import RunLog, jsonable
from ergsim.log.scene import frame_transforms, link_placements, scene_update
from ergsim.scenario import Scenario
from ergsim.sim.loop import ClosedLoop, ControlTick
from ergsim.sim.mesh_clearance import MeshClearance
from ergsim.sim.plant import PyBulletPlant
from ergsim.sim.reflexes import KINDS

MARKER = ".ergsim-run"
#: Rate of the Foxglove 3-D channels /scene and /tf, Hz.
SCENE_RATE = 20.0
OBSTACLE_KINDS = ("wall", "sphere", "cylinder")


class OutputError(ErgsimError):
    """The output folder cannot be used without losing something a user wrote."""


@dataclass
class RunResult:
    """Where a run wrote and what it found. ``stop_requested``: Ctrl-C was pressed during the
    run (its status is ``interrupted`` unless the loop had already ended)."""

    scenario: str
    directory: Path
    log: Path
    summary_path: Path
    summary: dict
    stop_requested: bool = False

    @property
    def status(self) -> str:
        return self.summary["status"]

    @property
    def passed(self) -> bool:
        return self.status == "completed" and all(row["passed"] for row in self.summary["expectations"])


def versions() -> dict[str, str]:
    """ergsim, pinocchio and pybullet versions (for the log's metadata)."""
    found = {"ergsim": ergsim.__version__}
    for package, key in (("pin", "pinocchio"), ("pybullet", "pybullet"), ("numpy", "numpy")):
        try:
            found[key] = metadata.version(package)
        except metadata.PackageNotFoundError:
            found[key] = "unknown"
    return found


def check_output(directory: Path, force: bool = False) -> None:
    """Raise :class:`OutputError` if a run may not write into ``directory``; write nothing.

    A folder that ergsim wrote (it holds the marker) may be reused: its run files are
    replaced. Any other existing, non-empty folder is refused unless ``force``, and so is a
    path that is (or lies under) a file, or a folder that cannot be written.
    """
    directory = Path(directory)
    existing = next((p for p in (directory, *directory.parents) if p.exists()), None)
    if existing is not None and not existing.is_dir():
        raise OutputError(f"{directory}: {existing} exists and is not a folder")
    if directory.is_dir() and any(directory.iterdir()) and not (directory / MARKER).exists() and not force:
        raise OutputError(
            f"{directory}: exists and was not written by ergsim; choose another output folder (-o) "
            "or pass --force to write into it"
        )
    if existing is not None and not os.access(existing, os.W_OK | os.X_OK):
        raise OutputError(f"{directory}: cannot write into {existing} (permission denied)")


def prepare_output(directory: Path, name: str, force: bool = False) -> None:
    """Make ``directory`` ready for a run of ``name`` without overwriting anything foreign
    (:func:`check_output`), and mark it as ergsim's."""
    check_output(directory, force)
    directory.mkdir(parents=True, exist_ok=True)
    (directory / MARKER).write_text(f"ergsim {ergsim.__version__} run of {name}\n")


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


class _Window:
    """Metrics between two times of ``expect: windows:``."""

    def __init__(self, start: float, stop: float, obstacles: list[str]) -> None:
        self.start, self.stop = start, stop
        self.max_error = {"qr_q": 0.0, "qr_qv": 0.0}
        self.min_clearance = dict.fromkeys(obstacles, math.inf)
        self.max_ee_speed = 0.0

    def as_dict(self) -> dict:
        return {
            "from": self.start,
            "to": self.stop,
            "max_error": dict(self.max_error),
            "min_clearance": {name: _finite(v) for name, v in self.min_clearance.items()},
            "max_ee_speed": self.max_ee_speed,
        }


class RunRecorder:
    """Observer of the closed loop: logs every channel and accumulates the summary's numbers.

    Clearances and violations are measured on the true state against the true obstacles (the
    people where they really are), at every control tick with the segment model and at the ERG
    rate with PyBullet's meshes; perceived clearances use the obstacles the ERG sees.
    """

    def __init__(
        self,
        scenario: Scenario,
        world: World,
        plant: PyBulletPlant,
        log: RunLog,
        mesh: MeshClearance | None,
        clearance_every: int,
        progress: Callable[[float], None] | None = None,
    ) -> None:
        self.scenario = scenario
        self.world = world
        self.plant = plant
        self.log = log
        self.mesh = mesh
        self.clearance_every = clearance_every
        self.scene_every = max(1, round(1.0 / (SCENE_RATE * plant.dt)))
        self.progress = progress
        self.limits = world.limits
        names = [o.name for o in world.true_obstacles]
        self.obstacle_violation = dict.fromkeys(names, 0.0)
        self.min_clearance = dict.fromkeys(names, math.inf)
        self.min_mesh_clearance = dict.fromkeys(names, math.inf)
        self.min_perceived_clearance = dict.fromkeys(world.perceived, math.inf)
        self.human_names = set(world.perceived)
        self.windows = [_Window(start, stop, names) for start, stop in scenario.windows]
        self.max_error = {"qr_q": 0.0, "qr_qv": 0.0}
        self.max_ee_speed = 0.0
        self.deltas: list[float] = []
        self.compute_ms: list[float] = []
        self.delta = math.inf  # the latest Δ: q_v is held while it is 0
        self.delta_zero_ticks = 0
        self.max_speed_when_delta_zero = 0.0
        self.human_violation_ticks = 0
        self.human_violation_delta_zero_ticks = 0
        self.human_max_ee_speed = 0.0
        self.human_ee_speed_sum = 0.0
        self.human_max_joint_speed = 0.0
        self.perceived_violation_ticks = 0
        self.perceived_violation_delta_zero = 0
        self.episodes: list[dict] = []  # contiguous stretches of a violated human constraint
        self._episode: dict | None = None
        self._previous_q_r: np.ndarray | None = None
        self._delta_was_zero = False
        # Set by an ERG tick whose prediction is valid: the control tick that follows (the same
        # state, the same perceived obstacles) counts whether the ERG saw a human constraint violated.
        self._count_perceived = False

    # -- observer ------------------------------------------------------------------------
    def on_erg(self, t: float, step: GovernorStep) -> None:
        self.delta = step.delta
        self._count_perceived = bool(self.world.perceived) and step.prediction is not None and step.prediction.valid
        self.deltas.append(step.delta)
        self.compute_ms.append(step.compute_ms["total"])
        self.log.erg_state(
            t,
            q_r=self.world.reference(t),
            q_v=step.q_v,
            delta=step.delta,
            delta_terms=step.terms,
            rho_att=step.rho_att,
            rho_rep=step.rho_rep,
            compute_ms=step.compute_ms,
            step_fraction=step.step_fraction,
            predictions=step.predictions,
        )
        zero = step.delta <= 0.0
        if zero and not self._delta_was_zero:
            crossing = sorted(name for name, value in step.terms.items() if not value > 0)
            self.log.event(t, "delta_zero", f"Δ = 0: q_v held ({', '.join(crossing)})", "warning", {"terms": crossing})
        elif self._delta_was_zero and not zero:
            self.log.event(t, "delta_positive", f"Δ = {step.delta:.3g}: q_v moves again")
        self._delta_was_zero = zero

    def on_control(self, tick: ControlTick) -> None:
        t, q, dq = tick.t, tick.q, tick.dq
        world = self.world
        self.log.joint_state(t, q, dq, tick.tau_cmd, tick.tau_applied)
        if world.environment is not None:
            for event in world.environment.drain_events():
                self.log.event(event.t, event.kind, event.message, event.level, event.data)
        if self._previous_q_r is None or not np.array_equal(tick.q_r, self._previous_q_r):
            if self._previous_q_r is not None and world.environment is None:
                self.log.event(
                    t,
                    "reference_change",
                    f"q_r = {np.round(tick.q_r, 4).tolist()} rad",
                    "info",
                    {"q_r": tick.q_r.tolist()},
                )
            self._previous_q_r = tick.q_r
        for reflex in tick.reflexes:
            self.log.event(t, "reflex", str(reflex), "warning", reflex.as_dict())

        ee_speed = float(np.linalg.norm(self.plant.last_ee_twist[:3]))
        self.max_ee_speed = max(self.max_ee_speed, ee_speed)
        joint_speed = float(np.abs(dq).max())
        error_q = float(np.linalg.norm(tick.q_r - q))
        error_qv = float(np.linalg.norm(tick.q_r - tick.q_v))
        self.max_error["qr_q"] = max(self.max_error["qr_q"], error_q)
        self.max_error["qr_qv"] = max(self.max_error["qr_qv"], error_qv)
        delta_zero = self.delta <= 0.0
        if delta_zero:
            self.delta_zero_ticks += 1
            self.max_speed_when_delta_zero = max(self.max_speed_when_delta_zero, ee_speed)

        clearance_tick = tick.k % self.clearance_every == 0
        scene_tick = tick.k % self.scene_every == 0
        # The segment model's points at q, once per tick, for every use below.
        points = world.robot.joint_points(q) if world.true_obstacles or scene_tick else None
        clearances = {}
        violated: list[tuple[str, float]] = []
        if world.true_obstacles:
            for obstacle in world.true_obstacles:
                value = float(obstacle.clearance(points))
                clearances[obstacle.name] = value
                if value < self.min_clearance[obstacle.name]:
                    self.min_clearance[obstacle.name] = value
                if -value > self.obstacle_violation[obstacle.name]:
                    self.obstacle_violation[obstacle.name] = -value
                if value < 0.0 and obstacle.name in self.human_names:
                    violated.append((obstacle.name, -value))
        # Perceived clearances (what the ERG sees of the people), once per ERG tick: they are
        # logged and they count the ERG ticks that saw a violation.
        perceived: dict[str, float] = {}
        if world.perceived and (clearance_tick or self._count_perceived):
            perceived = {name: float(obstacle.clearance(points)) for name, obstacle in world.perceived.items()}
        if self._count_perceived:
            self._count_perceived = False
            if any(value < 0.0 for value in perceived.values()):
                self.perceived_violation_ticks += 1
                self.perceived_violation_delta_zero += delta_zero
        self._track_episode(t, violated, ee_speed, delta_zero)
        if violated:
            self.human_violation_ticks += 1
            self.human_violation_delta_zero_ticks += delta_zero
            self.human_max_ee_speed = max(self.human_max_ee_speed, ee_speed)
            self.human_ee_speed_sum += ee_speed
            self.human_max_joint_speed = max(self.human_max_joint_speed, joint_speed)
        for window in self.windows:
            if window.start <= t <= window.stop:
                window.max_error["qr_q"] = max(window.max_error["qr_q"], error_q)
                window.max_error["qr_qv"] = max(window.max_error["qr_qv"], error_qv)
                window.max_ee_speed = max(window.max_ee_speed, ee_speed)
                for name, value in clearances.items():
                    window.min_clearance[name] = min(window.min_clearance[name], value)

        if clearance_tick:
            self._log_clearances(tick, clearances, perceived)
        if scene_tick:
            self._log_scene(t, q, points)
            if self.progress is not None:
                self.progress(t + self.plant.dt)

    def _track_episode(self, t: float, violated: list[tuple[str, float]], ee_speed: float, delta_zero: bool) -> None:
        """One entry per contiguous stretch of time with a human constraint violated (truth)."""
        episode = self._episode
        if violated:
            if episode is None:
                episode = self._episode = {
                    "start": t,
                    "end": t,
                    "obstacles": [],
                    "max_depth": 0.0,
                    "ee_speed_at_start": ee_speed,
                    "max_ee_speed": 0.0,
                    "_ticks": 0,
                    "_zero": 0,
                }
            episode["end"] = t
            for name, depth in violated:
                if name not in episode["obstacles"]:
                    episode["obstacles"].append(name)
                episode["max_depth"] = max(episode["max_depth"], depth)
            episode["max_ee_speed"] = max(episode["max_ee_speed"], ee_speed)
            episode["_ticks"] += 1
            episode["_zero"] += delta_zero
        elif episode is not None:
            self._close_episode()

    def _close_episode(self) -> None:
        episode = self._episode
        ticks, zero = episode.pop("_ticks"), episode.pop("_zero")
        episode["delta_zero_fraction"] = zero / ticks
        self.episodes.append(episode)
        self._episode = None

    def _log_scene(self, t: float, q: np.ndarray, points: np.ndarray) -> None:
        """/tf (the link frames) and /scene (link capsules, the true obstacles, the magenta
        shortest-distance lines) in the pose of the true state (q, its joint ``points``), for
        Foxglove's 3-D panel."""
        self.log.transforms(t, frame_transforms(t, link_placements(self.world.robot, q)))
        self.log.scene(t, scene_update(t, points, self.world.true_obstacles))

    def _log_clearances(self, tick: ControlTick, clearances: dict[str, float], perceived: dict[str, float]) -> None:
        q = tick.q
        mesh = self.mesh.measure(q) if self.mesh is not None else {}
        for name, value in mesh.items():
            self.min_mesh_clearance[name] = min(self.min_mesh_clearance[name], value)
        entries = {name: {"clearance": value, "mesh_clearance": mesh.get(name)} for name, value in clearances.items()}
        for name, value in perceived.items():
            self.min_perceived_clearance[name] = min(self.min_perceived_clearance[name], value)
            entries[name]["perceived_clearance"] = value
        limits = self.limits
        self.log.clearance(
            tick.t,
            obstacles=entries,
            limits={
                "joint_position": float(np.minimum(q - limits.q_min, limits.q_max - q).min()),
                "joint_velocity": float((limits.dq_max - np.abs(tick.dq)).min()),
                "torque": float((limits.tau_max - np.abs(tick.tau_cmd)).min()),
            },
        )

    # -- summary -------------------------------------------------------------------------
    def _final_clearance(self) -> dict[str, float]:
        """Segment-model clearance of each obstacle in the final state, m."""
        if not self.world.true_obstacles:
            return {}
        points = self.world.robot.joint_points(self.plant.q)
        return {o.name: float(o.clearance(points)) for o in self.world.true_obstacles}

    def _human_summary(self) -> dict | None:
        if not self.human_names:
            return None
        dt = self.plant.dt
        ticks = self.human_violation_ticks
        if self._episode is not None:
            self._close_episode()
        perceived = self.perceived_violation_ticks
        return {
            "violation_time_s": ticks * dt,
            "delta_zero_fraction": self.human_violation_delta_zero_ticks / ticks if ticks else None,
            "max_ee_speed": self.human_max_ee_speed if ticks else None,
            "mean_ee_speed": self.human_ee_speed_sum / ticks if ticks else None,
            "max_joint_speed": self.human_max_joint_speed if ticks else None,
            "perceived_violation_ticks": perceived,
            "delta_zero_fraction_perceived": self.perceived_violation_delta_zero / perceived if perceived else None,
            "max_marker_speed": self._max_marker_speed(),
            "episodes": self.episodes,
        }

    def _max_marker_speed(self) -> float:
        """The fastest any tracked marker moved over the run (100 Hz differences), m/s."""
        fastest = 0.0
        for person in self.world.environment.people:
            times = np.arange(0.0, self.plant.t, 0.01)
            if times.size < 2:
                continue
            positions = person.trace.sample(times)
            speeds = np.linalg.norm(np.diff(positions, axis=0), axis=2) / 0.01
            finite = speeds[np.isfinite(speeds)]
            if finite.size:
                fastest = max(fastest, float(finite.max()))
        return fastest

    def _ik_summary(self) -> dict | None:
        environment = self.world.environment
        if environment is None or environment.target is None:
            return None
        errors = np.array(environment.ik_errors)
        return {
            "max_position_error": float(errors[:, 0].max()) if errors.size else None,
            "max_rotation_error": float(errors[:, 1].max()) if errors.size else None,
            "unreachable_events": environment.ik_unreachable,
        }

    def summary(self, status: str, wall_time: float, error: str | None = None) -> dict:
        world, plant = self.world, self.plant
        sim_time = plant.t
        max_violation = {kind: plant.monitor.max_violation[kind] for kind in KINDS}
        for kind in OBSTACLE_KINDS:
            max_violation[kind] = max(
                (self.obstacle_violation[o.name] for o in world.true_obstacles if o.kind == kind), default=0.0
            )
        max_violation.update(self.obstacle_violation)
        end = max(sim_time - plant.dt, 0.0)
        q_r = world.reference(end)
        q_v = world.governor.q_v if world.governor is not None else q_r
        deltas = np.array(self.deltas)
        compute = np.array(self.compute_ms)
        summary = {
            "scenario": self.scenario.name,
            "status": status,
            "sim_time_s": sim_time,
            "wall_time_s": wall_time,
            "realtime_factor": sim_time / wall_time if wall_time > 0 else None,
            "max_violation": max_violation,
            "min_clearance": {name: _finite(v) for name, v in self.min_clearance.items()},
            "min_mesh_clearance": {name: _finite(v) for name, v in self.min_mesh_clearance.items()},
            "min_perceived_clearance": {name: _finite(v) for name, v in self.min_perceived_clearance.items()},
            "min_dsm": float(deltas.min()) if deltas.size else None,
            "dsm_zero_fraction": float(np.mean(deltas <= 0.0)) if deltas.size else None,
            "delta_zero_time_s": self.delta_zero_ticks * plant.dt,
            "max_speed_when_delta_zero": self.max_speed_when_delta_zero,
            "final_error": {
                "qr_qv": float(np.linalg.norm(q_r - q_v)),
                "qr_q": float(np.linalg.norm(q_r - plant.q)),
                "qv_q": float(np.linalg.norm(q_v - plant.q)),
            },
            "max_error": dict(self.max_error),
            "max_ee_speed": self.max_ee_speed,
            "final_clearance": self._final_clearance(),
            "erg_compute_ms": tick_stats(compute),
            "reflexes": [reflex.as_dict() for reflex in plant.monitor.reflexes],
        }
        human = self._human_summary()
        if human is not None:
            summary["human"] = human
        ik = self._ik_summary()
        if ik is not None:
            summary["ik"] = ik
        if self.windows:
            summary["windows"] = [window.as_dict() for window in self.windows]
        if error is not None:
            summary["error"] = error
        summary["expectations"] = evaluate(self.scenario.expect, summary)
        return summary


class StopRequest:
    """While active (main thread only), the first Ctrl-C asks the loop to stop at the end of
    the current control tick, so the log is never cut mid-message; a second one interrupts
    at once."""

    def __init__(self) -> None:
        self.requested = False
        self._previous = None

    def __call__(self) -> bool:
        return self.requested

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


def tick_stats(values: np.ndarray) -> dict[str, float] | None:
    """Mean, std, p50, p99 and max of per-tick times (ms); None for none."""
    values = np.asarray(values)
    if values.size == 0:
        return None
    return {
        "mean": float(values.mean()),
        "std": float(values.std()),
        "p50": float(np.percentile(values, 50)),
        "p99": float(np.percentile(values, 99)),
        "max": float(values.max()),
    }


def _write_json(path: Path, data: dict) -> None:
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(jsonable(data), indent=2) + "\n")
    os.replace(partial, path)


class NullLog:
    """Stands in for :class:`RunLog` when only the numbers are wanted (campaigns, benchmarks)."""

    def _ignore(self, *args: object, **kwargs: object) -> None:
        return None

    joint_state = erg_state = clearance = event = scene = transforms = close = _ignore


def _bare_summary(scenario: Scenario, status: str, sim_time: float, error: str | None) -> dict:
    """The summary of a run whose metrics could not be computed: status, time and the error."""
    summary = {"scenario": scenario.name, "status": status, "sim_time_s": sim_time}
    if error is not None:
        summary["error"] = error
    summary.update(expectations=[], reflexes=[])
    return summary


def _simulate(
    scenario: Scenario,
    world: World,
    plant: PyBulletPlant,
    log: RunLog | NullLog,
    mesh: MeshClearance | None,
    progress: Callable[[float], None] | None,
    stop: Callable[[], bool],
    observers: tuple = (),
) -> tuple[dict, str]:
    """Run the closed loop with a recorder; return (summary, status). Never raises for a
    failure building the loop, inside it or in its metrics: it becomes status ``failed`` with
    the error in the summary (a KeyboardInterrupt in the loop, status ``interrupted``)."""
    recorder: RunRecorder | None = None
    error = None
    start = time.perf_counter()
    try:
        # Clearances are logged at the ERG rate, also when the ERG is off (the loop then has no ERG tick).
        erg_every = checks.ticks_per(scenario.rates.control, scenario.rates.erg)
        recorder = RunRecorder(scenario, world, plant, log, mesh, erg_every, progress)
        loop = ClosedLoop(
            plant, world.controller, world.reference, world.governor, scenario.robot.halt_on_reflex, world.environment
        )
        status = loop.run(scenario.duration, (recorder, *observers), stop=stop)
        if status == "interrupted":
            log.event(plant.t, "interrupted", "run interrupted by the user", "error")
        if status == "halted_by_reflex":
            log.event(plant.t, "halted", f"halted by reflex: {loop.halted_by}", "error")
    except KeyboardInterrupt:
        status = "interrupted"
        log.event(plant.t, "interrupted", "run interrupted by the user", "error")
    except Exception as exc:  # a failed run still leaves a finalised log and a summary
        status, error = "failed", f"{type(exc).__name__}: {exc}"
        log.event(plant.t, "failed", error, "error")
    wall_time = time.perf_counter() - start
    try:
        if recorder is None:
            return _bare_summary(scenario, status, plant.t, error), status
        summary = recorder.summary(status, wall_time, error)
    except Exception as exc:  # never leave the log unfinished because a metric failed
        status = "failed"
        error = f"{error}; " if error else ""
        error += f"summary: {type(exc).__name__}: {exc}"
        summary = _bare_summary(scenario, status, plant.t, error)
    return summary, status


def simulate(scenario: Scenario, observers: tuple = (), mesh: bool = False) -> dict:
    """Simulate ``scenario`` and return its summary, writing nothing (no log, no files).

    ``observers`` see every tick as the recorder does; ``mesh`` adds PyBullet's mesh clearances.
    """
    world = build_world(scenario)
    with plant_for(scenario, world, mesh) as (plant, meshes), StopRequest() as stop:
        summary, _ = _simulate(scenario, world, plant, NullLog(), meshes, None, stop, observers)
    return summary


def run_scenario(
    scenario: Scenario,
    output_root: Path,
    progress: Callable[[float], None] | None = None,
    force: bool = False,
    world: World | None = None,
) -> RunResult:
    """Simulate ``scenario`` and write its log and summary under ``output_root/<name>/``.

    ``world`` is the scenario's :func:`~ergsim.build.build_world` if already built (it is
    used once: it holds the governor's state); by default it is built here.

    Raises :class:`OutputError` if the folder holds foreign files, and the world's errors
    (bad input), before anything is written. Once the log is open, whatever happens ends
    the run: Ctrl-C with status ``interrupted`` (the first one at the end of the current
    control tick), an exception with ``failed``; either way the log and summary are
    finalised and the result returned.
    """
    directory = Path(output_root) / scenario.name
    check_output(directory, force)
    log_path = directory / f"{scenario.name}.mcap"
    summary_path = directory / "summary.json"
    if world is None:
        world = build_world(scenario)
    with plant_for(scenario, world, mesh=True) as (plant, mesh), StopRequest() as stop:
        prepare_output(directory, scenario.name, force)
        log = RunLog(
            log_path,
            scenario.name,
            scenario.resolved_yaml(),
            scenario.source,
            versions(),
            constraint_names=[c.name for c in world.governor.dsm_constraints] if world.governor is not None else (),
            obstacle_names=[o.name for o in world.true_obstacles],
            perceived_names=list(world.perceived),
        )
        try:
            with log:  # anything raised in here closes the log as failed (interrupted) first
                summary, status = _simulate(scenario, world, plant, log, mesh, progress, stop)
                summary["log"] = log_path.name
                log.close(status, jsonable(summary))
                _write_json(summary_path, summary)
        except (Exception, KeyboardInterrupt) as exc:
            status = "interrupted" if isinstance(exc, KeyboardInterrupt) else "failed"
            summary = _bare_summary(scenario, status, plant.t, f"{type(exc).__name__}: {exc}")
            summary["log"] = log_path.name
            _write_json(summary_path, summary)
    return RunResult(scenario.name, directory, log_path, summary_path, summary, stop.requested)
