"""The terminal sets of the robot's own limits: Γ_q (joint range) and the linearised tail (speeds
and torques), checked against the closed loop itself on the real model."""

import numpy as np
import pytest
from scipy.linalg import expm

from ergsim.erg.constraints.terminal_limits import (
    LinearisedTail,
    TerminalJointRangeConstraint,
    TerminalSpeedConstraint,
    TerminalTorqueConstraint,
    joint_range_gamma,
)
from ergsim.erg.prediction import Predictor
from tests.conftest import KD, KP, Q0
from tests.erg.helpers import hand_built_prediction


def closed_loop(robot, q, dq, q_v, seconds: float, dt: float = 5e-4):
    """PD + g with q_v held on the model: the trajectory (q, dq) of a long, fine rollout."""
    predictor = Predictor(robot, KP, KD, dt=dt, steps=round(seconds / dt))
    prediction = predictor.predict(q, dq, q_v)
    assert prediction.valid
    return prediction


def energy(robot, q, dq, q_v) -> float:
    """V(q, q̇, q_v) of eq. (42), J."""
    e = q_v - q
    return robot.create_data().kinetic_energy(q, dq) + 0.5 * float(e @ (KP * e))


def test_gamma_is_the_binding_joints_spring_energy(limits):
    q_v = np.array(Q0)
    q_v[3] = limits.q_min[3] + 0.12  # joint 4, 0.12 rad from its lower end
    expected = 0.5 * KP[3] * 0.12**2
    assert joint_range_gamma(q_v, limits.q_min, limits.q_max, KP) == pytest.approx(expected, rel=1e-12)
    q_v[3] = limits.q_min[3] - 0.01  # beyond the range: no slack
    assert joint_range_gamma(q_v, limits.q_min, limits.q_max, KP) == 0.0


def test_margin_is_gamma_less_the_terminal_energy(limits):
    constraint = TerminalJointRangeConstraint(limits.q_min, limits.q_max, KP, kappa=7.5)
    q_v = np.array(Q0)
    prediction = hand_built_prediction(q_v=q_v, terminal_energy=2.0)
    assert constraint.margin(prediction) == pytest.approx(constraint.gamma(q_v) - 2.0, rel=1e-12)
    assert constraint.steady_state_margin(None) == np.inf


def test_no_joint_leaves_its_range_from_a_state_inside_the_set(robot, limits):
    """From random states with V ≤ Γ_q(q_v) (q_v near a limit, the energy split at random between
    the springs and the motion), 3 s of the closed loop on the model never leave the range; at
    four times Γ_q the same draw does leave it (the set is not vacuous)."""
    rng = np.random.default_rng(71)
    left_outside = 0
    for _ in range(12):
        j = int(rng.integers(7))
        q_v = np.clip(np.array(Q0) + rng.uniform(-0.3, 0.3, 7), limits.q_min + 0.2, limits.q_max - 0.2)
        lower = rng.uniform() < 0.5
        q_v[j] = (limits.q_min[j] if lower else limits.q_max[j]) + (1 if lower else -1) * rng.uniform(0.1, 0.2)
        gamma = joint_range_gamma(q_v, limits.q_min, limits.q_max, KP)
        # a state moving towards that limit, scaled so that V = 0.98 Γ_q
        dq = np.zeros(7)
        dq[j] = -1.0 if lower else 1.0
        e = np.zeros(7)
        e[j] = 0.3 * (-1.0 if lower else 1.0)
        q = q_v + e * rng.uniform(0.0, 1.0)
        scale = np.sqrt(0.98 * gamma / energy(robot, q_v + (q - q_v), dq, q_v)) if gamma > 0 else 0.0
        for factor, inside in ((scale, True), (2.0 * scale, False)):
            q0 = q_v + (q - q_v) * factor
            dq0 = dq * factor
            motion = closed_loop(robot, q0, dq0, q_v, 3.0)
            excess = np.maximum(limits.q_min - motion.q, motion.q - limits.q_max).max()
            if inside:
                assert energy(robot, q0, dq0, q_v) <= gamma * (1 + 1e-9)
                assert excess <= 1e-6, (j, q_v.tolist(), excess)
            else:
                left_outside += excess > 0
    assert left_outside >= 6


