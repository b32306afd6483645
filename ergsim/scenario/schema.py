"""The scenario's sections as pydantic models, their rules, and the ``expect`` grammar. SI units, angles in rad.

Each section is a frozen pydantic dataclass (:mod:`ergsim.scenario.base`) whose fields are its
keys, each declared once with its type, default, bounds and description; the rules across
keys (q_min < q_max, ζ > δ, step times, obstacle names) are its ``problems`` method. ``expect``
has a grammar of its own (nested or dotted paths into summary.json), read by
:func:`_read_expect`. :func:`build_scenario` validates a document and builds the
:class:`Scenario`.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import pydantic
import yaml
from pydantic import PlainSerializer
from pydantic_core import PydanticCustomError

from ergsim import checks
from ergsim.errors import ParameterError, excerpt
from ergsim.obstacles import KINDS
from ergsim.scenario.base import (
    Check,
    Flag,
    Integer,
    Items,
    NonNegative,
    Number,
    Positive,
    Rule,
    Spec,
    Takes,
    Text,
    Vector,
    dump,
    fail,
    fmt,
    frozen_array,
    key,
    leaf,
    number,
    show,
    spec,
    suggest,
    text,
    valid,
)
from ergsim.scenario.errors import OVERRIDE_FILE, KeyPath, Locations, Problem, Report, format_key, in_file_order
from ergsim.scenario.motion import HumanSpec, PerceptionSpec, PoseReferenceSpec
from ergsim.scenario.obstacle import Obstacle, Vec3
from ergsim.scenario.plant import PlantSpec
from ergsim.scenario.safety import SafetySpec
from ergsim.sim.status import EVERY_REFLEX_KIND, STATUSES
from ergsim.summary import is_lower_bound, metric_paths, window_metric_paths

N_JOINTS = 7
Joints = Vector(N_JOINTS)
PositiveJoints = Vector(N_JOINTS, gt=0)


# --------------------------------------------------------------------------------------------
# Rates and the robot
# --------------------------------------------------------------------------------------------


@spec
class Rates(Spec):
    """Loop rates (Hz): PD+g control and plant, ERG update, perception; control is a whole
    multiple of the others (the loop runs them every n-th control tick)."""

    control: Number(gt=0, lt=1e6, why=" (a run steps the plant once per control tick)") = key(
        "Hz, PD+g control and plant", 1000.0
    )
    erg: Positive = key("Hz, ERG update", 100.0)
    perception: Positive = key("Hz, perception of moving obstacles and plates", 100.0)

    def problems(self, check: Check) -> Iterator[Rule]:
        for slow, what in (("erg", "ERG"), ("perception", "perception")):
            rate = getattr(self, slow)
            if self.ok("control", slow) and checks.ticks_per(self.control, rate) is None:
                message = f"the control rate ({fmt(self.control)} Hz) must be a whole multiple of the {what} rate"
                yield (slow,), f"{message} ({fmt(rate)} Hz)"


@spec
class PayloadSpec(Spec):
    """A mass tied to the flange (frame ``panda_link8``)."""

    mass: NonNegative = key("kg")
    com: Vec3 = key("m, centre of mass in the flange frame", (0.0, 0.0, 0.0))
    inertia: Vector((3, 6)) | None = key(
        "kg m², about the COM in the flange frame: ixx, iyy, izz or ixx, iyy, izz, ixy, ixz, iyz "
        "(the order of ergsim.robot.Payload); null: a point mass",
        None,
    )
    radius: NonNegative = key(
        "m, its size: a sphere about the COM, part of the robot's body (0: no size)", 0.0, kw_only=True
    )

    def problems(self, check: Check) -> Iterator[Rule]:
        if self.ok("inertia") and self.inertia is not None:
            try:
                checks.inertia_tensor("inertia", self.inertia)
            except ParameterError as error:
                yield ("inertia",), error.reason


@spec
class LimitsSpec(Spec):
    """Limits of constraints (2)-(5)."""

    tau_max: PositiveJoints = key("Nm, joint torques")
    q_min: Joints = key("rad, lower joint limits")
    q_max: Joints = key("rad, upper joint limits")
    dq_max: PositiveJoints = key("rad/s, joint speeds")
    ee_linear_speed_max: Positive = key("m/s, end-effector linear speed")
    ee_angular_speed_max: Positive = key("rad/s, end-effector angular speed")

    @property
    def ordered(self) -> bool:
        return bool(np.all(self.q_min < self.q_max))

    def outside(self, q: np.ndarray) -> list[int]:
        """Indices of the joints of ``q`` outside [q_min, q_max]."""
        return [int(i) for i in np.flatnonzero((q < self.q_min) | (q > self.q_max))]

    def problems(self, check: Check) -> Iterator[Rule]:
        if not self.ok("q_min", "q_max"):
            return
        check.limits = self  # for q0 and the reference
        for i, (low, high) in enumerate(zip(self.q_min, self.q_max, strict=True)):
            if not low < high:
                yield ("q_max", i), f"must be > q_min ({fmt(low)} rad) at joint {i + 1}, got {fmt(high)}"


def _link_radii(value: object) -> str | np.ndarray:
    if isinstance(value, str):
        if value in LINK_RADII_NAMES:
            return value
        fail(
            f"must be {' or '.join(repr(n) for n in LINK_RADII_NAMES)} or a list of {N_JOINTS} radii (m), "
            f"got {excerpt(value)}"
        )
    if not isinstance(value, list | tuple):
        fail(f"expected panda, none or a list of {N_JOINTS} radii (m), got {show(value)}")
    if len(value) != N_JOINTS:
        fail(f"expected {N_JOINTS} radii, one per segment p_i → p_(i+1), got {len(value)}")
    radii = []
    for i, item in enumerate(value):
        radius = number(item, f" (segment p{i + 1}→p{i + 2})")
        if radius < 0.0:
            fail(f"must be >= 0, got {fmt(radius)} (segment p{i + 1}→p{i + 2})")
        radii.append(radius)
    return frozen_array(radii)


#: The named sets of ``robot.link_radii``: ``panda`` the capsules that cover the real Panda's
#: links (:mod:`ergsim.robot.capsules`), ``none`` the paper's segments.
LINK_RADII_NAMES = ("panda", "none")
LinkRadii = Annotated[
    Any,
    leaf(_link_radii),
    PlainSerializer(lambda value: value if isinstance(value, str) else np.asarray(value).tolist()),
]


@spec
class RobotBody(Spec):
    """Which Panda is built (:func:`ergsim.build.build_description`) and the ERG's model of its
    body (:mod:`ergsim.robot.body`)."""

    hand: Flag = key("whether the Franka Hand is mounted", False, kw_only=True)
    payload: PayloadSpec | None = key("a mass at the flange (null: none)", None, kw_only=True)
    link_radii: LinkRadii = key(
        "m, the capsule around each segment p_i → p_(i+1): panda (covering the real links, hand "
        "included when fitted), none (the paper's segments), or 7 radii",
        "panda",
        kw_only=True,
    )

    @property
    def radii(self) -> np.ndarray | None:
        """The 7 capsule radii (m) this names, or None for the paper's segments."""
        if isinstance(self.link_radii, str):
            from ergsim.robot.capsules import panda_link_radii

            return None if self.link_radii == "none" else panda_link_radii(self.hand)
        return self.link_radii


