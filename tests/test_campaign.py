"""The randomized static-obstacle campaign: its scenes, its runs, its command."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from ergsim import campaign
from ergsim.cli import main
from ergsim.outputs import MARKER
from ergsim.robot import PandaLimits
from ergsim.sweep.results import read_rows


def obstacles_of(case):
    """The case's obstacles on the capsules (the body the start is kept clear of: the stricter)."""
    return case.constraints(campaign._kinematics().robot.body)


def test_scenes_never_contain_the_start_and_are_reproducible():
    robot, limits = campaign._kinematics(), PandaLimits()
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
        start_points, target_points = robot.body_points(start), robot.body_points(target)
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
    robot = campaign._kinematics()
    for seed in range(40):
        case = campaign.generate(seed)
        start, target = np.array(case.start), np.array(case.target)
        path = [robot.body_points(start + s * (target - start)) for s in np.linspace(0.3, 1.0, 15)]
        for obstacle in obstacles_of(case):
            assert min(float(obstacle.clearance(points)) for points in path) < 0.05


@pytest.mark.slow
def test_the_clearance_terminal_set_closes_the_hole_on_case_36():
    """Case 36 (a wall across the path, ζ = 0.117 m, 100 Hz): with the paper's [energy] the arm
    goes through it (74 mm); with [energy, clearance] it does not."""
    paper = campaign.run_case(36, "paper")
    default = campaign.run_case(36, "default")
    assert paper["erg_rate"] == default["erg_rate"] == 100.0
    assert paper["max_violation"] > 0.05
    assert default["max_violation"] == 0.0 and default["min_clearance"] > 0.0
    for result in (paper, default):
        assert set(result) >= {"seed", "terminal", "zeta", "max_violation", "min_clearance", "time_to_reach_s"}
        assert result["max_violation"] == max(v for k, v in result.items() if k.startswith("max_violation.wall"))
        json.dumps(result)  # a JSON line


def test_table():
    results = [
        {**_run(0, "paper", 1.0), "max_violation": 0.01, "dsm_zero_fraction": 0.1},
        {**_run(1, "paper", None), "dsm_zero_fraction": 0.3, "limit_violations": "torque"},
        _run(0, "default", 2.0),
    ]
    paper, default = campaign.table(results)
    assert (paper["runs"], paper["violations"], paper["reached"], paper["limit_violations"]) == (2, 1, 1, 1)
    assert paper["worst_violation_mm"] == pytest.approx(10.0)
    assert paper["median_time_to_reach_s"] == 1.0 and paper["median_dsm_zero_fraction"] == pytest.approx(0.2)
    assert default["sets"] == "energy+clearance+joint_range+speed+torque" and default["violations"] == 0


@pytest.mark.slow
def test_campaign_command(tmp_path):
    result = CliRunner().invoke(
        main, ["campaign", "-n", "2", "--seed", "0", "--terminal", "default", "-o", str(tmp_path), "-q"]
    )
    assert result.exit_code == 0, result.output
    lines = read_rows(tmp_path / "rows.parquet")
    assert sorted((r["seed"], r["terminal"], r["model"]) for r in lines) == [
        (0, "default", "capsules"),
        (0, "default", "segments"),
        (1, "default", "capsules"),
        (1, "default", "segments"),
    ]
    assert all(r["min_mesh_clearance"] is not None for r in lines)  # the meshes are measured
    assert "| segments | energy+clearance+joint_range+speed+torque | 2 | 0 |" in result.output
    assert (
        "| capsules | energy+clearance+joint_range+speed+torque | 2 | 0 | 0.00 | 0 | 0.00 |" in result.output
    )  # no mesh crosses
    assert "| runs with limit violations | failed |" in result.output
    (row,) = [
        line
        for line in result.output.splitlines()
        if line.startswith("| capsules | energy+clearance+joint_range+speed+torque |")
    ]
    assert row.endswith("| 0 | 0 |")  # no run with limit violations, none failed
    assert (tmp_path / "table.md").read_text().strip() in result.output


@pytest.mark.slow
def test_case_rerun_writes_scenario_and_log(tmp_path):
    result = CliRunner().invoke(
        main, ["campaign", "--case", "1", "--terminal", "paper", "--model", "segments", "-o", str(tmp_path)]
    )
    assert result.exit_code == 0, result.output
    scenario = tmp_path / "case_1_paper.yaml"
    assert scenario.read_text().startswith("# ergsim campaign case")
    assert (tmp_path / "case_1_paper" / "case_1_paper.mcap").is_file()
    assert "case_1_paper: completed" in result.output


def test_campaign_never_writes_into_a_foreign_folder(tmp_path):
    (tmp_path / "table.md").write_text("my own notes\n")
    result = CliRunner().invoke(main, ["campaign", "-n", "1", "-o", str(tmp_path)])
    assert result.exit_code == 2 and "not written by ergsim" in result.output
    assert (tmp_path / "table.md").read_text() == "my own notes\n"


