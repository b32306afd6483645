"""The robot's fixed base (link 0): sampled from its collision mesh, and kept out of every scene."""

from pathlib import Path

import numpy as np
import pybullet
import pytest
from click.testing import CliRunner

from ergsim import campaign
from ergsim.cli import main
from ergsim.obstacles.sphere import SphereConstraint
from ergsim.obstacles.wall import WallConstraint
from ergsim.robot.base import BASE_TOLERANCE, base_depth, base_points
from ergsim.robot.description import _mesh_dir
from tests.paths import CONFIGS


def test_the_points_lie_on_the_mesh_that_pybullet_collides():
    """Every sampled point is on (or within rounding of) the surface PyBullet uses for link 0:
    its signed distance to the mesh (a sphere of no size at the point) is ~0."""
    points = base_points()
    assert points.shape[0] > 300 and points[:, 2].min() > -1e-3 and points[:, 2].max() < 0.15
    client = pybullet.connect(pybullet.DIRECT)
    try:
        shape = pybullet.createCollisionShape(
            pybullet.GEOM_MESH, fileName=str(Path(_mesh_dir()) / "link0.obj"), physicsClientId=client
        )
        body = pybullet.createMultiBody(0.0, shape, physicsClientId=client)
        probe_shape = pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=1e-4, physicsClientId=client)
        probe = pybullet.createMultiBody(0.0, probe_shape, basePosition=[1.0, 1.0, 1.0], physicsClientId=client)
        for point in points[:: max(1, points.shape[0] // 60)]:
            outward = point - np.array([-0.045, 0.0, 0.05])
            outward /= np.linalg.norm(outward)
            pybullet.resetBasePositionAndOrientation(
                probe, list(point + 0.01 * outward), [0, 0, 0, 1], physicsClientId=client
            )
            (closest,) = pybullet.getClosestPoints(body, probe, 0.1, physicsClientId=client) or [None]
            assert closest is not None and closest[8] < 0.0101 + 1e-4
    finally:
        pybullet.disconnect(client)


def test_an_obstacle_is_in_the_base_only_when_it_cuts_into_it():
    """A floor at z = 0 (the robot stands on it) touches the base without cutting into it; a
    plane 5 cm higher cuts 5 cm deep; a ball beside the base is out of it, one on it is in."""

    def wall(d: float):
        return lambda body: WallConstraint("floor", [0.0, 0.0, -1.0], d, 100.0, 0.01, 0.05, body=body)

    def ball(x: float):
        return lambda body: SphereConstraint("ball", [x, 0.0, 0.07], 0.05, 150.0, 0.01, 0.1, body=body)

    assert base_depth(wall(0.0)) < BASE_TOLERANCE
    assert base_depth(wall(-0.05)) == pytest.approx(0.05 - base_points()[:, 2].min(), abs=1e-9)
    assert base_depth(ball(0.1)) > 0.01 and base_depth(ball(0.4)) < 0.0


def test_campaign_scenes_never_cut_into_the_base():
    """Scene 424265 of the static campaign drew a wall through the base (110 mm, which no
    controller can pass): the generator now draws another obstacle there."""
    for seed in [*range(40), 424265]:
        for kind, entry in campaign.generate(seed).entries:
            assert base_depth(lambda body, kind=kind, entry=entry: campaign._constraint(kind, entry, body)) <= (
                BASE_TOLERANCE
            )


def test_a_scenario_with_an_obstacle_in_the_base_is_bad_input(tmp_path):
    path = tmp_path / "base.yaml"
    path.write_text(
        f"name: base\ninclude: {CONFIGS / 'erg_paper.yaml'}\nduration: 1.0\n"
        "obstacles:\n  walls:\n"
        "    - {name: wall0, normal: [0.075, 0.394, -0.916], d: -0.0724, delta: 0.01, zeta: 0.1, kappa: 100}\n"
    )
    result = CliRunner().invoke(main, ["validate", str(path)])
    assert result.exit_code == 2
    assert f"{path}:6: obstacles.walls[0]: obstacle 'wall0' cuts" in result.output
    assert "mm into the robot's fixed base (link 0)" in result.output