@spec
class RobotSpec(RobotBody):
    """The Panda and its PD+g controller, eq. (9)."""

    q0: Joints = key("rad, initial configuration")
    dq0: Joints = key("rad/s, initial joint speeds", (0.0,) * N_JOINTS)
    kp: PositiveJoints = key("Nm/rad, PD gains")
    kd: PositiveJoints = key("Nm s/rad, PD gains")
    limits: LimitsSpec = key("the limits", {})
    halt_on_reflex: Flag = key("stop at the first reflex, as the real robot does", False)

    def problems(self, check: Check) -> Iterator[Rule]:
        limits = check.limits
        if self.ok("q0") and limits is not None and limits.ordered:
            for joint in limits.outside(self.q0):
                q, low, high = self.q0[joint], limits.q_min[joint], limits.q_max[joint]
                yield (
                    ("q0",),
                    f"joint {joint + 1} is outside the joint range: {fmt(q)} rad not in [{fmt(low)}, {fmt(high)}]",
                )


# --------------------------------------------------------------------------------------------
# The governor
# --------------------------------------------------------------------------------------------


@spec
class TermSpec(Spec):
    """One ERG term (its NF part and DSM part). A disabled term may leave its
    parameters out (None); so may every term of a disabled ERG. Each term takes ``enabled``,
    ``kappa`` and, for some, more keys (:class:`ErgSpec`)."""

    enabled: Flag = key("false: the term is dropped", True)
    kappa: Positive = key("DSM gain κ")
    delta: NonNegative = key("rad, static margin δ (joint range only)")
    zeta: Positive = key("rad, influence distance ζ (joint range only)")
    e_term: Positive = key("J, the terminal energy E_term, eq. (41)")
    margin: NonNegative = key(
        "the ERG's tightening of the limit, for a plant that is not the model: a fraction of the limit "
        "(torque, speeds: the ERG keeps (1 - margin) of it), rad for the joint range (kept that much inside); "
        "null or absent: none",
        None,
    )

    switch = "enabled"

    def problems(self, check: Check) -> Iterator[Rule]:
        if self.ok("delta", "zeta") and None not in (self.delta, self.zeta) and not self.zeta > self.delta:
            yield ("zeta",), f"must exceed delta ({fmt(self.delta)} rad), got {fmt(self.zeta)}"


@spec
class PredictionSpec(Spec):
    """The DSM's trajectory prediction, eqs. (31)-(32)."""

    dt: Positive = key("s between samples")
    steps: Integer(ge=1, le=100_000, why=" (each ERG tick predicts them all)") = key("samples")


