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
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ergsim.build import build_world, plant_for
from ergsim.log.schemas import COMPUTE_BREAKDOWN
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

    def stats(self, part: str) -> TickStats | None:
        """Mean, std, p50, p99 and max of ``part`` (ms); None if no tick ran or the layer has no
        such part."""
        values = self.ticks_ms[part]
        return TickStats.of(values) if not np.all(np.isnan(values)) else None

    @property
    def label(self) -> str:
        """The ERG kernel for the ERG, else the method's name."""
        return self.kernel if self.method == "erg" else self.method


class _Timings:
    def __init__(self) -> None:
        self.ms: dict[str, list[float]] = {part: [] for part in PARTS}
        self.predictions: list[int] = []

    def on_control(self, tick) -> None:
        pass

    def on_erg(self, t, step) -> None:
        compute = step.compute_ms
        for part in PARTS:
            self.ms[part].append(compute.get(part, math.nan))
        self.predictions.append(step.predictions)


def bench_scenario(scenario: Scenario, duration: float | None = None) -> BenchResult:
    """Run ``scenario`` (for ``duration`` s, default its own) and time every tick of its safety
    layer (``safety.method``); a ValueError for ``none`` (no layer, nothing to time)."""
    method = scenario.safety_method
    if method == "none":
        raise ValueError(f"{scenario.name}: no safety layer (safety.method none or the ERG disabled), nothing to time")
    episode = build_world(scenario).start()
    timings = _Timings()
    with plant_for(episode) as (plant, _):
        start = time.perf_counter()
        run_episode(episode, plant, observers=(timings,), duration=duration)
        wall = time.perf_counter() - start
        sim_time = plant.t
    ticks = {part: np.array(v, dtype=float) for part, v in timings.ms.items()}
    layer = episode.governor if episode.governor is not None else episode.torque_filter
    rate = scenario.rates.control if episode.torque_filter is not None else scenario.rates.erg
    return BenchResult(
        scenario.name, layer.kernel_name, ticks, np.array(timings.predictions), sim_time, wall, method, rate
    )


def floor_ms(scenario: Scenario, repeats: int = 300, steps: int = 100) -> np.ndarray | None:
    """Wall times (ms) of ``repeats`` rollouts of ``steps`` bare Pinocchio steps (gravity + aba,
    symplectic Euler at the scenario's prediction step) in C++ for the scenario's robot, from its
    q0 with q_v = q0 + 0.1 rad; None where the compiled kernel is not built."""
    from ergsim.erg.native import NativeGovernor, native_module

    if native_module() is None or scenario.safety_method != "erg":
        return None
    episode = build_world(scenario).start()
    governor = episode.governor
    kernel = (governor if isinstance(governor, NativeGovernor) else NativeGovernor(governor)).kernel
    q0 = np.array(scenario.robot.q0, dtype=float)
    dq0 = np.zeros_like(q0)
    dt = scenario.erg.prediction.dt
    return np.array([kernel.bare_rollout_ms(q0, dq0, q0 + 0.1, steps, dt) for _ in range(repeats)])
