"""The moving world around the robot: people, their perception, and pose references.

Each control tick, :meth:`Environment.update` moves the **true** body-part obstacles to where
the trace says the person is (the ground truth that clearances and violations are measured
on). At the perception rate it also takes a perception sample (latency, noise, dropouts),
holds occluded markers (:class:`ergsim.human.MarkerTracker`), and moves the **perceived**
obstacles — the only ones the ERG sees. A pose reference (keyframes, or a plate perceived the
same way) is turned into q_r by IK at the perception rate, warm-started from the previous q_r.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ergsim.erg.constraints import ObstacleConstraint
from ergsim.human import HeadPart, LowerArmPart, MarkerTracker, PartGeometry, UpperArmPart, part_geometry
from ergsim.human.body import COINCIDENT, part_markers
from ergsim.ik import IKSolver
from ergsim.pose import PoseKeyframes, plate_pose
from ergsim.robot.model import RobotModel
from ergsim.sim.perception import Perception

if TYPE_CHECKING:  # the scenario's models sit above sim/ (docs/architecture.md): their types only
    from ergsim.scenario import HumanPartSpec, HumanSpec, PerceptionSpec, PoseReferenceSpec

#: IK iterations for the very first reference, from the initial configuration.
INITIAL_IK_ITERATIONS = 300


@dataclass
class EnvironmentEvent:
    """Something the log's /events should show: ``kind`` (marker_lost, marker_found,
    perception_dropout, ik_unreachable, ik_reachable), a message, structured data."""

    t: float
    kind: str
    message: str
    level: str = "info"
    data: dict = field(default_factory=dict)


def _part(spec: HumanPartSpec):
    if spec.part == "head":
        return HeadPart(spec.name, spec.markers[0], spec.radius)
    if spec.part == "upper_arm":
        return UpperArmPart(spec.name, spec.markers[0], spec.markers[1], spec.radius)
    return LowerArmPart(spec.name, spec.markers[0], spec.markers[1], spec.wrist_shift, spec.radius)


class BodyPartKind(Protocol):
    """What a person's body part needs of the obstacle kind of its shape (the kinds of
    :mod:`ergsim.obstacles`, passed down by :mod:`ergsim.build`): ``body_part``
    builds the constraint of a part (name, radius in m, its κ, δ, ζ, η and DSM switch, the
    robot's body)."""

    @property
    def body_part(self) -> Callable[..., Any] | None: ...


def _constraint(part, spec: HumanPartSpec, body, kinds: Mapping[str, BodyPartKind]) -> ObstacleConstraint:
    """The obstacle of a body part: of the kind its shape is (``kinds[part.kind]``), kept off
    the robot's ``body``."""
    shape = {"kappa": spec.kappa, "delta": spec.delta, "zeta": spec.zeta, "eta": spec.eta, "dsm": spec.dsm}
    build = kinds[part.kind].body_part
    if build is None:
        raise ValueError(f"obstacle kind {part.kind!r} has no body part")
    constraint: ObstacleConstraint = build(spec.name, spec.radius, shape, body)
    return constraint


def _move(obstacle: Any, geometry: PartGeometry) -> None:
    """Move ``obstacle`` to ``geometry``, whose points :func:`part_geometry` has validated
    (finite, shape (3,)): the constraint does not check them again, every tick (its
    ``follow``, defined by its kind's constraint class)."""
    obstacle.follow(geometry)


#: Control ticks of people's true geometry computed at once (:meth:`Person.follow_truth`).
TRUTH_BLOCK_TICKS = 1000


class _TruthBlock:
    """Every body part's true geometry over the control ticks ``first`` … ``first + count − 1``
    (``times``: ``ticks · dt``), computed at once: per part, its obstacle's ``move``, the points
    to move it to at each tick (m) and whether its markers were all seen (or held) then."""

    def __init__(self, first: int, times: np.ndarray, moves: list[tuple]):
        self.first = first
        self.count = times.shape[0]
        self.times = times.tolist()
        self.moves = moves


class Person:
    """One person: a true and a perceived obstacle per body part.

    The true parts follow the trace every control tick (:meth:`follow_truth`): the trace is
    recorded data, so their geometry is computed for a block of ticks at once, vectorised over
    time, with the same operations as :meth:`update_truth` (the reference, one tick at a time)
    and so the same values.
    """

    def __init__(
        self,
        spec: HumanSpec,
        perception: PerceptionSpec,
        rng: np.random.Generator,
        body=None,
        *,
        kinds: Mapping[str, BodyPartKind],
    ) -> None:
        self.name = spec.name
        self.trace = spec.trace.load()
        self.parts = [_part(part) for part in spec.parts]
        pairs = list(zip(self.parts, spec.parts, strict=True))
        self.true = [_constraint(part, part_spec, body, kinds) for part, part_spec in pairs]
        self.perceived = [_constraint(part, part_spec, body, kinds) for part, part_spec in pairs]
        self.perception = Perception(self.trace, perception.latency, perception.noise_std, perception.dropout, rng)
        self.tracker = MarkerTracker(self.trace.markers, spec.trace.max_gap)
        self._last_truth = np.full((len(self.trace.markers), 3), np.nan)
        self._columns = {name: index for index, name in enumerate(self.trace.markers)}
        self._block: _TruthBlock | None = None

    def _positions(self, markers: np.ndarray) -> dict[str, np.ndarray]:
        return dict(zip(self.trace.markers, markers, strict=True))

    def update_truth(self, t: float) -> None:
        """Move the true obstacles to the trace at ``t`` (occluded samples hold their last value)."""
        now = self.trace.position(t)
        seen = np.isfinite(now).all(axis=1)
        self._last_truth[seen] = now[seen]
        positions = self._positions(self._last_truth)
        for part, obstacle in zip(self.parts, self.true, strict=True):
            geometry = part_geometry(part, positions)
            if geometry is not None:
                _move(obstacle, geometry)

    def follow_truth(self, k: int, t: float, dt: float) -> None:
        """Move the true obstacles to the trace at control tick ``k`` (time ``t`` = ``k · dt``, s),
        as :meth:`update_truth` does, from the precomputed block of ticks (the next one when ``k``
        leaves it). The ticks come in order, as the loop runs them (a ValueError otherwise)."""
        block = self._block
        j = -1 if block is None else k - block.first
        if not 0 <= j < (0 if block is None else block.count):
            if block is not None and j != block.count:
                raise ValueError(f"{self.name}: tick {k} does not follow tick {block.first + block.count - 1}")
            block = self._block = self._truth_block(k, dt)
            j = 0
        if block.times[j] != t:
            raise ValueError(f"{self.name}: tick {k} is at {block.times[j]!r} s, not {t!r} s")
        for move, rows, valid in block.moves:
            if valid[j]:
                move(*rows[j], checked=True)

    def _truth_block(self, first: int, dt: float, count: int = TRUTH_BLOCK_TICKS) -> _TruthBlock:
        """The parts' geometry over ticks ``first`` … ``first + count − 1``, the markers held at
        their last seen positions as in :meth:`update_truth` (from where the truth was last
        updated, and then from block to block)."""
        times = np.arange(first, first + count) * dt
        now = self.trace.positions_at(times)  # (N, M, 3)
        seen = np.isfinite(now).all(axis=2)  # (N, M)
        ticks = np.arange(count)[:, None]
        latest = np.maximum.accumulate(np.where(seen, ticks, -1), axis=0)  # the last tick each marker was seen
        last_seen = now[np.maximum(latest, 0), np.arange(now.shape[1])]
        held = np.where((latest >= 0)[:, :, None], last_seen, self._last_truth)
        self._last_truth = held[-1].copy()
        moves = []
        for part, obstacle in zip(self.parts, self.true, strict=True):
            columns = [held[:, self._columns[marker]] for marker in part_markers(part)]
            finite = np.all([np.isfinite(c).all(axis=1) for c in columns], axis=0)
            if part.kind == "sphere":
                points = (columns[0].copy(),)  # the sphere's centre
            elif isinstance(part, UpperArmPart):
                points = (columns[0].copy(), columns[1].copy())  # the cylinder's axis
            else:
                elbow, forearm = columns
                along = forearm - elbow
                length = np.array([np.linalg.norm(a) for a in along])
                with np.errstate(divide="ignore", invalid="ignore"):
                    wrist = forearm + (part.wrist_shift / length)[:, None] * along
                coincident = length < COINCIDENT
                wrist[coincident] = forearm[coincident]
                points = (elbow.copy(), wrist)
            moves.append((obstacle.move, list(zip(*points, strict=True)), finite.tolist()))
        return _TruthBlock(first, times, moves)

    def perceive(self, t: float, events: list[EnvironmentEvent]) -> None:
        """Take a perception sample at ``t`` and move the perceived obstacles."""
        observed = self.perception.sample(t)
        if observed is None:
            events.append(EnvironmentEvent(t, "perception_dropout", f"{self.name}: perception sample lost", "debug"))
            return
        held = self.tracker.update(t, observed)
        for event in self.tracker.drain_events():
            kind = f"marker_{event.kind}"
            level = "warning" if event.kind == "lost" else "info"
            message = f"{self.name}: marker {event.marker} {event.kind}"
            events.append(EnvironmentEvent(event.t, kind, message, level, {"human": self.name, "marker": event.marker}))
        positions = self._positions(held)
        for part, obstacle in zip(self.parts, self.perceived, strict=True):
            geometry = part_geometry(part, positions)
            if geometry is not None:
                _move(obstacle, geometry)


class PoseTarget:
    """Where the end effector should be: pose keyframes, or a perceived plate."""

    def __init__(self, spec: PoseReferenceSpec, perception: PerceptionSpec, rng: np.random.Generator) -> None:
        self.keyframes = None
        self.plate = None
        if spec.keyframes is not None:
            frames = spec.keyframes
            self.keyframes = PoseKeyframes(
                [k.t for k in frames], [k.position for k in frames], [k.rotation for k in frames]
            )
        else:
            plate = spec.plate
            trace = plate.trace.load()
            self.plate = plate
            self.trace = trace
            self.indices = [trace.index(name) for name in plate.markers]
            self.perception = Perception(trace, perception.latency, perception.noise_std, perception.dropout, rng)
            self.tracker = MarkerTracker(trace.markers, plate.trace.max_gap)
        self.pose: np.ndarray | None = None

    def true_pose(self, t: float) -> np.ndarray | None:
        """The target without perception (for the log and the first IK), 4×4."""
        if self.keyframes is not None:
            return self.keyframes.pose(t)
        points = self.trace.position(t)[self.indices]
        if not np.isfinite(points).all():
            return None
        return plate_pose(points, self.plate.offset, self.plate.up)

    def perceive(self, t: float, events: list[EnvironmentEvent]) -> np.ndarray | None:
        """The target as the system sees it at ``t``; None while it cannot be seen."""
        if self.keyframes is not None:
            self.pose = self.keyframes.pose(t)
            return self.pose
        observed = self.perception.sample(t)
        if observed is None:
            events.append(EnvironmentEvent(t, "perception_dropout", "plate: perception sample lost", "debug"))
            return self.pose
        held = self.tracker.update(t, observed)
        for event in self.tracker.drain_events():
            level = "warning" if event.kind == "lost" else "info"
            events.append(
                EnvironmentEvent(event.t, f"marker_{event.kind}", f"plate: marker {event.marker} {event.kind}", level)
            )
        points = held[self.indices]
        if np.isfinite(points).all():
            self.pose = plate_pose(points, self.plate.offset, self.plate.up)
        return self.pose


class Environment:
    """People, perception and the pose reference of one run.

    Args:
        humans, perception, pose: the scenario's sections.
        robot, q_min, q_max, q0: for the IK (joint range in rad, initial configuration).
        perception_every: control ticks per perception sample.
        seed: the scenario's seed (the only randomness).
        control_period: s; given, the people's true geometry is computed for blocks of ticks at
            once (:meth:`Person.follow_truth`), else one tick at a time.
    """

    def __init__(
        self,
        humans: tuple[HumanSpec, ...],
        perception: PerceptionSpec,
        pose: PoseReferenceSpec | None,
        robot: RobotModel,
        q_min: np.ndarray,
        q_max: np.ndarray,
        q0: np.ndarray,
        perception_every: int,
        seed: int,
        control_period: float | None = None,
        *,
        kinds: Mapping[str, BodyPartKind],
    ) -> None:
        rng = np.random.default_rng(seed)
        self.people = [Person(spec, perception, rng, robot.body, kinds=kinds) for spec in humans]
        self.perception_every = perception_every
        self.control_period = control_period
        self.events: list[EnvironmentEvent] = []
        self.target = PoseTarget(pose, perception, rng) if pose is not None else None
        self.q_r = np.array(q0, dtype=float)
        self.ik_errors: list[tuple[float, float]] = []
        self.ik_unreachable = 0
        self._ik_failing = False
        if self.target is not None:
            self.solver = IKSolver(robot, q_min, q_max, iterations=pose.ik_iterations, damping=pose.ik_damping)
            first = self.target.true_pose(0.0)
            if first is not None:
                self._solve(0.0, first, INITIAL_IK_ITERATIONS)
        for person in self.people:
            person.update_truth(0.0)

    @property
    def true_obstacles(self) -> list[ObstacleConstraint]:
        """Body parts where the people really are (for clearances and violations)."""
        return [o for person in self.people for o in person.true]

    @property
    def perceived_obstacles(self) -> list[ObstacleConstraint]:
        """Body parts where the ERG believes they are."""
        return [o for person in self.people for o in person.perceived]

    def reference(self, t: float) -> np.ndarray:
        """q_r(t), rad: the latest IK solution (held between perception samples)."""
        return self.q_r

    def update(self, k: int, t: float) -> None:
        """Control tick ``k`` at time ``t``: truth every tick, perception and IK at their rate."""
        dt = self.control_period
        for person in self.people:
            if dt is None:
                person.update_truth(t)
            else:
                person.follow_truth(k, t, dt)
        if k % self.perception_every:
            return
        for person in self.people:
            person.perceive(t, self.events)
        if self.target is not None:
            pose = self.target.perceive(t, self.events)
            if pose is not None:
                self._solve(t, pose, None)

    def _solve(self, t: float, pose: np.ndarray, iterations: int | None) -> None:
        result = self.solver.solve(pose, self.q_r, iterations)
        self.q_r = result.q
        self.ik_errors.append((result.position_error, result.rotation_error))
        if not result.converged and not self._ik_failing:
            self.ik_unreachable += 1
            self.events.append(
                EnvironmentEvent(
                    t,
                    "ik_unreachable",
                    f"IK: target not reached ({result.position_error * 1e3:.1f} mm, "
                    f"{np.degrees(result.rotation_error):.2f} deg off); closest solution used",
                    "warning",
                    {"position_error": result.position_error, "rotation_error": result.rotation_error},
                )
            )
        elif result.converged and self._ik_failing:
            self.events.append(EnvironmentEvent(t, "ik_reachable", "IK: target reached again"))
        self._ik_failing = not result.converged

    def drain_events(self) -> list[EnvironmentEvent]:
        events, self.events = self.events, []
        return events
