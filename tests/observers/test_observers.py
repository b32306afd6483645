"""Each observer of the closed loop on its own, fed hand-made ticks of the real Panda model."""

from __future__ import annotations

import numpy as np
import pytest

from ergsim.erg.governor import GovernorStep
from ergsim.erg.prediction import Prediction
from ergsim.log import RunLog, read_log
from ergsim.observers import HumanMetrics, LogWriter, Measure, Progress, SafetyMetrics, SceneSampler
from ergsim.obstacles.sphere import SphereConstraint
from ergsim.obstacles.wall import WallConstraint
from ergsim.robot import PandaLimits
from ergsim.sim.loop import ControlTick
from ergsim.sim.reflexes import Reflex
from tests.conftest import Q0, QA

DT = 0.001


def tick(k: int, q=Q0, q_r=Q0, q_v=Q0, reflexes=(), ee_speed: float = 0.1) -> ControlTick:
    """Control tick k at the state q (rad), at rest, the end effector moving at ``ee_speed`` (m/s)."""
    zero = np.zeros(7)
    twist = np.array([ee_speed, 0.0, 0.0, 0.0, 0.0, 0.0])
    return ControlTick(k, k * DT, np.array(q), zero, np.array(q_r), np.array(q_v), zero, zero, list(reflexes), twist)


def step(delta: float, valid: bool = True, q_v=Q0) -> GovernorStep:
    nan = np.full((2, 8, 3), np.nan)
    prediction = Prediction(Q0, 0.002, np.zeros((2, 7)), np.zeros((2, 7)), np.zeros((1, 7)), nan, nan, 0.0, valid)
    return GovernorStep(
        q_v=np.array(q_v),
        delta=delta,
        terms={"torque": delta, "wall": delta},
        rho_att=np.zeros(7),
        rho_rep=np.zeros(7),
        step_fraction=0.0,
        predictions=1,
        compute_ms={"nf": 0.1, "prediction": 0.2, "margins": 0.1, "dsm": 0.3, "safeguard": 0.0, "total": 0.4},
        prediction=prediction,
    )


@pytest.fixture
def hand(robot) -> np.ndarray:
    return robot.create_data().joint_points(Q0)[7]


def test_measure_computes_each_quantity_once_per_tick_and_only_when_asked(robot, hand) -> None:
    ball = SphereConstraint("ball", hand + [0.0, 0.0, 0.3], 0.1, 150, 0.01, 0.4)
    measure = Measure(robot, [ball], {"head": SphereConstraint("head", hand, 0.1, 150, 0.01, 0.4)})
    first = tick(0)
    assert measure.mesh_clearances(first) == {}  # no mesh world
    assert "points" not in measure._cache
    clearances = measure.clearances(first)
    assert clearances["ball"] == float(ball.clearance(robot.create_data().joint_points(Q0)))
    assert measure.clearances(first) is clearances and measure.points(first) is measure.points(first)
    assert measure.perceived_clearances(first)["head"] < 0  # the head on the hand
    moved = tick(1, q=QA)
    assert measure.points(moved) is not measure.points(first)
    np.testing.assert_allclose(measure.points(moved), robot.create_data().joint_points(QA))


