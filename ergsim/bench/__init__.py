"""Compute time of the safety layer per scenario, like the paper's Fig. 14.

Each scenario runs through the same loop as ``ergsim run`` (:func:`ergsim.simulation.run_episode`:
the same governor, controller, reflex handling and metrics) without writing a log; every tick
of its safety layer (``safety.method``: the ERG, or an alternative of :mod:`ergsim.safety`,
the torque-level CBF included) is timed. The ERG's tick is split into the navigation field,
the prediction, the margins, the safeguard's extra predictions and the total (with the
compiled kernel the margins are fused into the prediction's rollout: its ``margins`` part is
0); the other layers report their total (the field alone its ``nf`` too), the parts they do
not have are NaN. The layers tick at different rates (the ERG and the layers that shape q_v at
``rates.erg``, the torque filter at ``rates.control``): :attr:`BenchResult.rate_hz`. :func:`floor_ms` measures the
machine's floor in the same run: a 100-step rollout of bare Pinocchio calls (gravity + aba per
step) from C++. Numbers to compare between runs on one machine, never asserted.

The compiled kernel runs the safeguard's acceptance rollout of q_r on a second thread during the
main prediction when ρ_rep = 0 (``speculative_safeguard``, :class:`~ergsim.erg.native.NativeGovernor`);
:func:`bench_scenario` can time it with that off (one thread), and counts how often it served.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import ergsim.sim.plant as plant_module
from ergsim.build import build_world, plant_for
from ergsim.erg.native import NativeGovernor, native_module
from ergsim.log.schemas import COMPUTE_BREAKDOWN
from ergsim.logged_run import run_scenario
from ergsim.scenario import Scenario
from ergsim.simulation import run_episode
from ergsim.summary import TickStats

PARTS = COMPUTE_BREAKDOWN  # nf, prediction, margins, safeguard, total (ms per ERG tick)


@dataclass
class BenchResult:
    """Per part, the safety layer's tick times in ms; plus the run's wall time and real-time
    factor. ``method``: the layer (``safety.method``); ``kernel``: the ERG kernel that ran
    (``python``, ``native``) or ``none``; ``rate_hz``: the layer's ticks per second."""

    scenario: str
    kernel: str = "python"
    ticks_ms: dict[str, np.ndarray] = field(default_factory=dict)
    predictions: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    sim_time: float = 0.0
    wall_time: float = 0.0
    method: str = "erg"
    rate_hz: float = 0.0
    #: Per ERG tick: the safeguard accepted the full step and it landed on q_r with ρ_rep = 0, so
    #: its acceptance rollout's input (q_r) did not depend on the prediction's Δ.
    onto_target: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    #: The compiled kernel's: whether its acceptance rollout of q_r ran on a second thread
    #: (``speculative_safeguard``), None for the other kernels and layers.
    speculative: bool | None = None
    #: Its speculative rollouts over the run (``NativeGovernor.speculation``: used, discarded,
    #: unstarted), empty for the other kernels and layers.
    speculation: dict[str, int] = field(default_factory=dict)
    #: Per ERG tick: its safeguard used the speculative acceptance rollout (compiled kernel only).
    speculated: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    def stats(self, part: str) -> TickStats | None:
        """Mean, std, p50, p99 and max of ``part`` (ms); None if no tick ran or the layer has no
        such part."""
        values = self.ticks_ms[part]
        return TickStats.of(values) if not np.all(np.isnan(values)) else None

    @property
    def label(self) -> str:
        """The ERG kernel for the ERG (``native, one thread`` with the speculation off), else the
        method's name."""
        if self.method != "erg":
            return self.method
        return f"{self.kernel}, one thread" if self.speculative is False else self.kernel


class _Timings:
    def __init__(self, reference=None, kernel=None) -> None:
        self.ms: dict[str, list[float]] = {part: [] for part in PARTS}
        self.predictions: list[int] = []
        self.reference = reference
        self.onto_target: list[bool] = []
        self.kernel = kernel  # the compiled kernel, whose speculation counter is read per tick
        self.used = 0
        self.speculated: list[bool] = []

    def on_control(self, tick) -> None:
        pass

    def on_erg(self, t, step) -> None:
        compute = step.compute_ms
        for part in PARTS:
            self.ms[part].append(compute.get(part, math.nan))
        self.predictions.append(step.predictions)
        if self.kernel is not None:
            used, self.used = self.used, self.kernel.speculative_used
            self.speculated.append(self.used > used)
        rho_rep = getattr(step, "rho_rep", None)
        self.onto_target.append(
            self.reference is not None
            and rho_rep is not None
            and step.step_fraction == 1.0
            and step.predictions >= 2
            and not np.any(rho_rep)
            and np.array_equal(step.q_v, self.reference(t))
        )


