"""The robot's body as the ERG sees it: capsules around segments between body points.

The paper models the arm as the segments p_i → p_{i+1} between its joint origins (Sec. III-A);
every clearance is measured to those lines. ergsim can give each segment a radius, so that the
ERG keeps its margins to the robot's surface rather than to its skeleton: a capsule is the set
of points within its radius of its segment, and a point's clearance to an obstacle is the
segment's distance minus the radius. A payload of known size is one more body point, a sphere
(a zero-length segment) at its centre of mass.

Body points: index 0 … n are p_1 … p_{n+1} (the joint origins and the end-effector point of
:meth:`ergsim.robot.RobotData.joint_points`); the extra points that follow (the payload's
centre) are fixed in the frame of the last joint. Segments name their two end points by index.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ergsim import checks
from ergsim.errors import ParameterError


@dataclass(frozen=True, eq=False)
class Body:
    """Capsules around segments between body points.

    Attributes:
        starts, ends: index of each segment's first and last body point, shape (m,).
        radii: each capsule's radius, m, shape (m,); 0 for the paper's segment model.
        extra_offsets: the body points beyond p_{n+1}, as positions in the frame of the last
            joint, m, shape (e, 3) (the payload's centre).
        labels: how messages name each segment (``"p7→p8"``, ``"payload"``).
        point_radii: per body point, the largest radius of the capsules that end there, m: a
            point-wise clearance (a wall's) minus it is the capsules' clearance.
    """

    starts: np.ndarray
    ends: np.ndarray
    radii: np.ndarray
    extra_offsets: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    labels: tuple[str, ...] = ()
    point_radii: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        starts = np.asarray(self.starts, dtype=int)
        ends = np.asarray(self.ends, dtype=int)
        radii = checks.nonnegative_vector("link_radii", self.radii, starts.shape[0])
        offsets = np.asarray(self.extra_offsets, dtype=float).reshape(-1, 3)
        if starts.shape != ends.shape or starts.ndim != 1 or not starts.size:
            raise ParameterError("body", f"segments need start and end indices of one shape, got {starts}, {ends}")
        count = int(max(starts.max(), ends.max())) + 1
        point_radii = np.zeros(count)
        np.maximum.at(point_radii, starts, radii)
        np.maximum.at(point_radii, ends, radii)
        for name, value in (
            ("starts", starts),
            ("ends", ends),
            ("radii", radii),
            ("extra_offsets", offsets),
            ("point_radii", point_radii),
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        labels = tuple(self.labels) or tuple(f"p{a + 1}→p{b + 1}" for a, b in zip(starts, ends, strict=True))
        object.__setattr__(self, "labels", labels)

    @classmethod
    def chain(cls, n_points: int, radii: Sequence[float] | None = None) -> Body:
        """The segments p_i → p_{i+1} of a chain of ``n_points`` points, with ``radii`` (m; zero,
        the paper's segment model, by default)."""
        index = np.arange(n_points - 1)
        return cls(index, index + 1, np.zeros(n_points - 1) if radii is None else np.asarray(radii, dtype=float))

    @property
    def n_points(self) -> int:
        """How many body points the segments span (the length of a points array), P."""
        return self.point_radii.shape[0]

    @property
    def is_skeleton(self) -> bool:
        """True for the paper's model: the joint-origin segments alone, of zero radius."""
        return not self.extra_offsets.size and not np.any(self.radii)

    def segments(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each segment's start and end points for body points (..., P, 3): two (..., m, 3)."""
        if points.shape[-2] != self.n_points:
            raise ParameterError("points", f"expected {self.n_points} body points, got {points.shape[-2]}")
        return points[..., self.starts, :], points[..., self.ends, :]

    def label(self, segment: int) -> str:
        """A segment's name for messages."""
        return self.labels[segment]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Body):
            return NotImplemented
        return (
            np.array_equal(self.starts, other.starts)
            and np.array_equal(self.ends, other.ends)
            and np.array_equal(self.radii, other.radii)
            and np.array_equal(self.extra_offsets, other.extra_offsets)
        )

    __hash__ = None  # type: ignore[assignment]


def panda_body(
    n_points: int,
    link_radii: Sequence[float] | None,
    payload_center: np.ndarray | None = None,
    payload_radius: float = 0.0,
) -> Body:
    """The Panda's body: its chain's segments with ``link_radii`` (m, one per segment; None: the
    paper's segment model) and, when there are radii and the payload has a size, the payload as a
    sphere of ``payload_radius`` (m) at ``payload_center`` (m, in the last joint's frame)."""
    if link_radii is None:
        return Body.chain(n_points)
    radii = checks.nonnegative_vector("link_radii", link_radii, n_points - 1)
    index = np.arange(n_points - 1)
    labels = [f"p{i + 1}→p{i + 2}" for i in index]
    if payload_center is None or payload_radius <= 0.0:
        return Body(index, index + 1, radii, labels=tuple(labels))
    payload = n_points  # the first extra point
    return Body(
        np.append(index, payload),
        np.append(index + 1, payload),
        np.append(radii, payload_radius),
        np.asarray(payload_center, dtype=float).reshape(1, 3),
        (*labels, "payload"),
    )