@spec
class TerminalClearanceSpec(Spec):
    """Γ(q_v), the clearance terminal set: the arm cannot reach a static obstacle."""

    kappa: Positive = key("its DSM gain", 7.5)


@spec
class TerminalJointRangeSpec(Spec):
    """Γ_q(q_v), the joint-range terminal set: no joint leaves its range after the horizon."""

    kappa: Positive = key("its DSM gain (it scales joules, as the terminal energy's)", 7.5)


@spec
class TerminalSpeedSpec(Spec):
    """The speed terminal set: the joint and end-effector speeds after the horizon, bounded on
    the closed loop linearised at q_v."""

    kappa: Positive = key("its DSM gain (it scales rad/s and m/s, as the joint speeds')", 70.0)


TERMINAL_SETS = ("energy", "clearance", "joint_range", "speed")


def _terminal_sets(value: object) -> tuple[str, ...]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list | tuple) or not value or not all(isinstance(item, str) for item in value):
        fail(f"expected a list of terminal sets ({', '.join(TERMINAL_SETS)}), got {show(value)}")
    unknown = [item for item in value if item not in TERMINAL_SETS]
    if unknown:
        fail(f"unknown terminal set {excerpt(unknown[0])}{suggest(unknown[0], TERMINAL_SETS)}")
    return tuple(dict.fromkeys(value))


TerminalSets = Annotated[tuple[str, ...], leaf(_terminal_sets), pydantic.PlainSerializer(lambda names: list(names))]
"""The terminal sets that bound the arm after the horizon."""
TERM_HINT = " (give its parameters, or write {enabled: false} to drop the term)"


def _term(description: str) -> Any:
    return key(description, hint=TERM_HINT, off={"enabled": False})


@spec
class ErgSpec(Spec):
    """The governor, eq. (12). When ``enabled`` is false the block may be partial: absent
    values are None and absent terms are ``TermSpec(enabled=False, kappa=None)``."""

    enabled: Flag = key("false: q_v = q_r, the raw reference goes to PD+g", True)
    update: Text(choices=("safeguarded", "literal")) = key("literal: eq. (12) as written", "safeguarded")
    eta: Positive = key("rad, attraction smoothing, eq. (14)")
    max_halvings: Integer(ge=0, le=64, why=" (a step halved 64 times is below a float's precision)") = key(
        "bisection steps of the safeguarded update", 10
    )
    safeguard_dt: Positive | None = key("s, step of the safeguard's acceptance test (null: the control period)", None)
    kernel: Text(choices=("auto", "native", "python")) = key(
        "which ERG kernel computes the ticks: native (compiled), python (the reference) or auto (native where built)",
        "auto",
    )
    prediction: PredictionSpec = key("the prediction", hint=" (e.g. {dt: 0.002, steps: 100})")
    terminal: TerminalSets = key(
        "energy (E_term, eq. 41, if its term is enabled), clearance (Γ), joint_range (Γ_q), speed (linearised tail)",
        TERMINAL_SETS,
    )
    terminal_clearance: TerminalClearanceSpec = key("the clearance terminal set", {})
    terminal_joint_range: TerminalJointRangeSpec = key("the joint-range terminal set", {})
    terminal_speed: TerminalSpeedSpec = key("the speed terminal set", {})
    terminal_energy: Annotated[TermSpec, Takes("enabled", "e_term", "kappa")] = _term("terminal energy, eq. (41)")
    torque: Annotated[TermSpec, Takes("enabled", "kappa", "margin")] = _term("joint torques, constraint (2)")
    joint_position: Annotated[TermSpec, Takes("enabled", "kappa", "delta", "zeta", "margin")] = _term("joint range (3)")
    joint_velocity: Annotated[TermSpec, Takes("enabled", "kappa", "margin")] = _term("joint speeds (4)")
    ee_velocity: Annotated[TermSpec, Takes("enabled", "kappa", "margin")] = _term("end-effector speeds (5)")

    switch = "enabled"

    @property
    def terms(self) -> dict[str, TermSpec]:
        """The five terms by name, in declaration order."""
        return {name: getattr(self, name) for name in TERM_NAMES}

    @property
    def terminal_clearance_kappa(self) -> float:
        return self.terminal_clearance.kappa

    def problems(self, check: Check) -> Iterator[Rule]:
        for name in ("torque", "joint_velocity", "ee_velocity"):
            term = getattr(self, name) if self.ok(name) else None
            if term is not None and term.ok("margin") and term.margin is not None and not term.margin < 1.0:
                yield (name, "margin"), f"is a fraction of the limit, below 1, got {fmt(term.margin)}"
        term = self.joint_position if self.ok("joint_position") else None
        limits = check.limits
        if term is not None and term.ok("margin") and term.margin and limits is not None and limits.ordered:
            half = float(np.min(np.asarray(limits.q_max) - np.asarray(limits.q_min))) / 2.0
            if not term.margin < half:
                yield (
                    ("joint_position", "margin"),
                    f"must leave a joint range (below {fmt(half)} rad), got {fmt(term.margin)}",
                )
        if self.ok("enabled", *TERM_NAMES) and self.enabled and not any(term.enabled for term in self.terms.values()):
            yield (), f"at least one term ({', '.join(TERM_NAMES)}) must be enabled when the ERG is"
        if self.ok("kernel") and self.enabled and self.kernel == "native":
            from ergsim.erg.native import unavailable_reason

            reason = unavailable_reason()
            if reason is not None:
                yield ("kernel",), f"native was asked for, but {reason} (auto or python run the Python kernel)"