def bench_scenario(
    scenario: Scenario, duration: float | None = None, speculative_safeguard: bool = True
) -> BenchResult:
    """Run ``scenario`` (for ``duration`` s, default its own) and time every tick of its safety
    layer (``safety.method``); a ValueError for ``none`` (no layer, nothing to time). With the
    compiled ERG kernel, ``speculative_safeguard`` False times it on one thread (no speculative
    acceptance rollout: the same ticks, computed one after the other)."""
    method = scenario.safety_method
    if method == "none":
        raise ValueError(f"{scenario.name}: no safety layer (safety.method none or the ERG disabled), nothing to time")
    episode = build_world(scenario).start()
    if isinstance(episode.governor, NativeGovernor) and not speculative_safeguard:
        episode.governor = NativeGovernor(episode.governor.reference, speculative_safeguard=False)
    compiled = episode.governor.kernel if isinstance(episode.governor, NativeGovernor) else None
    timings = _Timings(episode.reference, compiled)
    with plant_for(episode) as (plant, _):
        start = time.perf_counter()
        run_episode(episode, plant, observers=(timings,), duration=duration)
        wall = time.perf_counter() - start
        sim_time = plant.t
    ticks = {part: np.array(v, dtype=float) for part, v in timings.ms.items()}
    layer = episode.governor if episode.governor is not None else episode.torque_filter
    rate = scenario.rates.control if episode.torque_filter is not None else scenario.rates.erg
    result = BenchResult(
        scenario.name, layer.kernel_name, ticks, np.array(timings.predictions), sim_time, wall, method, rate
    )
    result.onto_target = np.array(timings.onto_target, dtype=bool)
    if isinstance(layer, NativeGovernor):
        result.speculative = speculative_safeguard
        result.speculation = layer.speculation
        result.speculated = np.array(timings.speculated, dtype=bool)
    return result


def floor_ms(scenario: Scenario, repeats: int = 300, steps: int = 100) -> np.ndarray | None:
    """Wall times (ms) of ``repeats`` rollouts of ``steps`` bare Pinocchio steps (gravity + aba,
    symplectic Euler at the scenario's prediction step) in C++ for the scenario's robot, from its
    q0 with q_v = q0 + 0.1 rad; None where the compiled kernel is not built."""

    if native_module() is None or scenario.safety_method != "erg":
        return None
    episode = build_world(scenario).start()
    governor = episode.governor
    kernel = (governor if isinstance(governor, NativeGovernor) else NativeGovernor(governor)).kernel
    q0 = np.array(scenario.robot.q0, dtype=float)
    dq0 = np.zeros_like(q0)
    dt = scenario.erg.prediction.dt
    return np.array([kernel.bare_rollout_ms(q0, dq0, q0 + 0.1, steps, dt) for _ in range(repeats)])


# -- whole runs --------------------------------------------------------------------------------

#: The parts of a whole run (``ergsim bench --whole``), in the order printed: what the loop spends
#: its wall time on, from the process start to its exit.
WHOLE_RUN_PARTS = (
    "start-up",  # the process's start (interpreter, imports) to the first tick
    "erg",  # the safety layer's ticks (the ERG's update)
    "physics",  # PyBullet's calls: set the torques, step, read the joint and end-effector state
    "plant wrapper",  # the plant's step beyond those calls (torque interface, reflex checks, copies)
    "controller",  # PD + g
    "environment",  # people, perception, IK
    "recorder",  # the summary's metrics (safety, people, model error), their measurements included
    "log",  # the log's channels (joint state, ERG state, clearances, /tf, /scene)
    "loop",  # the loop itself: references, tick records, the observers' dispatch
    "finalise",  # after the last tick: the summary, the log closed, summary.json, the process's exit
)
#: The parts that make the floor of a run: what it cannot avoid doing.
FLOOR_PARTS = ("erg", "physics")
#: PyBullet's calls the plant makes each step (the physics part and the floor).
PHYSICS_CALLS = ("setJointMotorControlArray", "stepSimulation", "getJointStates", "getLinkState")
#: The observers of each recorded part, by class name.
RECORDER_OBSERVERS = ("SafetyMetrics", "HumanMetrics", "ModelErrorMetrics")
LOG_OBSERVERS = ("LogWriter", "SceneSampler")


