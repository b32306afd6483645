"""The scenario's typed objects and their validation. SI units, angles in rad.

Each section of the YAML file has a field table (``_RATES``, ``_ROBOT``, ...) that says which
keys it holds, their types, defaults and ranges; :mod:`ergsim.scenario.fields` reads a mapping
against a table. What a table cannot say (q_min < q_max, ζ > δ, step times, obstacle names,
the expect paths) is checked by the ``_check_*`` functions. The objects are built only once
every check passed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ergsim import checks
from ergsim.errors import ParameterError
from ergsim.log.schemas import REFLEX_KINDS, STATUSES
from ergsim.scenario.errors import (
    OVERRIDE_FILE,
    KeyPath,
    Locations,
    Problem,
    Report,
    format_key,
    in_file_order,
)
from ergsim.scenario.fields import (
    BAD,
    OMIT,
    REQUIRED,
    Block,
    Boolean,
    ByValue,
    Field,
    Integer,
    Items,
    Number,
    Raw,
    String,
    Vector,
    fmt,
    frozen_array,
    number,
    ok,
    read_mapping,
    show,
    suggest,
    whole_multiple,
)
from ergsim.scenario.motion import (
    HUMAN_TABLE,
    PERCEPTION_TABLE,
    POSE_TABLE,
    HumanSpec,
    PerceptionSpec,
    PoseReferenceSpec,
    read_humans,
    read_perception,
    read_pose,
)

N_JOINTS = 7

# --------------------------------------------------------------------------------------------
# The typed objects
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Rates(ByValue):
    """Loop rates (Hz): PD+g control and plant, ERG update, perception. control / erg is whole."""

    control: float
    erg: float
    perception: float


@dataclass(frozen=True, eq=False)
class PayloadSpec(ByValue):
    """A mass tied to the flange: ``mass`` (kg), ``com`` (m, flange frame ``panda_link8``),
    ``inertia`` (kg m², about the COM in the flange frame, as given: 3 values ixx, iyy, izz or 6
    values ixx, iyy, izz, ixy, ixz, iyz, the order of :class:`ergsim.robot.Payload`) or None for
    a point mass."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray | None


@dataclass(frozen=True, eq=False)
class LimitsSpec(ByValue):
    """Limits of constraints (2)-(5): ``tau_max`` (Nm), ``q_min``, ``q_max`` (rad), ``dq_max``
    (rad/s), end-effector ``ee_linear_speed_max`` (m/s) and ``ee_angular_speed_max`` (rad/s)."""

    tau_max: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    dq_max: np.ndarray
    ee_linear_speed_max: float
    ee_angular_speed_max: float


@dataclass(frozen=True, eq=False)
class RobotSpec(ByValue):
    """The Panda: initial state ``q0`` (rad), ``dq0`` (rad/s); PD gains ``kp`` (Nm/rad), ``kd``
    (Nm s/rad) of eq. (9); ``hand``: Franka Hand mounted; ``payload`` or None; ``limits``;
    ``halt_on_reflex``: stop at the first reflex, as the real robot does."""

    q0: np.ndarray
    dq0: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    hand: bool
    payload: PayloadSpec | None
    limits: LimitsSpec
    halt_on_reflex: bool


@dataclass(frozen=True, eq=False)
class TermSpec(ByValue):
    """One ERG term (its NF part and DSM part). ``kappa``: DSM gain κ; ``delta``, ``zeta``
    (rad): static margin δ and influence distance ζ (joint range only); ``e_term`` (J): the
    terminal energy E_term, eq. (41).

    A disabled term may leave its parameters out (None); so may every term of a disabled ERG.
    """

    enabled: bool
    kappa: float | None
    delta: float | None = None
    zeta: float | None = None
    e_term: float | None = None


@dataclass(frozen=True, eq=False)
class PredictionSpec(ByValue):
    """The DSM's trajectory prediction, eqs. (31)-(32): ``steps`` samples ``dt`` (s) apart."""

    dt: float
    steps: int


@dataclass(frozen=True, eq=False)
class ErgSpec(ByValue):
    """The governor, eq. (12). ``enabled`` false: q_v = q_r. ``update``: ``"safeguarded"`` or
    ``"literal"``; ``eta`` (rad): attraction smoothing, eq. (14); ``max_halvings``: bisection
    steps of the safeguarded update; ``safeguard_dt`` (s) or None; ``prediction``;
    ``terminal``: the terminal sets used (``energy``: eq. 41, if its term is enabled too;
    ``clearance``: Γ(q_v) with gain ``terminal_clearance_kappa``); the terms.

    When ``enabled`` is false the block may be partial: absent values are None and absent terms
    are ``TermSpec(enabled=False, kappa=None)``.
    """

    enabled: bool
    update: str
    eta: float | None
    max_halvings: int
    safeguard_dt: float | None
    prediction: PredictionSpec | None
    terminal: tuple[str, ...]
    terminal_clearance_kappa: float | None
    terminal_energy: TermSpec
    torque: TermSpec
    joint_position: TermSpec
    joint_velocity: TermSpec
    ee_velocity: TermSpec

    @property
    def terms(self) -> dict[str, TermSpec]:
        """The five terms by name, in table order."""
        return {name: getattr(self, name) for name in TERM_NAMES}


