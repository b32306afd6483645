"""Γ(q_v): the bound behind the terminal set, checked against sampling on the real model."""

import numpy as np
import pytest

from ergsim.erg.constraints.terminal_clearance import TerminalClearanceConstraint, lever_arms
from ergsim.erg.prediction import Predictor
from ergsim.obstacles.cylinder import CylinderConstraint
from ergsim.obstacles.sphere import SphereConstraint
from ergsim.obstacles.wall import WallConstraint
from tests.conftest import KD, KP, Q0, random_configurations


def axis_distance(robot, q, joint, point):
    """Distance from point `point` (0-based) to the axis of joint `joint` (0-based) at q."""
    pose = robot.model.createData()
    import pinocchio as pin

    pin.forwardKinematics(robot.model, pose, q)
    frame = pose.oMi[joint + 1]
    axis = frame.rotation[:, 2]
    offset = robot.create_data().joint_points(q)[point] - frame.translation
    return float(np.linalg.norm(offset - (offset @ axis) * axis))


def test_lever_arms_bound_the_distance_to_each_joint_axis(robot, limits):
    lever = lever_arms(robot)
    assert lever.shape == (8, 7)
    assert np.all(np.triu(lever) == 0.0)  # point i is not moved by joints j >= i
    for q in random_configurations(limits, 30, seed=61):
        for joint in range(7):
            for point in range(joint + 1, 8):
                assert axis_distance(robot, q, joint, point) <= lever[point, joint] + 1e-12


def first_principles_lever(robot):
    """ℓ_ij, (n+1, n), m, rebuilt from the robot's joint placements without :func:`lever_arms`.

    Link m (0-based) runs from point m to point m+1; its length d_m is the norm of the fixed
    translation that places joint m+2 (Pinocchio's 1-based joint index) in the frame of joint
    m+1, or of the end-effector offset for the last link. Joint j turns everything from point
    j out, so ℓ_ij = d_j + … + d_{i−1} (zero for i <= j).
    """
    n = robot.nq
    lengths = [float(np.linalg.norm(robot.model.jointPlacements[m + 2].translation)) for m in range(n - 1)]
    lengths.append(float(np.linalg.norm(robot.ee_offset[:3, 3])))
    # The rigid links keep these lengths in every configuration.
    for q in (Q0, Q0 + 0.3):
        np.testing.assert_allclose(
            np.linalg.norm(np.diff(robot.create_data().joint_points(q), axis=0), axis=1), lengths, atol=1e-12
        )
    return np.array([[sum(lengths[j:i]) for j in range(n)] for i in range(n + 1)])


def first_principles_bounds(robot, kp):
    """b_i = ‖K_P^{-1/2} ℓ_i‖ per point (n+1,) and max(b_i, b_{i+1}) per segment (n,), m/√J."""
    point = np.sqrt((first_principles_lever(robot) ** 2 / kp).sum(axis=1))
    return point, np.maximum(point[:-1], point[1:])