def test_safety_metrics_track_clearance_violation_errors_and_windows(robot, hand) -> None:
    points = robot.create_data().joint_points(Q0)
    ball = SphereConstraint("ball", hand + [0.0, 0.3, 0.0], 0.1, 150, 0.01, 0.4)
    outside = float(ball.clearance(points))
    measure = Measure(robot, [ball], {})
    metrics = SafetyMetrics(measure, [(0.002, 0.003)], clearance_every=10)
    metrics.on_erg(0.0, step(5.0))
    metrics.on_control(tick(0, q_r=QA))
    metrics.on_erg(0.001, step(0.0))
    metrics.on_control(tick(1, ee_speed=0.7))
    ball.move(hand + [0.0, 0.05, 0.0])  # now into the hand's link
    inside = float(ball.clearance(points))
    assert outside > 0.1 and inside < -0.03
    metrics.on_control(tick(2, ee_speed=0.3))
    metrics.on_control(tick(3, ee_speed=0.2))
    assert metrics.min_clearance["ball"] == inside
    assert metrics.obstacle_violation["ball"] == -inside
    assert metrics.max_error["qr_q"] == pytest.approx(np.linalg.norm(QA - Q0))
    assert metrics.delta_zero_ticks == 3 and metrics.max_speed_when_delta_zero == 0.7
    assert metrics.delta_stats() == (0.0, 0.5)
    (window,) = metrics.window_results()
    assert window.max_ee_speed == 0.3 and window.min_clearance["ball"] == inside
    assert window.max_error.qr_q == 0.0
    assert metrics.final_error(QA, Q0, Q0).qr_qv == pytest.approx(np.linalg.norm(QA - Q0))


def test_a_window_measures_holds_violations_standstill_and_how_far_the_robot_moved(robot, hand) -> None:
    ball = SphereConstraint("ball", hand + [0.0, 0.3, 0.0], 0.1, 150, 0.01, 0.4)
    metrics = SafetyMetrics(Measure(robot, [ball], {}), [(0.0015, 0.0095)], clearance_every=2, dt=DT)
    moved_q_v = np.array(Q0) + [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.04]
    for k in range(12):
        if k % 2 == 0:  # ERG ticks every 2 ms: q_v moves 0.04 rad at 4 ms, then Δ = 0 from 6 ms to 9 ms
            held = 6 <= k <= 9
            metrics.on_erg(k * DT, step(0.0 if held else 2.0, q_v=moved_q_v if k >= 4 else Q0))
        if k == 5:
            ball.move(hand)  # the ball on the hand from 5 ms: violated
        q = QA if k == 8 else Q0  # the robot elsewhere for one tick
        metrics.on_control(tick(k, q=q, q_r=QA, q_v=moved_q_v if k >= 4 else Q0, ee_speed=0.005 if k >= 7 else 0.2))
    (window,) = metrics.window_results()
    assert window.min_dsm == 0.0 and window.max_qv_drift == pytest.approx(0.04)
    assert window.delta_zero_time_s == pytest.approx(0.004) and window.longest_hold_s == pytest.approx(0.004)
    assert window.standstill_s == pytest.approx(0.003)  # held and slower than 0.01 m/s from 7 ms to 9 ms
    assert window.violation_time_s == pytest.approx(0.004)  # 5 ms to 9 ms but for 8 ms (the robot elsewhere)
    assert window.hold_delay_s == pytest.approx(0.001)  # violated at 5 ms, held at 6 ms
    assert window.max_ee_speed_violated == pytest.approx(0.2)
    assert window.min_error.qr_q == 0.0 and window.min_error.qr_qv == pytest.approx(np.linalg.norm(QA - Q0))
    data = robot.create_data()
    moved = np.linalg.norm(data.joint_points(QA)[7] - data.joint_points(Q0)[7])
    assert window.max_ee_displacement == pytest.approx(moved)
    # q_r = QA at every tick; the ball at the hand from 5 ms (the window's ERG ticks: 2, 4, 6, 8 ms)
    at_reference = float(ball.clearance(data.body_points(QA)))
    ball.move(hand + [0.0, 0.3, 0.0])
    assert window.min_reference_clearance == pytest.approx(
        min(at_reference, float(ball.clearance(data.body_points(QA))))
    )
    assert window.to_json()["hold_delay_s"] == pytest.approx(0.001)


def test_a_window_without_violation_or_erg_tick_has_nulls(robot) -> None:
    metrics = SafetyMetrics(Measure(robot, [], {}), [(0.0, 0.001)], clearance_every=10, dt=DT)
    metrics.on_control(tick(0))
    window = metrics.window_results()[0].to_json()
    assert window["hold_delay_s"] is None and window["max_ee_speed_violated"] is None and window["min_dsm"] is None
    assert window["min_reference_clearance"] is None and window["violation_time_s"] == 0.0


