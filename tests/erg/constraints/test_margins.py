"""Each margin equals a direct recomputation, loop by loop, on a hand-built prediction."""

import numpy as np
import pytest

from ergsim.erg.constraints import (
    EEVelocityConstraint,
    JointPositionConstraint,
    JointVelocityConstraint,
    TerminalEnergyConstraint,
    TorqueConstraint,
)
from ergsim.errors import ParameterError
from ergsim.obstacles.cylinder import CylinderConstraint
from ergsim.obstacles.sphere import SphereConstraint
from ergsim.obstacles.wall import WallConstraint
from tests.conftest import Q0
from tests.erg.helpers import hand_built_prediction
from tests.erg.test_geometry import brute_point_segment, brute_segment_segment


def test_torque_margin_eq34(limits):
    prediction = hand_built_prediction(seed=1)
    expected = min(
        min(prediction.tau[k, i] + limits.tau_max[i], limits.tau_max[i] - prediction.tau[k, i])
        for k in range(prediction.steps)
        for i in range(7)
    )
    assert TorqueConstraint(limits.tau_max, 9.0).margin(prediction) == pytest.approx(expected)


def test_joint_position_margin_eq35(limits):
    prediction = hand_built_prediction(seed=2)
    expected = min(
        min(prediction.q[k, i] - limits.q_min[i], limits.q_max[i] - prediction.q[k, i])
        for k in range(prediction.steps + 1)
        for i in range(7)
    )
    constraint = JointPositionConstraint(limits.q_min, limits.q_max, 115.0, 0.1, 0.15)
    assert constraint.margin(prediction) == pytest.approx(expected)


def test_joint_velocity_margin_eq36(limits):
    prediction = hand_built_prediction(seed=3)
    expected = min(
        min(prediction.dq[k, i] + limits.dq_max[i], limits.dq_max[i] - prediction.dq[k, i])
        for k in range(prediction.steps + 1)
        for i in range(7)
    )
    assert JointVelocityConstraint(limits.dq_max, 70.0).margin(prediction) == pytest.approx(expected)


def test_ee_velocity_margin_eq37():
    prediction = hand_built_prediction(seed=4)
    expected = min(
        min(1.7 - np.sqrt(sum(v * v for v in twist[:3])), 2.5 - np.sqrt(sum(w * w for w in twist[3:])))
        for twist in prediction.ee_twist
    )
    assert EEVelocityConstraint(1.7, 2.5, 70.0).margin(prediction) == pytest.approx(expected)


def test_wall_margin_eq38():
    prediction = hand_built_prediction(seed=5)
    normal = np.array([np.cos(np.radians(310)), np.sin(np.radians(310)), 0.0])
    expected = min(0.55 - normal @ point for step in prediction.points for point in step)
    wall = WallConstraint("wall", normal, 0.55, 100.0, 0.01, 0.25)
    assert wall.margin(prediction) == pytest.approx(expected)


def test_sphere_margin_eq39():
    prediction = hand_built_prediction(seed=6)
    center, radius = np.array([0.4, 0.1, 0.5]), 0.1
    expected = min(
        brute_point_segment(step[i], step[i + 1], center) - radius for step in prediction.points for i in range(7)
    )
    sphere = SphereConstraint("head", center, radius, 150.0, 0.01, 0.4)
    assert sphere.margin(prediction) == pytest.approx(expected, abs=1e-6)


def test_cylinder_margin_eq40():
    prediction = hand_built_prediction(seed=7, steps=3)
    start, end, radius = np.array([0.5, -0.2, 0.0]), np.array([0.5, -0.2, 0.8]), 0.05
    expected = min(
        brute_segment_segment(step[i], step[i + 1], start, end) - radius for step in prediction.points for i in range(7)
    )
    cylinder = CylinderConstraint("post", start, end, radius, 150.0, 0.01, 0.4)
    assert cylinder.margin(prediction) == pytest.approx(expected, abs=1e-6)


def test_terminal_energy_margin_eq41():
    # E_term − V = 12 − 3.25 = 8.75 J, distinct from E_term, V and κ (a margin returning any
    # parameter, or κ (E_term − V), fails).
    prediction = hand_built_prediction(seed=8, terminal_energy=3.25)
    assert TerminalEnergyConstraint(12.0, 7.5).margin(prediction) == pytest.approx(8.75)


def test_margins_are_negative_when_the_prediction_crosses(limits):
    steps = 5
    crossing = hand_built_prediction(
        steps=steps,
        q=np.tile(Q0, (steps + 1, 1)),
        dq=np.zeros((steps + 1, 7)),
        tau=np.zeros((steps, 7)),
        points=np.tile([0.3, 0.0, 0.5], (steps + 1, 8, 1)),
    )
    crossing.q[3, 2] = limits.q_max[2] + 0.01
    crossing.dq[4, 6] = -limits.dq_max[6] - 0.2
    crossing.tau[1, 0] = limits.tau_max[0] + 1.0
    crossing.points[2, 7] = [0.8, 0.0, 0.5]
    assert JointPositionConstraint(limits.q_min, limits.q_max, 1, 0.1, 0.15).margin(crossing) == pytest.approx(-0.01)
    assert JointVelocityConstraint(limits.dq_max, 1).margin(crossing) == pytest.approx(-0.2)
    assert TorqueConstraint(limits.tau_max, 1).margin(crossing) == pytest.approx(-1.0)
    assert WallConstraint("w", [1, 0, 0], 0.7, 1, 0.01, 0.1).margin(crossing) <= -0.1 + 1e-12
    assert SphereConstraint("s", [0.8, 0.0, 0.5], 0.05, 1, 0.01, 0.1).margin(crossing) < 0


@pytest.mark.parametrize(
    ("factory", "message"),
    [
        (lambda: SphereConstraint("head", [0, 0, 1], -0.1, 150, 0.01, 0.4), r"^head.radius: must be > 0"),
        (lambda: SphereConstraint("head", [0, 0], 0.1, 150, 0.01, 0.4), r"^head.center: expected 3 values"),
        (lambda: CylinderConstraint("arm", [0, 0, 0], [0, 0, 1], 0.05, -1, 0.01, 0.4), r"^arm.kappa: must be > 0"),
        (lambda: WallConstraint("wall", [0, 0, 0], 0.5, 100, 0.01, 0.25), r"^wall.normal: must be a non-zero"),
        (lambda: WallConstraint("wall", [1, 0, 0], 0.5, 100, 0.3, 0.25), r"^wall.zeta: must exceed delta \(0.3 m\)"),
        (
            lambda: JointPositionConstraint(-np.ones(7), np.ones(7), 115, 0.2, 0.15),
            r"^joint_position.zeta: must exceed delta \(0.2 rad\), got 0.15$",
        ),
        (lambda: WallConstraint("wall", [1, 0, 0], float("nan"), 100, 0.01, 0.25), r"^wall.d: must be finite"),
        (lambda: TerminalEnergyConstraint(-12.0, 7.5), r"^terminal_energy.e_term: must be > 0"),
        (lambda: TorqueConstraint([87.0] * 6 + [0.0], 9.0), r"^torque.tau_max: values must be > 0"),
    ],
)
def test_bad_constraint_parameters(factory, message):
    with pytest.raises(ParameterError, match=message):
        factory()