TERM_NAMES = ("terminal_energy", "torque", "joint_position", "joint_velocity", "ee_velocity")


@dataclass(frozen=True, eq=False)
class JointStep(ByValue):
    """From time ``t`` (s) on, the reference is ``q`` (rad)."""

    t: float
    q: np.ndarray


@dataclass(frozen=True, eq=False)
class ReferenceSpec(ByValue):
    """The reference q_r(t): piecewise constant joint steps (q0 until the first step), or an
    end-effector ``pose`` reference turned into q_r by IK (:mod:`ergsim.scenario.motion`)."""

    joint_steps: tuple[JointStep, ...]
    pose: PoseReferenceSpec | None = None


@dataclass(frozen=True, eq=False)
class WallSpec(ByValue):
    """The half-space c·p > d is forbidden: unit ``normal`` c pointing into it, offset ``d`` (m).
    ``delta``, ``zeta`` (m): static margin and influence distance; ``kappa``: DSM gain; ``eta``
    (m): repulsion smoothing; ``dsm``: whether the wall takes part in the DSM."""

    name: str
    normal: np.ndarray
    d: float
    delta: float
    zeta: float
    kappa: float
    eta: float
    dsm: bool


@dataclass(frozen=True, eq=False)
class SphereSpec(ByValue):
    """A ball of ``radius`` (m) about ``center`` (m); the rest as for :class:`WallSpec`."""

    name: str
    center: np.ndarray
    radius: float
    delta: float
    zeta: float
    kappa: float
    eta: float
    dsm: bool


@dataclass(frozen=True, eq=False)
class CylinderSpec(ByValue):
    """A capsule of ``radius`` (m) about the segment ``p0``-``p1`` (m); the rest as for walls."""

    name: str
    p0: np.ndarray
    p1: np.ndarray
    radius: float
    delta: float
    zeta: float
    kappa: float
    eta: float
    dsm: bool


@dataclass(frozen=True, eq=False)
class ObstaclesSpec(ByValue):
    """Static obstacles, by type."""

    walls: tuple[WallSpec, ...]
    spheres: tuple[SphereSpec, ...]
    cylinders: tuple[CylinderSpec, ...]

    @property
    def all(self) -> tuple[WallSpec | SphereSpec | CylinderSpec, ...]:
        """Every obstacle: walls, then spheres, then cylinders."""
        return (*self.walls, *self.spheres, *self.cylinders)


@dataclass(frozen=True)
class Expectation:
    """A check of one summary metric (``check``, a dotted path into summary.json).

    ``min``/``max``: bounds on a number; ``equals``: the value of ``status``, or ``"none"`` for
    ``reflexes`` (no reflex at all); ``any_of``: reflex kinds for ``reflexes``.
    """

    check: str
    min: float | None = None
    max: float | None = None
    equals: str | None = None
    any_of: tuple[str, ...] | None = None


@dataclass(frozen=True, eq=False)
class Scenario(ByValue):
    """A validated scenario.

    Attributes:
        name: names the output folder. description: free text. duration (s). seed: the only
            source of randomness.
        rates, robot, erg, reference, obstacles: the sections.
        expect: the checks of ``ergsim run --check`` and ``ergsim replay``, in file order.
        source: the scenario file; source_text: its text (before includes).
        resolved: the merged, overridden document with defaults filled in (plain Python data).
        warnings: problems that do not stop the run.
    """

    name: str
    description: str
    duration: float
    seed: int
    rates: Rates
    robot: RobotSpec
    erg: ErgSpec
    reference: ReferenceSpec
    obstacles: ObstaclesSpec
    humans: tuple[HumanSpec, ...]
    perception: PerceptionSpec
    expect: tuple[Expectation, ...]
    windows: tuple[tuple[float, float], ...]
    source: Path
    source_text: str
    resolved: dict[str, Any]
    warnings: tuple[Problem, ...]

    def resolved_yaml(self) -> str:
        """``resolved`` as YAML (safe dumper, keys in schema order, vectors on one line).

        Loading it again gives an equal scenario.
        """
        return yaml.dump(self.resolved, Dumper=_Dumper, sort_keys=False, allow_unicode=True)


