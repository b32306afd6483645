"""The configurations shipped in the package: a scenario without ``include:`` runs on ergsim's
default, ``include: paper`` is the paper's method exactly, ``include: []`` is nothing, and the
repo's configs/ is the package's folder (not a copy)."""

from __future__ import annotations

from pathlib import Path

from ergsim import files
from ergsim.scenario import load_scenario
from tests.paths import ROOT
from tests.scenario.helpers import problems_of, write

TEN_LINES = """\
name: mine
duration: 2.0
reference:
  joint_steps: [{t: 0.5, q: [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]}]
obstacles:
  spheres: [{name: ball, center: [0.62, 0.0, 0.38], radius: 0.06, delta: 0.01, zeta: 0.4, kappa: 150}]
"""


def test_the_repos_configs_are_the_packages() -> None:
    assert (ROOT / "configs").resolve() == files.CONFIGS
    assert {"default", "paper", "erg_paper", "panda", "tightening_identified"} <= set(files.config_names())


def test_a_scenario_without_include_runs_on_ergsims_default(tmp_path: Path) -> None:
    scenario = load_scenario(write(tmp_path, "mine.yaml", TEN_LINES))
    paper = load_scenario(write(tmp_path, "paper.yaml", "include: paper\n" + TEN_LINES))
    explicit = load_scenario(write(tmp_path, "default.yaml", "include: default\n" + TEN_LINES))
    assert scenario.resolved == {**explicit.resolved} and scenario.resolved["robot"]["link_radii"] == "panda"
    assert scenario.erg.terminal == ("energy", "clearance", "joint_range", "speed", "torque")
    assert paper.erg.terminal == ("energy",) and paper.resolved["robot"]["link_radii"] == "none"
    for other in (scenario, paper):  # the Panda of configs/panda.yaml under both
        assert list(other.robot.kp) == [120.0, 120.0, 120.0, 100.0, 50.0, 45.0, 15.0]


def test_include_nothing_and_a_mistyped_name(tmp_path: Path) -> None:
    problems = problems_of(write(tmp_path, "bare.yaml", "include: []\n" + TEN_LINES))
    assert any(p.key == "robot.kp" and "required key is missing" in p.message for p in problems)
    [problem] = problems_of(write(tmp_path, "typo.yaml", "include: papr\n" + TEN_LINES))
    assert problem.key == "include" and problem.line == 1
    assert "no shipped configuration of that name; did you mean 'paper' or 'erg_paper'?" in problem.message


def test_a_file_beside_the_scenario_wins_over_a_shipped_name(tmp_path: Path) -> None:
    write(tmp_path, "paper", f"include: {files.CONFIGS / 'erg_paper.yaml'}\nrobot: {{kp: [1, 1, 1, 1, 1, 1, 1]}}\n")
    scenario = load_scenario(write(tmp_path, "s.yaml", "include: paper\n" + TEN_LINES))
    assert list(scenario.robot.kp) == [1.0] * 7
