"""The Foxglove 3-D messages (/scene, /scene/robot, /scene/body, /tf): foxglove-sdk's typed
messages built from the real Panda model and real constraints, valid against Foxglove's published
schemas, geometrically right (the meshes and capsules locked to the link frames land where the
model puts the links), and written and read back by RunLog."""

from __future__ import annotations

import base64
import json
import math
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from ergsim.erg.constraints import TorqueConstraint
from ergsim.erg.geometry import point_segment
from ergsim.errors import ParameterError
from ergsim.log import BODY_SCENE_TOPIC, ROBOT_SCENE_TOPIC, SCENE_TOPIC, TF_TOPIC, decoded, read_log, scene
from ergsim.log.meshes import STL_MEDIA_TYPE, link_shapes, read_stl, stl
from ergsim.log.scene import (
    SKELETON_RADIUS,
    body_update,
    closest_pair,
    frame_transforms,
    robot_update,
    scene_update,
    transforms,
)
from ergsim.observers.scene import PAYLOAD_LINK, link_frames, segment_frames
from ergsim.obstacles.cylinder import CylinderConstraint
from ergsim.obstacles.sphere import SphereConstraint
from ergsim.obstacles.wall import WallConstraint
from ergsim.robot.description import PandaDescription, Payload
from ergsim.robot.model import RobotModel
from tests.conftest import Q0, QA, QB, random_configurations
from tests.log.helpers import FOXGLOVE_SCHEMAS, random_rotation, stamp

EZ = np.array([0.0, 0.0, 1.0])
TOL = 1e-12


def foxglove_validator(name: str) -> jsonschema.Draft202012Validator:
    """A validator of Foxglove's own <name>.json; skips the test when ../shared is absent."""
    path = FOXGLOVE_SCHEMAS / f"{name}.json"
    if not path.is_file():
        pytest.skip(f"Foxglove's schemas are not available: {path} does not exist (a clone without ../shared)")
    return jsonschema.Draft202012Validator(json.loads(path.read_text()))


def json_form(value):
    """A decoded message as Foxglove's JSON encoding writes it (bytes as base64)."""
    if isinstance(value, bytes):
        return base64.b64encode(value).decode()
    if isinstance(value, dict):
        return {k: json_form(v) for k, v in value.items()}
    if isinstance(value, list):
        return [json_form(v) for v in value]
    return value


def quaternion_matrix(q: dict[str, float]) -> np.ndarray:
    """The rotation matrix of a unit quaternion {x, y, z, w}."""
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def vec(v: dict[str, float]) -> np.ndarray:
    return np.array([v["x"], v["y"], v["z"]])


def quat_norm(q: dict[str, float]) -> float:
    return math.sqrt(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2)


def cylinder_ends(cylinder: dict) -> tuple[np.ndarray, np.ndarray]:
    """The centres of a cylinder primitive's bottom and top faces: centre ∓ R · (0, 0, height/2)."""
    center = vec(cylinder["pose"]["position"])
    half = quaternion_matrix(cylinder["pose"]["orientation"]) @ (EZ * cylinder["size"]["z"] / 2)
    return center - half, center + half


def entity(message, entity_id: str) -> dict:
    """The entity ``entity_id`` of a SceneUpdate (a built message or its decoded dict)."""
    message = message if isinstance(message, dict) else decoded(message)
    (found,) = [e for e in message["entities"] if e["id"] == entity_id]
    return found


def pose_matrix(pose: dict) -> np.ndarray:
    """The 4×4 transform of a decoded Foxglove pose (or a FrameTransform's translation and rotation)."""
    matrix = np.eye(4)
    matrix[:3, :3] = quaternion_matrix(pose["orientation"] if "orientation" in pose else pose["rotation"])
    matrix[:3, 3] = vec(pose["position"] if "position" in pose else pose["translation"])
    return matrix


PAYLOAD = Payload(2.5, [0.0, 0.0, 0.05], radius=0.05)


@pytest.fixture(scope="module")
def models() -> dict[str, RobotModel]:
    """The Panda as the paper flew it (segments, a payload of no size), with ergsim's capsules and a
    sized payload, and with the Franka Hand."""
    from ergsim.robot.capsules import panda_link_radii

    return {
        "paper": RobotModel(PandaDescription(hand=False, payload=Payload(2.5, [0.0, 0.0, 0.05]))),
        "capsules": RobotModel(PandaDescription(hand=False, payload=PAYLOAD), panda_link_radii(hand=False)),
        "hand": RobotModel(PandaDescription(hand=True), panda_link_radii(hand=True)),
    }