class _Dumper(yaml.SafeDumper):
    """The safe dumper, writing lists of numbers in flow style: ``q0: [0.0, -0.7854, ...]``."""

    def represent_list(self, data: list) -> yaml.Node:
        flow = all(isinstance(item, int | float | str | bool) or item is None for item in data) and bool(data)
        return self.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow or None)


_Dumper.add_representer(list, _Dumper.represent_list)


# --------------------------------------------------------------------------------------------
# The field tables
# --------------------------------------------------------------------------------------------

_JOINTS = Vector(N_JOINTS)
_NAME = r"[A-Za-z0-9_.-]+"
_OBSTACLE_NAME = r"[A-Za-z0-9_-]+"

_RATES = {
    "control": Number(1000.0, gt=0),
    "erg": Number(100.0, gt=0),
    "perception": Number(100.0, gt=0),
}

_PAYLOAD = {
    "mass": Number(ge=0),
    "com": Vector(3, (0.0, 0.0, 0.0)),
    "inertia": Vector((3, 6), None, nullable=True),
}

_LIMITS = {
    "tau_max": Vector(N_JOINTS, gt=0),
    "q_min": _JOINTS,
    "q_max": _JOINTS,
    "dq_max": Vector(N_JOINTS, gt=0),
    "ee_linear_speed_max": Number(gt=0),
    "ee_angular_speed_max": Number(gt=0),
}

_ROBOT = {
    "q0": _JOINTS,
    "dq0": Vector(N_JOINTS, (0.0,) * N_JOINTS),
    "kp": Vector(N_JOINTS, gt=0),
    "kd": Vector(N_JOINTS, gt=0),
    "hand": Boolean(False),
    "payload": Block(_PAYLOAD, None, nullable=True),
    "limits": Block(_LIMITS),
    "halt_on_reflex": Boolean(False),
}

_ENABLED = Boolean(True)
_KAPPA = Number(gt=0)
_TERM_HINT = " (give its parameters, or write {enabled: false} to drop the term)"
_TERMS = {
    "terminal_energy": {"enabled": _ENABLED, "e_term": Number(gt=0), "kappa": _KAPPA},
    "torque": {"enabled": _ENABLED, "kappa": _KAPPA},
    "joint_position": {"enabled": _ENABLED, "kappa": _KAPPA, "delta": Number(ge=0), "zeta": Number(gt=0)},
    "joint_velocity": {"enabled": _ENABLED, "kappa": _KAPPA},
    "ee_velocity": {"enabled": _ENABLED, "kappa": _KAPPA},
}


class _TerminalSets(Field):
    """``erg.terminal``: which terminal sets bound the arm after the horizon, a non-empty list of
    ``energy`` (the paper's E_term, eq. 41) and ``clearance`` (Γ(q_v): the arm cannot reach a
    static obstacle; ergsim.erg.constraints.terminal_clearance)."""

    CHOICES = ("energy", "clearance")

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        if isinstance(raw, str):
            raw = [raw]
        if not isinstance(raw, list) or not raw or not all(isinstance(item, str) for item in raw):
            report.error(path, f"expected a list of terminal sets ({', '.join(self.CHOICES)}), got {show(raw)}")
            return BAD, raw
        unknown = [item for item in raw if item not in self.CHOICES]
        if unknown:
            report.error(path, f"unknown terminal set {unknown[0]!r}{suggest(unknown[0], self.CHOICES)}")
            return BAD, raw
        return tuple(dict.fromkeys(raw)), list(dict.fromkeys(raw))


_ERG: dict[str, Field] = {
    "enabled": _ENABLED,
    "update": String("safeguarded", choices=("safeguarded", "literal")),
    "eta": Number(gt=0),
    "max_halvings": Integer(10, ge=0),
    "safeguard_dt": Number(None, gt=0, nullable=True),
    "prediction": Block({"dt": Number(gt=0), "steps": Integer(ge=1)}, REQUIRED, hint=" (e.g. {dt: 0.002, steps: 100})"),
    "terminal": _TerminalSets(["energy", "clearance"]),
    "terminal_clearance": Block({"kappa": Number(7.5, gt=0)}),
    **{name: Block(table, REQUIRED, switch="enabled", hint=_TERM_HINT) for name, table in _TERMS.items()},
}

_STEP = {"t": Number(ge=0), "q": _JOINTS}
_REFERENCE = {"joint_steps": Items(_STEP), "pose": Block(POSE_TABLE, OMIT)}