TERM_NAMES = ("terminal_energy", "torque", "joint_position", "joint_velocity", "ee_velocity")

# --------------------------------------------------------------------------------------------
# The reference
# --------------------------------------------------------------------------------------------


@spec
class JointStep(Spec):
    """From time ``t`` (s) on, the reference is ``q`` (rad)."""

    t: NonNegative = key("s")
    q: Joints = key("rad")

    def problems(self, check: Check) -> Iterator[Rule]:
        if self.ok("t"):
            if check.duration is not None and not self.t < check.duration:
                yield ("t",), f"must be before the end of the run (duration {fmt(check.duration)} s), got {fmt(self.t)}"
            if check.step is not None and not self.t > check.step:
                yield ("t",), f"step times must increase strictly: {fmt(self.t)} follows {fmt(check.step)}"
            check.step = self.t


@spec
class ReferenceSpec(Spec):
    """The reference q_r(t): piecewise constant joint steps (q0 until the first step), or an
    end-effector ``pose`` reference turned into q_r by IK (:mod:`ergsim.scenario.motion`)."""

    joint_steps: Items(JointStep) = key("q_r(t), piecewise constant", ())
    pose: PoseReferenceSpec = key("an end-effector pose reference instead", None)

    def problems(self, check: Check) -> Iterator[Rule]:
        if self.ok("pose", "joint_steps") and self.pose is not None and self.joint_steps:
            yield (), "give either joint_steps or pose, not both"

    @classmethod
    def prepare(cls, data: dict[str, Any], check: Check, path: KeyPath | None) -> dict[str, Any]:
        check.step = None  # the time of the step before, for the next one
        return data


# --------------------------------------------------------------------------------------------
# Static obstacles
# --------------------------------------------------------------------------------------------

OBSTACLE_SPECS: dict[str, tuple[str, type[Obstacle]]] = {
    kind.group: (kind.name, kind.spec) for kind in KINDS.values() if kind.spec is not None
}
"""The static obstacle kinds (:mod:`ergsim.obstacles`): key of ``obstacles`` -> (kind, as
summary.json names it; its entry's section)."""

RESERVED_NAMES = (
    "torque",
    "joint_position",
    "joint_velocity",
    "ee_velocity",
    "ee_linear_velocity",
    "ee_angular_velocity",
    "terminal_energy",
    "terminal_clearance",
    "terminal_joint_range",
    "terminal_speed",
    *(kind for kind, _ in OBSTACLE_SPECS.values()),
)
"""Names an obstacle may not have: they name constraints or obstacle kinds in summary.json."""


class _Obstacles(Spec):
    """Static obstacles, by kind (the keys of :data:`OBSTACLE_SPECS`)."""

    @property
    def all(self) -> tuple[Obstacle, ...]:
        """Every obstacle, kind after kind (walls, spheres, cylinders, ...: the registry's order)."""
        return tuple(obstacle for group in OBSTACLE_SPECS for obstacle in getattr(self, group))

    @classmethod
    def prepare(cls, data: dict[str, Any], check: Check, path: KeyPath | None) -> dict[str, Any]:
        """The names: unique, not reserved; every valid one is known to the expect paths (also
        when the rest of its obstacle is not valid)."""
        first: dict[str, KeyPath] = {}
        for group, (kind, section) in OBSTACLE_SPECS.items():
            items = data.get(group)
            items = items if isinstance(items, list) and path is not None else []
            for i, item in enumerate(items):
                name = valid(section, "name", item.get("name")) if isinstance(item, dict) else None
                here = (*path, group, i)
                if name is None:
                    continue
                if name in first:
                    check.error((*here, "name"), f"{excerpt(name)} is already the name of {format_key(first[name])}")
                elif name in RESERVED_NAMES and not (name == kind and len(items) == 1):
                    why = "it names a constraint or an obstacle type in summary.json"
                    if name == kind:
                        why = (
                            f"max_violation.{kind} is the worst over all {group}; {excerpt(name)} may name the only one"
                        )
                    check.error((*here, "name"), f"{excerpt(name)} is a reserved name ({why})")
                else:
                    first[name] = here
        check.names.extend(first)
        return data