class _PartClock:
    """Seconds spent per part, summed over a run."""

    def __init__(self) -> None:
        self.spent: dict[str, float] = dict.fromkeys(WHOLE_RUN_PARTS, 0.0)

    def timed(self, part: str, function):
        """``function`` whose every call adds its wall time to ``part``."""
        clock = time.perf_counter
        spent = self.spent

        def call(*args, **kwargs):
            start = clock()
            try:
                return function(*args, **kwargs)
            finally:
                spent[part] += clock() - start

        return call


class _Timed:
    """``target`` with the methods ``methods`` timed into ``part``; everything else its own."""

    def __init__(self, target, clock: _PartClock, part: str, methods: tuple[str, ...]) -> None:
        self._target = target
        for name in methods:
            setattr(self, name, clock.timed(part, getattr(target, name)))

    def __getattr__(self, name: str):
        return getattr(self._target, name)


class _TimedPyBullet:
    """The ``pybullet`` module as the plant sees it, its per-step calls timed into ``physics``."""

    def __init__(self, module, clock: _PartClock) -> None:
        self._module = module
        for name in PHYSICS_CALLS:
            setattr(self, name, clock.timed("physics", getattr(module, name)))

    def __getattr__(self, name: str):
        return getattr(self._module, name)


class WholeRunTimer:
    """Times the parts of one run (``run_episode``'s ``instrument``): the loop's safety layer,
    plant, controller, environment and observers are wrapped, and PyBullet's calls in the plant.

    Attributes:
        clock: seconds per part (the loop's own part is what the loop's wall time leaves).
        loop_start, loop_end: ``time.time()`` at the first tick and after the last, s.
    """

    def __init__(self) -> None:
        self.clock = _PartClock()
        self.loop_start = self.loop_end = None
        self._patched = None

    def __call__(self, loop, observers: tuple) -> tuple:

        clock = self.clock
        if loop.governor is not None:
            loop.governor = _Timed(loop.governor, clock, "erg", ("update",))
        if getattr(loop, "torque_filter", None) is not None:  # a torque-level safety layer
            loop.torque_filter = _Timed(loop.torque_filter, clock, "erg", ("filter",))
        loop.controller = _Timed(loop.controller, clock, "controller", ("torque",))
        if loop.environment is not None:
            loop.environment = _Timed(loop.environment, clock, "environment", ("update",))
        loop.plant = _Timed(loop.plant, clock, "plant wrapper", ("step",))
        self._patched = (plant_module, plant_module.pybullet)
        plant_module.pybullet = _TimedPyBullet(plant_module.pybullet, clock)
        wrapped = []
        for observer in observers:
            name = type(observer).__name__
            part = "recorder" if name in RECORDER_OBSERVERS else "log" if name in LOG_OBSERVERS else "loop"
            wrapped.append(observer if part == "loop" else _Timed(observer, clock, part, ("on_control", "on_erg")))
        run = loop.run

        def timed_run(*args, **kwargs):
            self.loop_start = time.time()
            try:
                return run(*args, **kwargs)
            finally:
                self.loop_end = time.time()
                self.restore()

        loop.run = timed_run
        return tuple(wrapped)

    def restore(self) -> None:
        """Give the plant its own ``pybullet`` back."""
        if self._patched is not None:
            module, original = self._patched
            module.pybullet = original
            self._patched = None

    def parts(self) -> dict[str, float]:
        """Seconds per loop part: the plant wrapper without the physics inside it, the loop's own
        part the rest of the loop's wall time."""
        spent = dict(self.clock.spent)
        spent["plant wrapper"] -= spent["physics"]
        inside = sum(spent[part] for part in WHOLE_RUN_PARTS if part not in ("start-up", "loop", "finalise"))
        spent["loop"] = (self.loop_end - self.loop_start) - inside
        return spent


#: The stages of a run's start-up (``ergsim bench --whole``), from the process's start to its
#: first tick: the interpreter and the command line's imports; the scenario read and validated;
#: the rest (the world built, the plant, the mesh world and the log opened, the loop's imports).
STARTUP_STAGES = ("interpreter and imports", "scenario loaded", "world, plant and log set up")


