"""Boxes: the exact segment-box distance, the repulsion, the DSM margin, the terminal set Γ,
validation, the mesh-clearance world and the drawing, and the campaign's boxes."""

from __future__ import annotations

import numpy as np
import pytest

from ergsim import campaign
from ergsim.erg.constraints import TerminalClearanceConstraint
from ergsim.erg.prediction import Predictor
from ergsim.log import decoded
from ergsim.log.scene import scene_update
from ergsim.obstacles.box import BoxConstraint, segment_box, signed_distance
from ergsim.rotations import rotation_from_rpy_deg
from ergsim.scenario import ScenarioError, load_scenario
from ergsim.sim.mesh_clearance import MeshClearance
from tests.conftest import KD, KP, Q0, random_configurations
from tests.paths import CONFIGS, SCENARIOS

SAMPLES = 20001  # points per segment of the brute-force minimum


def random_box(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    center = rng.normal(size=3) * 0.3
    rotation = rotation_from_rpy_deg(rng.uniform(-180.0, 180.0, 3))
    half = rng.uniform(0.02, 0.3, 3)
    return center, rotation, half


def test_segment_box_distance_is_exact() -> None:
    """Against the least signed distance of 20001 points of each segment: never above it, and
    below it by no more than the sampling step can hide (the function is 1-Lipschitz)."""
    rng = np.random.default_rng(0)
    for trial in range(300):
        center, rotation, half = random_box(rng)
        starts = center + rng.normal(size=(6, 3)) * 0.4
        ends = starts + rng.normal(size=(6, 3)) * 0.5
        ends[0] = starts[0]  # a point
        ends[1] = starts[1] + rotation[:, trial % 3] * 0.4  # parallel to a face
        starts[2] = center  # from the centre: inside
        lam, distance, surface, direction = segment_box(starts, ends, center, rotation, half)
        along = np.linspace(0.0, 1.0, SAMPLES)
        points = starts[:, None] + along[None, :, None] * (ends - starts)[:, None]
        brute = signed_distance((points - center) @ rotation, half).min(axis=1)
        step = np.linalg.norm(ends - starts, axis=1) / (SAMPLES - 1)
        assert np.all(distance <= brute + 1e-12)
        assert np.all(distance >= brute - step - 1e-12)
        nearest = starts + lam[:, None] * (ends - starts)
        np.testing.assert_allclose(np.linalg.norm(nearest - surface, axis=1), np.abs(distance), atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(direction, axis=1), 1.0, atol=1e-12)
        # The direction points from the box out to the segment (outward through a face inside).
        outside = distance > 1e-9
        np.testing.assert_allclose(
            direction[outside], (nearest - surface)[outside] / distance[outside, None], atol=1e-9
        )
        assert distance[2] == pytest.approx(-half.min(), abs=1e-12) or distance[2] < -half.min() + 1e-12


def test_signed_distance_of_points() -> None:
    half = np.array([0.1, 0.2, 0.3])
    points = np.array([[0, 0, 0], [0.15, 0, 0], [0.15, 0.25, 0], [0.05, 0, 0], [0.1, 0.2, 0.3]])
    np.testing.assert_allclose(
        signed_distance(points, half), [-0.1, 0.05, np.hypot(0.05, 0.05), -0.05, 0.0], atol=1e-15
    )


def test_repulsion_raises_every_active_link_clearance(robot, limits) -> None:
    """Moving q_v a little along a link's repulsion term never lowers that link's clearance and,
    but where a link inside the box runs parallel to its nearest face (the least depth is then
    reached along a stretch of the link, not at one point), raises it."""
    rng = np.random.default_rng(1)
    checked = raised = 0
    for q in random_configurations(limits, 60, seed=2):
        config = robot.configuration(q)
        link = int(rng.integers(2, 7))
        middle = 0.5 * (config.points[link] + config.points[link + 1])
        center = middle + rng.normal(size=3) * 0.05 + [0.0, 0.0, 0.12]
        box = BoxConstraint("box", center, rng.uniform(0.05, 0.15, 3), rotation_from_rpy_deg(rng.uniform(-90, 90, 3)),
                            150.0, 0.01, 0.3)  # fmt: skip
        terms = box.repulsion_terms(config)
        for j in np.flatnonzero(np.linalg.norm(terms, axis=1) > 1e-6):
            ahead = box.clearances(robot.create_data().joint_points(q + 1e-6 * terms[j]))[j]
            now = box.clearances(config.points)[j]
            assert ahead >= now - 1e-12, (j, q)
            checked += 1
            raised += ahead > now
    assert checked > 30 and raised >= 0.9 * checked


def test_margin_is_the_least_clearance_over_the_prediction(robot) -> None:
    predictor = Predictor(robot, KP, KD, 0.002, 100)
    q_v = Q0 + np.array([0.3, 0.4, 0.0, 0.3, 0.0, -0.2, 0.0])
    prediction = predictor.predict(Q0, np.zeros(7), q_v)
    hand = robot.create_data().joint_points(q_v)[7]
    box = BoxConstraint("box", hand + [0.0, 0.0, -0.15], [0.3, 0.3, 0.1], np.eye(3), 150.0, 0.01, 0.3)
    each_step = [float(box.clearance(points)) for points in prediction.points]
    assert box.margin(prediction) == pytest.approx(min(each_step), abs=1e-12)
    assert box.steady_state_margin(robot.configuration(q_v)) == pytest.approx(
        float(box.clearance(robot.create_data().joint_points(q_v))) - 0.01, abs=1e-12
    )


def test_terminal_clearance_keeps_the_arm_off_a_box(robot) -> None:
    """Γ(q_v) over a box: every joint error with ½eᵀK_P e ≤ Γ keeps every link ≥ δ from it."""
    rng = np.random.default_rng(3)
    hand = robot.create_data().joint_points(Q0)[7]
    box = BoxConstraint("box", hand + [0.0, 0.0, -0.2], [0.2, 0.2, 0.1], rotation_from_rpy_deg([0, 0, 30]),
                        150.0, 0.01, 0.3)  # fmt: skip
    gamma_constraint = TerminalClearanceConstraint(robot, KP, [box], kappa=7.5)
    gamma = gamma_constraint.gamma(Q0)
    assert 0.0 < gamma < np.inf
    data = robot.create_data()
    for _ in range(300):
        direction = rng.normal(size=7)
        e = direction * np.sqrt(2.0 * gamma / (direction @ (KP * direction)))  # ½eᵀK_P e = Γ
        assert float(box.clearance(data.joint_points(Q0 + e))) >= box.delta - 1e-9


def test_box_scenarios_validate_and_bad_boxes_are_reported(tmp_path) -> None:
    scenario = load_scenario(SCENARIOS / "static_table_shelf.yaml")
    (table, shelf) = scenario.obstacles.boxes
    np.testing.assert_array_equal(table.size, [0.5, 0.5, 0.1])
    np.testing.assert_array_equal(shelf.rpy_deg, [0.0, 0.0, 10.0])
    path = tmp_path / "bad.yaml"
    path.write_text(
        f"name: bad\nduration: 1\ninclude: {CONFIGS / 'erg_paper.yaml'}\nobstacles:\n  boxes:\n"
        "    - {name: a, center: [0.5, 0, 0.3], size: [0.1, 0, 0.2], delta: 0.01, zeta: 0.2, kappa: 150}\n"
        "    - {name: b, center: [0.5, 0], size: [0.1, 0.1, 0.2], delta: 0.01, zeta: 0.2, kappa: 150}\n"
        "    - {name: c, centre: [0.5, 0, 0.3], size: [0.1, 0.1, 0.2], delta: 0.3, zeta: 0.2, kappa: 150}\n"
        "    - {name: d, center: [0.5, 0, 0.3], size: [0.1, 0.1, 0.2], delta: 0.01, zeta: 0.2, kappa: 150}\n"
        "    - {name: d, center: [0.5, 0, 0.3], size: [0.1, 0.1, 0.2], delta: 0.01, zeta: 0.2, kappa: 150}\n"
        "    - {name: box, center: [0.5, 0, 0.3], size: [0.1, 0.1, 0.2], delta: 0.01, zeta: 0.2, kappa: 150}\n"
    )
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    messages = [str(problem) for problem in error.value.problems]
    assert any("bad.yaml:6: obstacles.boxes[0].size[1]: must be > 0, got 0" in m for m in messages), messages
    assert any("bad.yaml:7: obstacles.boxes[1].center: expected 3 values, got 2" in m for m in messages), messages
    assert any("obstacles.boxes[2].centre: unknown key 'centre'; did you mean 'center'?" in m for m in messages)
    assert any("obstacles.boxes[2].zeta: must exceed delta (0.3 m), got 0.2" in m for m in messages), messages
    assert any("obstacles.boxes[4].name: 'd' is already the name of obstacles.boxes[3]" in m for m in messages)
    assert any("obstacles.boxes[5].name: 'box' is a reserved name (max_violation.box" in m for m in messages)


def test_mesh_clearance_of_the_links_lies_inside_the_segment_clearance(robot, paper_description) -> None:
    """PyBullet's link meshes are a few centimetres around the segments, so the mesh clearance to
    a box is below the segment clearance, and not far below."""
    hand = robot.create_data().joint_points(Q0)[7]
    box = BoxConstraint("box", hand + [0.0, 0.25, 0.0], [0.2, 0.1, 0.3], rotation_from_rpy_deg([0, 0, 20]),
                        150.0, 0.01, 0.3)  # fmt: skip
    mesh = MeshClearance(paper_description, [box])
    try:
        measured = mesh.measure(Q0)["box"]
    finally:
        mesh.close()
    segment = float(box.clearance(robot.create_data().joint_points(Q0)))
    assert 0.0 < measured < segment < measured + 0.15


def test_the_drawing_is_the_box(robot) -> None:
    rotation = rotation_from_rpy_deg([10.0, -20.0, 35.0])
    box = BoxConstraint("shelf", [0.4, -0.5, 0.4], [0.4, 0.04, 0.6], rotation, 150.0, 0.01, 0.2)
    message = decoded(scene_update(0.0, robot.create_data().joint_points(Q0), [box], influence=True))
    (entity,) = [e for e in message["entities"] if e["id"] == "shelf"]
    solid, zone = entity["cubes"]
    assert solid["size"] == {"x": 0.4, "y": 0.04, "z": 0.6}
    assert zone["size"] == pytest.approx({"x": 0.8, "y": 0.44, "z": 1.0})
    q = solid["pose"]["orientation"]
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    matrix = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    np.testing.assert_allclose(matrix, rotation, atol=1e-12)


def test_the_campaign_places_boxes_that_never_contain_the_start() -> None:
    with_boxes = 0
    for seed in range(60):
        case = campaign.generate(seed)
        boxes = case.obstacles.get("boxes", ())
        with_boxes += bool(boxes)
        for entry in boxes:
            assert len(entry["size"]) == 3 and min(entry["size"]) >= 0.05 and entry["kappa"] == 150.0
    assert with_boxes > 10
