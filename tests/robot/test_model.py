"""RobotModel against PyBullet and against finite differences of itself."""

import numpy as np
import pybullet
import pytest

from ergsim.errors import ParameterError
from ergsim.sim.plant import PyBulletPlant
from tests.conftest import Q0, random_configurations


@pytest.fixture
def data(robot):
    """A workspace of the paper's robot (its own Pinocchio data)."""
    return robot.create_data()


def test_joint_points_match_pybullet_link_frames(robot, data, paper_description, limits):
    with PyBulletPlant(paper_description, limits) as plant:
        for q in random_configurations(limits, 20, seed=3):
            plant.reset(q)
            frames = plant.link_frame_positions()
            points = data.joint_points(q)
            for i in range(1, 8):
                np.testing.assert_allclose(points[i - 1], frames[f"panda_link{i}"], atol=1e-7)
            np.testing.assert_allclose(points[7], frames["panda_link8"], atol=1e-7)


def test_panda_has_coincident_joint_origins(robot, data):
    points = data.joint_points(Q0)
    assert points.shape == (8, 3)
    np.testing.assert_allclose(points[0], [0, 0, 0.333])
    np.testing.assert_allclose(points[0], points[1])  # p_1 = p_2
    np.testing.assert_allclose(points[4], points[5])  # p_5 = p_6


def test_point_jacobians_match_finite_differences(robot, data, limits):
    eps = 1e-7
    for q in random_configurations(limits, 10, seed=4):
        jacobians = data.point_jacobians(q)
        assert jacobians.shape == (8, 3, 7)
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = eps
            numeric = (data.joint_points(q + dq) - data.joint_points(q - dq)) / (2 * eps)
            np.testing.assert_allclose(jacobians[:, :, j], numeric, atol=1e-7)


def test_ee_twist_linear_part_is_jacobian_times_velocity(robot, data, limits):
    rng = np.random.default_rng(5)
    for q in random_configurations(limits, 10, seed=5):
        dq = rng.normal(size=7)
        twist = data.ee_twist(q, dq)
        np.testing.assert_allclose(twist[:3], data.point_jacobians(q)[7] @ dq, atol=1e-12)
        # Angular part: finite difference of the end-effector rotation.
        eps = 1e-7
        rotation_now = data.ee_pose(q)[:3, :3]
        rotation_next = data.ee_pose(q + eps * dq)[:3, :3]
        skew = (rotation_next - rotation_now) / eps @ rotation_now.T
        np.testing.assert_allclose(twist[3:], [skew[2, 1], skew[0, 2], skew[1, 0]], atol=1e-5)


def test_forward_dynamics_inverts_the_equation_of_motion(robot, data, limits):
    rng = np.random.default_rng(6)
    for q in random_configurations(limits, 10, seed=6):
        dq, tau = rng.normal(size=7), rng.normal(size=7) * 10
        ddq = data.forward_dynamics(q, dq, tau)
        np.testing.assert_allclose(data.mass_matrix(q) @ ddq + data.nonlinear_effects(q, dq), tau, atol=1e-9)
        assert data.kinetic_energy(q, dq) == pytest.approx(0.5 * dq @ data.mass_matrix(q) @ dq)


def test_mass_matrix_is_symmetric_positive_definite(robot, data, limits):
    for q in random_configurations(limits, 10, seed=7):
        mass = data.mass_matrix(q)
        np.testing.assert_array_equal(mass, mass.T)
        assert np.linalg.eigvalsh(mass).min() > 0


def test_configuration_computes_each_quantity_once(robot, data):
    config = robot.configuration(Q0)
    assert config.points is config.points
    assert config.jacobians is config.jacobians
    np.testing.assert_allclose(config.gravity, data.gravity(Q0))
    assert np.linalg.norm(config.jacobian_pinvs[0]) == 0.0  # the base point cannot move
    with pytest.raises(ValueError):
        config.q[0] = 1.0


def test_bad_joint_vectors(robot, data):
    with pytest.raises(ParameterError, match=r"^q: expected 7 values, got 6"):
        data.joint_points(np.zeros(6))
    with pytest.raises(ParameterError, match=r"^dq: values must be finite"):
        data.forward_dynamics(Q0, [np.nan] * 7, np.zeros(7))
    with pytest.raises(ParameterError, match=r"^tau: expected 7 values"):
        data.forward_dynamics(Q0, np.zeros(7), np.zeros(8))


def test_pybullet_and_pinocchio_load_the_same_file(paper_description):
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(paper_description.urdf_path()), useFixedBase=True, physicsClientId=client)
        names = [
            pybullet.getJointInfo(body, i, physicsClientId=client)[1].decode()
            for i in range(pybullet.getNumJoints(body, physicsClientId=client))
        ]
        assert "payload_joint" in names
    finally:
        pybullet.disconnect(client)


def test_model_and_data_are_apart(robot):
    """Two users of one model compute in their own data: one's call never changes what the
    other computed, and the model holds no computation state."""
    first, second = robot.create_data(), robot.create_data()
    assert first.data is not second.data and not hasattr(robot, "data")
    points = first.joint_points(Q0)
    before = np.array(first.data.oMi[7].translation)
    second.joint_points(Q0 + 0.5)
    np.testing.assert_array_equal(first.data.oMi[7].translation, before)
    np.testing.assert_array_equal(first.joint_points(Q0), points)
