"""Whether a scenario's robot starts (or is sent) into a static obstacle, with its body model.

Started inside one (or its static margin δ), the robot has nowhere admissible to go and the run
says nothing useful: a start there is bad input, a reference step there a warning.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Sequence

import numpy as np

from ergsim.obstacles import KINDS
from ergsim.robot import PandaDescription, Payload, RobotModel
from ergsim.robot.base import BASE_TOLERANCE, base_depth


@functools.lru_cache(maxsize=8)
def _robot(hand: bool, payload: tuple | None, radii: tuple[float, ...] | None):
    description = PandaDescription(hand=hand, payload=None if payload is None else Payload(*payload))
    return RobotModel(description, radii)


def _model(robot_spec):
    payload = robot_spec.payload
    key = None
    if payload is not None:
        inertia = None if payload.inertia is None else tuple(payload.inertia)
        key = (payload.mass, tuple(payload.com), inertia, payload.radius)
    radii = robot_spec.radii
    return _robot(robot_spec.hand, key, None if radii is None else tuple(float(r) for r in radii))


def _worst(obstacle, points: np.ndarray) -> tuple[str, float]:
    """The part of the body nearest to the obstacle (a segment; for a wall a point) and its clearance, m."""
    clearances = obstacle.clearances(points)
    i = int(np.argmin(clearances))
    body = obstacle.body_for(points)
    if not obstacle.per_point:
        return f"segment {body.label(i)}", float(clearances[i])
    payload = i >= points.shape[0] - body.extra_offsets.shape[0]  # the body points beyond p_(n+1)
    return f"point {'the payload' if payload else f'p{i + 1}'}", float(clearances[i])


def _collisions(robot_spec, obstacles_spec, q: np.ndarray) -> Iterator[tuple[str, str, float, float]]:
    """(obstacle name, body part, clearance m, δ m) of each static obstacle q puts the body within δ of."""
    robot = _model(robot_spec)
    points = robot.create_data().body_points(q)
    for kind in KINDS.values():
        for spec in getattr(obstacles_spec, kind.group, ()):
            obstacle = kind.build(spec, robot.body)
            part, clearance = _worst(obstacle, points)
            if clearance < obstacle.delta:
                yield spec.name, part, clearance, obstacle.delta


def base_collisions(obstacles_spec) -> Iterator[tuple[str, int, str]]:
    """(obstacles group, index, message) of each static obstacle that cuts into the robot's fixed
    base (link 0) beyond :data:`ergsim.robot.base.BASE_TOLERANCE`: no controller could keep it off."""
    for kind in KINDS.values():
        for i, spec in enumerate(getattr(obstacles_spec, kind.group, ())):
            depth = base_depth(lambda body, kind=kind, spec=spec: kind.build(spec, body))
            if depth > BASE_TOLERANCE:
                cuts = f"obstacle {spec.name!r} cuts {1e3 * depth:.1f} mm into the robot's fixed base (link 0)"
                yield kind.group, i, f"{cuts}, which no controller can move: move the obstacle"


def starting_collisions(robot_spec, obstacles_spec) -> Iterator[str]:
    """One message per static obstacle that the initial configuration q0 is in, or within δ of."""
    model = "the paper's segments" if robot_spec.radii is None else "its capsules"
    for name, part, clearance, delta in _collisions(robot_spec, obstacles_spec, robot_spec.q0):
        where = "inside" if clearance < 0.0 else f"within the static margin δ = {delta:g} m of"
        yield (
            f"the robot starts {where} obstacle {name!r}: {part} has a clearance of {clearance:.4f} m "
            f"({model}); move q0 or the obstacle"
        )


def step_collisions(robot_spec, obstacles_spec, steps: Sequence) -> Iterator[tuple[int, str]]:
    """(step index, message) for each joint step whose configuration is inside an obstacle or
    within its δ: steady-state inadmissible, so the ERG will stop short of it."""
    for i, step in enumerate(steps):
        for name, part, clearance, delta in _collisions(robot_spec, obstacles_spec, step.q):
            puts = f"puts {part} {clearance:.4f} m from obstacle {name!r} (δ = {delta:g} m)"
            yield i, f"{puts}: steady-state inadmissible, the ERG will stop short of it"