ObstaclesSpec = spec(
    type(
        "ObstaclesSpec",
        (_Obstacles,),
        {
            "__module__": __name__,
            "__doc__": _Obstacles.__doc__,
            "__annotations__": {group: Items(section) for group, (_, section) in OBSTACLE_SPECS.items()},
            **{group: key(f"the static {kind}s", ()) for group, (kind, _) in OBSTACLE_SPECS.items()},
        },
    )
)
# --------------------------------------------------------------------------------------------
# expect: checks of summary metrics
# --------------------------------------------------------------------------------------------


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


class Expectations(tuple):
    """The checks of ``expect`` in file order (a tuple of :class:`Expectation`) and the mapping
    they were read from (``given``, written back into ``Scenario.resolved``)."""

    given: dict[str, Any]

    def __new__(cls, checks: tuple[Expectation, ...], given: dict[str, Any]) -> Expectations:
        self = super().__new__(cls, checks)
        self.given = given
        return self

    @property
    def windows(self) -> tuple[tuple[float, float], ...]:
        """The (from, to) times (s) of ``expect: windows:`` (valid by now)."""
        return tuple((float(w["from"]), float(w["to"])) for w in self.given.get("windows", []))


def window_events(expect: Mapping[str, Any]) -> tuple[tuple[float, str], ...]:
    """The (time s, label) of every window of an ``expect`` mapping (as a scenario or its
    resolved document holds it) that names the event it checks with ``at`` (and ``label``)."""
    windows = expect.get("windows") if isinstance(expect, Mapping) else None
    return tuple(
        (float(w["at"]), str(w.get("label", ""))) for w in windows or () if isinstance(w, Mapping) and "at" in w
    )


def _expect(value: Any, info: pydantic.ValidationInfo) -> Any:
    """``expect``, loaded: its checks, read against the obstacle names known by then."""
    check = info.context
    if not isinstance(check, Check) or isinstance(value, Expectations):
        return value
    if not isinstance(value, dict):
        fail(f"expected a mapping, got {show(value)}")
    checks = _read_expect(check, (*check.root, "expect"), value, tuple(check.names), tuple(check.perceived))
    return Expectations(checks, value)


Expect = Annotated[
    tuple[Expectation, ...],
    pydantic.PlainValidator(_expect),
    pydantic.PlainSerializer(lambda checks: checks.given),
]


def _number(report: Check, path: KeyPath, value: object, what: str = "") -> float | None:
    try:
        return number(value, what)
    except PydanticCustomError as error:
        report.error(path, error.message())
        return None


def _read_expect(
    report: Check,
    path: KeyPath,
    expect: dict[str, Any],
    obstacle_names: tuple[str, ...],
    perceived_names: tuple[str, ...],
) -> tuple[Expectation, ...]:
    """Flatten the expect mapping (nested or dotted keys) into checks of the summary's metrics
    (:func:`ergsim.summary.metric_paths`), in file order."""

    def windows(where: KeyPath, value: object) -> list[Expectation]:
        return _read_windows(report, where, value, obstacle_names)

    metrics = metric_paths(obstacle_names, perceived_names, tuple(KINDS))
    return tuple(_read_checks(report, path, expect, metrics, {"windows": windows}))


def _read_windows(report: Check, here: KeyPath, windows: object, obstacle_names: tuple[str, ...]) -> list[Expectation]:
    """``windows: [{from: t0, to: t1, max_error: {qr_q: ...}, min_clearance: {...}}]``: checks
    of metrics measured between t0 and t1 (s), named ``windows.<i>.<metric>``. Optionally the
    event the window checks: ``at`` (its time, s, e.g. the paper's) and ``label`` (a text), which
    ``ergsim plot --events`` draws."""
    if not isinstance(windows, list):
        report.error(here, f"expected a list of windows {{from: t0, to: t1, <checks>}}, got {show(windows)}")
        return []
    metrics = window_metric_paths(obstacle_names)
    out: list[Expectation] = []
    for i, window in enumerate(windows):
        where = (*here, i)
        if not isinstance(window, dict):
            report.error(where, f"expected a mapping, got {show(window)}")
            continue
        bounds = {end: _number(report, (*where, end), window.get(end)) for end in ("from", "to")}
        if None not in bounds.values() and not bounds["to"] > bounds["from"]:
            report.error((*where, "to"), f"must be after from ({fmt(bounds['from'])} s), got {fmt(bounds['to'])}")
        if "at" in window:
            _number(report, (*where, "at"), window["at"])
        if "label" in window and not isinstance(window["label"], str):
            report.error((*where, "label"), f"expected a text, got {show(window['label'])}")
        special = dict.fromkeys(("from", "to", "at", "label"))
        inner = _read_checks(report, where, window, metrics, special, noun="window check")
        out.extend(Expectation(f"windows.{i}.{e.check}", e.min, e.max, e.equals, e.any_of) for e in inner)
    return out


_Special = Callable[[KeyPath, object], list[Expectation]]


