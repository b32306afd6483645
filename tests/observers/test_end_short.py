"""Metrics that mean what they say: time_to_reach_s and reached against q_r, time_to_settle_s
against where q_v ends, the pose error of a pose reference, and why a run ended short
(``end_short``): on hand-built inputs and on real runs."""

import math

import pytest

from ergsim.observers.causes import end_short
from ergsim.scenario import load_scenario
from ergsim.simulation import simulate
from tests.paths import SCENARIOS
from tests.runs import QA, QB, wall_scenario_text


def test_the_reason_names_the_terms_holding_delta_and_the_repelling_constraints():
    terms = {"torque": 3.0, "wall": -0.2, "terminal_clearance": 0.0, "terminal_energy": 5.0}
    found = end_short("erg", terms, 0.0, {"wall": 0.4, "sphere": 0.0, "torque": 1e-12})
    assert found["holding"] == ["terminal_clearance", "wall"]
    assert found["least_term"] == "wall"
    assert found["repelled_by"] == ["wall"]
    assert "held by terminal_clearance, wall" in found["reason"] and "repulsion of wall" in found["reason"]
    moving = end_short("erg", {"torque": 2.0, "wall": 0.5}, 0.5, {})
    assert moving["holding"] == [] and moving["least_term"] == "wall" and "bounded by wall" in moving["reason"]
    assert "torque filter" in end_short("cbf_torque", None, None, {})["reason"]
    assert end_short("none", None, None, {})["least_term"] is None


def run(tmp_path, step: str, duration: float):
    path = tmp_path / "wall.yaml"
    path.write_text(wall_scenario_text("wall", "a step next to the Exp. 3 wall", duration, step=step))
    return simulate(load_scenario(path)).to_json()


def test_a_step_behind_the_wall_ends_short_and_says_the_wall_holds_it(tmp_path):
    summary = run(tmp_path, QB, 4.0)  # qB is behind the wall: the ERG stops at an admissible q_v
    assert summary["status"] == "completed"
    assert summary["final_error"]["qr_qv"] > 0.1
    assert summary["time_to_reach_s"] is None and summary["reached"] is False
    assert summary["time_to_settle_s"] is not None  # it did settle, onto where q_v ended
    short = summary["end_short"]
    assert "wall" in short["repelled_by"] or "wall" in short["holding"] or short["least_term"] == "wall", short
    assert short["reason"]
    assert summary["final_error"]["pose_position_m"] is None  # a joint reference: no pose error


def test_a_reachable_step_is_reached_and_has_no_end_short(tmp_path):
    summary = run(tmp_path, QA, 3.0)
    assert summary["reached"] is True and summary["end_short"] is None
    assert summary["final_error"]["qr_q"] < 0.02
    # q_v ends on q_r, so reaching q_r and settling onto q_v are the same event
    assert summary["time_to_reach_s"] == pytest.approx(summary["time_to_settle_s"])
    assert 0.0 < summary["time_to_reach_s"] < 2.9


def test_a_pose_reference_reports_the_end_effector_s_pose_error():
    summary = simulate(load_scenario(SCENARIOS / "exp4_virtual_wall_follow.yaml", ["duration=1.5", "expect={}"]))
    final = summary.to_json()["final_error"]
    assert final["pose_position_m"] is not None and 0.0 <= final["pose_position_m"] < 1.0
    assert 0.0 <= final["pose_rotation_rad"] <= math.pi
