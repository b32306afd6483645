"""A real run with a person: ground truth and perception in the log and the summary."""

import numpy as np
import pytest
from click.testing import CliRunner

from ergsim.cli import main
from ergsim.human import keyframe_trace, write_csv_trace
from ergsim.log import read_log
from ergsim.logged_run import run_scenario
from ergsim.scenario import load_scenario
from tests.paths import CONFIGS
from tests.scenario.helpers import write

REST = {"cap": [1.1, 0.0, 1.0], "shoulder": [1.0, 0.2, 0.75], "elbow": [1.0, 0.2, 0.45], "forearm": [0.95, 0.2, 0.33]}
REACH = {
    "cap": [0.9, 0.0, 0.98],
    "shoulder": [0.85, 0.15, 0.75],
    "elbow": [0.56, 0.07, 0.77],
    "forearm": [0.44, 0.04, 0.76],
}


@pytest.fixture(scope="module")
def human_run(tmp_path_factory):
    """A fast reach into the robot holding q0 (0.25 s), then back; 2 s in all."""
    directory = tmp_path_factory.mktemp("human")
    frames = [(0.0, REST), (0.5, REST), (0.75, REACH), (1.3, REACH), (1.8, REST), (2.5, REST)]
    write_csv_trace(directory / "op.csv", keyframe_trace(frames), rate=100.0)
    text = f"""\
name: reach
duration: 2.0
seed: 3
include: {CONFIGS}/erg_paper.yaml
perception: {{latency: 0.01, noise_std: 0.001, dropout: 0.05}}
humans:
  - name: op
    trace: {{csv: op.csv}}
    head: {{marker: cap}}
    upper_arm: {{shoulder: shoulder, elbow: elbow}}
    lower_arm: {{elbow: elbow, forearm: forearm, wrist_shift: 0.14}}
expect:
  human: {{delta_zero_fraction_perceived: 1.0}}
"""
    scenario = load_scenario(write(directory, "reach.yaml", text))
    return scenario, run_scenario(scenario, directory / "out")


def test_summary_reports_the_encounter(human_run):
    _, result = human_run
    summary = result.summary
    human = summary["human"]
    assert human["violation_time_s"] > 0.0  # too fast to avoid
    assert human["perceived_violation_ticks"] > 0
    assert human["delta_zero_fraction_perceived"] == 1.0  # Δ = 0 whenever the ERG sees a violation
    assert 0.0 < human["delta_zero_fraction"] <= 1.0
    assert human["max_ee_speed"] >= human["mean_ee_speed"] > 0.0
    assert human["max_marker_speed"] > 1.5  # m/s
    assert set(summary["min_perceived_clearance"]) == {"op_head", "op_upper_arm", "op_lower_arm"}
    assert summary["max_violation"]["op_lower_arm"] == pytest.approx(-summary["min_clearance"]["op_lower_arm"])
    # the scenario has no cylinder of its own: the person's arm is reported under its own name only
    assert summary["max_violation"]["cylinder"] == 0.0 and summary["max_violation"]["sphere"] == 0.0
    assert summary["delta_zero_time_s"] > 0.0
    assert result.passed


def test_log_has_true_and_perceived_clearances(human_run):
    _, result = human_run
    contents = read_log(result.log)  # every message decoded with the schema the log embeds
    assert contents.declared_names("/constraints/clearance", "obstacles.perceived_clearance") == [
        "op_head",
        "op_upper_arm",
        "op_lower_arm",
    ]
    _, true = contents.series("/constraints/clearance", "obstacles.op_lower_arm.clearance")
    _, seen = contents.series("/constraints/clearance", "obstacles.op_lower_arm.perceived_clearance")
    assert true.shape == seen.shape == (200,)
    assert np.nanmax(np.abs(true - seen)) > 0.005  # perception lags and is noisy
    kinds = {m["kind"] for m in contents.messages["/events"]}
    assert {"delta_zero", "perception_dropout"} <= kinds


@pytest.mark.slow
def test_same_seed_same_log(human_run, tmp_path):
    scenario, first = human_run
    again = run_scenario(scenario, tmp_path)
    a, b = read_log(first.log), read_log(again.log)

    def without_timing(messages):
        return [{k: v for k, v in m.items() if k != "compute_ms"} for m in messages]

    assert without_timing(a.messages["/erg/state"]) == without_timing(b.messages["/erg/state"])
    assert a.messages["/constraints/clearance"] == b.messages["/constraints/clearance"]
    assert a.messages["/robot/joint_state"] == b.messages["/robot/joint_state"]


def test_bad_trace_exits_2_naming_file_and_marker(tmp_path):
    write_csv_trace(tmp_path / "op.csv", keyframe_trace([(0.0, REST), (3.0, REST)]), rate=100.0)
    text = f"""\
name: bad
duration: 2.0
include: {CONFIGS}/erg_paper.yaml
humans:
  - name: op
    trace: {{csv: op.csv, markers: {{cap: CAP}}}}
    head: {{marker: cap}}
"""
    result = CliRunner().invoke(main, ["run", str(write(tmp_path, "bad.yaml", text)), "-o", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert "op.csv" in result.output and "marker 'cap'" in result.output and "CAP" in result.output
    assert not (tmp_path / "out").exists()


def test_each_violation_episode_is_reported(human_run):
    _, result = human_run
    episodes = result.summary["human"]["episodes"]
    assert episodes, "the fast reach should hit the robot at least once"
    total = 0.0
    for episode in episodes:
        assert episode["end"] >= episode["start"]
        assert episode["obstacles"] and set(episode["obstacles"]) <= {"op_head", "op_upper_arm", "op_lower_arm"}
        deepest = max(result.summary["max_violation"][name] for name in ("op_head", "op_upper_arm", "op_lower_arm"))
        assert 0.0 < episode["max_depth"] <= deepest + 1e-12
        assert episode["max_ee_speed"] >= episode["ee_speed_at_start"] >= 0.0
        assert 0.0 <= episode["delta_zero_fraction"] <= 1.0
        total += episode["end"] - episode["start"] + 0.001
    assert total == pytest.approx(result.summary["human"]["violation_time_s"])