def _read_checks(
    report: Check,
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
        for name, value in mapping.items():
            at = (*where, name)
            check = f"{prefix}.{name}" if prefix else str(name)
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
                    at,
                    f"expected a mapping of checks under {excerpt(check)} (e.g. {{{example}: ...}}), got {show(value)}",
                )
            else:
                if prefix:  # suggest among the names under the prefix
                    names = [m.removeprefix(f"{prefix}.") for m in metrics if m.startswith(f"{prefix}.")]
                    hint = suggest(str(name), names)
                else:
                    hint = _top_level_hint(check, metrics, prefixes, special)
                message = f"unknown {noun} {excerpt(check)}{hint}"
                if _names_an_obstacle(check):  # unknown perhaps only because an obstacle or a person was rejected
                    report.dependent_error(at, message, ("obstacles",), ("humans",))
                else:
                    report.error(at, message)

    walk("", checks, here)
    return out


_PLACEHOLDER = "\0"


@functools.cache
def _named_metrics() -> tuple[tuple[str, ...], ...]:
    """The metric paths (split at the dots) that exist only for a scenario with obstacles or
    people, a name's place in them marked with a placeholder."""
    named, person = f"{_PLACEHOLDER}obstacle", f"{_PLACEHOLDER}person"
    without = set(metric_paths((), (), tuple(KINDS))) | set(window_metric_paths(()))
    with_names = (*metric_paths((named, person), (person,), tuple(KINDS)), *window_metric_paths((named,)))
    return tuple(tuple(path.split(".")) for path in with_names if path not in without)


def _names_an_obstacle(check: str) -> bool:
    """Whether ``check`` (a dotted path of ``expect:``, perhaps a prefix of one) has the shape
    of a check of an obstacle or a person (``min_clearance.wall``, ``human.max_marker_speed``):
    unknown, it may be so only because that obstacle or person was rejected."""
    parts = check.split(".")
    return any(
        len(parts) <= len(path) and all(a == b or b.startswith(_PLACEHOLDER) for a, b in zip(parts, path, strict=False))
        for path in _named_metrics()
    )


def _top_level_hint(check: str, metrics: tuple[str, ...], prefixes: list[str], special: Mapping[str, Any]) -> str:
    """A did-you-mean for an unknown top-level check: among the metrics under its prefix for a
    dotted ``prefix.name`` whose prefix is known, else among the first-level names (so the hint
    does not change with the obstacles a scenario has, nor with the obstacle kinds there are)."""
    head, _, _ = check.rpartition(".")
    if head in prefixes:
        return suggest(check, [m for m in metrics if m.startswith(f"{head}.")])
    first = dict.fromkeys(m.split(".", 1)[0] for m in (*metrics, *prefixes))
    return suggest(check, [*first, *special])


def _given_twice(report: Check, check: str, root: KeyPath, first: KeyPath, second: KeyPath) -> str:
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
    return f"check {excerpt(check)} is given twice: as {again} and{place} as {before}"


def _spelling(keys: KeyPath) -> str:
    """How a check is written under its expect mapping: ``("max_error", "qr_q")`` ->
    ``max_error: {qr_q: ...}``; ``("max_error.qr_q",)`` -> ``max_error.qr_q: ...``."""
    written = "..."
    for part in reversed(keys[1:]):
        written = f"{{{part}: {written}}}"
    return f"{keys[0]}: {written}"


def _expectation(report: Check, here: KeyPath, check: str, value: object) -> Expectation | None:
    """One leaf of ``expect``; None (and a reported error) if malformed."""
    if check == "status":
        if isinstance(value, str) and value in STATUSES:
            return Expectation(check, equals=value)
        report.error(here, f"must be one of {', '.join(STATUSES)}, got {show(value)}")
        return None
    if check == "reflexes":
        return _reflexes(report, here, value)
    if isinstance(value, dict):
        for name in value:
            if name not in ("min", "max"):
                report.error((*here, name), f"unknown key {excerpt(name)}{suggest(str(name), ['min', 'max'])}")
        bounds = {name: _number(report, (*here, name), value[name]) for name in ("min", "max") if name in value}
        if not bounds:
            report.error(here, "expected a bound: a number or a mapping {min: ..., max: ...}")
            return None
        if None in bounds.values():
            return None
        if "min" in bounds and "max" in bounds and bounds["min"] > bounds["max"]:
            report.error(here, f"min ({fmt(bounds['min'])}) must not exceed max ({fmt(bounds['max'])})")
            return None
        return Expectation(check, min=bounds.get("min"), max=bounds.get("max"))
    bound = _number(report, here, value, " (or a mapping {min: ..., max: ...})")
    if bound is None:
        return None
    if is_lower_bound(check):
        return Expectation(check, min=bound)
    return Expectation(check, max=bound)