def make_obstacles() -> list:
    return [
        WallConstraint("wall", [0.0, 0.6, 0.8], 1.1, kappa=10.0, delta=0.05, zeta=0.2),
        SphereConstraint("sphere", [0.5, 0.2, 0.5], 0.1, kappa=10.0, delta=0.05, zeta=0.2),
        CylinderConstraint("person.arm", [0.4, -0.3, 0.2], [0.6, -0.2, 1.1], 0.07, kappa=10.0, delta=0.05, zeta=0.2),
    ]


@pytest.fixture(scope="module")
def configurations(limits) -> list[np.ndarray]:
    return [Q0, QA, QB, *random_configurations(limits, 12, seed=3)]


def random_obstacles(rng: np.random.Generator, points: np.ndarray) -> list:
    """A wall, a sphere and a cylinder placed near (sometimes into) the robot."""
    near = points[rng.integers(len(points))] + rng.normal(scale=0.15, size=3)
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    axis = rng.normal(size=3)
    return [
        WallConstraint("w", normal, float(normal @ near), kappa=1.0, delta=0.01, zeta=0.1),
        SphereConstraint("s", near, rng.uniform(0.02, 0.3), kappa=1.0, delta=0.01, zeta=0.1),
        CylinderConstraint(
            "c", near - 0.3 * axis, near + 0.3 * axis, rng.uniform(0.02, 0.2), kappa=1.0, delta=0.01, zeta=0.1
        ),
    ]


def test_obstacle_primitives_have_the_obstacle_s_geometry(robot) -> None:
    wall, sphere, cylinder = make_obstacles()
    message = decoded(scene_update(0.0, robot.create_data().joint_points(Q0), [wall, sphere, cylinder]))

    drawn = entity(message, "sphere")
    (ball,) = drawn["spheres"]
    np.testing.assert_array_equal(vec(ball["pose"]["position"]), sphere.center)
    assert ball["size"] == {"x": 0.2, "y": 0.2, "z": 0.2}
    assert drawn["cubes"] == drawn["cylinders"] == [] and drawn["metadata"] == [{"key": "kind", "value": "sphere"}]

    drawn = entity(message, "person.arm")
    (body,) = drawn["cylinders"]
    bottom, top = cylinder_ends(body)
    np.testing.assert_allclose(bottom, cylinder.start, atol=TOL)
    np.testing.assert_allclose(top, cylinder.end, atol=TOL)
    assert body["size"]["x"] == body["size"]["y"] == 2 * 0.07
    centres = [vec(s["pose"]["position"]) for s in drawn["spheres"]]
    np.testing.assert_array_equal(centres, [cylinder.start, cylinder.end])
    assert all(s["size"]["x"] == 2 * 0.07 for s in drawn["spheres"])

    drawn = entity(message, "wall")
    (plate,) = drawn["cubes"]
    centre = vec(plate["pose"]["position"])
    np.testing.assert_allclose(centre, wall.offset * wall.normal, atol=TOL)  # closest to the base
    assert math.isclose(centre @ wall.normal, wall.offset, abs_tol=TOL)  # on the plane
    rotation = quaternion_matrix(plate["pose"]["orientation"])
    np.testing.assert_allclose(rotation @ EZ, wall.normal, atol=TOL)  # thin axis along the normal
    assert plate["size"] == {"x": 2.0, "y": 2.0, "z": 0.005}

    for name in ("sphere", "person.arm"):  # translucent orange
        for primitive in entity(message, name)["spheres"] + entity(message, name)["cylinders"]:
            color = primitive["color"]
            assert color["r"] > color["g"] > color["b"] and 0 < color["a"] < 1
    color = plate["color"]  # translucent blue-grey
    assert color["b"] > color["g"] > color["r"] and 0 < color["a"] < 1


