"""The multi-rate loop and the paper's Exp. 1 closed loop (Sec. V-C)."""

import numpy as np
import pytest

from ergsim.control import PDGravity
from ergsim.erg import Governor
from ergsim.errors import ParameterError
from ergsim.sim.loop import ClosedLoop
from ergsim.sim.plant import PyBulletPlant
from ergsim.sim.reference import StepReference
from tests.conftest import EXP1_STEPS, KD, KP, Q0, QA, exp1_constraints

EXP1_DURATION = 9.5  # s: 3 s after the last step


class Trace:
    """Keeps what the tests look at."""

    def __init__(self) -> None:
        self.control_ticks = 0
        self.erg_times: list[float] = []
        self.deltas: list[float] = []
        self.last = None

    def on_control(self, tick) -> None:
        self.control_ticks += 1
        self.last = tick

    def on_erg(self, t, step) -> None:
        self.erg_times.append(t)
        self.deltas.append(step.delta)


def run_exp1(robot, description, limits, update="safeguarded", erg=True, duration=EXP1_DURATION):
    reference = StepReference(Q0, EXP1_STEPS)
    governor = None
    if erg:
        governor = Governor(robot, KP, KD, exp1_constraints(limits), eta=0.05, rate=100.0, update=update)
    trace = Trace()
    with PyBulletPlant(description, limits, dt=1e-3, q0=Q0) as plant:
        status = ClosedLoop(plant, PDGravity(robot, KP, KD), reference, governor).run(duration, (trace,))
        final_q = plant.q.copy()
        return status, plant.monitor, trace, np.linalg.norm(reference(duration) - final_q)


def test_erg_runs_at_its_own_rate(robot, paper_description, limits):
    governor = Governor(robot, KP, KD, exp1_constraints(limits), rate=100.0)
    trace = Trace()
    with PyBulletPlant(paper_description, limits, q0=Q0) as plant:
        loop = ClosedLoop(plant, PDGravity(robot, KP, KD), StepReference(Q0, [(0.02, QA)]), governor)
        assert loop.run(0.05, (trace,)) == "completed"
    assert trace.control_ticks == 50
    np.testing.assert_allclose(trace.erg_times, [0.0, 0.01, 0.02, 0.03, 0.04], atol=1e-12)
    assert trace.last.t == pytest.approx(0.049)


def test_control_rate_must_be_a_multiple_of_the_erg_rate(robot, paper_description, limits):
    governor = Governor(robot, KP, KD, exp1_constraints(limits), rate=300.0)
    message = r"^rates: the control rate \(1000 Hz\) must be a whole multiple"
    with PyBulletPlant(paper_description, limits, q0=Q0) as plant, pytest.raises(ParameterError, match=message):
        ClosedLoop(plant, PDGravity(robot, KP, KD), StepReference(Q0), governor)


def test_stop_request_interrupts_and_reflex_can_halt(robot, paper_description, limits):
    with PyBulletPlant(paper_description, limits, q0=Q0) as plant:
        loop = ClosedLoop(plant, PDGravity(robot, KP, KD), StepReference(Q0))
        assert loop.run(1.0, stop=lambda: loop.k >= 10) == "interrupted"
        assert loop.k == 10
    with PyBulletPlant(paper_description, limits, q0=Q0) as plant:
        loop = ClosedLoop(plant, PDGravity(robot, KP, KD), StepReference(Q0, [(0.01, QA)]), halt_on_reflex=True)
        assert loop.run(1.0) == "halted_by_reflex"
        assert loop.halted_by.kind == "torque" and loop.halted_by.t == pytest.approx(0.01)


@pytest.mark.slow
def test_exp1_safeguarded_erg_violates_nothing_and_converges(robot, paper_description, limits):
    status, monitor, trace, final_error = run_exp1(robot, paper_description, limits)
    assert status == "completed"
    assert monitor.max_violation == {
        "torque": 0.0,
        "joint_position": 0.0,
        "joint_velocity": 0.0,
        "ee_linear_velocity": 0.0,
        "ee_angular_velocity": 0.0,
    }
    assert monitor.reflexes == []
    assert final_error < 0.02
    assert min(trace.deltas) >= 0.0
    assert len(trace.deltas) == 950


def test_exp1_without_erg_exceeds_a_torque_or_speed_limit(robot, paper_description, limits):
    """The paper's reason for the ERG (Sec. V-C): a raw step makes the robot stop on a reflex."""
    _, monitor, _, _ = run_exp1(robot, paper_description, limits, erg=False, duration=1.0)
    assert monitor.max_violation["torque"] > 0.0 or monitor.max_violation["joint_velocity"] > 0.0
    assert monitor.reflexes[0].t == pytest.approx(0.5)


@pytest.mark.slow
def test_exp1_literal_update_at_100hz_overshoots_torque(robot, paper_description, limits, record_property):
    """The law as written at 100 Hz (docs/experiments.md, "The discrete update"): reported, and its first
    step alone commands more than τ_max."""
    status, monitor, _, _ = run_exp1(robot, paper_description, limits, update="literal", duration=4.0)
    violations = {kind: round(value, 4) for kind, value in monitor.max_violation.items() if value > 0}
    record_property("exp1_literal_max_violation", violations)
    print(f"\nExp 1, literal update at 100 Hz, max violation over 4 s: {violations}")
    assert status == "completed"
    assert monitor.max_violation["torque"] > 1.0
    first = monitor.reflexes[0]
    assert first.kind == "torque" and first.t == pytest.approx(0.5)
