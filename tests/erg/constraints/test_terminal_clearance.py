"""Γ(q_v): the bound behind the terminal set, checked against sampling on the real model."""

import numpy as np
import pytest

from ergsim.erg.constraints import CylinderConstraint, SphereConstraint, WallConstraint
from ergsim.erg.constraints.terminal_clearance import TerminalClearanceConstraint, lever_arms
from ergsim.erg.prediction import Predictor
from tests.conftest import KD, KP, Q0, random_configurations


def axis_distance(robot, q, joint, point):
    """Distance from point `point` (0-based) to the axis of joint `joint` (0-based) at q."""
    pose = robot.model.createData()
    import pinocchio as pin

    pin.forwardKinematics(robot.model, pose, q)
    frame = pose.oMi[joint + 1]
    axis = frame.rotation[:, 2]
    offset = robot.joint_points(q)[point] - frame.translation
    return float(np.linalg.norm(offset - (offset @ axis) * axis))


def test_lever_arms_bound_the_distance_to_each_joint_axis(robot, limits):
    lever = lever_arms(robot)
    assert lever.shape == (8, 7)
    assert np.all(np.triu(lever) == 0.0)  # point i is not moved by joints j >= i
    for q in random_configurations(limits, 30, seed=61):
        for joint in range(7):
            for point in range(joint + 1, 8):
                assert axis_distance(robot, q, joint, point) <= lever[point, joint] + 1e-12


def test_point_displacement_bound_against_sampling(robot, limits):
    gamma = TerminalClearanceConstraint(robot, KP, [], kappa=7.5)
    rng = np.random.default_rng(62)
    for q_v in random_configurations(limits, 40, seed=62):
        for _ in range(10):
            e = rng.normal(size=7) * rng.uniform(0.01, 0.5)
            moved = robot.joint_points(q_v + e) - robot.joint_points(q_v)
            energy = float(e @ (KP * e))  # = 2 * (½ eᵀ K_P e)
            assert np.all(np.linalg.norm(moved, axis=1) <= gamma.point_bound * np.sqrt(energy) + 1e-12)


def obstacles_around(points, rng):
    """Obstacles at random distances from the arm at q_v, outside it by more than delta."""
    i = rng.integers(2, 7)
    near = points[i] + rng.uniform() * (points[i + 1] - points[i])
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    centre = near + rng.normal(size=3) * 0.25
    return [
        WallConstraint("wall", normal, float((points @ normal).max()) + rng.uniform(0.02, 0.2), 100, 0.01, 0.1),
        SphereConstraint("ball", centre, 0.05, 150, 0.01, 0.2),
        CylinderConstraint("post", centre, centre + rng.normal(size=3) * 0.3, 0.04, 150, 0.01, 0.2),
    ]


def test_inside_gamma_no_point_of_the_arm_comes_closer_than_delta(robot, limits):
    """For random q_v and random e with ½ eᵀ K_P e <= Γ(q_v): every segment keeps its obstacle
    clearance above δ (the bound says: above c − b √(2V) >= δ)."""
    rng = np.random.default_rng(63)
    checked = 0
    for q_v in random_configurations(limits, 60, seed=63):
        points = robot.joint_points(q_v)
        obstacles = [o for o in obstacles_around(points, rng) if o.clearance(points) > o.delta]
        if not obstacles:
            continue
        gamma = TerminalClearanceConstraint(robot, KP, obstacles, kappa=7.5)
        bound = gamma.gamma(q_v)
        assert bound > 0.0
        for _ in range(25):
            e = rng.normal(size=7)
            e *= np.sqrt(2.0 * bound * rng.uniform(0.2, 1.0) / float(e @ (KP * e)))  # ½ eᵀ K_P e <= Γ
            moved = robot.joint_points(q_v + e)
            for obstacle in obstacles:
                assert obstacle.clearance(moved) >= obstacle.delta - 1e-9, obstacle.name
            checked += 1
    assert checked > 500


def test_gamma_is_the_least_slack_squared_over_twice_the_bound_squared(robot):
    points = robot.joint_points(Q0)
    hand = points[7]
    ball = SphereConstraint("ball", hand + [0.0, 0.0, 0.3], 0.1, 150, 0.01, 0.4)
    gamma = TerminalClearanceConstraint(robot, KP, [ball], kappa=7.5)
    slack = ball.clearances(points) - 0.01
    expected = min(slack[i] ** 2 / (2 * gamma.segment_bound[i] ** 2) for i in range(7) if gamma.segment_bound[i] > 0)
    assert gamma.gamma(Q0) == pytest.approx(expected)
    assert gamma.steady_state_margin(robot.configuration(Q0)) == np.inf  # at rest V = 0 <= Γ
    assert TerminalClearanceConstraint(robot, KP, [], kappa=7.5).gamma(Q0) == np.inf


def test_terminal_margin_equals_a_direct_recomputation(robot):
    points = robot.joint_points(Q0)
    wall = WallConstraint("wall", [1.0, 0.0, 0.0], float(points[:, 0].max()) + 0.15, 100, 0.01, 0.1)
    gamma = TerminalClearanceConstraint(robot, KP, [wall], kappa=7.5)
    q_v = Q0 + np.array([0.2, 0.1, 0.0, 0.1, 0.0, 0.0, 0.0])
    prediction = Predictor(robot, KP, KD).predict(Q0, np.zeros(7), q_v)
    slack = wall.clearances(robot.joint_points(q_v)) - 0.01
    bounds = gamma.point_bound
    direct = min(slack[i] ** 2 / (2 * bounds[i] ** 2) for i in range(8) if bounds[i] > 0)
    assert gamma.margin(prediction) == pytest.approx(direct - prediction.terminal_energy)
    # Within δ of the wall Γ = 0: the margin is −V, and Δ = 0 unless the arm is at rest.
    close = WallConstraint("close", [1.0, 0.0, 0.0], float(points[:, 0].max()) + 0.005, 100, 0.01, 0.1)
    at_rest = Predictor(robot, KP, KD).predict(Q0, np.zeros(7), Q0)
    assert TerminalClearanceConstraint(robot, KP, [close], 7.5).margin(at_rest) == pytest.approx(0.0, abs=1e-12)


def test_exp3_wall_with_a_narrow_influence_margin_is_held_only_with_the_clearance_set():
    """DESIGN.md's prototype case: the Exp. 3 wall with ζ = 0.05 m. With the paper's [energy]
    the PD transient after the horizon carries the hand through; with Γ it stays off."""
    from ergsim.run import simulate
    from ergsim.scenario import load_scenario
    from tests.paths import SCENARIOS

    path = SCENARIOS / "exp3_wall_with_dsm.yaml"
    narrow = "obstacles.walls[0].zeta=0.05"
    paper = simulate(load_scenario(path, [narrow, "erg.terminal=[energy]"]))
    ours = simulate(load_scenario(path, [narrow]))
    assert paper["max_violation"]["wall"] > 0.02  # m (measured 0.040)
    assert ours["max_violation"]["wall"] == 0.0
    assert ours["final_clearance"]["wall"] > 0.01  # settled in front of it, beyond δ
