"""ERG compute time per scenario, like the paper's Fig. 14.

Each scenario's closed loop runs without a log; every ERG tick's wall time is split into
the navigation field, the prediction, the margins, the safeguard's extra predictions and the
total. Numbers to compare between runs on one machine, never asserted.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ergsim.build import build_world, plant_for
from ergsim.log.schemas import COMPUTE_BREAKDOWN
from ergsim.run import tick_stats
from ergsim.scenario import Scenario
from ergsim.sim.loop import ClosedLoop

PARTS = COMPUTE_BREAKDOWN  # nf, prediction, margins, safeguard, total (ms per ERG tick)


@dataclass
class BenchResult:
    """Per part, ERG tick times in ms; plus the run's wall time and real-time factor."""

    scenario: str
    ticks_ms: dict[str, np.ndarray] = field(default_factory=dict)
    predictions: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    sim_time: float = 0.0
    wall_time: float = 0.0

    def stats(self, part: str) -> dict[str, float] | None:
        """Mean, std, p50, p99 and max of ``part`` (ms); None if no ERG tick ran."""
        return tick_stats(self.ticks_ms[part])


class _Timings:
    def __init__(self) -> None:
        self.ms: dict[str, list[float]] = {part: [] for part in PARTS}
        self.predictions: list[int] = []

    def on_control(self, tick) -> None:
        pass

    def on_erg(self, t, step) -> None:
        for part in PARTS:
            self.ms[part].append(step.compute_ms[part])
        self.predictions.append(step.predictions)


def bench_scenario(scenario: Scenario, duration: float | None = None) -> BenchResult:
    """Run ``scenario`` (for ``duration`` s, default its own) and time every ERG tick."""
    world = build_world(scenario)
    if world.governor is None:
        raise ValueError(f"{scenario.name}: the ERG is disabled, nothing to time")
    timings = _Timings()
    sim_time = scenario.duration if duration is None else min(duration, scenario.duration)
    with plant_for(scenario, world) as (plant, _):
        loop = ClosedLoop(plant, world.controller, world.reference, world.governor, environment=world.environment)
        start = time.perf_counter()
        loop.run(sim_time, (timings,))
        wall = time.perf_counter() - start
    ticks = {part: np.array(v) for part, v in timings.ms.items()}
    return BenchResult(scenario.name, ticks, np.array(timings.predictions), sim_time, wall)