_SHAPE = {
    "delta": Number(ge=0),
    "zeta": Number(gt=0),
    "kappa": _KAPPA,
    "eta": Number(0.001, gt=0),
    "dsm": Boolean(True),
}
_OBSTACLE = String(pattern=_OBSTACLE_NAME, why=" (it is used in expect paths such as min_clearance.<name>)")
_WALL = {"name": _OBSTACLE, "normal": Vector(3, OMIT), "normal_deg": Number(OMIT), "d": Number(), **_SHAPE}
_SPHERE = {"name": _OBSTACLE, "center": Vector(3), "radius": Number(gt=0), **_SHAPE}
_CYLINDER = {"name": _OBSTACLE, "p0": Vector(3), "p1": Vector(3), "radius": Number(gt=0), **_SHAPE}
_OBSTACLES = {"walls": Items(_WALL), "spheres": Items(_SPHERE), "cylinders": Items(_CYLINDER)}
_OBSTACLE_TYPES = {"walls": "wall", "spheres": "sphere", "cylinders": "cylinder"}

_TOP = {
    "name": String(pattern=_NAME, why=" (it names the output folder)"),
    "description": String(""),
    "duration": Number(gt=0),
    "seed": Integer(0, ge=0),
    "rates": Block(_RATES),
    "robot": Block(_ROBOT),
    "erg": Block(_ERG, switch="enabled"),
    "reference": Block(_REFERENCE),
    "obstacles": Block(_OBSTACLES),
    "humans": Items(HUMAN_TABLE),
    "perception": Block(PERCEPTION_TABLE),
    "expect": Raw({}),
}

# --------------------------------------------------------------------------------------------
# What summary.json offers to `expect`
# --------------------------------------------------------------------------------------------

RESERVED_NAMES = (
    "torque",
    "joint_position",
    "joint_velocity",
    "ee_velocity",
    "ee_linear_velocity",
    "ee_angular_velocity",
    "terminal_energy",
    "wall",
    "sphere",
    "cylinder",
)
_PLAIN_METRICS = (
    "min_dsm",
    "dsm_zero_fraction",
    "final_error.qr_qv",
    "final_error.qr_q",
    "final_error.qv_q",
    "max_error.qr_q",
    "max_error.qr_qv",
    "delta_zero_time_s",
    "max_speed_when_delta_zero",
    "human.violation_time_s",
    "human.delta_zero_fraction",
    "human.max_ee_speed",
    "human.max_joint_speed",
    "human.mean_ee_speed",
    "human.delta_zero_fraction_perceived",
    "human.max_marker_speed",
    "max_ee_speed",
    "ik.max_position_error",
    "ik.max_rotation_error",
    "ik.unreachable_events",
    "status",
    "reflexes",
)


#: Metrics for which a bare number in ``expect`` is a lower bound (all others: an upper bound).
_LOWER_BOUND_PREFIXES = ("min_", "final_clearance.", "human.delta_zero_fraction", "human.max_marker_speed")
#: What a window of ``expect: windows:`` measures between its ``from`` and ``to`` times.
WINDOW_METRICS = ("max_error.qr_q", "max_error.qr_qv", "max_ee_speed")


def is_lower_bound(check: str) -> bool:
    """Whether a bare number bounds ``check`` from below (clearances, DSM) rather than above."""
    metric = check.split(".", 2)[2] if check.startswith("windows.") else check
    return metric.startswith(_LOWER_BOUND_PREFIXES)