def test_influence_draws_the_zeta_surfaces(robot) -> None:
    wall, sphere, cylinder = make_obstacles()
    message = decoded(scene_update(0.0, robot.create_data().joint_points(Q0), [wall, sphere, cylinder], influence=True))
    inner, outer = entity(message, "sphere")["spheres"]
    assert outer["size"]["x"] == pytest.approx(2 * (sphere.radius + sphere.zeta))
    assert outer["color"]["a"] < inner["color"]["a"]
    drawn = entity(message, "person.arm")
    assert [c["size"]["x"] for c in drawn["cylinders"]] == pytest.approx([0.14, 0.14 + 2 * cylinder.zeta])
    _, plate = entity(message, "wall")["cubes"]
    np.testing.assert_allclose(vec(plate["pose"]["position"]), (wall.offset - wall.zeta) * wall.normal, atol=TOL)
    assert {"key": "zeta", "value": "0.2000 m"} in drawn["metadata"]


def test_closest_pair_realises_the_clearance(robot, configurations) -> None:
    rng = np.random.default_rng(11)
    inside = 0
    for q in configurations:
        points = robot.create_data().joint_points(q)
        for _ in range(15):
            for obstacle in random_obstacles(rng, points):
                a, b = closest_pair(points, obstacle)
                clearance = float(obstacle.clearance(points))
                inside += clearance < 0
                assert np.isfinite(a).all() and np.isfinite(b).all()
                assert math.isclose(np.linalg.norm(a - b), abs(clearance), abs_tol=1e-9)
                _, on_chain = point_segment(points[:-1], points[1:], a)
                assert np.min(np.linalg.norm(on_chain - a, axis=1)) < 1e-9  # a is on the robot
                if obstacle.kind == "wall":
                    assert math.isclose(b @ obstacle.normal, obstacle.offset, abs_tol=1e-9)
                    assert math.isclose(obstacle.offset - a @ obstacle.normal, clearance, abs_tol=1e-12)
                elif obstacle.kind == "sphere":
                    assert math.isclose(np.linalg.norm(b - obstacle.center), obstacle.radius, abs_tol=1e-9)
                else:
                    _, on_axis = point_segment(obstacle.start, obstacle.end, b)
                    assert math.isclose(np.linalg.norm(b - on_axis), obstacle.radius, abs_tol=1e-9)
    assert inside > 10  # robots inside obstacles were tried too


def test_closest_pair_with_zero_directions_has_no_nan(robot) -> None:
    points = robot.create_data().joint_points(Q0)
    on_joint = SphereConstraint("s", points[0], 0.1, kappa=1.0, delta=0.01, zeta=0.1)  # p1 = p2: a zero segment too
    a, b = closest_pair(points, on_joint)
    np.testing.assert_allclose(a, points[0], atol=TOL)
    assert math.isclose(np.linalg.norm(b - points[0]), 0.1, abs_tol=TOL)
    through = CylinderConstraint("c", points[3] - [0, 0.3, 0], points[3] + [0, 0.3, 0], 0.05, 1.0, 0.01, 0.1)
    a, b = closest_pair(points, through)
    assert np.isfinite(b).all()
    _, on_axis = point_segment(through.start, through.end, b)
    assert math.isclose(np.linalg.norm(b - on_axis), 0.05, abs_tol=TOL)
    degenerate = CylinderConstraint("d", points[3], points[3], 0.05, 1.0, 0.01, 0.1)  # a zero-length axis
    _, b = closest_pair(points, degenerate)
    assert math.isclose(np.linalg.norm(b - points[3]), 0.05, abs_tol=TOL)
    touching = WallConstraint("w", [1.0, 0.0, 0.0], float(points[:, 0].max()), 1.0, 0.01, 0.1)  # touches it
    a, b = closest_pair(points, touching)
    np.testing.assert_allclose(a, b, atol=TOL)
    message = decoded(scene_update(0.0, points, [on_joint, through, degenerate, touching]))
    assert all(math.isfinite(v) for v in numbers(message))
    assert len(entity(message, "d")["cylinders"]) == 0 and len(entity(message, "d")["spheres"]) == 1


