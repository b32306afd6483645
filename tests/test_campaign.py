"""The randomized static-obstacle campaign: its scenes, its runs, its command."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from ergsim import campaign
from ergsim.cli import main
from ergsim.robot import PandaLimits


def obstacles_of(case):
    kinds = [("wall", case.walls), ("sphere", case.spheres), ("cylinder", case.cylinders)]
    return [campaign._constraint(kind, spec) for kind, specs in kinds for spec in specs]


def test_scenes_never_contain_the_start_and_are_reproducible():
    robot, limits = campaign._robot(), PandaLimits()
    inadmissible = 0
    rates = set()
    for seed in range(150):
        case = campaign.generate(seed)
        assert case == campaign.generate(seed)  # from its seed alone
        start, target = np.array(case.start), np.array(case.target)
        assert np.all(start >= limits.q_min + 0.25) and np.all(start <= limits.q_max - 0.25)
        assert 0.6 - 1e-9 <= np.linalg.norm(target - start) <= 2.0 + 1e-9 or np.any(
            np.isclose(target, limits.q_min + 0.25) | np.isclose(target, limits.q_max - 0.25)
        )
        obstacles = obstacles_of(case)
        assert 1 <= len(obstacles) <= 3
        start_points, target_points = robot.joint_points(start), robot.joint_points(target)
        for obstacle in obstacles:
            assert obstacle.clearance(start_points) >= campaign.DELTA + 0.02
            assert obstacle.delta == campaign.DELTA and 0.03 <= obstacle.zeta <= 0.4
        admissible = all(o.clearance(target_points) >= campaign.DELTA for o in obstacles)
        assert case.target_admissible == admissible
        inadmissible += not admissible
        rates.add(case.erg_rate)
    assert rates == {100.0, 1000.0}
    assert 10 < inadmissible < 140  # some targets are behind an obstacle, most are not


def test_obstacles_lie_across_the_path():
    """Each obstacle sits on the arm somewhere along the straight joint-space path: the arm's
    clearance to it, along that path, comes within a few centimetres of zero or below."""
    robot = campaign._robot()
    for seed in range(40):
        case = campaign.generate(seed)
        start, target = np.array(case.start), np.array(case.target)
        path = [robot.joint_points(start + s * (target - start)) for s in np.linspace(0.3, 1.0, 15)]
        for obstacle in obstacles_of(case):
            assert min(float(obstacle.clearance(points)) for points in path) < 0.05


def test_the_clearance_terminal_set_closes_the_hole_on_case_0():
    """Case 0 (a cylinder across the path, ζ = 0.064 m, 100 Hz): with the paper's [energy] the
    arm goes through it; with [energy, clearance] it does not."""
    paper = campaign.run_case(0, "paper")
    default = campaign.run_case(0, "default")
    assert paper["erg_rate"] == default["erg_rate"] == 100.0
    assert paper["max_violation"] > 0.005
    assert default["max_violation"] == 0.0 and default["min_clearance"] > 0.0
    assert default["time_to_reach"] is not None
    for result in (paper, default):
        assert set(result) >= {"seed", "terminal", "zeta", "max_violation", "min_clearance", "time_to_reach"}
        json.dumps(result)  # a JSON line


def test_table():
    results = [
        {
            "terminal": "paper",
            "status": "completed",
            "max_violation": 0.01,
            "time_to_reach": 1.0,
            "dsm_zero_fraction": 0.1,
            "limit_violations": {},
        },
        {
            "terminal": "paper",
            "status": "completed",
            "max_violation": 0.0,
            "time_to_reach": None,
            "dsm_zero_fraction": 0.3,
            "limit_violations": {"torque": 1.0},
        },
        {
            "terminal": "default",
            "status": "completed",
            "max_violation": 0.0,
            "time_to_reach": 2.0,
            "dsm_zero_fraction": 0.0,
            "limit_violations": {},
        },
    ]
    paper, default = campaign.table(results)
    assert (paper["runs"], paper["violations"], paper["reached"], paper["limit_violations"]) == (2, 1, 1, 1)
    assert paper["worst_violation_mm"] == pytest.approx(10.0)
    assert paper["median_time_to_reach_s"] == 1.0 and paper["median_dsm_zero_fraction"] == pytest.approx(0.2)
    assert default["sets"] == "energy+clearance" and default["violations"] == 0


def test_campaign_command(tmp_path):
    result = CliRunner().invoke(
        main, ["campaign", "-n", "2", "--seed", "0", "--terminal", "default", "-o", str(tmp_path), "-q"]
    )
    assert result.exit_code == 0, result.output
    lines = [json.loads(line) for line in (tmp_path / "campaign.jsonl").read_text().splitlines()]
    assert [(r["seed"], r["terminal"]) for r in lines] == [(0, "default"), (1, "default")]
    assert "| energy+clearance | 2 | 0 |" in result.output
    assert (tmp_path / "table.md").read_text().strip() in result.output


def test_case_rerun_writes_scenario_and_log(tmp_path):
    result = CliRunner().invoke(main, ["campaign", "--case", "1", "--terminal", "paper", "-o", str(tmp_path)])
    assert result.exit_code == 0, result.output
    scenario = tmp_path / "case_1_paper.yaml"
    assert scenario.read_text().startswith("# ergsim campaign case")
    assert (tmp_path / "case_1_paper" / "case_1_paper.mcap").is_file()
    assert "case_1_paper: completed" in result.output


def test_campaign_never_writes_into_a_foreign_folder(tmp_path):
    (tmp_path / "campaign.jsonl").write_text("my own notes\n")
    result = CliRunner().invoke(main, ["campaign", "-n", "1", "-o", str(tmp_path)])
    assert result.exit_code == 2 and "not written by ergsim" in result.output
    assert (tmp_path / "campaign.jsonl").read_text() == "my own notes\n"


def _run(seed: int, terminal: str, time_to_reach: float | None) -> dict:
    return {
        "seed": seed,
        "terminal": terminal,
        "status": "completed",
        "max_violation": 0.0,
        "time_to_reach": time_to_reach,
        "dsm_zero_fraction": 0.0,
        "limit_violations": {},
    }


def test_paired_time_cost_compares_the_same_scenes():
    results = [
        _run(0, "paper", 1.0),
        _run(0, "default", 1.5),
        _run(1, "paper", 2.0),
        _run(1, "default", 3.0),
        _run(2, "paper", None),
        _run(2, "default", 2.5),  # reached only with the clearance set
        _run(3, "paper", 0.5),
        _run(3, "default", None),  # reached only without it
        _run(4, "paper", 9.0),  # no default run: not a pair
        {"seed": 5, "terminal": "default", "status": "failed", "error": "boom"},
        _run(5, "paper", 1.0),
    ]
    cost = campaign.paired_time_cost(results)
    assert cost["scenes"] == 4 and cost["both_reached"] == 2
    assert cost["median_extra_time_s"] == pytest.approx(0.75)
    assert cost["median_time_ratio"] == pytest.approx(1.5)
    assert (cost["only_default_reached"], cost["only_paper_reached"]) == (1, 1)


def test_resume_keeps_finished_runs_and_runs_the_rest(tmp_path):
    first = CliRunner().invoke(main, ["campaign", "-n", "1", "--terminal", "default", "-o", str(tmp_path), "-q"])
    assert first.exit_code == 0, first.output
    (run_0,) = [json.loads(line) for line in (tmp_path / "campaign.jsonl").read_text().splitlines()]
    run_0["wall_time_s"] = -1.0  # marks the kept line: a re-run would measure a real time
    partial = tmp_path / "campaign.jsonl.partial"
    partial.write_text(json.dumps(run_0) + '\n{"seed": 1, "terminal": "def')  # cut short mid-line
    (tmp_path / "campaign.jsonl").unlink()

    refused = CliRunner().invoke(main, ["campaign", "-n", "2", "--terminal", "default", "-o", str(tmp_path)])
    assert refused.exit_code == 2 and "--resume" in refused.output
    assert partial.read_text().startswith(json.dumps(run_0))  # untouched

    resumed = CliRunner().invoke(
        main, ["campaign", "-n", "2", "--terminal", "default", "-o", str(tmp_path), "-q", "--resume"]
    )
    assert resumed.exit_code == 0, resumed.output
    lines = [json.loads(line) for line in (tmp_path / "campaign.jsonl").read_text().splitlines()]
    assert [(r["seed"], r["wall_time_s"] == -1.0) for r in lines] == [(0, True), (1, False)]
    assert not partial.exists()
    assert "| energy+clearance | 2 | 0 |" in resumed.output


def test_comparing_both_sets_reports_the_paired_speed_cost(tmp_path):
    result = CliRunner().invoke(main, ["campaign", "-n", "1", "--seed", "1", "-o", str(tmp_path), "-q"])
    assert result.exit_code == 0, result.output
    assert "| energy | 1 |" in result.output and "| energy+clearance | 1 |" in result.output
    assert "Same scenes, [energy, clearance] against [energy]: of 1 scenes" in result.output
