"""Slips a new user makes, caught or taken care of: joint angles in degrees, a shorter run of a
shipped scenario with --set duration=, a trace started part-way in, a mistyped closed choice."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from ergsim.cli import main
from ergsim.plot.sweep import left_out
from ergsim.scenario import ScenarioError, load_scenario
from tests.paths import ROOT
from tests.scenario.helpers import BODY_LINE, problems_of, scenario_file

EXP3 = ROOT / "scenarios" / "exp3_wall_with_dsm.yaml"
EXP6 = ROOT / "scenarios" / "exp6_human_follow_reference.yaml"


def test_a_reference_in_degrees_is_an_error_that_says_so(tmp_path: Path) -> None:
    path = scenario_file(tmp_path, "reference:\n  joint_steps: [{t: 0.2, q: [0, -45, 0, -135, 0, 90, 45]}]\n")
    [problem] = problems_of(path)
    assert problem.line == BODY_LINE + 1
    assert problem.key == "reference.joint_steps[0].q"
    assert "joint 2 is -45" in problem.message and "degrees" in problem.message
    assert "[0, -0.7854, 0, -2.356, 0, 1.571, 0.7854]" in problem.message


def test_q0_in_degrees_and_an_angle_just_inside_two_pi(tmp_path: Path) -> None:
    [problem] = problems_of(scenario_file(tmp_path, "robot: {q0: [0, 0, 0, -90, 0, 90, 45]}\n"))
    assert problem.key == "robot.q0" and "joint 4 is -90" in problem.message
    # 6.28 rad is past every Panda joint's range (a warning, the ERG stops short), not a slip.
    path = scenario_file(tmp_path, "reference:\n  joint_steps: [{t: 0.2, q: [6.28, 0, 0, -2, 0, 2, 0.8]}]\n", "b.yaml")
    scenario = load_scenario(path)
    assert any("outside the joint range at joint 1" in w.message for w in scenario.warnings)


def test_a_shorter_duration_from_set_drops_the_later_steps_with_a_warning() -> None:
    full = load_scenario(EXP3)
    assert [step.t for step in full.reference.joint_steps] == [0.5, 3.5]
    short = load_scenario(EXP3, ["duration=3"])
    assert short.duration == 3.0
    assert [step.t for step in short.reference.joint_steps] == [0.5]
    np.testing.assert_array_equal(short.reference.joint_steps[0].q, full.reference.joint_steps[0].q)
    [warning] = [w for w in short.warnings if "dropped" in w.message]
    assert warning.key == "reference.joint_steps[1]" and warning.line == 13
    assert "dropped 1 step at or after the end of the run (duration 3 s, set by --set): t = 3.5 s" in warning.message


def test_a_duration_in_the_file_before_its_steps_is_still_an_error(tmp_path: Path) -> None:
    steps = "[{t: 0.2, q: [0, -0.3, 0, -2, 0, 2, 0.8]}, {t: 6, q: [0, 0, 0, -2, 0, 2, 0.8]}]"
    body = f"reference:\n  joint_steps: {steps}\n"
    [problem] = problems_of(scenario_file(tmp_path, body))
    assert problem.key == "reference.joint_steps[1].t" and "before the end of the run" in problem.message
    # ... and so is --set duration= before every step: no run would have a reference.
    problems = problems_of(EXP3, ["duration=0.4"])
    assert [p.key for p in problems] == ["reference.joint_steps[0].t", "reference.joint_steps[1].t"]


def test_a_trace_started_part_way_in() -> None:
    whole = load_scenario(EXP6, ["duration=5"])
    later = load_scenario(EXP6, ["duration=5", "humans[0].trace.start=2.5"])
    a, b = whole.humans[0].trace.load(), later.humans[0].trace.load()
    assert b.end_time == pytest.approx(a.end_time - 2.5)
    for t in (0.0, 1.0, 2.4):
        np.testing.assert_allclose(b.position(t), a.position(t + 2.5), equal_nan=True)
    with pytest.raises(ScenarioError) as info:
        load_scenario(EXP6, [f"humans[0].trace.start={math.floor(a.end_time)}"])
    assert "started" in str(info.value) and "before the end of the run" in str(info.value)


def test_closed_choices_on_the_command_line_suggest_the_near_one() -> None:
    runner = CliRunner()
    result = runner.invoke(main, ["campaign", "--kind", "limit"])
    assert result.exit_code == 2 and "did you mean 'limits'?" in result.output
    result = runner.invoke(main, ["plot", str(EXP3), "--figure", "clearence"])
    assert result.exit_code == 2 and "unknown figure 'clearence'; did you mean 'clearances'?" in result.output


def test_a_sweep_figure_says_what_it_left_out() -> None:
    rows = [
        {"status": "completed", "time_to_reach_s": 1.2},
        {"status": "completed", "time_to_reach_s": None},
        {"status": "failed"},
        {"status": "completed", "time_to_reach_s": float("nan")},
    ]
    assert left_out(rows, "time_to_reach_s") == "left out: 3 of 4 cases (1 did not finish, 2 without a value)"
    assert left_out(rows[:1], "time_to_reach_s") == ""
