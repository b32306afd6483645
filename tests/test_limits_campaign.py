"""The limits campaign: its scenes, its verdict and its command."""

import json

import numpy as np
from click.testing import CliRunner

from ergsim import limits_campaign as limits
from ergsim.cli import main
from ergsim.robot import PandaLimits
from ergsim.scenario import scenario_from_document
from ergsim.sweep.results import read_rows
from ergsim.sweep.runner import RunOptions
from ergsim.sweep.runner import run_case as run_sweep_case


def test_scenes_are_reproducible_and_of_both_shapes():
    bounds = PandaLimits()
    shapes, rates, beyond, papers = set(), set(), 0, 0
    for seed in range(200):
        case = limits.generate(seed)
        assert case == limits.generate(seed)
        start, target = np.array(case.start), np.array(case.target)
        assert np.all(start >= bounds.q_min + 0.25 - 1e-6) and np.all(start <= bounds.q_max - 0.25 + 1e-6)
        scale = case.kp[0] / limits.PAPER_KP[0]
        assert 0.3 - 1e-3 <= scale <= 2.5 + 1e-3
        papers += case.kp == limits.PAPER_KP and case.kd == limits.PAPER_KD
        np.testing.assert_allclose(np.array(case.kp) / limits.PAPER_KP, scale, rtol=1e-3)
        assert 0.0 <= case.payload_mass <= 3.0
        if case.shape == "near_limit":
            j = case.joint - 1
            edge = min(abs(target[j] - bounds.q_min[j]), abs(target[j] - bounds.q_max[j]))
            assert abs(edge - abs(case.offset)) < 1e-4  # (the offset is kept to 0.1 mrad)
            beyond += bool(np.any(target < bounds.q_min) or np.any(target > bounds.q_max))
        else:
            assert 2.5 - 1e-5 <= np.linalg.norm(target - start) <= 4.5 + 1e-5
        shapes.add(case.shape)
        rates.add(case.erg_rate)
    assert shapes == set(limits.SHAPES) and rates == {100.0, 1000.0}
    assert beyond > 40  # most references near a limit lie beyond it
    assert 40 < papers < 100  # a third with the paper's gains


def test_every_scene_is_a_valid_scenario_on_both_plants():
    for seed in range(10):
        for plant in limits.PLANTS:
            document = limits.generate(seed).scenario(limits.TERMINAL_SETS["default"], plant)
            scenario = scenario_from_document(document, "<test>")
            assert scenario.erg.terminal == ("energy", "clearance", "joint_range", "speed", "torque")
            assert (scenario.plant is None) == (plant == "ideal")


def row(seed, terminal="default", plant="ideal", status="completed", **excess):
    values = {f"max_violation.{limit}": excess.get(limit, 0.0) for limit in limits.LIMIT_TOLERANCES}
    return {"seed": seed, "terminal": terminal, "plant": plant, "status": status, "time_to_reach_s": 1.0,
            "reflex_count": int(bool(excess)), **values}  # fmt: skip


def test_the_verdict_judges_the_default_set_alone():
    rows = [
        row(0),
        row(1, joint_position=5e-5),  # within its tolerance
        row(2, joint_velocity=0.01),
        row(3, terminal="paper", ee_angular_velocity=0.2),
        row(4, status="failed"),
    ]
    problems = limits.failures(rows)
    assert any("seed 2" in p and "joint_velocity exceeded by 0.01" in p for p in problems)
    assert any(p.startswith("FAILED: seed 4") for p in problems)
    assert not any("seed 3" in p or "seed 0" in p for p in problems)
    (default, paper) = limits.table(rows)
    assert default["joint_velocity_runs"] == 1 and default["joint_position_runs"] == 0 and default["failed"] == 1
    assert paper["ee_angular_velocity_runs"] == 1 and paper["ee_angular_velocity_worst"] == 0.2


def test_the_command_runs_scenes_and_writes_the_table(tmp_path):
    """Two scenes (a reference beyond a limit, a fast move; ERG at 100 Hz) with both terminal sets
    on the ideal plant: rows, a table and the verdict."""
    out = tmp_path / "limits"
    result = CliRunner().invoke(main, ["campaign", "--kind", "limits", "-n", "2", "--seed", "1", "-o", str(out), "-q"])
    assert result.exit_code in (0, 1), result.output
    rows = read_rows(out)
    assert sorted((r["seed"], r["terminal"]) for r in rows) == [
        (1, "default"),
        (1, "paper"),
        (2, "default"),
        (2, "paper"),
    ]
    assert {r["shape"] for r in rows} == {"near_limit", "fast_move"}
    assert all(r["status"] == "completed" and "limits_exceeded" in r for r in rows)
    text = (out / "table.md").read_text()
    assert "Limits campaign: 2 scenes from seed 1." in text
    assert "| ideal | energy+clearance+joint_range+speed+torque |" in text
    assert json.loads((out / "sweep.json").read_text())["kind"] == "limits"
    assert result.exit_code == (1 if limits.failures(rows) else 0)


def test_the_torque_terminal_set_holds_the_torques_after_the_horizon():
    """Scene 436, the one of 500 whose PD + g transient passed joint 2's torque limit 0.3 s after
    q_v last moved (0.145 Nm) before the torque terminal set: with ergsim's default set no limit
    is exceeded and no reflex fires; without the torque set the excess returns."""
    default = limits.run_case(436, "default")
    assert default["status"] == "completed" and default["limits_exceeded"] == "" and default["reflex_count"] == 0
    assert default["max_violation.torque"] <= limits.LIMIT_TOLERANCES["torque"]
    (case,) = limits.sweep_cases([436], ["default"], overrides=["erg.terminal=[energy, clearance, joint_range, speed]"])
    without = run_sweep_case(case, RunOptions(logs="none")).row
    assert without["max_violation.torque"] > 0.1