def _reflexes(report: Check, here: KeyPath, value: object) -> Expectation | None:
    if value == "none":
        return Expectation("reflexes", equals="none")
    if not isinstance(value, dict):
        report.error(here, f"expected none or {{any_of: [kinds]}}, got {show(value)}")
        return None
    for name in value:
        if name != "any_of":
            report.error((*here, name), f"unknown key {excerpt(name)}{suggest(str(name), ['any_of'])}")
    kinds = value.get("any_of")
    if not isinstance(kinds, list) or not kinds:
        report.error((*here, "any_of"), f"expected a non-empty list of reflex kinds, got {show(kinds)}")
        return None
    good = True
    for i, kind in enumerate(kinds):
        if kind not in EVERY_REFLEX_KIND:
            report.error(
                (*here, "any_of", i), f"unknown reflex kind {show(kind)}{suggest(str(kind), EVERY_REFLEX_KIND)}"
            )
            good = False
    return Expectation("reflexes", any_of=tuple(kinds)) if good else None


# --------------------------------------------------------------------------------------------
# The scenario
# --------------------------------------------------------------------------------------------


def _folder_name(value: object) -> str:
    name = text(value, pattern=r"[A-Za-z0-9_.-]+", why=" (it names the output folder)")
    if name in (".", ".."):
        fail("must not be '.' or '..' (it names the output folder)")
    return name


def folder_name_error(value: object) -> str | None:
    """Why ``value`` cannot name an output folder (a scenario's or a sweep's ``name``), or None."""
    try:
        _folder_name(value)
    except PydanticCustomError as error:
        return error.message()
    return None


@spec
class Document(Spec):
    """The keys of a scenario file (after includes and overrides)."""

    name: Annotated[str, leaf(_folder_name)] = key("names the output folder outputs/<name>/")
    description: Text() = key("free text", "")
    duration: Positive = key("s")
    seed: Integer(ge=0) = key("the only source of randomness", 0)
    rates: Rates = key("loop rates", {})
    robot: RobotSpec = key("the robot", {})
    erg: ErgSpec = key("the governor", {})
    safety: SafetySpec = key("the safety layer: erg, nf_only, ssm, cbf or none", {})
    reference: ReferenceSpec = key("the reference q_r(t)", {})
    obstacles: ObstaclesSpec = key("static obstacles", {})
    humans: Items(HumanSpec) = key("people, as moving obstacles", ())
    perception: PerceptionSpec = key("how moving obstacles and plates reach the ERG", {})
    plant: PlantSpec | None = key(
        "how the simulated robot differs from the model (absent, null: it is the model)", None
    )
    expect: Expect = key("checks of the summary (ergsim run --check, ergsim replay)", {})

    @classmethod
    def prepare(cls, data: dict[str, Any], check: Check, path: KeyPath | None) -> dict[str, Any]:
        check.duration = valid(cls, "duration", data.get("duration"))  # for the steps and traces
        return data

    @property
    def safety_method(self) -> str:
        """The safety layer that runs: ``safety.method``, or ``none`` for the default method with
        ``erg.enabled: false``."""
        method = self.safety.method
        return "none" if method == "erg" and not self.erg.enabled else method

    def range_promise(self) -> str:
        """What happens to a reference outside the joint range: the ERG stops short where its
        joint-range term and the joint-range terminal set (docs/terminal-limits.md) hold the range
        before and after the horizon; otherwise nothing keeps the arm from passing the limit."""
        method = self.safety_method
        if method == "none":
            return "the ERG is off (erg.enabled: false), so PD+g drives the arm past the limit (a Franka reflex)"
        if method != "erg":
            return f"safety.method {method} does not hold the joint range after a step; the arm may pass the limit"
        if not self.erg.joint_position.enabled:
            return "erg.joint_position is disabled, so nothing holds the range: the arm may pass the limit"
        if "joint_range" not in self.erg.terminal:
            return (
                "erg.terminal has no joint_range, so the range is held over the horizon only and the arm may "
                "pass the limit after it (a Franka reflex)"
            )
        return "the ERG will stop short"

    def plain(self, data: dict[str, Any]) -> dict[str, Any]:
        """As :meth:`Spec.plain`, without ``plant`` when there is none (the resolved scenario of a
        run whose plant is the model is what it was before the section existed)."""
        plain = super().plain(data)
        if plain.get("plant", True) is None:
            del plain["plant"]
        return plain

    def problems(self, check: Check) -> Iterator[Rule]:
        """The navigation field alone needs the ERG's parameters (``erg.enabled``). A reference
        step outside the joint range is a warning that says whether the ERG holds the range
        there (:meth:`range_promise`). The robot must not start inside a static obstacle or its
        static margin δ (with the scenario's body model); a reference step there is a warning
        (the ERG stops short). No static obstacle may cut into the robot's fixed base (link 0)."""
        if self.ok("safety", "erg") and self.safety.method == "nf_only" and not self.erg.enabled:
            yield ("safety", "method"), "nf_only uses the ERG's navigation field: erg.enabled must be true"
        limits = check.limits
        if self.ok("reference", "erg", "safety") and limits is not None and limits.ordered:
            promise = self.range_promise()
            for i, step in enumerate(self.reference.joint_steps):
                for joint in limits.outside(step.q):
                    yield (
                        ("reference", "joint_steps", i, "q"),
                        f"outside the joint range at joint {joint + 1} ({fmt(step.q[joint])} rad not in "
                        f"[{fmt(limits.q_min[joint])}, {fmt(limits.q_max[joint])}]): {promise}",
                        "warning",
                    )
        if not self.ok("robot", "obstacles") or not self.obstacles.all:
            return
        if check.failed(("robot",), ("obstacles",)):
            return
        from ergsim.scenario.collisions import base_collisions, starting_collisions, step_collisions

        for group, i, message in base_collisions(self.obstacles):
            yield ("obstacles", group, i), message
        if not self.robot.ok("q0", "hand", "payload", "link_radii"):
            return

        for message in starting_collisions(self.robot, self.obstacles):
            yield ("robot", "q0"), message
        if self.ok("reference"):
            for i, message in step_collisions(self.robot, self.obstacles, self.reference.joint_steps):
                yield ("reference", "joint_steps", i, "q"), message, "warning"