def closed_loop_matrix(data, q_v) -> np.ndarray:
    """A = [[0, I], [−M⁻¹K_P, −M⁻¹K_D]] at q_v, M = M(q_v)."""
    mass = data.mass_matrix(q_v)
    zero, one = np.zeros((7, 7)), np.eye(7)
    return np.block([[zero, one], [-np.linalg.solve(mass, np.diag(KP)), -np.linalg.solve(mass, np.diag(KD))]])


def linear_peaks(data, q_v, x0, seconds: float = 3.0, dt: float = 0.002) -> np.ndarray:
    """The peaks of |q̇_j|, ‖ṗ_e‖, ‖ω_e‖ and |τ_j| of the closed loop linearised at q_v from x0 =
    [q − q_v, q̇], by its exact transition matrix over ``seconds``; τ = g(q_v) + (G − K_P)(q − q_v)
    − K_D q̇, the PD + g torque with g linearised (G = ∂g/∂q at q_v)."""
    n = 7
    step = expm(closed_loop_matrix(data, q_v) * dt)
    jacobian = data.ee_jacobian(q_v)
    gravity, stiffness = data.gravity(q_v), data.gravity_derivative(q_v) - np.diag(KP)
    x = np.array(x0, dtype=float)
    peak = np.zeros(2 * n + 2)
    for _ in range(round(seconds / dt)):
        v = x[n:]
        torque = gravity + stiffness @ x[:n] - KD * v
        outputs = np.concatenate(
            [np.abs(v), [np.linalg.norm(jacobian[:3] @ v), np.linalg.norm(jacobian[3:] @ v)], np.abs(torque)]
        )
        peak = np.maximum(peak, outputs)
        x = step @ x
    return peak


def test_the_tail_bounds_the_linearised_motion(robot, limits):
    """Σ_m |c_m| ‖C w_m‖ bounds every speed and torque of the linear closed loop at q_v (exact
    matrix exponential, 3 s) from random states. From a state that excites the least damped mode pair
    alone it is twice that mode's output amplitude, which the motion comes within its decay over
    half a period of: the bound is loose only by adding the modes' amplitudes up, as if their
    peaks came together."""
    tail = LinearisedTail(robot, KP, KD)
    data = robot.create_data()
    rng = np.random.default_rng(72)
    n = 7
    for _ in range(8):
        q_v = rng.uniform(limits.q_min + 0.3, limits.q_max - 0.3)
        x0 = np.concatenate([rng.normal(size=n) * 0.1, rng.normal(size=n) * 0.5])
        bounds = tail.bounds(q_v, q_v + x0[:n], x0[n:])
        assert np.all(linear_peaks(data, q_v, x0) <= bounds * (1 + 1e-9))
        at_rest = tail.torque_bounds(q_v, q_v, np.zeros(n))  # no motion: the gravity torques alone
        np.testing.assert_allclose(at_rest, np.abs(data.gravity(q_v)), rtol=1e-12)
        eigenvalues, modes = np.linalg.eig(closed_loop_matrix(data, q_v))
        m = int(np.argmin(-eigenvalues.real / np.abs(eigenvalues)))  # the smallest damping ratio
        pair = 2.0 * np.real(modes[:, m]) * 0.2 / np.abs(modes[n:, m]).max()
        single = tail.speed_bounds(q_v, q_v + pair[:n], pair[n:])
        peaks = linear_peaks(data, q_v, pair)[: n + 2]
        ratio = -eigenvalues[m].real / abs(eigenvalues[m].imag)
        assert np.all(peaks <= single * (1 + 1e-9))
        assert peaks.max() >= np.exp(-np.pi * ratio) * single.max() * 0.999


