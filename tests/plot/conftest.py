"""Real short runs shared by the plot tests (nothing mocked).

- ``wall``: 0.6 s, a wall with its DSM term, a joint step at 0.1 s, the terminal sets
  ``[energy, clearance]`` (without ergsim's speed set, which keeps q_v slow enough here that Δ
  stays above 0); Δ reaches 0 at ~0.41 s (the end-effector speed term predicts a violation, as in
  the paper's Exp. 1).
- ``nodsm``: the same with ``obstacles.walls[0].dsm=false``, for overlays (cf. Exps. 2 vs 3).
- ``off``: the same with the ERG off: the raw step triggers reflexes; no /erg/state.
- ``literal``: the ERG on with eq. (12) stepped as written at 100 Hz (``erg.update=literal``):
  too coarse a step, so reflexes fire while /erg/state is logged (docs/experiments.md, "The discrete update").
- ``truncated``: the first 60 % of ``nodsm``'s bytes, cut before its Δ first reaches 0 (with the
  wall in the DSM, the clearance terminal set holds Δ at 0 earlier).

``human_run``: Exp. 5 cut to 0.3 s with a static sphere and cylinder added (perceived obstacles).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from ergsim.log import RunLogContents, read_log
from ergsim.logged_run import run_scenario
from ergsim.scenario import load_scenario
from tests.paths import SCENARIOS
from tests.runs import QA, wall_scenario_text

SCENARIO = wall_scenario_text(
    "plot_wall",
    "A 0.6 s joint step next to a wall (plot tests)",
    0.6,
    step=QA,
    body="erg:\n  terminal: [energy, clearance]\n",
)


@dataclass
class Run:
    log: Path
    contents: RunLogContents


@dataclass
class Runs:
    wall: Run
    nodsm: Run
    off: Run
    literal: Run
    truncated: Run  # the first 60 % of nodsm's bytes


@pytest.fixture(scope="session")
def runs(tmp_path_factory) -> Runs:
    directory = tmp_path_factory.mktemp("plot_runs")
    path = directory / "plot_wall.yaml"
    path.write_text(SCENARIO)
    made = {}
    for key, overrides in (
        ("wall", []),
        ("nodsm", ["obstacles.walls[0].dsm=false", "name=plot_wall_nodsm"]),
        ("off", ["erg.enabled=false", "name=plot_wall_off"]),
        ("literal", ["erg.update=literal", "name=plot_wall_literal"]),
    ):
        result = run_scenario(load_scenario(path, overrides), directory / "out")
        assert result.status == "completed"
        made[key] = Run(result.log, read_log(result.log))
    cut = directory / "cut" / "plot_wall_cut.mcap"
    cut.parent.mkdir()
    data = made["nodsm"].log.read_bytes()
    cut.write_bytes(data[: int(0.6 * len(data))])
    made["truncated"] = Run(cut, read_log(cut))
    return Runs(**made)


HUMAN_OVERRIDES = [
    "duration=0.3",
    "name=plot_human",
    "obstacles.spheres=[{name: ball, center: [0.3, 0.5, 0.5], radius: 0.1, delta: 0.01, zeta: 0.4, kappa: 150}]",
    "obstacles.cylinders=[{name: post, p0: [0.5, -0.4, 0.0], p1: [0.5, -0.4, 0.8], radius: 0.05, delta: 0.01, "
    "zeta: 0.3, kappa: 150}]",
]


@pytest.fixture(scope="session")
def human_run(tmp_path_factory) -> Run:
    """Exp. 5 cut to 0.3 s, with a static sphere ``ball`` and cylinder ``post`` added: the person's
    head (a sphere) and arms (cylinders) are perceived obstacles (10 ms latency, noise, dropouts)."""
    directory = tmp_path_factory.mktemp("plot_human")
    scenario = load_scenario(SCENARIOS / "exp5_human_static_reference.yaml", HUMAN_OVERRIDES)
    result = run_scenario(scenario, directory)
    assert result.status == "completed"
    return Run(result.log, read_log(result.log))
