"""The plant's effects one by one: Gaz et al.'s friction, libfranka's filter and rate limiter,
the delay and lost packets, sensing, and perturbed inertials that stay physical."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from ergsim import checks
from ergsim.robot import PandaDescription, RobotModel
from ergsim.robot.perturbation import PlantDescription, link_inertials, perturbed_inertials
from ergsim.sim.friction import GAZ2019_PHI1, GAZ2019_PHI2, GAZ2019_PHI3, JointFriction
from ergsim.sim.plant import PyBulletPlant
from ergsim.sim.sensing import Sensing
from ergsim.sim.status import COMMUNICATION_REFLEX, MAX_LOST_PACKETS
from ergsim.sim.torque_interface import TorqueInterface, lowpass_gain
from tests.conftest import PAPER_PAYLOAD, Q0

DT = 1e-3


def test_gaz_friction_is_the_formula_at_sampled_speeds_and_opposes_motion() -> None:
    friction = JointFriction.gaz2019(viscous=np.full(7, 0.1))
    rng = np.random.default_rng(3)
    for dq in rng.uniform(-2.5, 2.5, (200, 7)):
        tau = friction.torque(dq)
        for i in range(7):
            phi1, phi2, phi3 = GAZ2019_PHI1[i], GAZ2019_PHI2[i], GAZ2019_PHI3[i]
            expected = phi1 / (1 + np.exp(-phi2 * (dq[i] + phi3))) - phi1 / (1 + np.exp(-phi2 * phi3)) + 0.1 * dq[i]
            assert tau[i] == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert np.all(tau * dq > 0.0)  # the plant subtracts it: it always opposes the motion
    assert np.array_equal(friction.torque(np.zeros(7)), np.zeros(7))
    assert JointFriction.gaz2019(scale=0.5).torque(np.full(7, 0.3)) == pytest.approx(
        0.5 * JointFriction.gaz2019().torque(np.full(7, 0.3))
    )


def test_the_plant_applies_friction_against_the_motion(limits) -> None:
    """One step of the same command from the same moving state, with and without friction:
    the velocity differs by −dt M(q)⁻¹ τ_f(q̇)."""
    description = PandaDescription(hand=False, payload=PAPER_PAYLOAD)
    dq0 = np.array([0.4, -0.3, 0.5, 0.2, -0.6, 0.3, 0.8])
    friction = JointFriction.gaz2019()
    velocities = []
    for with_friction in (False, True):
        with PyBulletPlant(description, limits, q0=Q0, dq0=dq0, friction=friction if with_friction else None) as plant:
            tau = plant.gravity(Q0)
            applied, _ = plant.step(tau)
            assert np.array_equal(applied, tau)  # the motors' torque; friction acts in the joints
            velocities.append(plant.dq)
            mass = plant.mass_matrix(Q0)
    expected = -DT * np.linalg.solve(mass, friction.torque(dq0))
    np.testing.assert_allclose(velocities[1] - velocities[0], expected, rtol=1e-6, atol=1e-9)
    assert np.dot(velocities[1] - velocities[0], mass @ dq0) < 0.0  # it takes energy out


def _step_response(interface: TorqueInterface, ticks: int, step: np.ndarray) -> np.ndarray:
    """The torque the joints get: the command 0 at the first tick, ``step`` from then on."""
    out = [interface.send(np.zeros(7), 0.0)[0]]
    out += [interface.send(step, k * DT)[0] for k in range(1, ticks)]
    return np.array(out)


def test_lowpass_and_rate_limit_follow_libfranka_on_a_step() -> None:
    step = np.array([0.5, 5.0, -5.0, 20.0, -0.2, 3.0, 1.0])  # Nm
    gain = lowpass_gain(DT, 100.0)
    assert gain == pytest.approx(1e-3 / (1e-3 + 1 / (2 * np.pi * 100)))
    filtered = _step_response(TorqueInterface(DT, cutoff_hz=100.0), 30, step)
    k = np.arange(30)[:, None]
    np.testing.assert_allclose(filtered, step * (1 - (1 - gain) ** k), rtol=1e-12, atol=1e-12)

    limited = _step_response(TorqueInterface(DT, rate_limit=True), 30, step)
    np.testing.assert_allclose(limited, np.sign(step) * np.minimum(np.abs(step), k * 1.0), atol=1e-12)

    both = _step_response(TorqueInterface(DT, cutoff_hz=100.0, rate_limit=True), 30, step)
    expected = [np.zeros(7)]
    for _ in range(29):  # the filter first, then the limiter, both against the last torque sent
        last = expected[-1]
        u = gain * step + (1 - gain) * last
        expected.append(last + np.clip(u - last, -1.0, 1.0))
    np.testing.assert_allclose(both, np.array(expected), atol=1e-12)
    assert np.any(np.abs(np.diff(both, axis=0)) > 1.0 - 1e-9)  # the limiter did act


def test_the_command_reaches_the_joints_one_tick_late_and_a_lost_one_keeps_the_torque() -> None:
    step = np.full(7, 2.0)
    delayed = _step_response(TorqueInterface(DT, delay_ticks=1), 5, step)
    np.testing.assert_array_equal(delayed[:2], np.zeros((2, 7)))
    np.testing.assert_array_equal(delayed[2:], np.tile(step, (3, 1)))

    interface = TorqueInterface(DT, packet_loss=0.5, rng=np.random.default_rng(1))
    applied, lost_before = [], []
    for k in range(200):
        lost_before.append(interface.lost_total)
        applied.append(interface.send(np.full(7, float(k)), k * DT)[0].copy())
    lost = np.diff([*lost_before, interface.lost_total]) > 0
    assert 60 < lost.sum() < 140
    for k in range(1, 200):  # each tick: its own command, or the last one that arrived
        assert applied[k][0] == (applied[k - 1][0] if lost[k] else k)


def test_more_than_20_lost_packets_in_a_row_is_the_communication_reflex() -> None:
    interface = TorqueInterface(DT, packet_loss=0.999, rng=np.random.default_rng(0))
    interface.send(np.ones(7), 0.0)  # the first command is what the robot holds (its packet is lost too)
    reflexes = []
    for k in range(1, 40):
        torque, reflex = interface.send(np.full(7, 5.0), k * DT)
        np.testing.assert_array_equal(torque, np.ones(7))
        if reflex is not None:
            reflexes.append((k, reflex))
    assert len(reflexes) == 1
    k, reflex = reflexes[0]
    assert reflex.kind == COMMUNICATION_REFLEX and reflex.value == MAX_LOST_PACKETS + 1
    assert k == MAX_LOST_PACKETS and reflex.t == pytest.approx(k * DT) and interface.lost_in_a_row == 40


def test_sensing_is_seeded_quantised_and_differentiates_the_measured_q() -> None:
    q = np.linspace(-1.0, 1.0, 7)
    noise = np.full(7, 1e-3)

    def samples(seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
        sensing = Sensing(DT, noise, quantization=1e-4, rng=np.random.default_rng(seed))
        return [sensing.measure(q + 0.001 * k, np.zeros(7)) for k in range(50)]

    first, again, other = samples(5), samples(5), samples(6)
    assert all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) for a, b in zip(first, again, strict=True))
    assert not np.array_equal(first[3][0], other[3][0])
    for k in range(1, 50):
        q_m, dq_m = first[k]
        np.testing.assert_allclose(q_m / 1e-4, np.round(q_m / 1e-4), atol=1e-6)
        np.testing.assert_allclose(dq_m, (q_m - first[k - 1][0]) / DT, rtol=1e-12)
    errors = np.array([s[0] - (q + 0.001 * k) for k, s in enumerate(first)])
    assert 0.5e-3 < errors.std() < 1.5e-3
    exact = Sensing(DT, np.zeros(7), finite_difference=False)
    q_m, dq_m = exact.measure(q, np.ones(7))
    assert np.array_equal(q_m, q) and np.array_equal(dq_m, np.ones(7))


@pytest.mark.parametrize("hand", [False, True])
def test_perturbed_inertials_stay_physical_and_load_in_both_simulators(hand: bool, limits) -> None:
    description = PandaDescription(hand=hand, payload=PAPER_PAYLOAD)
    nominal = {i.link: i for i in link_inertials(description.urdf)}
    for seed in range(20):
        perturbed = perturbed_inertials(description, 0.3, np.random.default_rng(seed))
        assert {i.link for i in perturbed} == set(nominal) - {"payload"}
        for inertial in perturbed:
            assert inertial.mass > 0.0
            i = inertial.inertia
            entries = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
            checks.inertia_tensor(inertial.link, entries)  # positive semi-definite, triangle inequality
            assert np.all(np.linalg.eigvalsh(inertial.inertia) > 0.0)
            # Wensing et al.'s full physical consistency: the 4x4 pseudo-inertia is positive definite
            m, c = inertial.mass, inertial.com
            second = 0.5 * np.trace(i) * np.eye(3) - i + m * np.outer(c, c)
            pseudo = np.block([[second, m * c[:, None]], [m * c[None, :], np.array([[m]])]])
            assert np.all(np.linalg.eigvalsh(pseudo) > 0.0)
            assert inertial.mass != nominal[inertial.link].mass
    plant_description = PlantDescription(hand=hand, payload=PAPER_PAYLOAD, inertials=perturbed)
    loaded = {i.link: i for i in link_inertials(plant_description.urdf)}
    for inertial in perturbed:
        assert loaded[inertial.link].mass == inertial.mass
        np.testing.assert_array_equal(loaded[inertial.link].inertia, inertial.inertia)
    assert loaded["payload"].mass == nominal["payload"].mass
    model = RobotModel(plant_description)
    with PyBulletPlant(plant_description, limits, q0=Q0) as plant:
        info = pybullet.getDynamicsInfo(plant.body, plant.link_indices["panda_link3"], physicsClientId=plant.client)
        assert info[0] == pytest.approx(loaded["panda_link3"].mass)
        gravity = model.create_data().gravity(Q0)
        np.testing.assert_allclose(plant.gravity(Q0), gravity, rtol=1e-8, atol=1e-8)
    assert perturbed_inertials(description, 0.0, np.random.default_rng(0)) == ()
    assert PlantDescription(hand=hand, payload=PAPER_PAYLOAD).urdf == description.urdf


def test_the_effects_refuse_bad_parameters_in_code_too() -> None:
    from ergsim.errors import ParameterError

    for kwargs in ({"cutoff_hz": 1000.0}, {"cutoff_hz": 0.0}, {"delay_ticks": -1}, {"packet_loss": 1.0}):
        with pytest.raises(ParameterError):
            TorqueInterface(DT, **kwargs)
    with pytest.raises(ParameterError, match="phi1"):
        JointFriction(-np.ones(7), np.ones(7), np.zeros(7), np.zeros(7))
    with pytest.raises(ParameterError, match="q_noise"):
        Sensing(DT, -np.ones(7))
