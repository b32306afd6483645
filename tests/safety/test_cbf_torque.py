"""The torque-level CBF: its kinematics and barrier derivatives against finite differences of the
model, the QP's solution against its rows, the people's closing speed between perception
samples, infeasible ticks, and a closed-loop run on the real plant that keeps a wall."""

import numpy as np
import pytest

from ergsim.errors import ParameterError
from ergsim.robot.limits import DDQ_MAX
from ergsim.robot.model import RobotData
from ergsim.safety.cbf_torque import BodyMotion, TorqueBarrierFilter, TorqueBarrierParameters, TorqueBarriers
from ergsim.safety.pairs import PairWatch
from tests.safety.helpers import LIMITS, Q0, hand, panda, sphere

DQ = np.array([0.4, -0.3, 0.5, 0.6, -0.8, 0.7, 1.1])  # rad/s: every joint moves


def _clearances(data: RobotData, obstacles, q) -> np.ndarray:
    points = data.body_points(q)
    return np.concatenate([o.clearances(points) for o in obstacles])


def test_the_body_motion_is_the_models_points_jacobians_and_dynamics():
    robot = panda()
    data = robot.create_data()
    motion = BodyMotion(robot)
    motion.compute(Q0, DQ)
    np.testing.assert_allclose(motion.points, data.body_points(Q0), atol=1e-12)
    np.testing.assert_allclose(motion.jacobians, data.body_jacobians(Q0), atol=1e-12)
    np.testing.assert_allclose(motion.velocities, data.body_jacobians(Q0) @ DQ, atol=1e-12)
    # J̇ q̇: the derivative of J(q) q̇ along q(t) = q + t q̇, by central differences.
    eps = 1e-6
    ahead, behind = data.body_jacobians(Q0 + eps * DQ) @ DQ, data.body_jacobians(Q0 - eps * DQ) @ DQ
    np.testing.assert_allclose(motion.drifts, (ahead - behind) / (2 * eps), atol=1e-6)
    np.testing.assert_allclose(motion.minv, np.linalg.inv(data.mass_matrix(Q0)), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(motion.nle, data.nonlinear_effects(Q0, DQ), atol=1e-10)
    twist = data.ee_twist(Q0, DQ)
    np.testing.assert_allclose(motion.velocities[robot.nq], twist[:3], atol=1e-12)
    np.testing.assert_allclose(motion.angular_velocity, twist[3:], atol=1e-12)


def test_the_barriers_derivatives_are_those_of_the_clearance_along_the_motion():
    robot = panda()
    data = robot.create_data()
    obstacles = [sphere(robot, hand(robot) + [0.15, 0.05, -0.05]), sphere(robot, [0.3, -0.4, 0.3], name="other")]
    barriers = TorqueBarriers(robot, obstacles, [False, False])
    h, gradient, dh, drift = barriers.evaluate(Q0, DQ, 0.0)
    clearance = _clearances(data, obstacles, Q0)
    np.testing.assert_allclose(h, clearance - 0.01, atol=1e-12)
    pairs = PairWatch(robot, obstacles, [False, False]).evaluate(Q0, 0.0)
    np.testing.assert_allclose(gradient, pairs.gradient, atol=1e-5)
    np.testing.assert_allclose(dh, gradient @ DQ, atol=1e-12)  # static: ḣ = ∇h q̇
    # d = q̇ᵀ ∇²h q̇: the second derivative of h along q(t) = q + t q̇.
    eps = 1e-4
    second = (
        _clearances(data, obstacles, Q0 + eps * DQ) - 2 * clearance + _clearances(data, obstacles, Q0 - eps * DQ)
    ) / eps**2
    np.testing.assert_allclose(drift, second, rtol=1e-3, atol=1e-4)
    # ... so that h(t) ≈ h + t ḣ + ½ t² (∇h q̈ + d) along a motion with an acceleration too.
    ddq = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0, -4.0])
    t = 1e-3
    q_t = Q0 + t * DQ + 0.5 * t * t * ddq
    predicted = clearance + t * dh + 0.5 * t * t * (gradient @ ddq + drift)
    np.testing.assert_allclose(_clearances(data, obstacles, q_t), predicted, atol=1e-8)


def test_a_persons_closing_speed_is_measured_between_their_samples_and_held():
    robot = panda()
    centre = hand(robot) + [0.3, 0.0, 0.0]
    ball = sphere(robot, centre)
    barriers = TorqueBarriers(robot, [ball], [True])
    _, _, dh, _ = barriers.evaluate(Q0, np.zeros(7), 0.0)
    np.testing.assert_array_equal(dh, 0.0)  # nothing seen move yet
    # The perceived part moves once per 10 ms (100 Hz) towards the hand at 0.5 m/s; the filter ticks at 1 kHz.
    speed = 0.5
    for k in range(1, 31):
        t = k * 1e-3
        if k % 10 == 0:
            ball.move(centre - [speed * t, 0.0, 0.0])
        _, _, dh, _ = barriers.evaluate(Q0, np.zeros(7), t)
        if k >= 10:
            # The hand's pair closes at the part's speed along their normal (x here, up to the segment's direction).
            assert dh.min() == pytest.approx(-speed, rel=0.05), k
    # A lost sample: the next move covers 20 ms, the speed stays the part's.
    ball.move(centre - [speed * 0.05, 0.0, 0.0])
    _, _, dh, _ = barriers.evaluate(Q0, np.zeros(7), 0.05)
    assert dh.min() == pytest.approx(-speed, rel=0.05)