@spec
class Scenario(Document):
    """A validated scenario.

    Attributes:
        name: names the output folder. description: free text. duration (s). seed: the only
            source of randomness.
        rates, robot, erg, reference, obstacles, humans, perception, plant: the sections
            (plant None: the simulated robot is the model).
        expect: the checks of ``ergsim run --check`` and ``ergsim replay``, in file order.
        windows: the (from, to) times (s) of ``expect: windows:``.
        source: the scenario file; source_text: its text (before includes).
        resolved: the merged, overridden document with defaults filled in (plain Python data).
        warnings: problems that do not stop the run.
    """

    source: Path = pydantic.Field(None)
    source_text: str = ""
    resolved: dict[str, Any] = pydantic.Field(default_factory=dict)
    warnings: tuple[Problem, ...] = ()

    @property
    def windows(self) -> tuple[tuple[float, float], ...]:
        return getattr(self.expect, "windows", ())

    @property
    def perceived_names(self) -> tuple[str, ...]:
        """The people's body parts, as obstacles: ``<person>_<part>``."""
        return tuple(part.name for human in self.humans for part in human.parts)

    @property
    def obstacle_names(self) -> tuple[str, ...]:
        """Every obstacle's name: the static ones, then the people's body parts."""
        return (*(o.name for o in self.obstacles.all), *self.perceived_names)

    def resolved_yaml(self) -> str:
        """``resolved`` as YAML (safe dumper, keys in declaration order, vectors on one line).

        Loading it again gives an equal scenario.
        """
        return yaml.dump(self.resolved, Dumper=_Dumper, sort_keys=False, allow_unicode=True)


class _Dumper(yaml.SafeDumper):
    """The safe dumper, writing lists of numbers in flow style: ``q0: [0.0, -0.7854, ...]``."""

    def represent_list(self, data: list) -> yaml.Node:
        flow = all(isinstance(item, int | float | str | bool) or item is None for item in data) and bool(data)
        return self.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow or None)


_Dumper.add_representer(list, _Dumper.represent_list)


def build_scenario(
    document: dict[str, Any], locations: Locations, source: Path, source_text: str, report: Report | None = None
) -> Scenario:
    """Validate a merged, overridden scenario ``document`` and build its :class:`Scenario`.

    ``locations`` says where each key was set, for the messages. Raises ScenarioError with
    every error found (and problems already in ``report``); warnings go to Scenario.warnings.
    """
    report = Report(locations) if report is None else report
    valid_document = Check(report, document).validate(Document, document)
    report.raise_if_errors()
    fields = {f.name: getattr(valid_document, f.name) for f in dataclasses.fields(Document)}
    return Scenario(
        **fields,
        source=source,
        source_text=source_text,
        resolved=dump(valid_document),
        warnings=tuple(in_file_order(report.warnings)),
    )


def robot_body(robot: object, source: str) -> tuple[bool, PayloadSpec | None]:
    """``hand`` and ``payload`` of the ``robot`` mapping of a resolved scenario (e.g. the one a
    run log holds), read with the schema's keys and defaults (no hand; no payload unless one
    is given, of mass 0 included) into what :attr:`RobotSpec.hand` and :attr:`RobotSpec.payload`
    would be; the other keys are not read. Raises ScenarioError, citing ``source`` as the file,
    if either is invalid."""
    report = Report({(): (source, None)})
    if not isinstance(robot, Mapping):
        report.error(("robot",), f"expected a mapping, got {show(robot)}")
        report.raise_if_errors()
    body = {name: robot[name] for name in ("hand", "payload") if name in robot}  # type: ignore[union-attr]
    valid_body = Check(report, body, ("robot",)).validate(RobotBody, body)
    report.raise_if_errors()
    return valid_body.hand, valid_body.payload
