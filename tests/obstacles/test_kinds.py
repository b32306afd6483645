"""Every registered obstacle kind, the same checks: its constraint, its PyBullet shape and its
/scene drawing describe one and the same obstacle, and the campaign's entries build.

A new kind (a new module of ergsim.obstacles) is tested here without touching this file.
"""

from __future__ import annotations

import numpy as np
import pytest
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

from ergsim._pybullet import pybullet
from ergsim.campaign import _constraint
from ergsim.log import decoded
from ergsim.log.scene import scene_update
from ergsim.obstacles import KINDS, Placement, group, kind_of
from tests.conftest import Q0, random_configurations


def samples(kind, count: int, seed: int = 0):
    """``count`` obstacles of ``kind`` from its campaign sampler, around random points."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for i in range(count):
        point = rng.uniform([-0.5, -0.5, 0.1], [0.7, 0.5, 0.9])
        start_point = point + rng.normal(size=3) * 0.2
        entry = kind.sample(rng, f"{kind.name}{i}", Placement(point, start_point, 0.01, 0.2))
        obstacles.append(_constraint(kind, entry))
    return obstacles


KIND_NAMES = [name for name, kind in KINDS.items() if kind.sample is not None]


def test_the_registry_names_each_kind_and_group_once() -> None:
    assert list(KINDS)[:3] == ["wall", "sphere", "cylinder"]
    assert len({kind.group for kind in KINDS.values()}) == len(KINDS)
    for name, kind in KINDS.items():
        assert kind.name == name and group(kind.group) is kind
        assert kind.constraint.kind == name


@pytest.mark.parametrize("name", KIND_NAMES)
def test_closest_points_realise_the_clearance(name, robot, limits) -> None:
    kind = KINDS[name]
    data = robot.create_data()
    for obstacle, q in zip(samples(kind, 30), random_configurations(limits, 30, seed=1), strict=True):
        assert kind_of(obstacle) is kind
        points = data.joint_points(q)
        robot_point, obstacle_point, clearance = obstacle.closest_points(points)
        assert clearance == pytest.approx(float(obstacle.clearance(points)), abs=1e-12)
        assert np.linalg.norm(robot_point - obstacle_point) == pytest.approx(abs(clearance), abs=1e-9)
        assert np.all(np.isfinite(robot_point)) and np.all(np.isfinite(obstacle_point))


@pytest.mark.parametrize("name", KIND_NAMES)
def test_the_pybullet_shape_is_the_constraint_s_shape(name) -> None:
    """A tiny probe sphere's PyBullet distance to the kind's shape equals the constraint's
    clearance of that point (a zero-length segment) less the probe's radius."""
    kind = KINDS[name]
    probe_radius = 1e-3
    rng = np.random.default_rng(2)
    client = pybullet.connect(pybullet.DIRECT)
    try:
        probe_shape = pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=probe_radius, physicsClientId=client)
        probe = pybullet.createMultiBody(0.0, probe_shape, physicsClientId=client)
        for obstacle in samples(kind, 8, seed=3):
            shape = kind.mesh(obstacle)
            body = pybullet.createMultiBody(
                0.0,
                shape.create(pybullet, client),
                basePosition=list(shape.position),
                baseOrientation=list(shape.orientation),
                physicsClientId=client,
            )
            for point in rng.uniform([-0.8, -0.8, -0.2], [1.0, 0.8, 1.2], size=(40, 3)):
                expected = float(obstacle.clearance(np.array([point, point])))
                if abs(expected) > 0.5:  # PyBullet's planes and margins are only exact nearby
                    continue
                pybullet.resetBasePositionAndOrientation(probe, point.tolist(), [0, 0, 0, 1], physicsClientId=client)
                found = pybullet.getClosestPoints(probe, body, 2.0, physicsClientId=client)
                measured = min(p[8] for p in found) + probe_radius
                assert measured == pytest.approx(expected, abs=2e-3), (obstacle.name, point)
            pybullet.removeBody(body, physicsClientId=client)
    finally:
        pybullet.disconnect(physicsClientId=client)


@pytest.mark.parametrize("name", KIND_NAMES)
def test_the_drawing_is_a_valid_scene_entity(name, robot) -> None:
    kind = KINDS[name]
    obstacles = samples(kind, 3, seed=4)
    points = robot.create_data().joint_points(Q0)
    for influence in (False, True):
        built = scene_update(0.0, points, obstacles, influence=influence)
        SceneUpdate.FromString(built.encode())  # Foxglove's own descriptor parses it
        message = decoded(built)
        for obstacle in obstacles:
            (entity,) = [e for e in message["entities"] if e["id"] == obstacle.name]
            assert {"key": "kind", "value": name} in entity["metadata"]
            drawn = kind.draw(obstacle, influence)
            count = len(drawn.cubes) + len(drawn.spheres) + len(drawn.cylinders)
            assert count == len(entity["cubes"]) + len(entity["spheres"]) + len(entity["cylinders"]) > 0
            if influence:
                assert count > len(kind.draw(obstacle, False).cubes) + len(kind.draw(obstacle, False).spheres)