def test_human_metrics_count_episodes_and_what_the_erg_saw(robot, hand) -> None:
    true_head = SphereConstraint("operator_head", hand + [0.0, 0.0, 0.5], 0.1, 150, 0.01, 0.4)
    seen_head = SphereConstraint("operator_head", hand + [0.0, 0.0, 0.5], 0.1, 150, 0.01, 0.4)
    measure = Measure(robot, [true_head], {"operator_head": seen_head})
    human = HumanMetrics(measure, [], DT)
    for k in range(10):
        inside = 3 <= k < 6
        true_head.move(hand if inside else hand + [0.0, 0.0, 0.5])
        if k == 4:
            seen_head.move(hand)
            human.on_erg(k * DT, step(0.0))
        human.on_control(tick(k, ee_speed=0.1 * k))
    summary = human.result(0.01)
    (episode,) = summary.episodes
    assert (episode.start, episode.end) == (0.003, 0.005)
    assert episode.obstacles == ["operator_head"] and episode.max_depth == pytest.approx(0.1)
    assert episode.ee_speed_at_start == pytest.approx(0.3) and episode.max_ee_speed == pytest.approx(0.5)
    assert summary.violation_time_s == pytest.approx(0.003)
    assert summary.perceived_violation_ticks == 1 and summary.delta_zero_fraction_perceived == 1.0
    assert summary.delta_zero_fraction == pytest.approx(2 / 3)  # Δ = 0 from tick 4 on


def test_log_writer_writes_the_channels_and_events(tmp_path, robot, hand) -> None:
    wall = WallConstraint("wall", [1.0, 0.0, 0.0], 0.9, 100, 0.01, 0.25)
    measure = Measure(robot, [wall], {})
    path = tmp_path / "run.mcap"
    log = RunLog(path, "run", "name: run\n", None, {"ergsim": "test"}, constraint_names=["torque", "wall"],
                 obstacle_names=["wall"])  # fmt: skip
    references = {0: Q0, 1: Q0, 2: QA, 3: QA}
    writer = LogWriter(log, measure, PandaLimits(), lambda t: references[round(t / DT)], None, clearance_every=2)
    reflex = Reflex("torque", 0.002, 90.0, 87.0, 2)
    for k in range(4):
        writer.on_erg(k * DT, step(1.0 if k < 2 else 0.0))
        writer.on_control(tick(k, q_r=references[k], reflexes=[reflex] if k == 2 else []))
    log.close("completed")
    contents = read_log(path)
    assert len(contents.messages["/robot/joint_state"]) == 4 and len(contents.messages["/erg/state"]) == 4
    assert [m["t"] for m in contents.messages["/constraints/clearance"]] == [0.0, 0.002]
    clearance = contents.messages["/constraints/clearance"][0]["obstacles"]["wall"]["clearance"]
    assert clearance == pytest.approx(float(wall.clearance(robot.create_data().joint_points(Q0))))
    kinds = [(m["kind"], m["t"]) for m in contents.messages["/events"]]
    assert kinds == [("delta_zero", 0.002), ("reference_change", 0.002), ("reflex", 0.002)]


def test_scene_sampler_and_progress_run_at_their_rates(tmp_path, robot, hand) -> None:
    ball = SphereConstraint("ball", hand + [0.0, 0.0, 0.3], 0.1, 150, 0.01, 0.4)
    measure = Measure(robot, [ball], {})
    path = tmp_path / "scene.mcap"
    log = RunLog(path, "run", "name: run\n", None, {"ergsim": "test"}, obstacle_names=["ball"])
    sampler = SceneSampler(log, measure, [ball], every=50)
    shown = []
    progress = Progress(shown.append, every=50, dt=DT)
    for k in range(120):
        sampler.on_control(tick(k))
        progress.on_control(tick(k))
    log.close("completed")
    contents = read_log(path)
    assert [m["t"] for m in contents.messages["/scene"]] == [0.0, 0.05, 0.1]
    assert len(contents.messages["/tf"]) == 3
    assert shown == pytest.approx([0.001, 0.051, 0.101])