def _run(seed: int, terminal: str, time_to_reach: float | None, model: str = "segments") -> dict:
    return {
        "seed": seed,
        "terminal": terminal,
        "model": model,
        "status": "completed",
        "max_violation": 0.0,
        "time_to_reach_s": time_to_reach,
        "dsm_zero_fraction": 0.0,
        "limit_violations": "",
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
        {"seed": 5, "terminal": "default", "model": "segments", "status": "failed", "error": "boom"},
        _run(5, "paper", 1.0),
    ]
    cost = campaign.paired_time_cost(results)
    assert cost["scenes"] == 4 and cost["both_reached"] == 2
    assert cost["median_extra_time_s"] == pytest.approx(0.75)
    assert cost["median_time_ratio"] == pytest.approx(1.5)
    assert (cost["only_default_reached"], cost["only_paper_reached"]) == (1, 1)


def test_the_static_campaign_pairs_and_tables_the_time_to_settle():
    """Its targets often lie behind the obstacles (q_r not reached in 4 s): the time to settle
    onto where q_v ends is what the terminal sets' cost is compared on."""
    results = [
        {**_run(0, "paper", None), "time_to_settle_s": 1.0},
        {**_run(0, "default", None), "time_to_settle_s": 1.4},
        {**_run(1, "paper", None), "time_to_settle_s": 2.0},
        {**_run(1, "default", None), "time_to_settle_s": None},
    ]
    cost = campaign.paired_time_cost(results, metric="time_to_settle_s")
    assert cost["both_reached"] == 1 and cost["median_extra_time_s"] == pytest.approx(0.4)
    assert "both settled 1" in campaign.paired_sentence("segments", cost)
    paper, default = campaign.table(results)
    assert (paper["reached"], paper["settled"], paper["median_time_to_settle_s"]) == (0, 2, 1.5)
    assert "| settled | median time to settle (s) |" in campaign.markdown([paper, default], 2, 0)


@pytest.mark.slow
def test_resume_keeps_finished_runs_and_runs_the_rest(tmp_path):
    command = ["campaign", "--terminal", "default", "--model", "segments", "-o", str(tmp_path), "-q"]
    first = CliRunner().invoke(main, [*command, "-n", "1"])
    assert first.exit_code == 0, first.output
    (run_0,) = [json.loads(line) for line in (tmp_path / "rows.jsonl").read_text().splitlines()]
    run_0["wall_time_s"] = -1.0  # marks the kept line: a re-run would measure a real time
    (tmp_path / "rows.jsonl").write_text(json.dumps(run_0) + '\n{"case": 1, "seed": 1, "terminal": "def')  # cut short

    refused = CliRunner().invoke(main, [*command, "-n", "2"])
    assert refused.exit_code == 2 and "--resume" in refused.output
    assert (tmp_path / "rows.jsonl").read_text().startswith(json.dumps(run_0))  # untouched

    resumed = CliRunner().invoke(main, [*command, "-n", "2", "--resume"])
    assert resumed.exit_code == 0, resumed.output
    lines = [json.loads(line) for line in (tmp_path / "rows.jsonl").read_text().splitlines()]
    assert [(r["seed"], r["wall_time_s"] == -1.0) for r in lines] == [(0, True), (1, False)]
    parquet = read_rows(tmp_path / "rows.parquet")
    assert [(r["seed"], r["wall_time_s"] == -1.0) for r in parquet] == [(0, True), (1, False)]
    assert "| segments | energy+clearance+joint_range+speed+torque | 2 | 0 |" in resumed.output


@pytest.mark.slow
def test_comparing_both_sets_reports_the_paired_speed_cost(tmp_path):
    result = CliRunner().invoke(
        main, ["campaign", "-n", "1", "--seed", "1", "--model", "segments", "-o", str(tmp_path), "-q"]
    )
    assert result.exit_code == 0, result.output
    assert (
        "| segments | energy | 1 |" in result.output
        and "| segments | energy+clearance+joint_range+speed+torque | 1 |" in result.output
    )
    assert "Same scenes (segments), ergsim's default set against [energy]: of 1 scenes" in result.output


def _violating(seed: int, terminal: str, violation: float) -> dict:
    return {**_run(seed, terminal, 1.0), "max_violation": violation}