def _filter(robot, obstacles, **parameters) -> TorqueBarrierFilter:
    return TorqueBarrierFilter(
        robot, LIMITS, obstacles, [False] * len(obstacles), TorqueBarrierParameters(**parameters), 1000.0
    )


def test_far_from_every_barrier_the_filter_passes_the_nominal_torque():
    robot = panda()
    layer = _filter(robot, [sphere(robot, [3.0, 3.0, 3.0])])
    gravity = robot.create_data().gravity(Q0)
    nominal = gravity + np.array([2.0, -2.0, 1.0, 1.0, 0.1, -0.1, 0.02])  # within q̈_max too
    tau, step = layer.filter(0.0, Q0, np.zeros(7), Q0 + 0.1, nominal)
    np.testing.assert_allclose(tau, nominal, atol=1e-6)
    assert step.delta == 1.0 and not step.events
    np.testing.assert_array_equal(step.q_v, Q0 + 0.1)
    assert set(step.terms) == {"ball"} and step.compute_ms["total"] > 0


def test_near_a_barrier_the_filtered_torque_meets_every_row_and_the_limits():
    robot = panda()
    data = robot.create_data()
    ball = sphere(robot, hand(robot) + [0.22, 0.0, 0.0])  # h ≈ 3 cm (the hand's capsule and the payload)
    alpha1, alpha0 = 20.0, 100.0
    layer = _filter(robot, [ball], alpha1=alpha1, alpha0=alpha0)
    barriers = TorqueBarriers(robot, [ball], [False])
    pairs = PairWatch(robot, [ball], [False]).evaluate(Q0, 0.0)
    towards = -pairs.gradient[int(np.argmin(pairs.clearance))]
    dq = 0.5 * towards / np.linalg.norm(towards)  # moving into the ball
    nominal = data.gravity(Q0) + 40.0 * towards / np.linalg.norm(towards)
    tau, step = layer.filter(0.0, Q0, dq, Q0, nominal)
    assert step.delta == 1.0
    assert np.all(np.abs(tau) <= LIMITS.tau_max + 1e-9)
    ddq = np.linalg.solve(data.mass_matrix(Q0), tau - data.nonlinear_effects(Q0, dq))
    h, gradient, dh, drift = barriers.evaluate(Q0, dq, 0.0)
    assert np.all(gradient @ ddq + drift + alpha1 * dh + alpha0 * h >= -1e-4)
    assert not np.allclose(tau, nominal, atol=1e-3)  # the nominal torque would have broken a row
    free = np.linalg.solve(data.mass_matrix(Q0), nominal - data.nonlinear_effects(Q0, dq))
    assert np.any(gradient @ free + drift + alpha1 * dh + alpha0 * h < 0)
    # Joint and end-effector speed rows: the speeds' barriers hold at the filtered acceleration.
    rate, keep = 50.0, 0.95
    assert np.all(ddq <= rate * (keep * LIMITS.dq_max - dq) + 1e-6)
    assert np.all(ddq >= -rate * (keep * LIMITS.dq_max + dq) - 1e-6)
    assert step.terms["ball"] == pytest.approx(float(h.min()))


def test_the_joint_range_barrier_brakes_a_joint_heading_for_its_limit():
    robot = panda()
    data = robot.create_data()
    layer = _filter(robot, [])
    q = Q0.copy()
    q[3] = -0.2  # joint 4, 0.13 rad from q_max = -0.0698
    dq = np.zeros(7)
    dq[3] = 0.6  # rad/s towards it: the barrier asks q̈₄ ≤ −3.98 rad/s² (Franka's q̈_max: 12.5)
    tau, step = layer.filter(0.0, q, dq, q, data.gravity(q))
    ddq = np.linalg.solve(data.mass_matrix(q), tau - data.nonlinear_effects(q, dq))
    h = LIMITS.q_max[3] - 0.05 - q[3]
    assert -ddq[3] - 20.0 * dq[3] + 100.0 * h >= -1e-6
    assert ddq[3] < -3.9 and step.delta == 1.0 and step.terms == {}