def whole_run_child(scenario: Scenario, marks: dict[str, float], output: str, report) -> None:
    """One whole run as ``ergsim run`` does it (log and summary written into ``output``), its parts
    timed; ``report(dict)`` gets the seconds per part (start-up from ``marks["spawned"]``, the
    parent's ``time.time()`` when it started this process; ``marks["command"]`` and
    ``marks["loaded"]`` when the command began and when the scenario was loaded), the simulated
    time and the ERG ticks."""

    timer = WholeRunTimer()
    ticks = _Ticks()

    def instrument(loop, observers):
        return (*timer(loop, observers), ticks)

    result = run_scenario(scenario, Path(output), force=True, instrument=instrument)
    finished = time.time()
    parts = timer.parts()
    parts["start-up"] = timer.loop_start - marks["spawned"]
    stages = (marks["command"], marks["loaded"], timer.loop_start)
    startup = dict(zip(STARTUP_STAGES, np.diff((marks["spawned"], *stages)).tolist(), strict=True))
    report(
        {
            "startup": startup,
            "scenario": scenario.name,
            "status": result.status,
            "sim_time": result.summary["sim_time_s"],
            "erg_ticks": ticks.erg,
            "control_ticks": ticks.control,
            "kernel": result.summary.get("kernel"),
            "parts": parts,
            "loop_wall": timer.loop_end - timer.loop_start,
            "finished_at": finished,
        }
    )


class _Ticks:
    """Counts the control and ERG ticks of a run."""

    def __init__(self) -> None:
        self.control = self.erg = 0

    def on_control(self, tick) -> None:
        self.control += 1

    def on_erg(self, t, step) -> None:
        self.erg += 1


@dataclass
class WholeRun:
    """The medians over repeated whole runs of one scenario (seconds per part, ``parts``; the
    start-up's stages, ``startup``), and what they add up to: ``wall`` (the process's start to
    its exit), ``floor`` (its ERG ticks and PyBullet calls), the loop's wall time and ``ratio``,
    each run's wall time over its own floor."""

    scenario: str
    kernel: str | None
    sim_time: float
    control_ticks: int
    erg_ticks: int
    parts: dict[str, float]
    wall: float
    loop_wall: float
    floor: float
    repeats: int
    startup: dict[str, float]
    ratio: float  # the median over the runs of each one's wall time over its floor

    @property
    def loop_ratio(self) -> float:
        return self.loop_wall / self.floor


def bench_whole_run(path, overrides: tuple[str, ...] = (), repeats: int = 3) -> WholeRun:
    """Run the scenario file ``path`` ``repeats`` times as ``ergsim run`` does, each in a fresh
    process (``ergsim bench --whole-run-child``), its log written to a temporary folder; return the
    medians of the parts, of the wall time (start to exit) and of the floor, each measured in its run."""

    runs = []
    with tempfile.TemporaryDirectory(prefix="ergsim-whole-") as folder:
        for index in range(repeats):
            report = Path(folder) / f"report-{index}.json"
            command = [sys.executable, "-m", "ergsim.cli", "bench", "--whole-run-child", str(report), str(path)]
            for override in overrides:
                command += ["--set", override]
            spawned = time.time()
            done = subprocess.run(
                [*command, "--spawned-at", repr(spawned), "--output", str(Path(folder) / "runs")],
                capture_output=True,
                text=True,
            )
            exited = time.time()
            if done.returncode != 0 or not report.exists():
                raise RuntimeError(f"{path}: the timed run failed:\n{done.stderr[-2000:]}")
            run = json.loads(report.read_text())
            run["wall"] = exited - spawned
            run["parts"]["finalise"] = exited - spawned - run["parts"]["start-up"] - run["loop_wall"]
            runs.append(run)
    parts = {part: float(np.median([run["parts"][part] for run in runs])) for part in WHOLE_RUN_PARTS}
    startup = {stage: float(np.median([run["startup"][stage] for run in runs])) for stage in STARTUP_STAGES}
    floor = float(np.median([sum(run["parts"][part] for part in FLOOR_PARTS) for run in runs]))
    first = runs[0]
    return WholeRun(
        first["scenario"],
        first["kernel"],
        first["sim_time"],
        first["control_ticks"],
        first["erg_ticks"],
        parts,
        float(np.median([run["wall"] for run in runs])),
        float(np.median([run["loop_wall"] for run in runs])),
        floor,
        repeats,
        startup,
        float(np.median([run["wall"] / sum(run["parts"][part] for part in FLOOR_PARTS) for run in runs])),
    )