def test_failures_decide_the_exit_code():
    ok = [_run(0, "default", 1.0), _violating(1, "default", campaign.VIOLATION_TOLERANCE)]  # at the tolerance: ok
    assert campaign.failures(ok) == []
    # The paper's set is compared, not judged: its violations never fail a campaign.
    assert campaign.failures([*ok, _violating(2, "paper", 0.05), {**_run(3, "paper", None), "status": "failed"}]) == []
    violated = campaign.failures([*ok, _violating(4, "default", 0.0123)])
    assert violated == ["VIOLATION: seed 4 (segments, default set): 12.30 mm into an obstacle"]
    crashed = {"seed": 5, "terminal": "default", "model": "segments", "status": "failed", "error": "RuntimeError: boom"}
    assert campaign.failures([*ok, crashed]) == ["FAILED: seed 5 (segments, default set): failed: RuntimeError: boom"]
    both = {**_violating(6, "default", 0.002), "status": "failed", "error": "FloatingPointError: nan"}
    assert campaign.failures([both]) == [
        "VIOLATION: seed 6 (segments, default set): 2.00 mm into an obstacle",
        "FAILED: seed 6 (segments, default set): failed: FloatingPointError: nan",
    ]
    # The meshes are judged for the capsules (which cover them), compared for the segments.
    segments = {**_run(7, "default", 1.0), "max_mesh_violation": 0.02}
    capsules = {**_run(7, "default", 1.0, "capsules"), "max_mesh_violation": 0.02}
    assert campaign.failures([segments]) == []
    assert campaign.failures([capsules]) == [
        "MESH VIOLATION: seed 7 (capsules, default set): the link meshes 20.00 mm into an obstacle"
    ]
    (row,) = campaign.table([crashed, _run(7, "default", 1.0)])
    assert (row["runs"], row["failed"]) == (1, 1)  # the failed run has no metrics; it is counted apart


def test_make_test_campaign_fails_on_a_violation_with_the_default_set(tmp_path):
    """`make test` runs `ergsim campaign -n 20 -j 2 --terminal default --quiet`: a default run
    that violates an obstacle makes it exit 1 with a message. The violating run here is a kept
    row of an interrupted campaign (--resume), so nothing needs simulating."""
    (case,) = campaign.sweep_cases([0], ["default"], ["segments"])
    (tmp_path / MARKER).write_text("campaign\n")
    row = {"case": 0, **case.params, **_violating(0, "default", 0.0123)}
    (tmp_path / "rows.jsonl").write_text(json.dumps(row) + "\n")
    command = ["campaign", "-n", "1", "-j", "2", "--terminal", "default", "--model", "segments", "--quiet"]
    result = CliRunner().invoke(main, [*command, "-o", str(tmp_path), "--resume"])
    assert result.exit_code == 1, result.output
    assert "VIOLATION: seed 0 (segments, default set): 12.30 mm into an obstacle" in result.output
    assert "| segments | energy+clearance+joint_range+speed+torque | 1 | 1 | 12.30 |" in result.output
    assert json.loads((tmp_path / "rows.jsonl").read_text()) == row


def test_the_campaign_is_a_sweep_of_validated_scenes():
    cases = campaign.sweep_cases([3, 4], ["paper", "default"], ["segments", "capsules"])
    assert [c.params["seed"] for c in cases] == [3, 3, 3, 3, 4, 4, 4, 4]
    assert [(c.params["model"], c.params["terminal"]) for c in cases[:4]] == [
        ("segments", "paper"),
        ("segments", "default"),
        ("capsules", "paper"),
        ("capsules", "default"),
    ]
    assert [c.index for c in cases] == list(range(8))
    first = cases[0]
    scene = campaign.generate(3)
    assert first.document["robot"]["q0"] == list(scene.start) and first.document["robot"]["link_radii"] == "none"
    assert cases[2].document["robot"]["link_radii"] == "panda"
    assert first.document["erg"]["terminal"] == ["energy"]
    assert cases[1].document["erg"]["terminal"] == ["energy", "clearance", "joint_range", "speed", "torque"]
    names = first.meta["obstacles"]
    assert names == [entry["name"] for _, entry in scene.entries]
    row = {f"max_violation.{n}": 0.001 * i for i, n in enumerate(names)}
    row |= {f"min_clearance.{n}": 0.1 - 0.01 * i for i, n in enumerate(names)}
    row |= {f"min_mesh_clearance.{n}": -0.002 if i == 0 else 0.05 for i, n in enumerate(names)}
    limits = {"torque": 0.0, "joint_position": 0.0, "joint_velocity": 0.5, "ee_linear_velocity": 0.0}
    row |= {f"max_violation.{k}": v for k, v in (limits | {"ee_angular_velocity": 0.1}).items()}
    derived = campaign.derive(first, row)
    assert derived["max_violation"] == pytest.approx(0.001 * (len(names) - 1))
    assert derived["min_clearance"] == pytest.approx(0.1 - 0.01 * (len(names) - 1))
    assert derived["min_mesh_clearance"] == -0.002 and derived["max_mesh_violation"] == 0.002
    assert derived["limit_violations"] == "joint_velocity,ee_angular_velocity"