def test_distance_lines_join_the_closest_pairs(robot) -> None:
    obstacles = make_obstacles()
    points = robot.create_data().joint_points(QA)
    drawn = entity(scene_update(0.0, points, obstacles), "distances")
    (line,) = drawn["lines"]
    assert line["type"] == 2  # LINE_LIST: segments 0-1, 2-3, …
    assert line["thickness"] == 2.0 and line["scale_invariant"] is True
    assert line["color"] == {"r": 1.0, "g": 0.0, "b": 1.0, "a": 1.0}  # magenta
    assert line["colors"] == line["indices"] == []
    assert line["pose"] == {
        "position": {"x": 0.0, "y": 0.0, "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
    }
    ends = [vec(p) for p in line["points"]]
    assert len(ends) == 2 * len(obstacles)
    for k, obstacle in enumerate(obstacles):
        a, b = closest_pair(points, obstacle)
        np.testing.assert_array_equal(ends[2 * k], a)
        np.testing.assert_array_equal(ends[2 * k + 1], b)
        clearance = float(obstacle.clearance(points))
        assert drawn["metadata"][k] == {"key": obstacle.name, "value": f"{clearance:.4f} m"}
        label = drawn["texts"][k]
        assert label["text"] == f"{obstacle.name}: {clearance:.3f} m"
        np.testing.assert_allclose(vec(label["pose"]["position"]), (a + b) / 2, atol=TOL)
    assert entity(scene_update(0.0, points, []), "distances")["lines"] == []


def numbers(value) -> list[float]:
    """Every float of a decoded message."""
    if isinstance(value, float):
        return [value]
    if isinstance(value, dict):
        return [x for v in value.values() for x in numbers(v)]
    if isinstance(value, list):
        return [x for v in value for x in numbers(v)]
    return []


def body_message(model: RobotModel, q: np.ndarray):
    data = model.create_data()
    placements = dict(data.link_placements(q))
    return body_update(0.0, model.body, data.body_points(q), [(f, placements[f]) for f in segment_frames(model)])


def robot_message(model: RobotModel):
    payload = model.description.payload
    drawn = None if payload is None else ("panda_link8", payload.com.tolist(), payload.radius, f"{payload.mass:g} kg")
    return robot_update(0.0, link_shapes(model.description.urdf, frozenset({PAYLOAD_LINK})), drawn)


# -- validity -------------------------------------------------------------------------------------


def all_scene_messages(robot, configurations, models) -> list[dict]:
    messages = []
    for k, q in enumerate(configurations):
        points = robot.create_data().joint_points(q)
        messages.append(scene_update(0.05 * k, points, make_obstacles()))
        messages.append(scene_update(0.05 * k, points, make_obstacles(), influence=True, frame_id="base"))
        messages.append(scene_update(0.05 * k, points, make_obstacles()[1:], show_distances=False))
        messages.append(scene_update(0.05 * k, points, []))
    for model in models.values():
        messages += [body_message(model, Q0), robot_message(model)]
    return [decoded(m) for m in messages]


def all_tf_messages(robot, configurations) -> list[dict]:
    return [
        decoded(frame_transforms(0.05 * k, robot.create_data().link_placements(q)))
        for k, q in enumerate(configurations)
    ]


def test_scene_and_tf_messages_valid_against_foxglove_s_schemas(robot, configurations, models) -> None:
    scene_validator = foxglove_validator("SceneUpdate")
    tf_validator = foxglove_validator("FrameTransforms")
    one_tf_validator = foxglove_validator("FrameTransform")
    for message in all_scene_messages(robot, configurations, models):
        scene_validator.validate(json_form(message))
        assert all(math.isfinite(v) for v in numbers(message))
    for message in all_tf_messages(robot, configurations):
        tf_validator.validate(message)
        for transform in message["transforms"]:
            one_tf_validator.validate(transform)


def test_entities_share_frame_time_lifetime_and_ids(robot) -> None:
    t = 12.345678912
    message = decoded(scene_update(t, robot.create_data().joint_points(Q0), make_obstacles(), frame_id="panda_link0"))
    assert message["deletions"] == []
    assert [e["id"] for e in message["entities"]] == ["wall", "sphere", "person.arm", "distances"]
    for e in message["entities"]:
        assert e["frame_id"] == "panda_link0"
        assert e["timestamp"] == {"sec": 12, "nsec": 345678912} == stamp(t)
        assert e["lifetime"] == {"sec": 0, "nsec": 0} and e["frame_locked"] is False
        assert e["arrows"] == e["triangles"] == e["models"] == []
    without = decoded(scene_update(t, robot.create_data().joint_points(Q0), make_obstacles(), show_distances=False))
    assert [e["id"] for e in without["entities"]] == ["wall", "sphere", "person.arm"]


# -- /scene/body ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["paper", "capsules", "hand"])
def test_body_capsules_locked_to_their_frames_follow_the_robot(models, limits, name: str) -> None:
    """Drawn once at q0, each capsule moved by its frame's /tf pose at another q lands on the
    body points of that q: every segment is fixed in the frame it is locked to."""
    model = models[name]
    body = model.body
    message = decoded(body_message(model, Q0))
    frames = segment_frames(model)
    assert [e["id"] for e in message["entities"]] == [f"body/{f}" for f in dict.fromkeys(frames)]
    for e in message["entities"]:
        assert e["frame_locked"] is True and e["frame_id"] == e["id"].removeprefix("body/")
        metadata = {m["key"]: m["value"] for m in e["metadata"]}
        assert metadata["model"] == ("segments (the paper's model)" if body.is_skeleton else "capsules at their radii")
    for q in random_configurations(limits, 8, seed=7):
        data = model.create_data()
        points = data.body_points(q)
        message_tf = decoded(frame_transforms(0.0, data.link_placements(q)))
        tf = {t["child_frame_id"]: pose_matrix(t) for t in message_tf["transforms"]}
        drawn_by_frame = {e["frame_id"]: e for e in message["entities"]}
        cylinders = {f: list(drawn_by_frame[f]["cylinders"]) for f in drawn_by_frame}
        spheres = {f: list(drawn_by_frame[f]["spheres"]) for f in drawn_by_frame}
        for index, (a, b) in enumerate(zip(body.starts, body.ends, strict=True)):
            frame = frames[index]
            radius = body.radii[index] if body.radii[index] > 0 else SKELETON_RADIUS
            if np.linalg.norm(points[b] - points[a]) > 1e-9:
                cylinder = cylinders[frame].pop(0)
                bottom, top = ((tf[frame] @ np.append(end, 1.0))[:3] for end in cylinder_ends(cylinder))
                np.testing.assert_allclose(bottom, points[a], atol=1e-9)
                np.testing.assert_allclose(top, points[b], atol=1e-9)
                assert cylinder["size"]["x"] == pytest.approx(2 * radius, abs=1e-15)
                ends = [spheres[frame].pop(0), spheres[frame].pop(0)]
            else:
                ends = [spheres[frame].pop(0)]
            for sphere, point in zip(ends, (points[a], points[b]), strict=False):
                centre = (tf[frame] @ np.append(vec(sphere["pose"]["position"]), 1.0))[:3]
                np.testing.assert_allclose(centre, point, atol=1e-9)
                assert sphere["size"]["x"] == pytest.approx(2 * radius, abs=1e-15)
        assert all(not c for c in cylinders.values()) and all(not s for s in spheres.values())


def test_body_draws_the_capsules_at_their_radii(models) -> None:
    capsules = decoded(body_message(models["capsules"], Q0))
    diameters = sorted(s["size"]["x"] for e in capsules["entities"] for s in e["spheres"])
    assert max(diameters) == pytest.approx(2 * models["capsules"].body.radii.max())
    assert pytest.approx(2 * 0.05) in diameters  # the payload's sphere
    paper = decoded(body_message(models["paper"], Q0))
    drawn = {c["size"]["x"] for e in paper["entities"] for c in e["cylinders"] + e["spheres"]}
    assert drawn == {2 * SKELETON_RADIUS}  # the paper's segments, drawn thin


# -- /scene/robot ---------------------------------------------------------------------------------


def test_link_shapes_are_loaded_once_per_urdf_and_read_only(models) -> None:
    urdf = models["paper"].description.urdf
    shapes = link_shapes(urdf, frozenset({PAYLOAD_LINK}))
    assert link_shapes(urdf, frozenset({PAYLOAD_LINK})) is shapes
    assert link_shapes(urdf) is not shapes  # another key
    mesh = next(shape for shape in shapes if shape.kind == "mesh")
    for array in (mesh.pose, mesh.vertices, mesh.triangles):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 0


@pytest.mark.parametrize("name", ["paper", "capsules", "hand"])
def test_robot_meshes_are_the_urdf_s_collision_meshes_in_their_link_frames(models, name: str) -> None:
    model = models[name]
    message = decoded(robot_message(model))
    shapes = link_shapes(model.description.urdf, frozenset({PAYLOAD_LINK}))
    frames = {shape.frame for shape in shapes}
    expected_frames = {f"panda_link{i}" for i in range(8)} | (
        {"panda_hand", "panda_leftfinger", "panda_rightfinger"} if model.description.hand else set()
    )
    assert frames == expected_frames
    by_id = {e["id"]: e for e in message["entities"]}
    for shape in shapes:
        e = by_id[f"robot/{shape.frame}"]
        assert e["frame_id"] == shape.frame and e["frame_locked"] is True
        (model_primitive,) = list(e["models"])  # one mesh per Panda link
        assert model_primitive["media_type"] == STL_MEDIA_TYPE == "model/stl" and model_primitive["url"] == ""
        assert model_primitive["override_color"] is True
        normals, corners = read_stl(model_primitive["data"])
        assert len(corners) == len(shape.triangles)
        in_frame = shape.pose[:3, :3] @ shape.vertices.T
        local = pose_matrix(model_primitive["pose"])
        np.testing.assert_allclose(local, shape.pose, atol=1e-12)
        np.testing.assert_allclose(corners, shape.vertices[shape.triangles], atol=1e-6)  # float32
        lengths = np.linalg.norm(normals, axis=1)
        assert np.all((np.abs(lengths - 1) < 1e-5) | (lengths == 0))
        assert in_frame.shape[0] == 3
    payload = model.description.payload
    if payload is None:
        assert "payload" not in by_id
    else:
        drawn = by_id["payload"]
        assert drawn["frame_id"] == "panda_link8" and drawn["frame_locked"] is True
        (sphere,) = drawn["spheres"]
        np.testing.assert_array_equal(vec(sphere["pose"]["position"]), payload.com)
        radius = payload.radius if payload.radius > 0 else scene.PAYLOAD_MARKER_RADIUS
        assert sphere["size"]["x"] == pytest.approx(2 * radius)
        assert {m["key"]: m["value"] for m in drawn["metadata"]}["payload"] == "2.5 kg"


def test_stl_is_binary_stl_of_the_mesh() -> None:
    vertices = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    triangles = np.array([[0, 1, 2], [0, 1, 3], [1, 1, 2]])  # the last one degenerate
    data = stl(vertices, triangles, "x" * 100)
    assert len(data) == 84 + 3 * 50 and data[:80] == b"x" * 80
    normals, corners = read_stl(data)
    np.testing.assert_array_equal(normals, [[0, 0, 1], [0, -1, 0], [0, 0, 0]])
    np.testing.assert_array_equal(corners, vertices[triangles])
    with pytest.raises(ValueError, match="binary STL of 3 facets"):
        read_stl(data[:-1])


# -- /tf ------------------------------------------------------------------------------------------


def test_frame_transforms_reproduce_the_poses(robot, configurations) -> None:
    rng = np.random.default_rng(5)
    half_turns = [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])]
    near_half_turn = np.array([[-1.0, 1e-9, 0.0], [-1e-9, -1.0, 0.0], [0.0, 0.0, 1.0]])
    rotations = [np.eye(3), *half_turns, near_half_turn, *(random_rotation(rng) for _ in range(50))]
    placements = []
    for k, rotation in enumerate(rotations):
        pose = np.eye(4)
        pose[:3, :3] = rotation
        pose[:3, 3] = rng.normal(size=3)
        placements.append((f"frame{k}", pose))
    for q in configurations[:5]:
        placements += [(f"{name}@{q[0]:.3f}", pose) for name, pose in robot.create_data().link_placements(q)]
    message = decoded(frame_transforms(3.25, placements, parent="base"))
    assert len(message["transforms"]) == len(placements)
    for (child, pose), transform in zip(placements, message["transforms"], strict=True):
        assert transform["child_frame_id"] == child and transform["parent_frame_id"] == "base"
        assert transform["timestamp"] == stamp(3.25)
        np.testing.assert_array_equal(vec(transform["translation"]), pose[:3, 3])
        rotation = transform["rotation"]
        assert abs(quat_norm(rotation) - 1) < TOL and rotation["w"] >= 0
        np.testing.assert_allclose(quaternion_matrix(rotation), pose[:3, :3], atol=1e-12)
    assert decoded(frame_transforms(0.0, []))["transforms"] == []