def metric_paths(obstacle_names: tuple[str, ...]) -> tuple[str, ...]:
    """Every check ``expect`` accepts, given the scenario's obstacle names."""
    violations = (*REFLEX_KINDS, "wall", "sphere", "cylinder", *obstacle_names)
    return (
        *(f"max_violation.{name}" for name in dict.fromkeys(violations)),
        *(f"min_clearance.{name}" for name in obstacle_names),
        *(f"min_mesh_clearance.{name}" for name in obstacle_names),
        *(f"final_clearance.{name}" for name in obstacle_names),
        *(f"min_perceived_clearance.{name}" for name in obstacle_names),
        *_PLAIN_METRICS,
    )


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def build_scenario(
    document: dict[str, Any], locations: Locations, source: Path, source_text: str, report: Report | None = None
) -> Scenario:
    """Validate a merged, overridden scenario ``document`` and build its :class:`Scenario`.

    ``locations`` says where each key was set, for the messages. Raises ScenarioError with
    every error found (and problems already in ``report``); warnings go to Scenario.warnings.
    """
    report = Report(locations) if report is None else report
    values, resolved = read_mapping(report, (), document, _TOP)
    if values["name"] in (".", ".."):
        report.error(("name",), "must not be '.' or '..' (it names the output folder)")
    whole_multiple(report, ("rates", "erg"), values["rates"], "erg", "ERG")
    _check_robot(report, values["robot"])
    _check_erg(report, values["erg"])
    limits = values["robot"]["limits"] if ok(values["robot"]) else None
    _check_reference(report, values["reference"], values["duration"], limits)
    names = _check_obstacles(report, values["obstacles"])
    humans = read_humans(report, values["humans"], values["duration"]) if ok(values["humans"]) else ()
    names = _check_human_names(report, humans, names)
    perception = read_perception(report, values["perception"], values["rates"])
    pose = read_pose(report, values["reference"]["pose"], values["duration"]) if ok(values["reference"]) else None
    if pose is not None and values["reference"]["joint_steps"]:
        report.error(("reference",), "give either joint_steps or pose, not both")
    _absolute_trace_paths(resolved, humans, pose)
    expect = _read_expect(report, ("expect",), values["expect"], names) if ok(values["expect"]) else ()
    report.raise_if_errors()
    return Scenario(
        name=values["name"],
        description=values["description"],
        duration=values["duration"],
        seed=values["seed"],
        rates=Rates(**values["rates"]),
        robot=_robot(values["robot"]),
        erg=_erg(values["erg"]),
        reference=ReferenceSpec(tuple(JointStep(**step) for step in values["reference"]["joint_steps"]), pose),
        obstacles=_obstacles(values["obstacles"]),
        humans=humans,
        perception=perception,
        expect=expect,
        windows=_windows(values["expect"]) if ok(values["expect"]) else (),
        source=source,
        source_text=source_text,
        resolved=resolved,
        warnings=tuple(in_file_order(report.warnings)),
    )


def _check_robot(report: Report, robot: dict[str, Any]) -> None:
    if not ok(robot):
        return
    payload = robot["payload"]
    if ok(payload) and ok(payload["inertia"]):
        try:
            checks.inertia_tensor("inertia", payload["inertia"])
        except ParameterError as error:
            report.error(("robot", "payload", "inertia"), error.reason)
    if not ok(robot["limits"]):
        return
    limits = robot["limits"]
    if not ok(limits["q_min"], limits["q_max"]):
        return
    ordered = True
    for i, (low, high) in enumerate(zip(limits["q_min"], limits["q_max"], strict=True)):
        if not low < high:
            report.error(
                ("robot", "limits", "q_max", i),
                f"must be > q_min ({fmt(low)} rad) at joint {i + 1}, got {fmt(high)}",
            )
            ordered = False
    if ordered and ok(robot["q0"]):
        for joint in _outside(robot["q0"], limits):
            q, low, high = robot["q0"][joint], limits["q_min"][joint], limits["q_max"][joint]
            report.error(
                ("robot", "q0"),
                f"joint {joint + 1} is outside the joint range: {fmt(q)} rad not in [{fmt(low)}, {fmt(high)}]",
            )


def _outside(q: np.ndarray, limits: dict[str, Any]) -> list[int]:
    """Indices of the joints of ``q`` outside [q_min, q_max]."""
    return [int(i) for i in np.flatnonzero((q < limits["q_min"]) | (q > limits["q_max"]))]


def _check_erg(report: Report, erg: dict[str, Any]) -> None:
    if not ok(erg):
        return
    position = erg["joint_position"]
    if ok(position) and ok(position["delta"], position["zeta"]) and not position["zeta"] > position["delta"]:
        report.error(
            ("erg", "joint_position", "zeta"),
            f"must exceed delta ({fmt(position['delta'])} rad), got {fmt(position['zeta'])}",
        )
    if erg["enabled"] is True:
        terms = [erg[name] for name in TERM_NAMES]
        if all(ok(term) for term in terms) and not any(term["enabled"] is not False for term in terms):
            report.error(("erg",), f"at least one term ({', '.join(TERM_NAMES)}) must be enabled when the ERG is")


def _check_reference(report: Report, reference: dict[str, Any], duration: object, limits: dict | None) -> None:
    if not ok(reference) or not ok(reference["joint_steps"]):
        return
    previous = None
    for i, step in enumerate(reference["joint_steps"]):
        if not ok(step):
            continue
        here = ("reference", "joint_steps", i)
        if ok(step["t"]):
            if ok(duration) and not step["t"] < duration:
                report.error(
                    (*here, "t"),
                    f"must be before the end of the run (duration {fmt(duration)} s), got {fmt(step['t'])}",
                )
            if previous is not None and not step["t"] > previous:
                report.error(
                    (*here, "t"), f"step times must increase strictly: {fmt(step['t'])} follows {fmt(previous)}"
                )
            previous = step["t"]
        if ok(step["q"]) and ok(limits) and ok(limits["q_min"], limits["q_max"]):
            for joint in _outside(step["q"], limits):
                report.warning(
                    (*here, "q"),
                    f"outside the joint range at joint {joint + 1} ({fmt(step['q'][joint])} rad not in "
                    f"[{fmt(limits['q_min'][joint])}, {fmt(limits['q_max'][joint])}]): the ERG will stop short",
                )


