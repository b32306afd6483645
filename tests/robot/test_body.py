"""The robot's body: body points and their Jacobians, capsules that cover the real Panda's
meshes (recomputed from the meshes, and checked with PyBullet's closest points)."""

from __future__ import annotations

import numpy as np
import pytest

from ergsim._pybullet import pybullet
from ergsim.errors import ParameterError
from ergsim.robot import PandaDescription, Payload, RobotModel
from ergsim.robot.body import Body, panda_body
from ergsim.robot.capsules import PANDA_LINK_RADII, covering_radii, panda_link_radii
from tests.conftest import Q0, random_configurations

PAYLOAD = Payload(2.5, [0.0, 0.0, 0.05], radius=0.05)


def capsule_model(hand: bool) -> RobotModel:
    description = PandaDescription(hand=hand, payload=None if hand else PAYLOAD)
    return RobotModel(description, panda_link_radii(hand))


def test_the_paper_s_body_is_the_joint_segments() -> None:
    robot = RobotModel(PandaDescription(hand=False, payload=PAYLOAD))
    assert robot.body.is_skeleton and robot.body.n_points == 8
    np.testing.assert_array_equal(robot.body.starts, np.arange(7))
    np.testing.assert_array_equal(robot.create_data().body_points(Q0), robot.create_data().joint_points(Q0))


def test_the_payload_is_a_sphere_at_its_centre_of_mass() -> None:
    robot = capsule_model(hand=False)
    body = robot.body
    assert body.labels[-1] == "payload" and body.radii[-1] == 0.05 and body.n_points == 9
    assert body.starts[-1] == body.ends[-1] == 8  # a zero-length segment
    data = robot.create_data()
    points = data.body_points(Q0)
    flange = data.ee_pose(Q0)  # the flange frame (no hand)
    np.testing.assert_allclose(points[8], flange[:3, :3] @ [0.0, 0.0, 0.05] + flange[:3, 3], atol=1e-12)
    # The wall-wise radius of a point is the largest of the capsules that end there.
    assert body.point_radii[7] == body.radii[6] and body.point_radii[8] == 0.05


def test_body_jacobians_match_finite_differences(limits) -> None:
    robot = capsule_model(hand=False)
    data = robot.create_data()
    eps = 1e-7
    for q in random_configurations(limits, 10, seed=8):
        jacobians = data.body_jacobians(q)
        assert jacobians.shape == (9, 3, 7)
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = eps
            numeric = (data.body_points(q + dq) - data.body_points(q - dq)) / (2 * eps)
            np.testing.assert_allclose(jacobians[:, :, j], numeric, atol=1e-7)


def test_bad_bodies() -> None:
    with pytest.raises(ParameterError, match=r"^link_radii: expected 7 values, got 6"):
        panda_body(8, [0.1] * 6)
    with pytest.raises(ParameterError, match=r"^link_radii: values must be >= 0"):
        Body.chain(8, [0.1, 0.1, -0.1, 0.1, 0.1, 0.1, 0.1])
    body = Body.chain(8, [0.1] * 7)
    with pytest.raises(ParameterError, match=r"^points: expected 8 body points, got 9"):
        body.segments(np.zeros((9, 3)))


@pytest.mark.parametrize("hand", [False, True], ids=["flange", "hand"])
def test_the_panda_radii_are_the_least_that_cover_the_meshes(hand: bool) -> None:
    """Recomputed from the installed collision meshes: equal to the shipped set, so a change of
    the meshes (or of the kinematics) shows up here."""
    radii, assignment = covering_radii(hand)
    assert radii == PANDA_LINK_RADII["hand" if hand else "flange"]
    assert assignment["panda_link5"] == 3  # the forearm is covered by the elbow-to-wrist segment
    assert radii[4] == 0.0  # no link is given to the zero-length wrist segment p5 → p6


def _capsule_clearance(points: np.ndarray, body: Body, probe: np.ndarray) -> float:
    """The least distance (m) of a point to the body's capsules (negative inside)."""
    starts, ends = body.segments(points)
    direction = ends - starts
    length_sq = (direction * direction).sum(axis=1)
    lam = np.clip(((probe - starts) * direction).sum(axis=1) / np.where(length_sq > 0, length_sq, 1.0), 0.0, 1.0)
    lam = np.where(length_sq > 0, lam, 0.0)
    nearest = starts + lam[:, None] * direction
    return float((np.linalg.norm(probe - nearest, axis=1) - body.radii).min())