def test_the_samplers_transforms_are_the_link_placements(models, limits) -> None:
    """What the scene sampler writes every ERG tick (Pinocchio's SE3ToXYZQUAT rows) is the pose of
    every link frame, as frame_transforms gives it from the 4×4 placements."""
    import pinocchio as pin

    from ergsim.observers.scene import SceneSampler

    model = models["hand"]

    class Data:
        robot = model

    class Measure:
        data = Data()

    sampler = SceneSampler(None, Measure(), [], every=50, tf_every=10)
    names = [name for _, name in link_frames(model)]
    for q in random_configurations(limits, 5, seed=2):
        fast = decoded(transforms(0.0, names, sampler._placements(q)))
        slow = decoded(frame_transforms(0.0, model.create_data().link_placements(q)))
        assert [t["child_frame_id"] for t in fast["transforms"]] == [t["child_frame_id"] for t in slow["transforms"]]
        for a, b in zip(fast["transforms"], slow["transforms"], strict=True):
            np.testing.assert_allclose(pose_matrix(a), pose_matrix(b), atol=1e-12)
            assert a["rotation"]["w"] >= 0
    assert pin is not None


def test_link_placements_are_the_model_s_link_frames(robot, configurations) -> None:
    for q in configurations[:5]:
        placements = dict(robot.create_data().link_placements(q))
        assert list(placements)[:9] == [f"panda_link{i}" for i in range(9)]
        np.testing.assert_array_equal(placements["panda_link0"], np.eye(4))
        points = robot.create_data().joint_points(q)
        for i in range(1, 8):  # link i's frame sits on joint i's origin p_i
            np.testing.assert_allclose(placements[f"panda_link{i}"][:3, 3], points[i - 1], atol=TOL)
        np.testing.assert_allclose(placements["panda_link8"], robot.create_data().ee_pose(q), atol=TOL)
        message = decoded(frame_transforms(0.0, robot.create_data().link_placements(q)))
        assert [t["parent_frame_id"] for t in message["transforms"]] == ["world"] * len(placements)