def _check_obstacles(report: Report, obstacles: dict[str, Any]) -> tuple[str, ...]:
    """Check each obstacle and the names; returns the valid names (for the expect paths)."""
    if not ok(obstacles):
        return ()
    first: dict[str, KeyPath] = {}
    for group, kind in _OBSTACLE_TYPES.items():
        items = obstacles[group]
        if not ok(items):
            continue
        for i, item in enumerate(items):
            if not ok(item):
                continue
            here = ("obstacles", group, i)
            if ok(item["delta"], item["zeta"]) and not item["zeta"] > item["delta"]:
                report.error((*here, "zeta"), f"must exceed delta ({fmt(item['delta'])} m), got {fmt(item['zeta'])}")
            if kind == "wall":
                _check_normal(report, here, item)
            name = item["name"]
            if not ok(name):
                continue
            if name in first:
                report.error((*here, "name"), f"{name!r} is already the name of {format_key(first[name])}")
            elif name in RESERVED_NAMES and not (name == kind and len(items) == 1):
                why = "it names a constraint or an obstacle type in summary.json"
                if name == kind:
                    why = f"max_violation.{kind} is the worst over all {group}; {name!r} may name the only one"
                report.error((*here, "name"), f"{name!r} is a reserved name ({why})")
            else:
                first[name] = here
    return tuple(first)


def _check_human_names(report: Report, humans: tuple[HumanSpec, ...], names: tuple[str, ...]) -> tuple[str, ...]:
    """Human body parts are obstacles named <human>_<part>: unique among all obstacles."""
    taken = set(names)
    out = list(names)
    for i, human in enumerate(humans):
        for part in human.parts:
            if part.name in taken:
                report.error(("humans", i, "name"), f"obstacle name {part.name!r} (human {human.name!r}) is taken")
                continue
            taken.add(part.name)
            out.append(part.name)
    return tuple(out)


def _absolute_trace_paths(resolved: dict[str, Any], humans: tuple[HumanSpec, ...], pose) -> None:
    """Trace paths in ``resolved`` become absolute, so the resolved YAML loads from anywhere."""
    for human, plain in zip(humans, resolved.get("humans", []), strict=False):
        if human.trace.path is not None:
            plain["trace"][human.trace.kind] = str(human.trace.path)
    if pose is not None and pose.plate is not None and pose.plate.trace.path is not None:
        trace = resolved["reference"]["pose"]["plate"]["trace"]
        trace[pose.plate.trace.kind] = str(pose.plate.trace.path)


def _check_normal(report: Report, here: KeyPath, wall: dict[str, Any]) -> None:
    given = [key for key in ("normal", "normal_deg") if wall[key] is not None]
    if len(given) != 1:
        both = "both normal and normal_deg are given" if given else "neither normal nor normal_deg is given"
        report.error(here, f"give exactly one of normal (3 values) or normal_deg (degrees): {both}")
    elif given == ["normal"] and ok(wall["normal"]) and np.linalg.norm(wall["normal"]) < 1e-9:
        report.error((*here, "normal"), "must be a non-zero vector, got [0, 0, 0]")


def _read_expect(
    report: Report, path: KeyPath, expect: dict[str, Any], obstacle_names: tuple[str, ...]
) -> tuple[Expectation, ...]:
    """Flatten the expect mapping (nested or dotted keys) into checks, in file order."""

    def windows(where: KeyPath, value: object) -> list[Expectation]:
        return _read_windows(report, where, value, obstacle_names)

    return tuple(_read_checks(report, path, expect, metric_paths(obstacle_names), {"windows": windows}))


def _read_windows(report: Report, here: KeyPath, windows: object, obstacle_names: tuple[str, ...]) -> list[Expectation]:
    """``windows: [{from: t0, to: t1, max_error: {qr_q: ...}, min_clearance: {...}}]``: checks
    of metrics measured between t0 and t1 (s), named ``windows.<i>.<metric>``."""
    if not isinstance(windows, list):
        report.error(here, f"expected a list of windows {{from: t0, to: t1, <checks>}}, got {show(windows)}")
        return []
    metrics = (*WINDOW_METRICS, *(f"min_clearance.{name}" for name in obstacle_names))
    out: list[Expectation] = []
    for i, window in enumerate(windows):
        where = (*here, i)
        if not isinstance(window, dict):
            report.error(where, f"expected a mapping, got {show(window)}")
            continue
        bounds = {key: number(report, (*where, key), window.get(key)) for key in ("from", "to")}
        if BAD not in bounds.values() and not bounds["to"] > bounds["from"]:
            report.error((*where, "to"), f"must be after from ({fmt(bounds['from'])} s), got {fmt(bounds['to'])}")
        inner = _read_checks(report, where, window, metrics, {"from": None, "to": None}, noun="window check")
        out.extend(Expectation(f"windows.{i}.{e.check}", e.min, e.max, e.equals, e.any_of) for e in inner)
    return out