def test_bounds_equal_a_first_principles_recomputation(robot):
    point, segment = first_principles_bounds(robot, KP)
    gamma = TerminalClearanceConstraint(robot, KP, [], kappa=7.5)
    np.testing.assert_allclose(gamma.point_bound, point, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(gamma.segment_bound, segment, rtol=1e-12, atol=0.0)
    assert point[0] == point[1] == 0.0 and np.all(point[2:] > 0.0)  # p_1 = p_2 on joint 1's axis: never moved


def test_point_displacement_bound_against_sampling(robot, limits):
    gamma = TerminalClearanceConstraint(robot, KP, [], kappa=7.5)
    rng = np.random.default_rng(62)
    for q_v in random_configurations(limits, 40, seed=62):
        for _ in range(10):
            e = rng.normal(size=7) * rng.uniform(0.01, 0.5)
            moved = robot.create_data().joint_points(q_v + e) - robot.create_data().joint_points(q_v)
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


def test_inside_gamma_no_point_of_the_arm_comes_closer_than_its_bound(robot, limits):
    """For random q_v and random e with V = ½ eᵀ K_P e <= Γ(q_v): each point p_i moves at most
    b_i √(2V), so no clearance c_k (per point or segment k) drops below c_k(q_v) − b_k √(2V),
    and none below δ (which V <= Γ guarantees).

    Half of the e point along K_P^{-1} ℓ_i for a random point i, where the Cauchy-Schwarz step
    is tight: there the bound is within 1/√2 of p_3's true displacement (joints 1 and 2 move
    p_3 at right angles), so a bound 0.7 times this one fails.
    """
    lever = first_principles_lever(robot)
    rng = np.random.default_rng(63)
    checked = 0
    for q_v in random_configurations(limits, 60, seed=63):
        points = robot.create_data().joint_points(q_v)
        obstacles = [o for o in obstacles_around(points, rng) if o.clearance(points) > o.delta]
        if not obstacles:
            continue
        gamma = TerminalClearanceConstraint(robot, KP, obstacles, kappa=7.5)
        limit = gamma.gamma(q_v)
        assert limit > 0.0
        for _ in range(25):
            aligned = rng.choice([-1.0, 1.0]) * lever[rng.integers(2, 8)] / KP  # along K_P^{-1} ℓ_i
            e = rng.normal(size=7) if rng.uniform() < 0.5 else aligned
            energy = limit * rng.uniform(0.2, 1.0)
            e *= np.sqrt(2.0 * energy / float(e @ (KP * e)))  # ½ eᵀ K_P e = energy <= Γ
            moved = robot.create_data().joint_points(q_v + e)
            reach = np.sqrt(2.0 * energy)
            displacement = np.linalg.norm(moved - points, axis=1)
            assert np.all(displacement <= gamma.point_bound * reach + 1e-12)
            for obstacle in obstacles:
                floor = obstacle.clearances(points) - gamma.bounds(obstacle) * reach
                assert np.all(obstacle.clearances(moved) >= floor - 1e-12), obstacle.name
                assert obstacle.clearance(moved) >= obstacle.delta - 1e-9, obstacle.name
            checked += 1
    assert checked > 500


def test_gamma_is_the_least_slack_squared_over_twice_the_bound_squared(robot):
    points = robot.create_data().joint_points(Q0)
    hand = points[7]
    ball = SphereConstraint("ball", hand + [0.0, 0.0, 0.3], 0.1, 150, 0.01, 0.4)
    gamma = TerminalClearanceConstraint(robot, KP, [ball], kappa=7.5)
    slack = ball.clearances(points) - 0.01
    _, bounds = first_principles_bounds(robot, KP)
    expected = min(slack[i] ** 2 / (2 * bounds[i] ** 2) for i in range(7) if bounds[i] > 0)
    assert gamma.gamma(Q0) == pytest.approx(expected)
    assert gamma.steady_state_margin(robot.configuration(Q0)) == np.inf  # at rest V = 0 <= Γ
    assert TerminalClearanceConstraint(robot, KP, [], kappa=7.5).gamma(Q0) == np.inf


def test_terminal_margin_equals_a_direct_recomputation(robot):
    points = robot.create_data().joint_points(Q0)
    wall = WallConstraint("wall", [1.0, 0.0, 0.0], float(points[:, 0].max()) + 0.15, 100, 0.01, 0.1)
    gamma = TerminalClearanceConstraint(robot, KP, [wall], kappa=7.5)
    q_v = Q0 + np.array([0.2, 0.1, 0.0, 0.1, 0.0, 0.0, 0.0])
    prediction = Predictor(robot, KP, KD).predict(Q0, np.zeros(7), q_v)
    slack = wall.clearances(robot.create_data().joint_points(q_v)) - 0.01
    bounds, _ = first_principles_bounds(robot, KP)
    direct = min(slack[i] ** 2 / (2 * bounds[i] ** 2) for i in range(8) if bounds[i] > 0)
    assert gamma.margin(prediction) == pytest.approx(direct - prediction.terminal_energy)
    # Within δ of the wall Γ = 0: the margin is −V, and Δ = 0 unless the arm is at rest.
    close = WallConstraint("close", [1.0, 0.0, 0.0], float(points[:, 0].max()) + 0.005, 100, 0.01, 0.1)
    at_rest = Predictor(robot, KP, KD).predict(Q0, np.zeros(7), Q0)
    assert TerminalClearanceConstraint(robot, KP, [close], 7.5).margin(at_rest) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.slow
def test_exp3_wall_with_a_narrow_influence_margin_is_held_only_with_the_clearance_set():
    """The narrow-margin case of docs/terminal-sets.md: the Exp. 3 wall with ζ = 0.05 m. With the paper's [energy]
    the PD transient after the horizon carries the hand through; with Γ it stays off."""
    from ergsim.scenario import load_scenario
    from ergsim.simulation import simulate
    from tests.paths import SCENARIOS

    path = SCENARIOS / "exp3_wall_with_dsm.yaml"
    narrow = "obstacles.walls[0].zeta=0.05"
    paper = simulate(load_scenario(path, [narrow, "erg.terminal=[energy]"])).to_json()
    ours = simulate(load_scenario(path, [narrow])).to_json()
    assert paper["max_violation"]["wall"] > 0.02  # m (measured 0.040)
    assert ours["max_violation"]["wall"] == 0.0
    assert ours["final_clearance"]["wall"] > 0.01  # settled in front of it, beyond δ
