"""The Foxglove 3-D channels: /tf (link frames), /scene/robot (meshes), /scene/body (capsules), /scene."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ergsim.erg.constraints import ObstacleConstraint
from ergsim.erg.governor import GovernorStep
from ergsim.log.meshes import link_shapes
from ergsim.log.scene import body_update, robot_update, scene_update, transforms
from ergsim.observers.measure import Measure
from ergsim.robot.description import FLANGE_FRAME
from ergsim.robot.model import RobotModel
from ergsim.sim.loop import ControlTick

#: Rate of /scene (obstacles, people, distance lines), Hz.
SCENE_RATE = 20.0
#: The URDF link of the payload's collision sphere: drawn as the payload (robot_update), not as a link.
PAYLOAD_LINK = "payload"


def link_frames(robot: RobotModel) -> list[tuple[int, str]]:
    """(Pinocchio frame index, name) of every link frame of the robot (its BODY frames): the
    child frames of /tf."""
    return [(i, frame.name) for i, frame in enumerate(robot.model.frames) if frame.type == pin.FrameType.BODY]


def segment_frames(robot: RobotModel) -> list[str]:
    """For each segment of the robot's body, the link frame it is fixed in.

    Body point k < n is p_{k+1}, the origin of joint k + 1 (fixed in that joint's link and in its
    parent's); p_{n+1} and the extra points (the payload) are fixed in the last joint's link. A
    segment p_a → p_b (a ≤ b, b = a + 1 on the chain) is thus fixed in the link of joint
    min(a + 1, n): its start is that link's origin and its end a fixed point of it."""
    model = robot.model
    joint_link: dict[int, str] = {}
    for frame in model.frames:
        identity = np.allclose(frame.placement.homogeneous, np.eye(4))
        if frame.type == pin.FrameType.BODY and frame.parentJoint not in joint_link and identity:
            joint_link[frame.parentJoint] = frame.name
    body = robot.body
    return [joint_link[min(int(min(a, b)) + 1, robot.nq)] for a, b in zip(body.starts, body.ends, strict=True)]


class SceneSampler:
    """Writes the 3-D scene in the pose of the true state.

    - at the first tick: ``/scene/robot`` (the URDF's link meshes and the payload) and
      ``/scene/body`` (the ERG's capsules or segments), both locked to the link frames;
    - every ``tf_every`` control ticks (the ERG's period): ``/tf``, every link frame's pose;
    - every ``every`` control ticks: ``/scene`` (the true obstacles, with their distance lines).

    Args:
        log: the run log (:class:`ergsim.log.RunLog`).
        measure: the tick's shared measurements (the body points; its robot gives the frames).
        obstacles: the true obstacles to draw, with their shortest distance lines.
        every: control ticks between /scene messages (``round(1 / (SCENE_RATE · dt))``).
        tf_every: control ticks between /tf messages (the ERG's period); ``every`` if None.
    """

    def __init__(
        self, log, measure: Measure, obstacles: Sequence[ObstacleConstraint], every: int, tf_every: int | None = None
    ) -> None:
        self.log = log
        self.measure = measure
        self.obstacles = list(obstacles)
        self.every = every
        self.tf_every = every if tf_every is None else tf_every
        self.robot = measure.data.robot
        # Its own Pinocchio data: the frames are computed here, apart from the metrics' data.
        self._model = self.robot.model
        self._data = self._model.createData()
        frames = link_frames(self.robot)
        self._frame_ids = [i for i, _ in frames]
        self._frame_names = [name for _, name in frames]
        self._started = False

    def on_erg(self, t: float, step: GovernorStep) -> None:
        pass

    def _placements(self, q: np.ndarray) -> np.ndarray:
        """Each link frame's (x, y, z, qx, qy, qz, qw) at q, quaternions with w ≥ 0."""
        pin.forwardKinematics(self._model, self._data, q)
        pin.updateFramePlacements(self._model, self._data)
        placements = self._data.oMf
        rows = np.array([pin.SE3ToXYZQUAT(placements[i]) for i in self._frame_ids])
        rows[rows[:, 6] < 0.0, 3:] *= -1.0
        return rows

    def _start(self, tick: ControlTick) -> None:
        robot = self.robot
        description = robot.description
        payload = description.payload
        drawn = None
        if payload is not None and payload.mass > 0:
            drawn = (FLANGE_FRAME, payload.com.tolist(), payload.radius, f"{payload.mass:g} kg")
        self.log.robot(tick.t, robot_update(tick.t, link_shapes(description.urdf, frozenset({PAYLOAD_LINK})), drawn))
        names = segment_frames(robot)
        by_name = {name: i for i, name in zip(self._frame_ids, self._frame_names, strict=True)}
        pin.forwardKinematics(self._model, self._data, tick.q)
        pin.updateFramePlacements(self._model, self._data)
        poses = [(name, np.array(self._data.oMf[by_name[name]].homogeneous)) for name in names]
        self.log.body(tick.t, body_update(tick.t, robot.body, self.measure.points(tick), poses))
        self._started = True

    def on_control(self, tick: ControlTick) -> None:
        if not self._started:
            self._start(tick)
        t = tick.t
        if tick.k % self.tf_every == 0:
            self.log.transforms(t, transforms(t, self._frame_names, self._placements(tick.q)))
        if tick.k % self.every == 0:
            self.log.scene(t, scene_update(t, self.measure.points(tick), self.obstacles))
