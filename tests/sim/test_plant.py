"""The PyBullet plant obeys the same model as Pinocchio, saturates torques and raises reflexes."""

import numpy as np
import pybullet
import pytest

from ergsim.control import PDGravity
from ergsim.errors import ParameterError
from ergsim.robot import PandaDescription, Payload, RobotModel
from ergsim.sim.plant import PyBulletPlant
from tests.conftest import KD, KP, Q0, random_configurations

DESCRIPTIONS = {
    "bare arm": PandaDescription(hand=False),
    "paper payload": PandaDescription(hand=False, payload=Payload(2.5, [0.0, 0.0, 0.05])),
    "hand and payload": PandaDescription(
        hand=True, payload=Payload(1.2, [0.02, -0.01, 0.08], [0.004, 0.005, 0.003, 0.0002, -0.0001, 0.0003])
    ),
}


@pytest.mark.parametrize("name", list(DESCRIPTIONS))
def test_mass_matrix_and_gravity_agree_with_pinocchio(name, limits):
    description = DESCRIPTIONS[name]
    robot = RobotModel(description)
    with PyBulletPlant(description, limits) as plant:
        for q in random_configurations(limits, 60, seed=11):
            mass_pin, mass_bullet = robot.create_data().mass_matrix(q), plant.mass_matrix(q)
            assert np.abs(mass_pin - mass_bullet).max() <= 1e-8 * np.abs(mass_pin).max()
            gravity_pin, gravity_bullet = robot.create_data().gravity(q), plant.gravity(q)
            assert np.abs(gravity_pin - gravity_bullet).max() <= 1e-8 * np.abs(gravity_pin).max()


@pytest.mark.parametrize("name", ["bare arm", "paper payload"])
def test_pd_gravity_rollout_matches_pinocchio_forward_dynamics(name, limits):
    """0.5 s of PD+g from a moving state: PyBullet and symplectic Euler on Pinocchio's ABA."""
    description = DESCRIPTIONS[name]
    robot = RobotModel(description)
    controller = PDGravity(robot, KP, KD)
    rng = np.random.default_rng(12)
    dt = 1e-3
    for _ in range(3):
        q0 = Q0 + rng.normal(0.0, 0.2, 7)
        dq0 = rng.normal(0.0, 0.3, 7)
        q_v = q0 + rng.normal(0.0, 0.1, 7)
        q, dq = q0.copy(), dq0.copy()
        worst = 0.0
        with PyBulletPlant(description, limits, dt=dt, q0=q0, dq0=dq0) as plant:
            for _ in range(500):
                plant.step(controller.torque(plant.q, plant.dq, q_v))
                tau = np.clip(controller.torque(q, dq, q_v), -limits.tau_max, limits.tau_max)
                dq = dq + robot.create_data().forward_dynamics(q, dq, tau) * dt
                q = q + dq * dt
                worst = max(worst, float(np.abs(q - plant.q).max()))
        assert worst < 1e-3
        assert np.linalg.norm(q - q0) > 0.05  # the robot did move


def test_default_damping_and_velocity_motors_are_off(paper_description, limits):
    with PyBulletPlant(paper_description, limits) as plant:
        for link in range(-1, pybullet.getNumJoints(plant.body, physicsClientId=plant.client)):
            info = pybullet.getDynamicsInfo(plant.body, link, physicsClientId=plant.client)
            assert info[6] == 0.0 and info[7] == 0.0, f"link {link} damping {info[6:8]}"
        # With exactly g(q) applied the arm must not move at all (no motor holds or brakes it).
        robot = RobotModel(paper_description)
        plant.reset(Q0, np.full(7, 0.1))
        kinetic_start = robot.create_data().kinetic_energy(plant.q, plant.dq)
        for _ in range(50):
            plant.step(robot.create_data().gravity(plant.q))
        kinetic_end = robot.create_data().kinetic_energy(plant.q, plant.dq)
        assert kinetic_end == pytest.approx(kinetic_start, rel=2e-2)


def test_torque_is_saturated_and_reported(paper_description, limits):
    with PyBulletPlant(paper_description, limits, q0=Q0) as plant:
        command = np.array([200.0, -200.0, 0.0, 0.0, 30.0, 0.0, -1.0])
        applied, reflexes = plant.step(command)
        np.testing.assert_allclose(applied, [87.0, -87.0, 0.0, 0.0, 12.0, 0.0, -1.0])
        assert [r.kind for r in reflexes] == ["torque"]
        assert reflexes[0].joint == 1 and reflexes[0].value == 200.0 and reflexes[0].limit == 87.0
        assert plant.monitor.max_violation["torque"] == pytest.approx(113.0)


def test_speed_and_range_reflexes(paper_description, limits):
    robot = RobotModel(paper_description)
    q = Q0.copy()
    q[3] = limits.q_max[3] + 0.01
    dq = np.zeros(7)
    dq[6] = 2.7
    with PyBulletPlant(paper_description, limits, q0=q, dq0=dq) as plant:
        _, reflexes = plant.step(robot.create_data().gravity(plant.q))
        kinds = {r.kind: r for r in reflexes}
        assert kinds["joint_position"].joint == 4
        assert kinds["joint_velocity"].joint == 7
        assert plant.monitor.max_violation["joint_velocity"] == pytest.approx(2.7 - 2.61)


def test_time_counts_steps_exactly(paper_description, limits):
    """plant.t is steps · dt, not a running sum of dt, so it equals the loop's tick time k · dt."""
    robot = RobotModel(paper_description)
    steps = 1500
    with PyBulletPlant(paper_description, limits, q0=Q0) as plant:
        accumulated = 0.0
        for k in range(1, steps + 1):
            plant.step(robot.create_data().gravity(plant.q))
            accumulated += plant.dt
            assert plant.t == k * plant.dt
        assert accumulated != steps * plant.dt  # a running sum has drifted by now (1.4999999999999456 s)
        # A reflex raised at the next step carries the tick time k · dt, bit for bit.
        _, reflexes = plant.step(np.full(7, 200.0))
        assert reflexes and all(r.t == steps * plant.dt for r in reflexes)
        plant.reset(Q0, t=2.0)
        plant.step(robot.create_data().gravity(plant.q))
        assert plant.t == 2.0 + plant.dt


def test_ee_twist_matches_model(paper_description, limits):
    robot = RobotModel(paper_description)
    rng = np.random.default_rng(13)
    with PyBulletPlant(paper_description, limits) as plant:
        for q in random_configurations(limits, 5, seed=13):
            dq = rng.normal(size=7)
            plant.reset(q, dq)
            np.testing.assert_allclose(plant.ee_twist(), robot.create_data().ee_twist(q, dq), atol=1e-9)


def test_bad_plant_arguments(paper_description, limits):
    with pytest.raises(ParameterError, match=r"^dt: must be > 0"):
        PyBulletPlant(paper_description, limits, dt=0.0)
    with pytest.raises(ParameterError, match=r"^q0: expected 7 values"):
        PyBulletPlant(paper_description, limits, q0=np.zeros(3))
    with PyBulletPlant(paper_description, limits) as plant, pytest.raises(FloatingPointError, match="non-finite"):
        plant.step(np.full(7, np.nan))
