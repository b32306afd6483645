"""How many cases a minute a sweep runs here, per executor and number of workers, and what Ray
adds per case (``ergsim bench --sweep``).

The same small sweep (the paper's Exp. 3 wall next to a joint step, ``cases`` runs of
``duration`` s each, no logs) runs with each executor and worker count in turn, in this one
process, so the numbers are side by side from one moment of this (shared, noisy) machine. Ray's
overhead per case is measured on cases that simulate almost nothing (one control tick), where
all that is left is scheduling, shipping the case and its row, and building the world.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from ergsim import files
from ergsim.scenario import scenario_from_document
from ergsim.sweep.cases import Case
from ergsim.sweep.engine import SweepRun, run_sweep
from ergsim.sweep.executors import start_local_ray
from ergsim.sweep.runner import RunOptions

#: The Exp. 3 wall and one joint step (the scenario of the sweep tests).
_SCENARIO = {
    "name": "bench",
    "duration": 1.0,
    "reference": {"joint_steps": [{"t": 0.1, "q": [0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]}]},
    "obstacles": {"walls": [{"name": "wall", "normal_deg": 310, "d": 0.55, "delta": 0.01, "zeta": 0.25, "kappa": 100}]},
}


@dataclass
class SweepTiming:
    """One executor and worker count: the sweep's wall time (s, the Ray instance's start
    apart, ``startup_s``) and cases per minute."""

    executor: str
    workers: int
    cases: int
    duration_s: float
    wall_s: float
    startup_s: float = 0.0

    @property
    def cases_per_minute(self) -> float:
        return 60.0 * self.cases / self.wall_s


def bench_cases(count: int, duration: float) -> list[Case]:
    """``count`` cases of the bench scenario, ``duration`` s each, differing in ζ (m)."""
    cases = []
    for index in range(count):
        document = {**_SCENARIO, "include": str(files.CONFIGS / "erg_paper.yaml"), "duration": duration}
        if duration <= _SCENARIO["reference"]["joint_steps"][0]["t"]:
            document["reference"] = {"joint_steps": []}
        document["obstacles"] = {"walls": [{**_SCENARIO["obstacles"]["walls"][0], "zeta": 0.2 + 0.01 * index}]}
        resolved = scenario_from_document(document, "<ergsim bench --sweep>").resolved
        resolved["name"] = f"bench_{index:03d}"
        cases.append(Case(index, resolved["name"], {"zeta": 0.2 + 0.01 * index}, resolved, "<bench>"))
    return cases


def time_sweep(cases: list[Case], executor: str, workers: int) -> tuple[float, float]:
    """(wall time of running ``cases``, of starting the Ray instance first; 0 for local), s."""
    startup = 0.0
    if executor == "ray":
        # optional dependency (ergsim[ray]): only the Ray executor imports it
        import ray

        start = time.perf_counter()
        start_local_ray(workers)
        startup = time.perf_counter() - start
    try:
        with tempfile.TemporaryDirectory(prefix="ergsim-bench-sweep-") as folder:
            start = time.perf_counter()
            rows = run_sweep(cases, RunOptions(logs="none"), Path(folder), SweepRun(executor, workers))
            wall = time.perf_counter() - start
    finally:
        if executor == "ray":
            ray.shutdown()
    failed = [row for row in rows if row.get("status") != "completed"]
    if failed:
        raise RuntimeError(f"bench case failed: {failed[0].get('error')}")
    return wall, startup


def bench_sweeps(cases: int = 8, duration: float = 1.0, executors: tuple[str, ...] = ("local", "ray")) -> dict:
    """Cases per minute for each executor with 1 and 2 workers, and Ray's overhead per case (s):
    ``{"timings": [SweepTiming...], "overhead": {workers: s per case}}``."""
    timings = []
    for executor in executors:
        for workers in (1, 2):
            wall, startup = time_sweep(bench_cases(cases, duration), executor, workers)
            timings.append(SweepTiming(executor, workers, cases, duration, wall, startup))
    overhead = {}
    if "ray" in executors:
        tiny = bench_cases(cases, 0.001)
        for workers in (1, 2):
            local, _ = time_sweep(tiny, "local", workers)
            ray, _ = time_sweep(tiny, "ray", workers)
            overhead[workers] = {
                "local_s_per_case": local / cases,
                "ray_s_per_case": ray / cases,
                "ray_overhead_s_per_case": (ray - local) / cases,
            }
    return {"timings": timings, "overhead": overhead}