def test_an_infeasible_qp_applies_the_least_violation_torque_and_is_an_event():
    robot = panda()
    # Deep inside a ball: h ≈ −0.3 m asks for more than the torque limits give (no rate bound:
    # else the relaxed tick's braking torque could not be left at once when the ball is gone).
    layer = _filter(robot, [sphere(robot, hand(robot), radius=0.3)], torque_rate=None)
    gravity = robot.create_data().gravity(Q0)
    tau, first = layer.filter(0.0, Q0, np.zeros(7), Q0, gravity)
    assert first.delta == 0.0
    assert [e.kind for e in first.events] == ["cbf_torque_infeasible"]
    assert first.events[0].level == "warning" and first.events[0].data["slack"] > 0
    assert np.all(np.abs(tau) <= LIMITS.tau_max + 1e-9)
    _, second = layer.filter(0.001, Q0, np.zeros(7), Q0, gravity)
    assert second.events == [] and second.delta == 0.0  # one event per stretch
    assert layer.infeasible_ticks == 2
    # Out of it again: feasible, one event.
    layer.barriers.obstacles[0].move(hand(robot) + [2.0, 0.0, 0.0])
    _, third = layer.filter(0.002, Q0, np.zeros(7), Q0, gravity)
    assert third.delta == 1.0 and [e.kind for e in third.events] == ["cbf_torque_feasible"]


def test_the_torque_moves_at_most_the_rate_bound_per_tick():
    robot = panda()
    data = robot.create_data()
    far = [sphere(robot, [3.0, 3.0, 3.0])]
    layer = _filter(robot, far, torque_rate=1000.0, acceleration_scale=None)
    gravity = data.gravity(Q0)
    first, _ = layer.filter(0.0, Q0, np.zeros(7), Q0, gravity)
    np.testing.assert_allclose(first, gravity, atol=1e-6)  # the first tick: nothing sent before
    jump = gravity + np.array([30.0, -20.0, 10.0, 5.0, 0.2, -0.2, 0.05])  # a reference step's PD torque
    second, _ = layer.filter(0.001, Q0, np.zeros(7), Q0 + 0.2, jump)
    assert np.all(np.abs(second - first) <= 1.0 + 1e-9)  # 1000 Nm/s × 1 ms
    assert np.max(np.abs(second - first)) > 0.99  # ... and it goes as far as it may
    free = _filter(robot, far, torque_rate=None, acceleration_scale=None)
    np.testing.assert_allclose(free.filter(0.0, Q0, np.zeros(7), Q0, jump)[0], jump, atol=1e-6)
    # With Franka's acceleration limits (the default) the same jump is cut to q̈_max.
    bounded, _ = _filter(robot, far, torque_rate=None).filter(0.0, Q0, np.zeros(7), Q0, jump)
    ddq = np.linalg.solve(data.mass_matrix(Q0), bounded - data.nonlinear_effects(Q0, np.zeros(7)))
    assert np.all(np.abs(ddq) <= np.array(DDQ_MAX) + 1e-6) and np.max(np.abs(ddq) / np.array(DDQ_MAX)) > 0.999


def test_parameters_with_complex_roots_are_refused():
    with pytest.raises(ParameterError, match="complex roots"):
        TorqueBarrierParameters(alpha1=10.0, alpha0=100.0)
    TorqueBarrierParameters(alpha1=20.0, alpha0=100.0)  # a double root: critically damped


def test_a_closed_loop_run_keeps_the_wall_and_franka_s_limits(tmp_path):
    """The Exp. 3 wall and a step behind it (qB) on the real PyBullet plant: the filter stops the
    arm at the barrier, sends no torque beyond τ_max, reaches no reflex, logs q_v = q_r, and the
    arm settles where the filter holds it (time to reach: where q ends at rest)."""
    from ergsim.scenario import load_scenario
    from ergsim.simulation import simulate
    from tests.runs import wall_scenario_text

    path = tmp_path / "wall.yaml"
    path.write_text(wall_scenario_text("wall", "torque CBF test, the Exp. 3 wall", 4.0))  # at rest by ~3.4 s
    summary = simulate(load_scenario(path, ["safety.method=cbf_torque"])).to_json()
    assert summary["status"] == "completed"
    assert summary["max_violation"]["wall"] == 0.0
    assert summary["min_clearance"]["wall"] >= 0.01 - 1e-4  # h = D − δ ≥ 0, to the solver's tolerance
    assert all(summary["max_violation"][kind] == 0.0 for kind in ("torque", "joint_velocity", "ee_linear_velocity"))
    assert summary["reflexes"] == []
    assert summary["final_error"]["qr_qv"] == 0.0 and summary["final_error"]["qr_q"] > 0.1  # qB is behind the wall
    assert summary["time_to_settle_s"] is not None and summary["kernel"] is None  # at rest short of qB
    assert summary["time_to_reach_s"] is None and not summary["reached"]
    assert "torque filter" in summary["end_short"]["reason"]
    assert summary["erg_compute_ms"]["p50"] > 0  # one record per 1 kHz tick
