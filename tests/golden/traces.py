"""Golden traces: what the ERG computed at every tick of two paper experiments.

The traces were recorded before the shell around the ERG core was redesigned; every later
version must reproduce them (to 1e-12), so a refactoring that changes a result shows up.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ergsim.log import jsonable
from ergsim.scenario import load_scenario
from ergsim.simulation import simulate
from tests.paths import SCENARIOS as SCENARIO_DIR

GOLDEN = Path(__file__).resolve().parent
SCENARIOS = ("exp1_obstacle_free", "exp6_human_follow_reference")
#: Golden runs whose scenario and traces are frozen under tests/golden/inputs/ (the scenario of
#: the same name under scenarios/ has changed since; the golden pins the loop, not the trace).
FROZEN_INPUTS = GOLDEN / "inputs"


class _Recorder:
    def __init__(self) -> None:
        self.rows: dict[str, list] = {"t": [], "q": [], "dq": [], "q_v": [], "delta": [], "step_fraction": []}
        self.terms: dict[str, list[float]] = {}
        self._pending: tuple | None = None

    def on_erg(self, t, step) -> None:
        self._pending = (t, step)

    def on_control(self, tick) -> None:
        if self._pending is None:
            return
        t, step = self._pending
        self._pending = None
        self.rows["t"].append(t)
        self.rows["q"].append(np.array(tick.q))
        self.rows["dq"].append(np.array(tick.dq))
        self.rows["q_v"].append(np.array(step.q_v))
        self.rows["delta"].append(step.delta)
        self.rows["step_fraction"].append(step.step_fraction)
        for name, value in step.terms.items():
            self.terms.setdefault(name, []).append(value)


#: Summary fields that measure the machine or name the ERG kernel that ran, not the simulation.
TIMING_FIELDS = ("wall_time_s", "realtime_factor", "erg_compute_ms", "kernel")


def untimed(summary: dict) -> dict:
    """``summary`` as JSON data without its timing fields."""
    return {key: value for key, value in jsonable(summary).items() if key not in TIMING_FIELDS}


def scenario_path(name: str) -> Path:
    """The scenario file golden run ``name`` replays."""
    frozen = FROZEN_INPUTS / f"{name}.yaml"
    return frozen if frozen.exists() else SCENARIO_DIR / f"{name}.yaml"


#: The terminal sets the golden runs were recorded with ([energy, clearance], the default until
#: the joint-range and speed sets joined it): the goldens pin the loop around the ERG, and those
#: sets have tests of their own (tests/erg/constraints/test_terminal_limits.py, the campaigns).
GOLDEN_TERMINAL = "erg.terminal=[energy,clearance]"


def record_trace(name: str, kernel: str = "python") -> tuple[dict[str, np.ndarray], dict]:
    """Run scenario ``name`` (its frozen copy in tests/golden/inputs/ if there is one, else the
    one of scenarios/) with the ERG ``kernel`` (the golden runs are the Python kernel's) and the
    golden terminal sets; return its per-ERG-tick arrays and its untimed summary."""
    recorder = _Recorder()
    scenario = load_scenario(scenario_path(name), [f"erg.kernel={kernel}", GOLDEN_TERMINAL])
    summary = simulate(scenario, observers=(recorder,))
    trace = {key: np.array(values, dtype=float) for key, values in recorder.rows.items()}
    trace["term_names"] = np.array(list(recorder.terms))
    for term, values in recorder.terms.items():
        trace[f"term.{term}"] = np.array(values, dtype=float)
    return trace, untimed(summary.to_json())