def test_builders_reject_bad_input(robot, limits, models) -> None:
    points = robot.create_data().joint_points(Q0)
    obstacles = make_obstacles()
    model = models["capsules"]
    frames = [(f, np.eye(4)) for f in segment_frames(model)]
    body_points = model.create_data().body_points(Q0)
    bad_calls = {
        r"^t:": lambda: scene_update(-1.0, points, obstacles),
        r"^t: .*nan": lambda: frame_transforms(math.nan, []),
        r"^points: .*shape \(8, 2\)": lambda: scene_update(0.0, points[:, :2], obstacles),
        r"^points: .*finite": lambda: scene_update(0.0, np.full((8, 3), np.nan), obstacles),
        r"^obstacles: cannot draw .*torque": lambda: scene_update(0.0, points, [TorqueConstraint(limits.tau_max, 1.0)]),
        r"^obstacles: cannot draw": lambda: closest_pair(points, object()),
        r"^obstacles: entity ids must be unique": lambda: scene_update(0.0, points, obstacles + obstacles[:1]),
        r"^obstacles: .*'distances'": lambda: scene_update(
            0.0, points, [SphereConstraint("distances", [0, 0, 0], 1, 1, 0, 1)]
        ),
        r"^placements\.a: not a rigid transform": lambda: frame_transforms(0.0, [("a", 2 * np.eye(4))]),
        r"^placements\.a: expected a finite 4×4": lambda: frame_transforms(0.0, [("a", np.eye(3))]),
        r"^children: child frames must be unique": lambda: frame_transforms(0.0, [("a", np.eye(4))] * 2),
        r"^children: child frames .*'world'": lambda: frame_transforms(0.0, [("world", np.eye(4))]),
        r"^xyzquat: expected shape \(1, 7\)": lambda: transforms(0.0, ["a"], np.zeros((2, 7))),
        r"^xyzquat: values must be finite": lambda: transforms(0.0, ["a"], np.full((1, 7), np.inf)),
        r"^segment_frames: expected one frame per segment": lambda: body_update(0.0, model.body, body_points, []),
        r"^points: the body spans": lambda: body_update(0.0, model.body, body_points[:3], frames),
        r"^segment_frames\[0\]: not a rigid": lambda: body_update(
            0.0, model.body, body_points, [(f, 3 * p) for f, p in frames]
        ),
        r"^payload\.radius: must be finite": lambda: robot_update(0.0, [], ("f", [0, 0, 0], -1.0, "x")),
        r"^payload\.center: must be finite": lambda: robot_update(0.0, [], ("f", [0, math.nan, 0], 0.0, "x")),
        r"^distances\.w: must be finite": lambda: scene.scene_update(0.0, points, [NanWall()]),
    }
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    bad_calls[r"^placements\.m: not a rigid transform"] = lambda: frame_transforms(0.0, [("m", mirror)])
    for pattern, call in bad_calls.items():
        with pytest.raises(ParameterError, match=pattern):
            call()