_Special = Callable[[KeyPath, object], list[Expectation]]


def _read_checks(
    report: Report,
    here: KeyPath,
    checks: Mapping[str, Any],
    metrics: tuple[str, ...],
    special: Mapping[str, _Special | None],
    noun: str = "check",
) -> list[Expectation]:
    """The checks of ``checks`` (at ``here``), nested (``max_error: {qr_q: 0.1}``) or dotted
    (``max_error.qr_q: 0.1``) paths into ``metrics``, in file order. A check given twice (in two
    spellings) is an error. ``special``: keys of ``checks`` that are not checks, each read by
    its function (``windows``) or, for None, by the caller (a window's ``from`` and ``to``)."""
    prefixes = sorted({m.rsplit(".", 1)[0] for m in metrics if "." in m})
    found: dict[str, KeyPath] = {}
    out: list[Expectation] = []

    def walk(prefix: str, mapping: Mapping[str, Any], where: KeyPath) -> None:
        for key, value in mapping.items():
            at = (*where, key)
            check = f"{prefix}.{key}" if prefix else str(key)
            if not prefix and check in special:
                read = special[check]
                if read is not None:
                    out.extend(read(at, value))
            elif check in metrics:
                if check in found:
                    report.error(at, _given_twice(report, check, here, found[check], at))
                    continue
                found[check] = at
                expectation = _expectation(report, at, check, value)
                if expectation is not None:
                    out.append(expectation)
            elif check in prefixes and isinstance(value, dict):
                walk(check, value, at)
            elif check in prefixes:
                example = next(m for m in metrics if m.startswith(f"{check}.")).removeprefix(f"{check}.")
                report.error(
                    at, f"expected a mapping of checks under {check!r} (e.g. {{{example}: ...}}), got {show(value)}"
                )
            else:
                if prefix:  # suggest among the names under the prefix
                    names = [m.removeprefix(f"{prefix}.") for m in metrics if m.startswith(f"{prefix}.")]
                    hint = suggest(str(key), names)
                else:
                    hint = suggest(check, [*metrics, *prefixes, *special])
                report.error(at, f"unknown {noun} {check!r}{hint}")

    walk("", checks, here)
    return out


def _given_twice(report: Report, check: str, root: KeyPath, first: KeyPath, second: KeyPath) -> str:
    """The message for ``check`` given at ``first`` and again at ``second`` (both under ``root``),
    showing both spellings: ``max_error.qr_q: ...`` and ``max_error: {qr_q: ...}``."""
    file, line = report.where(first)
    if file == OVERRIDE_FILE:
        place = " in --set"
    elif file is not None and file != report.where(second)[0]:
        place = f" in {file}" if line is None else f" at {file}:{line}"
    else:
        place = "" if line is None else f" on line {line}"
    again, before = _spelling(second[len(root) :]), _spelling(first[len(root) :])
    return f"check {check!r} is given twice: as {again} and{place} as {before}"


def _spelling(keys: KeyPath) -> str:
    """How a check is written under its expect mapping: ``("max_error", "qr_q")`` ->
    ``max_error: {qr_q: ...}``; ``("max_error.qr_q",)`` -> ``max_error.qr_q: ...``."""
    text = "..."
    for key in reversed(keys[1:]):
        text = f"{{{key}: {text}}}"
    return f"{keys[0]}: {text}"


def _expectation(report: Report, here: KeyPath, check: str, value: object) -> Expectation | None:
    """One leaf of ``expect``; None (and a reported error) if malformed."""
    if check == "status":
        if isinstance(value, str) and value in STATUSES:
            return Expectation(check, equals=value)
        report.error(here, f"must be one of {', '.join(STATUSES)}, got {show(value)}")
        return None
    if check == "reflexes":
        return _reflexes(report, here, value)
    if isinstance(value, dict):
        for key in value:
            if key not in ("min", "max"):
                report.error((*here, key), f"unknown key {key!r}{suggest(str(key), ['min', 'max'])}")
        bounds = {key: number(report, (*here, key), value[key]) for key in ("min", "max") if key in value}
        if not bounds:
            report.error(here, "expected a bound: a number or a mapping {min: ..., max: ...}")
            return None
        if BAD in bounds.values():
            return None
        if "min" in bounds and "max" in bounds and bounds["min"] > bounds["max"]:
            report.error(here, f"min ({fmt(bounds['min'])}) must not exceed max ({fmt(bounds['max'])})")
            return None
        return Expectation(check, min=bounds.get("min"), max=bounds.get("max"))
    bound = number(report, here, value, " (or a mapping {min: ..., max: ...})")
    if bound is BAD:
        return None
    if is_lower_bound(check):
        return Expectation(check, min=bound)
    return Expectation(check, max=bound)


