"""What an obstacle kind declares, in one place: :class:`ObstacleKind`.

A kind (a module of :mod:`ergsim.obstacles`) is an ERG constraint class (its clearance,
repulsion and DSM margin, :class:`ergsim.erg.constraints.ObstacleConstraint`) together with
how a run builds it from the scenario, how PyBullet's mesh-clearance world models it
(:class:`ergsim.sim.shapes.MeshShape`), how /scene draws it
(:class:`ergsim.log.primitives.Primitives`) and how the random static campaign places one.

The layers below the kinds (the log's /scene, the mesh-clearance world, the environment's
people) do not import them: the first two ask an obstacle for its ``draw`` and ``mesh`` (the
kind's functions, as methods of its constraint class: dispatch on the class), and the
environment gets the registry (:data:`ergsim.obstacles.KINDS`) passed down by
:mod:`ergsim.build` to build people's body parts by the name of their shape.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ergsim.erg.constraints import ObstacleConstraint
from ergsim.keys import Flag, NonNegative, Positive, Spec, Text, key, spec
from ergsim.log.primitives import Primitives
from ergsim.sim.shapes import MeshShape

#: Where a person's body part whose markers have never been seen is kept, m (out of every
#: influence margin).
FAR_AWAY = np.array([1.0e3, 1.0e3, 1.0e3])

ObstacleName = Text(pattern=r"[A-Za-z0-9_-]+", why=" (it is used in expect paths such as min_clearance.<name>)")


@spec
class Obstacle(Spec):
    """What every static obstacle's scenario entry has, whatever its kind: its ``name`` and how
    the ERG avoids it (ζ > δ is the constraint's rule, :class:`ergsim.erg.constraints.InfluenceConstraint`)."""

    name: ObstacleName = key("names it in the summary and in expect paths")
    delta: NonNegative = key("m, static margin δ", kw_only=True)
    zeta: Positive = key("m, influence distance ζ", kw_only=True)
    kappa: Positive = key("DSM gain κ", kw_only=True)
    eta: Positive = key("m, repulsion smoothing η", 0.001, kw_only=True)
    dsm: Flag = key("whether the obstacle takes part in the DSM (false: repulsion only, Exp. 2)", True, kw_only=True)


@dataclass(frozen=True)
class Placement:
    """Where the random campaign puts an obstacle: on ``point`` (m), a point of the arm at a
    configuration along the start → target path, which started at ``start_point`` (m); with
    the campaign's margins ``delta`` and ``zeta`` (m)."""

    point: np.ndarray
    start_point: np.ndarray
    delta: float
    zeta: float


@dataclass(frozen=True)
class ObstacleKind:
    """One kind of obstacle.

    Attributes:
        name: the kind's name (``box``): ``max_violation.<name>`` is the worst over all
            obstacles of the kind; /scene's ``kind`` metadata.
        group: the scenario's key (``obstacles.<group>``, e.g. ``boxes``).
        constraint: the ERG constraint class.
        spec: the scenario entry's model (a typed, validated object), or None for a kind that
            only people's body parts use.
        build: ``build(entry, body)``, the constraint of one validated scenario entry for the
            robot's :class:`ergsim.robot.body.Body` (None: the paper's segments).
        mesh: the obstacle's shape in the mesh-clearance world.
        draw: ``draw(obstacle, influence)``, the obstacle's primitives in /scene (with its
            influence zone ζ when ``influence``).
        sample: ``sample(rng, name, placement)``, a random scenario entry for the static
            campaign, or None if the campaign does not use the kind.
        body_part: ``body_part(name, radius, shape, body)`` builds the constraint of a person's
            body part of this shape (parked at :data:`FAR_AWAY` until its markers are seen;
            ``shape`` holds κ, δ, ζ, η and the DSM switch; ``body`` the robot's), or None if no
            body part has this shape.
        follow: ``follow(obstacle, geometry)`` moves it to a body part's
            :class:`ergsim.human.PartGeometry` (whose points are already checked).
    """

    name: str
    group: str
    constraint: type[ObstacleConstraint]
    spec: type | None
    build: Callable[..., ObstacleConstraint]
    mesh: Callable[[ObstacleConstraint], MeshShape]
    draw: Callable[[ObstacleConstraint, bool], Primitives]
    sample: Callable[[np.random.Generator, str, Placement], dict] | None = None
    body_part: Callable[..., ObstacleConstraint] | None = None
    follow: Callable[[ObstacleConstraint, Any], None] | None = None