def test_the_tail_bounds_the_closed_loop_after_the_horizon(robot, limits):
    """On the nonlinear closed loop (the model, q_v held), from states a 200 ms prediction ends
    in: the speeds of the next 3 s, and the PD + g torque's departure from g(q_v), stay within
    their linearised bounds plus 10 % (the linearisation's share, measured in
    docs/terminal-limits.md; the torques' at most 0.89 of it on these draws)."""
    tail = LinearisedTail(robot, KP, KD)
    data = robot.create_data()
    predictor = Predictor(robot, KP, KD, dt=0.001, steps=200)
    rng = np.random.default_rng(73)
    for _ in range(8):
        q = rng.uniform(limits.q_min + 0.4, limits.q_max - 0.4)
        q_v = q + rng.normal(size=7) * 0.3
        end = predictor.predict(q, np.zeros(7), q_v)
        bounds = tail.speed_bounds(q_v, end.q[-1], end.dq[-1])
        gravity = data.gravity(q_v)
        departure_bound = tail.torque_bounds(q_v, end.q[-1], end.dq[-1]) - np.abs(gravity)
        after = closed_loop(robot, end.q[-1], end.dq[-1], q_v, 3.0)
        twists = np.array([data.ee_twist(qk, dqk) for qk, dqk in zip(after.q[::10], after.dq[::10], strict=True)])
        peak = np.concatenate(
            [
                np.abs(after.dq).max(axis=0),
                [np.linalg.norm(twists[:, :3], axis=1).max(), np.linalg.norm(twists[:, 3:], axis=1).max()],
            ]
        )
        assert np.all(peak <= 1.1 * bounds + 1e-6), (peak / bounds).max()
        torques = np.array(
            [KP * (q_v - qk) - KD * dqk + data.gravity(qk) for qk, dqk in zip(after.q[::4], after.dq[::4], strict=True)]
        )
        departure = np.abs(torques - gravity).max(axis=0)
        assert np.all(departure <= 1.1 * departure_bound + 1e-6), (departure / departure_bound).max()


def test_speed_margin_and_steady_state(robot, limits):
    tail = LinearisedTail(robot, KP, KD)
    constraint = TerminalSpeedConstraint(tail, limits.dq_max, 1.7, 2.5, kappa=70.0)
    q_v = np.array(Q0)
    at_rest = hand_built_prediction(q_v=q_v, q=np.tile(q_v, (6, 1)), dq=np.zeros((6, 7)))
    assert constraint.margin(at_rest) == pytest.approx(min(limits.dq_max.min(), 1.7, 2.5))
    moving = hand_built_prediction(q_v=q_v, q=np.tile(q_v + 0.2, (6, 1)), dq=np.ones((6, 7)))
    bounds = tail.speed_bounds(q_v, q_v + 0.2, np.ones(7))
    limit = np.concatenate([limits.dq_max, [1.7, 2.5]])
    assert constraint.margin(moving) == pytest.approx((limit - bounds).min(), rel=1e-12)
    assert constraint.steady_state_margin(None) == min(limits.dq_max.min(), 1.7, 2.5)


def test_torque_margin_and_steady_state(robot, limits):
    tail = LinearisedTail(robot, KP, KD)
    constraint = TerminalTorqueConstraint(tail, limits.tau_max, kappa=9.0)
    q_v = np.array(Q0)
    gravity = np.abs(robot.create_data().gravity(q_v))
    at_rest = hand_built_prediction(q_v=q_v, q=np.tile(q_v, (6, 1)), dq=np.zeros((6, 7)))
    assert constraint.margin(at_rest) == pytest.approx((limits.tau_max - gravity).min(), rel=1e-9)
    moving = hand_built_prediction(q_v=q_v, q=np.tile(q_v + 0.2, (6, 1)), dq=np.ones((6, 7)))
    bounds = tail.torque_bounds(q_v, q_v + 0.2, np.ones(7))
    assert np.all(bounds > gravity)
    assert constraint.margin(moving) == pytest.approx((limits.tau_max - bounds).min(), rel=1e-12)
    assert constraint.steady_state_margin(robot.configuration(q_v)) == pytest.approx(
        (limits.tau_max - gravity).min(), rel=1e-12
    )
