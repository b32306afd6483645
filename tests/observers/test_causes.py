"""Every reflex explained where the run knows why: the causes of ergsim.observers.causes, on
hand-built inputs and on real runs."""

import json

from ergsim.logged_run import run_scenario
from ergsim.observers.causes import ReferenceMoves, explain
from ergsim.scenario import load_scenario
from tests.paths import CONFIGS


class Term:
    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled


class Erg:
    """The fields of the scenario's erg section that explain() reads."""

    def __init__(self, terminal=("energy", "clearance", "joint_range", "speed", "torque"), **disabled: bool) -> None:
        self.terminal = terminal
        for term in ("torque", "joint_position", "joint_velocity", "ee_velocity"):
            setattr(self, term, Term(term not in disabled))


def reflex(kind: str, t: float) -> dict:
    return {"kind": kind, "t": t, "value": 1.0, "limit": 0.9, "joint": 4}


def moves(*times: float) -> ReferenceMoves:
    recorded = ReferenceMoves()
    for t in times:
        recorded.moved(t)
    return recorded


def test_held_for_is_the_time_since_the_last_move():
    recorded = moves(0.1, 0.2, 0.5)
    assert recorded.held_for(0.05) is None
    assert recorded.held_for(0.2) == 0.0
    assert abs(recorded.held_for(0.8) - 0.3) < 1e-12


def test_each_cause():
    since = moves(0.0, 0.5)

    def why(kind="joint_position", t=0.8, method="erg", erg=None, effects=()):
        return explain(reflex(kind, t), method, erg or Erg(), effects, since, 0.2, 0.002)

    assert "no safety layer" in why(method="none")
    assert why(method="ssm").startswith("safety.method ssm")
    assert "erg.ee_velocity.enabled: false" in why("ee_angular_velocity", erg=Erg(ee_velocity=False))
    assert "beyond the prediction horizon: q_v had been held 0.300 s" in why()
    assert "erg.terminal has no joint_range" in why(erg=Erg(terminal=("energy",)))
    assert "erg.terminal has no speed" in why("joint_velocity", erg=Erg(terminal=("energy",)))
    assert "despite the joint_range terminal set" in why()
    assert "despite the torque terminal set" in why("torque")
    assert "erg.terminal has no torque" in why("torque", erg=Erg(terminal=("energy",)))
    assert "on the ideal plant" in why(t=0.6)
    assert "the plant is not the model (friction, torque_interface)" in why(
        t=0.6, effects=("friction", "torque_interface")
    )
    assert "lost" in why("communication_constraints_violation")


def test_a_run_reports_the_cause_of_its_reflex(tmp_path):
    """Joint 4 sent beyond its range with the paper's terminal set: the PD transient passes the
    limit after the horizon (the summary says so); with ergsim's default set it does not."""
    path = tmp_path / "j4.yaml"
    path.write_text(
        f"name: j4\ninclude: {CONFIGS / 'erg_paper.yaml'}\nduration: 1.0\nrobot: {{link_radii: panda}}\n"
        "reference:\n  joint_steps:\n    - {t: 0.2, q: [0, -0.3, 0, -3.3, 0, 2.0, 0.8]}\n"
    )
    paper = run_scenario(load_scenario(path, ["erg.terminal=[energy,clearance]", "name=paper"]), tmp_path / "out")
    (first, *_) = json.loads(paper.summary_path.read_text())["reflexes"]
    assert first["kind"] == "joint_position" and first["joint"] == 4
    assert first["cause"].startswith("beyond the prediction horizon") and "no joint_range" in first["cause"]
    default = run_scenario(load_scenario(path, ["name=default"]), tmp_path / "out")
    summary = json.loads(default.summary_path.read_text())
    assert summary["reflexes"] == [] and summary["max_violation"]["joint_position"] == 0.0