def test_safety_metrics_reduced_in_blocks_are_the_tick_by_tick_figures(robot, hand) -> None:
    """2500 ticks (over two block boundaries) of random states, the reference moving now and then,
    Δ = 0 at times and a tick with a NaN speed: every run-wide figure is what taking the ticks one
    at a time gives (Python's max and min, the norms of each tick's vectors), exactly."""
    from ergsim.observers.safety import BLOCK_TICKS

    rng = np.random.default_rng(7)
    wall = WallConstraint("wall", [0.0, 0.0, 1.0], -0.1, 150, 0.01, 0.4)
    ball = SphereConstraint("ball", hand, 0.1, 150, 0.01, 0.4)
    measure = Measure(robot, [wall, ball], {"ball": ball})
    metrics = SafetyMetrics(measure, [], clearance_every=10)
    data = robot.create_data()
    expected = {"qr_q": 0.0, "qr_qv": 0.0, "ee": 0.0, "zero_ticks": 0, "zero_speed": 0.0, "static": 0}
    least, deepest = {"wall": np.inf, "ball": np.inf}, {"wall": 0.0, "ball": 0.0}
    q_r = Q0.copy()
    changed_at, reach_t = 0.0, []
    ticks = 2 * BLOCK_TICKS + 500
    for k in range(ticks):
        delta = 0.0 if rng.random() < 0.2 else 1.0
        if k % 10 == 0:
            metrics.on_erg(k * DT, step(delta))
        if rng.random() < 0.01:
            q_r = Q0 + rng.normal(0.0, 0.3, 7)
            changed_at = k * DT
        q = Q0 + rng.normal(0.0, 0.4, 7)
        speed = np.nan if k == 1234 else float(rng.uniform(0.0, 2.0))
        current = tick(k, q=q, q_r=q_r, q_v=q_r + rng.normal(0.0, 0.1, 7), ee_speed=speed)
        metrics.on_control(current)
        expected["qr_q"] = max(expected["qr_q"], float(np.linalg.norm(current.q_r - current.q)))
        expected["qr_qv"] = max(expected["qr_qv"], float(np.linalg.norm(current.q_r - current.q_v)))
        expected["ee"] = max(expected["ee"], float(np.linalg.norm(current.ee_twist[:3])))
        if metrics.delta <= 0.0:
            expected["zero_ticks"] += 1
            expected["zero_speed"] = max(expected["zero_speed"], float(np.linalg.norm(current.ee_twist[:3])))
        points = data.body_points(q)
        values = {o.name: float(o.clearance(points)) for o in (wall, ball)}
        expected["static"] += values["wall"] < 0.0
        for name, value in values.items():
            least[name] = min(least[name], value)
            deepest[name] = max(deepest[name], -value)
        if k % metrics.reach_every == 0:
            reach_t.append(k * DT)
    assert metrics.max_error == {"qr_q": expected["qr_q"], "qr_qv": expected["qr_qv"]}
    assert metrics.max_ee_speed == expected["ee"]
    assert metrics.delta_zero_ticks == expected["zero_ticks"] > 0
    assert metrics.max_speed_when_delta_zero == expected["zero_speed"]
    assert metrics.static_violation_ticks == expected["static"] > 0
    assert metrics.min_clearance == least and metrics.obstacle_violation == deepest
    assert metrics.reference_changed_at == changed_at > 0.0
    assert metrics.reach_t == reach_t and len(metrics.reach_q) == len(reach_t)
