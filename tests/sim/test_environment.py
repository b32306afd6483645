"""The environment: true and perceived body parts, lost markers, the IK reference."""

import numpy as np
import pytest

from ergsim.human import keyframe_trace, write_csv_trace
from ergsim.obstacles import KINDS
from ergsim.scenario import load_scenario
from ergsim.sim.environment import Environment
from tests.conftest import Q0
from tests.paths import CONFIGS
from tests.scenario.helpers import write

ARM = {"cap": [1.0, 0.0, 1.0], "shoulder": [1.0, 0.2, 0.75], "elbow": [1.0, 0.2, 0.45], "forearm": [1.0, 0.2, 0.32]}


def approaching(directory):
    """The whole person moves 0.5 m towards the robot (-x) in 1 s; the forearm is hidden 0.4-0.7 s."""
    frames = [(0.0, ARM), (1.0, {k: [v[0] - 0.5, v[1], v[2]] for k, v in ARM.items()}), (2.0, ARM)]
    trace = keyframe_trace(frames).resampled(100.0)
    positions = trace.positions.copy()
    hidden = (trace.times >= 0.4) & (trace.times < 0.7)
    positions[hidden, trace.index("forearm")] = np.nan
    trace = type(trace)(trace.markers, trace.times, positions, trace.source, trace.interpolation)
    write_csv_trace(directory / "person.csv", trace)


def scenario(directory, perception="{latency: 0.05}"):
    approaching(directory)
    text = f"""\
name: env
duration: 2
include: {CONFIGS}/erg_paper.yaml
perception: {perception}
humans:
  - name: op
    trace: {{csv: person.csv, max_gap: 0.1}}
    head: {{marker: cap}}
    lower_arm: {{elbow: elbow, forearm: forearm, wrist_shift: 0.14}}
"""
    return load_scenario(write(directory, "env.yaml", text))


def environment_of(spec, robot, limits):
    return Environment(
        spec.humans, spec.perception, spec.reference.pose, robot, limits.q_min, limits.q_max, Q0, 10, 0, kinds=KINDS
    )


def test_true_and_perceived_parts(tmp_path, robot, limits):
    spec = scenario(tmp_path)
    environment = environment_of(spec, robot, limits)
    true_head, true_arm = environment.true_obstacles
    seen_head, _ = environment.perceived_obstacles
    assert [o.name for o in environment.true_obstacles] == ["op_head", "op_lower_arm"]
    for k in range(501):  # 0.5 s at 1 kHz
        environment.update(k, k * 0.001)
    trace = spec.humans[0].trace.load()
    np.testing.assert_allclose(true_head.center, trace.position(0.5)[trace.index("cap")], atol=1e-12)
    # Perceived at 100 Hz, 50 ms late: the head as it was at 0.45 s.
    np.testing.assert_allclose(seen_head.center, trace.position(0.45)[trace.index("cap")], atol=1e-12)
    assert true_arm.radius == 0.05 and true_head.radius == 0.10


def test_lost_marker_is_held_and_reported(tmp_path, robot, limits):
    spec = scenario(tmp_path, "{latency: 0.0}")
    trace = spec.humans[0].trace.load()
    environment = environment_of(spec, robot, limits)
    _, arm = environment.perceived_obstacles
    events = []
    for k in range(1001):
        environment.update(k, k * 0.001)
        if k == 600:
            # The forearm marker is held where it was last seen (0.39 s); the elbow moves on.
            elbow = trace.position(0.6)[trace.index("elbow")]
            forearm = trace.position(0.39)[trace.index("forearm")]
            wrist = forearm + 0.14 * (forearm - elbow) / np.linalg.norm(forearm - elbow)
            np.testing.assert_allclose(arm.start, elbow, atol=1e-12)
            np.testing.assert_allclose(arm.end, wrist, atol=1e-12)
            held_end = arm.end.copy()
        events += environment.drain_events()
    kinds = [(e.kind, e.data.get("marker")) for e in events]
    assert ("marker_lost", "forearm") in kinds and ("marker_found", "forearm") in kinds
    lost = next(e for e in events if e.kind == "marker_lost")
    assert lost.t == pytest.approx(0.5, abs=0.011)  # 0.1 s after it was last seen at 0.39 s
    assert not np.array_equal(arm.end, held_end)  # and it follows again once found


def test_pose_keyframes_become_q_r_by_ik(tmp_path, robot, limits):
    text = f"""\
name: pose
duration: 2
include: {CONFIGS}/erg_paper.yaml
reference:
  pose:
    keyframes:
      - {{t: 0.0, position: [0.31, 0.0, 0.59], rpy_deg: [180, 0, -45]}}
      - {{t: 1.0, position: [0.40, 0.10, 0.45], rpy_deg: [180, 0, -45]}}
      - {{t: 1.5, position: [2.0, 0.0, 0.5], rpy_deg: [180, 0, -45]}}
"""
    spec = load_scenario(write(tmp_path, "pose.yaml", text))
    environment = environment_of(spec, robot, limits)
    # Solved from q0 before the run starts, with a generous budget.
    np.testing.assert_allclose(
        robot.create_data().ee_pose(environment.reference(0.0))[:3, 3], [0.31, 0.0, 0.59], atol=1e-4
    )
    for k in range(1001):
        environment.update(k, k * 0.001)
    np.testing.assert_allclose(
        robot.create_data().ee_pose(environment.reference(1.0))[:3, 3], [0.40, 0.10, 0.45], atol=1e-4
    )
    assert environment.drain_events() == []
    for k in range(1001, 2001):
        environment.update(k, k * 0.001)
    events = environment.drain_events()
    assert [e.kind for e in events] == ["ik_unreachable"]  # 2 m away: once, closest solution used
    assert environment.ik_unreachable == 1
    q_r = environment.reference(2.0)
    assert np.all(q_r >= limits.q_min) and np.all(q_r <= limits.q_max)


def test_truth_in_blocks_is_the_truth_tick_by_tick(tmp_path, robot, limits):
    """The true parts computed for blocks of ticks at once (a hidden marker held, over block
    boundaries) take exactly the values of the one-tick-at-a-time reference, every tick."""
    spec = scenario(tmp_path)
    blocks = Environment(
        spec.humans,
        spec.perception,
        None,
        robot,
        limits.q_min,
        limits.q_max,
        Q0,
        10,
        0,
        control_period=0.001,
        kinds=KINDS,
    )
    reference = environment_of(spec, robot, limits)
    for k in range(2300):  # past the trace's end (2 s) and over two block boundaries
        t = k * 0.001
        blocks.update(k, t)
        reference.update(k, t)
        for ours, theirs in zip(blocks.true_obstacles, reference.true_obstacles, strict=True):
            if ours.kind == "sphere":
                assert np.array_equal(ours.center, theirs.center), (k, ours.name)
            else:
                assert np.array_equal(ours.start, theirs.start) and np.array_equal(ours.end, theirs.end), (k, ours.name)
    with pytest.raises(ValueError, match="does not follow"):
        blocks.people[0].follow_truth(5000, 5.0, 0.001)


def test_positions_at_is_position_at_each_time():
    trace = keyframe_trace([(0.0, ARM), (1.0, {k: [v[0] - 0.5, v[1], v[2]] for k, v in ARM.items()})])
    sampled = trace.resampled(100.0)
    times = np.concatenate([[-1.0, 0.0], np.arange(0, 1200) * 0.001, [1.0, 3.0]])
    for source in (trace, sampled):
        block = source.positions_at(times)
        for t, row in zip(times, block, strict=True):
            assert np.array_equal(row, source.position(float(t)), equal_nan=True), t