class NanWall(WallConstraint):
    """A wall whose closest points are not finite (a bug a builder must refuse to draw)."""

    def __init__(self) -> None:
        super().__init__("w", [1.0, 0.0, 0.0], 1.0, kappa=1.0, delta=0.01, zeta=0.1)

    def closest_points(self, points):
        a, _, clearance = super().closest_points(points)
        return a, np.full(3, np.nan), clearance


# -- the log --------------------------------------------------------------------------------------


@pytest.fixture
def scene_log(new_log, robot, models) -> tuple[Path, dict[str, list]]:
    """1 s of /scene at 20 Hz and /tf at 100 Hz (plus joint states at 1 kHz), the robot and its
    body once, and the messages built."""
    log = new_log("scene.mcap")
    built: dict[str, list] = {SCENE_TOPIC: [], TF_TOPIC: [], ROBOT_SCENE_TOPIC: [], BODY_SCENE_TOPIC: []}
    model = models["capsules"]
    built[ROBOT_SCENE_TOPIC].append((0.0, robot_message(model)))
    log.robot(0.0, built[ROBOT_SCENE_TOPIC][-1][1])
    built[BODY_SCENE_TOPIC].append((0.0, body_message(model, Q0)))
    log.body(0.0, built[BODY_SCENE_TOPIC][-1][1])
    for k in range(1000):
        t = k * 1e-3
        q = Q0 + 0.4 * np.sin(2 * np.pi * t + np.arange(7))
        log.joint_state(t, q, np.zeros(7), np.zeros(7), np.zeros(7))
        if k % 10 == 0:
            built[TF_TOPIC].append((t, frame_transforms(t, robot.create_data().link_placements(q))))
            log.transforms(t, built[TF_TOPIC][-1][1])
        if k % 50 == 0:
            message = scene_update(t, robot.create_data().joint_points(q), make_obstacles(), influence=k == 0)
            built[SCENE_TOPIC].append((t, message))
            log.scene(t, message)
    return log.close("completed"), built