def _reflexes(report: Report, here: KeyPath, value: object) -> Expectation | None:
    if value == "none":
        return Expectation("reflexes", equals="none")
    if not isinstance(value, dict):
        report.error(here, f"expected none or {{any_of: [kinds]}}, got {show(value)}")
        return None
    for key in value:
        if key != "any_of":
            report.error((*here, key), f"unknown key {key!r}{suggest(str(key), ['any_of'])}")
    kinds = value.get("any_of")
    if not isinstance(kinds, list) or not kinds:
        report.error((*here, "any_of"), f"expected a non-empty list of reflex kinds, got {show(kinds)}")
        return None
    good = True
    for i, kind in enumerate(kinds):
        if kind not in REFLEX_KINDS:
            report.error((*here, "any_of", i), f"unknown reflex kind {show(kind)}{suggest(str(kind), REFLEX_KINDS)}")
            good = False
    return Expectation("reflexes", any_of=tuple(kinds)) if good else None


# --------------------------------------------------------------------------------------------
# Building the objects (every value is valid by now)
# --------------------------------------------------------------------------------------------


def _windows(expect: dict[str, Any]) -> tuple[tuple[float, float], ...]:
    """The (from, to) times of ``expect: windows:`` (valid by now), s."""
    return tuple((float(w["from"]), float(w["to"])) for w in expect.get("windows", []))


def _robot(v: dict[str, Any]) -> RobotSpec:
    return RobotSpec(**{**v, "payload": _payload(v["payload"]), "limits": LimitsSpec(**v["limits"])})


def _payload(v: dict[str, Any] | None) -> PayloadSpec | None:
    return None if v is None else PayloadSpec(**v)


#: The keys of ``robot`` that say which Panda is built (:func:`ergsim.build.build_description`).
_BODY = ("hand", "payload")


def robot_body(robot: object, source: str) -> tuple[bool, PayloadSpec | None]:
    """``hand`` and ``payload`` of the ``robot`` mapping of a resolved scenario (e.g. the one a
    run log holds), read with the schema's fields and defaults (no hand; no payload unless one
    is given, of mass 0 included) into what :attr:`RobotSpec.hand` and :attr:`RobotSpec.payload`
    would be; the other keys are not read. Raises ScenarioError, citing ``source`` as the file,
    if either is invalid."""
    report = Report({(): (source, None)})
    if not isinstance(robot, Mapping):
        report.error(("robot",), f"expected a mapping, got {show(robot)}")
        report.raise_if_errors()
    given = {key: robot[key] for key in _BODY if key in robot}  # type: ignore[union-attr]
    values, _ = read_mapping(report, ("robot",), given, {key: _ROBOT[key] for key in _BODY})
    report.raise_if_errors()
    return values["hand"], _payload(values["payload"])


def _erg(v: dict[str, Any]) -> ErgSpec:
    prediction = None if v["prediction"] is None else PredictionSpec(**v["prediction"])
    clearance = v["terminal_clearance"]
    v = {key: value for key, value in v.items() if key != "terminal_clearance"}
    v["terminal_clearance_kappa"] = None if clearance is None else clearance["kappa"]
    terms = {
        name: TermSpec(enabled=False, kappa=None) if v[name] is None else TermSpec(**v[name]) for name in TERM_NAMES
    }
    return ErgSpec(**{**v, "prediction": prediction, **terms})


def _obstacles(v: dict[str, Any]) -> ObstaclesSpec:
    walls = []
    for wall in v["walls"]:
        if wall["normal"] is not None:
            normal = frozen_array(wall["normal"] / np.linalg.norm(wall["normal"]))
        else:
            angle = math.radians(wall["normal_deg"])
            normal = frozen_array([math.cos(angle), math.sin(angle), 0.0])
        fields_ = {key: value for key, value in wall.items() if key != "normal_deg"}
        walls.append(WallSpec(**{**fields_, "normal": normal}))
    return ObstaclesSpec(
        walls=tuple(walls),
        spheres=tuple(SphereSpec(**sphere) for sphere in v["spheres"]),
        cylinders=tuple(CylinderSpec(**cylinder) for cylinder in v["cylinders"]),
    )
