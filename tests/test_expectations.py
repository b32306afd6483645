"""Expectation rows: each check form against a summary."""

from ergsim.expectations import check, describe, evaluate, lookup
from ergsim.scenario import Expectation

SUMMARY = {
    "status": "completed",
    "max_violation": {"torque": 0.0, "wall": 0.0012},
    "min_clearance": {"wall": 0.03},
    "final_error": {"qr_q": 0.004},
    "min_dsm": None,
    "reflexes": [{"kind": "torque", "t": 0.5, "value": 90.0, "limit": 87.0, "joint": 2}],
}


def test_lookup_follows_dotted_paths():
    assert lookup(SUMMARY, "max_violation.wall") == 0.0012
    assert lookup(SUMMARY, "max_violation.sphere") is None
    assert lookup(SUMMARY, "status.deeper") is None


def test_bounds():
    assert check(Expectation("max_violation.wall", max=0.0005), SUMMARY)["passed"] is False
    assert check(Expectation("max_violation.torque", max=0.0), SUMMARY)["passed"] is True
    row = check(Expectation("min_clearance.wall", min=0.02, max=0.04), SUMMARY)
    assert row == {"check": "min_clearance.wall", "op": "in", "bound": [0.02, 0.04], "value": 0.03, "passed": True}
    assert check(Expectation("min_clearance.wall", min=0.05), SUMMARY)["op"] == ">="


def test_missing_or_null_values_fail():
    assert check(Expectation("min_dsm", min=0.0), SUMMARY)["passed"] is False
    assert check(Expectation("min_clearance.box", min=0.0), SUMMARY)["passed"] is False


def test_status_and_reflexes():
    assert check(Expectation("status", equals="completed"), SUMMARY)["passed"]
    assert not check(Expectation("reflexes", equals="none"), SUMMARY)["passed"]
    assert check(Expectation("reflexes", any_of=("joint_velocity", "torque")), SUMMARY)["passed"]
    assert not check(Expectation("reflexes", any_of=("joint_velocity",)), SUMMARY)["passed"]


def test_evaluate_and_describe():
    rows = evaluate([Expectation("max_violation.wall", max=0.0005), Expectation("status", equals="completed")], SUMMARY)
    assert [row["passed"] for row in rows] == [False, True]
    assert describe(rows[0]) == "max_violation.wall = 0.0012 (<= 0.0005) FAILED"
    assert describe(check(Expectation("min_clearance.wall", min=0.0, max=0.1), SUMMARY)).endswith("(in [0, 0.1]) ok")