def test_log_with_the_scene_reads_back_exactly(scene_log, foxglove_schema) -> None:
    path, built = scene_log
    contents = read_log(path)
    assert contents.complete
    for topic, messages in built.items():
        name = "foxglove.FrameTransforms" if topic == TF_TOPIC else "foxglove.SceneUpdate"
        assert contents.schema_names[topic] == name
        assert contents.messages[topic] == [{**decoded(m), "t": round(t * 1e9) / 1e9} for t, m in messages], topic
    assert [len(contents.messages[t]) for t in (SCENE_TOPIC, TF_TOPIC, ROBOT_SCENE_TOPIC, BODY_SCENE_TOPIC)] == [
        20,
        100,
        1,
        1,
    ]
    t, _ = contents.series(TF_TOPIC, "t")  # a t on every message, as on every other channel
    np.testing.assert_allclose(t, np.arange(100) * 0.01, rtol=0, atol=1e-12)
    validator = jsonschema.Draft202012Validator(foxglove_schema("SceneUpdate"))
    for topic in (SCENE_TOPIC, ROBOT_SCENE_TOPIC, BODY_SCENE_TOPIC):
        for message in contents.messages[topic]:
            validator.validate(json_form({k: v for k, v in message.items() if k != "t"}))


# -- imports ----------------------------------------------------------------------------------


def test_importing_ergsim_log_does_not_load_pinocchio() -> None:
    code = "import sys, ergsim.log; assert 'pinocchio' not in sys.modules and 'ergsim.erg' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).parents[2])