@pytest.mark.parametrize("hand", [False, True], ids=["flange", "hand"])
def test_the_meshes_lie_inside_the_capsules(hand: bool, limits) -> None:
    """At 200 random configurations, for probe points around the arm, PyBullet's distance from
    the probe to the robot's collision meshes (every link but the fixed base; the hand or the
    payload's sphere included) is never below the probe's distance to the capsules: no part of a
    mesh sticks out of the capsules."""
    robot = capsule_model(hand)
    data = robot.create_data()
    client = pybullet.connect(pybullet.DIRECT)
    rng = np.random.default_rng(11)
    checked = 0
    try:
        panda = pybullet.loadURDF(str(robot.description.urdf_path()), useFixedBase=True, physicsClientId=client)
        joints = [j for j in range(pybullet.getNumJoints(panda, physicsClientId=client))
                  if pybullet.getJointInfo(panda, j, physicsClientId=client)[2] == pybullet.JOINT_REVOLUTE]  # fmt: skip
        links = range(pybullet.getNumJoints(panda, physicsClientId=client))  # every link but the base (-1)
        probe = pybullet.createMultiBody(
            0.0, pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=1e-3, physicsClientId=client),
            physicsClientId=client,
        )  # fmt: skip
        for q in random_configurations(limits, 200, seed=12):
            for joint, angle in zip(joints, q, strict=True):
                pybullet.resetJointState(panda, joint, float(angle), physicsClientId=client)
            points = data.body_points(q)
            for _ in range(3):
                anchor = points[int(rng.integers(1, points.shape[0]))]
                position = anchor + rng.normal(size=3) * 0.12
                capsules = _capsule_clearance(points, robot.body, position)
                if capsules <= 0.002:
                    continue  # inside a capsule: nothing to compare
                pybullet.resetBasePositionAndOrientation(probe, position.tolist(), [0, 0, 0, 1], physicsClientId=client)
                mesh = min(
                    min((p[8] for p in pybullet.getClosestPoints(panda, probe, 1.0, linkIndexA=link,
                                                                 physicsClientId=client)), default=1.0)
                    for link in links
                ) + 1e-3  # fmt: skip
                assert mesh >= capsules - 1e-4, (q, position, mesh, capsules)
                checked += 1
    finally:
        pybullet.disconnect(physicsClientId=client)
    assert checked > 300


def test_scene_draws_the_capsules_at_their_radii() -> None:
    from ergsim.log import decoded
    from ergsim.log.scene import SKELETON_RADIUS, body_update
    from ergsim.observers.scene import segment_frames

    for robot in (capsule_model(hand=False), RobotModel(PandaDescription(hand=False, payload=PAYLOAD))):
        body = robot.body
        data = robot.create_data()
        points = data.body_points(Q0)
        placements = dict(data.link_placements(Q0))
        frames = [(f, placements[f]) for f in segment_frames(robot)]
        message = decoded(body_update(0.0, body, points, frames))
        cylinders = [c for e in message["entities"] for c in e["cylinders"]]
        spheres = [s for e in message["entities"] for s in e["spheres"]]
        starts, ends = body.segments(points)
        long_enough = np.linalg.norm(ends - starts, axis=1) > 1e-9
        drawn = np.where(body.radii > 0, body.radii, SKELETON_RADIUS)[long_enough]
        np.testing.assert_allclose([c["size"]["x"] / 2 for c in cylinders], drawn, atol=1e-15)
        diameters = sorted(s["size"]["x"] for s in spheres)
        if not body.is_skeleton:
            assert max(diameters) == pytest.approx(2 * 0.201)  # the shoulder
            assert 2 * 0.05 in diameters or pytest.approx(2 * 0.092) == max(d for d in diameters if d < 0.3)
        for entity in message["entities"]:
            model = {m["key"]: m["value"] for m in entity["metadata"]}["model"]
            assert model == ("segments (the paper's model)" if body.is_skeleton else "capsules at their radii")
