"""The scenario's sections as pydantic models (:mod:`ergsim.keys`). SI units, angles in rad.

A rule across the keys of one section is its ``rules`` method; what reads several sections is
:mod:`ergsim.scenario.semantic`, ``expect`` is :mod:`ergsim.scenario.expect`.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import pydantic
import yaml
from pydantic import PlainSerializer, PlainValidator

from ergsim import checks
from ergsim.errors import ParameterError, excerpt
from ergsim.keys import (
    MISSING,
    Flag,
    Integer,
    Items,
    KeyPath,
    NonNegative,
    NotTaken,
    Number,
    Positive,
    Spec,
    Text,
    Vec3,
    Vector,
    fail,
    fmt,
    frozen_array,
    increasing,
    key,
    optional,
    show,
    spec,
    suggest,
    validate,
)
from ergsim.obstacles import KINDS
from ergsim.robot.capsules import panda_link_radii
from ergsim.scenario.errors import Problem, Report
from ergsim.scenario.expect import Expect, Expectation, window_events
from ergsim.scenario.motion import HumanSpec, PerceptionSpec, PoseReferenceSpec
from ergsim.scenario.plant import PlantSpec
from ergsim.scenario.safety import SafetySpec

__all__ = ["Expectation", "window_events"]  # (where they were declared before)

N_JOINTS = 7
Joints = Vector(N_JOINTS)
PositiveJoints = Vector(N_JOINTS, gt=0)

#: Beyond it a revolute joint's angle can only be a slip into degrees (the Panda's widest range
#: is ±2.9 rad), rad.
RADIANS_BOUND = 2.0 * math.pi


def _in_radians(values: np.ndarray) -> np.ndarray:
    beyond = np.flatnonzero(np.abs(np.asarray(values)) > RADIANS_BOUND)
    if beyond.size:
        joint, value = int(beyond[0]), float(values[beyond[0]])
        fail(
            f"joint {joint + 1} is {fmt(value)}: beyond ±2π rad a revolute joint's angle can only be in degrees; "
            f"angles are in radians (as radians: [{', '.join(f'{math.radians(v):.4g}' for v in values)}])"
        )
    return values


#: Joint angles, rad (all seven of the Panda's joints are revolute).
JointAngles = Annotated[Joints, pydantic.AfterValidator(_in_radians)]


@spec
class Rates(Spec):
    """Loop rates (Hz); control is a whole multiple of the others (they run every n-th control tick)."""

    control: Number(gt=0, lt=1e6, why=" (a run steps the plant once per control tick)") = key(
        "Hz, PD+g control and plant", 1000.0
    )
    erg: Positive = key("Hz, ERG update", 100.0)
    perception: Positive = key("Hz, perception of moving obstacles and plates", 100.0)

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        for slow, what in (("erg", "ERG"), ("perception", "perception")):
            if checks.ticks_per(self.control, getattr(self, slow)) is None:
                message = f"the control rate ({fmt(self.control)} Hz) must be a whole multiple of the {what} rate"
                yield (slow,), f"{message} ({fmt(getattr(self, slow))} Hz)"


def _inertia(value: np.ndarray | None) -> np.ndarray | None:
    try:
        return value if value is None else (checks.inertia_tensor("inertia", value), value)[1]
    except ParameterError as error:
        return fail(error.reason)


@spec
class PayloadSpec(Spec):
    """A mass tied to the flange (frame ``panda_link8``)."""

    mass: NonNegative = key("kg")
    com: Vec3 = key("m, centre of mass in the flange frame", (0.0, 0.0, 0.0))
    inertia: Annotated[Vector((3, 6)) | None, pydantic.AfterValidator(_inertia)] = key(
        "kg m², about the COM in the flange frame: ixx, iyy, izz or ixx, iyy, izz, ixy, ixz, iyz "
        "(the order of ergsim.robot.Payload); null: a point mass",
        None,
    )
    radius: NonNegative = key(
        "m, its size: a sphere about the COM, part of the robot's body (0: no size)", 0.0, kw_only=True
    )


@spec
class LimitsSpec(Spec):
    """Limits of constraints (2)-(5)."""

    tau_max: PositiveJoints = key("Nm, joint torques")
    q_min: JointAngles = key("rad, lower joint limits")
    q_max: JointAngles = key("rad, upper joint limits")
    dq_max: PositiveJoints = key("rad/s, joint speeds")
    ee_linear_speed_max: Positive = key("m/s, end-effector linear speed")
    ee_angular_speed_max: Positive = key("rad/s, end-effector angular speed")

    def outside(self, q: np.ndarray) -> list[int]:
        """Indices of the joints of ``q`` outside [q_min, q_max]."""
        return [int(i) for i in np.flatnonzero((q < self.q_min) | (q > self.q_max))]

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        for i, (low, high) in enumerate(zip(self.q_min, self.q_max, strict=True)):
            if not low < high:
                yield ("q_max", i), f"must be > q_min ({fmt(low)} rad) at joint {i + 1}, got {fmt(high)}"


#: The named sets of ``robot.link_radii``: ``panda`` the capsules that cover the real Panda's
#: links (:mod:`ergsim.robot.capsules`), ``none`` the paper's segments.
LINK_RADII_NAMES = ("panda", "none")


def _link_radii(value: object) -> str | np.ndarray:
    if isinstance(value, str):
        if value in LINK_RADII_NAMES:
            return value
        names = " or ".join(repr(n) for n in LINK_RADII_NAMES)
        fail(f"must be {names} or a list of {N_JOINTS} radii (m), got {excerpt(value)}")
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, list | tuple):
        fail(f"expected panda, none or a list of {N_JOINTS} radii (m), got {show(value)}")
    if len(value) != N_JOINTS:
        fail(f"expected {N_JOINTS} radii, one per segment p_i → p_(i+1), got {len(value)}")
    for i, radius in enumerate(value):
        segment = f" (segment p{i + 1}→p{i + 2})"
        if isinstance(radius, bool) or not isinstance(radius, int | float):
            fail(f"expected a number, got {show(radius)}{segment}")
        if isinstance(radius, int) and abs(radius) > sys.float_info.max:  # beyond a float: as keys' numbers say it
            fail(f"number too large, got {show(radius)}{segment}")
        if not np.isfinite(float(radius)) or radius < 0.0:
            fail(f"must be >= 0, got {fmt(radius)}{segment}" if radius < 0 else f"must be finite{segment}")
    return frozen_array(value)


LinkRadii = Annotated[
    Any,
    PlainValidator(_link_radii),
    PlainSerializer(lambda value: value if isinstance(value, str) else np.asarray(value).tolist()),
]


@spec
class RobotBody(Spec):
    """Which Panda is built (:func:`ergsim.build.build_description`), the ERG's model of its body."""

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
            return None if self.link_radii == "none" else panda_link_radii(self.hand)
        return self.link_radii


@spec
class RobotSpec(RobotBody):
    """The Panda and its PD+g controller, eq. (9)."""

    q0: JointAngles = key("rad, initial configuration")
    dq0: Joints = key("rad/s, initial joint speeds", (0.0,) * N_JOINTS)
    kp: PositiveJoints = key("Nm/rad, PD gains")
    kd: PositiveJoints = key("Nm s/rad, PD gains")
    limits: LimitsSpec = key("the limits", {})
    halt_on_reflex: Flag = key("stop at the first reflex, as the real robot does", False)

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        for j in self.limits.outside(self.q0):
            low, high = fmt(self.limits.q_min[j]), fmt(self.limits.q_max[j])
            yield ("q0",), f"joint {j + 1} is outside the joint range: {fmt(self.q0[j])} rad not in [{low}, {high}]"


@spec
class TermSpec(Spec):
    """One ERG term (its NF and DSM parts), with the keys of :data:`TERM_KEYS`; a disabled term
    (or any term of a disabled ERG) may leave its parameters out (None)."""

    enabled: Flag = key("false: the term is dropped", True)
    kappa: Positive | None = optional("DSM gain κ")
    delta: NonNegative | None = optional("rad, static margin δ (joint range only)")
    zeta: Positive | None = optional("rad, influence distance ζ (joint range only)")
    e_term: Positive | None = optional("J, the terminal energy E_term, eq. (41)")
    margin: NonNegative = key(
        "the ERG's tightening of the limit, for a plant that is not the model: a fraction of the limit "
        "(torque, speeds: the ERG keeps (1 - margin) of it), rad for the joint range (kept that much inside); "
        "null or absent: none",
        None,
    )


#: The keys each term takes (beyond ``enabled``), the demanded ones first.
TERM_KEYS = {
    "terminal_energy": ("e_term", "kappa"),
    "torque": ("kappa", "margin"),
    "joint_position": ("kappa", "delta", "zeta", "margin"),
    "joint_velocity": ("kappa", "margin"),
    "ee_velocity": ("kappa", "margin"),
}
TERM_NAMES = tuple(TERM_KEYS)


@spec
class PredictionSpec(Spec):
    """The DSM's trajectory prediction, eqs. (31)-(32)."""

    dt: Positive = key("s, between samples")
    steps: Integer(ge=1, le=100_000, why=" (each ERG tick predicts them all)") = key("samples")


def _terminal_set(name: str, gain: str, kappa: float) -> Any:
    """The section of one terminal set: its DSM gain (``gain`` says what it scales)."""
    fields = {
        "__module__": __name__,
        "__annotations__": {"kappa": Positive},
        "kappa": key(f"its DSM gain{gain}", kappa),
    }
    return spec(type(name, (Spec,), fields))


#: Γ(q_v), the clearance terminal set: the arm cannot reach a static obstacle.
TerminalClearanceSpec = _terminal_set("TerminalClearanceSpec", "", 7.5)
#: Γ_q(q_v), the joint-range terminal set: no joint leaves its range after the horizon.
TerminalJointRangeSpec = _terminal_set("TerminalJointRangeSpec", " (it scales joules, as the terminal energy's)", 7.5)
#: The speed and torque terminal sets: the joint and end-effector speeds, the joint torques after
#: the horizon, bounded on the closed loop linearised at q_v.
TerminalSpeedSpec = _terminal_set("TerminalSpeedSpec", " (it scales rad/s and m/s, as the joint speeds')", 70.0)
TerminalTorqueSpec = _terminal_set("TerminalTorqueSpec", " (it scales Nm, as the torques')", 9.0)

TERMINAL_SETS = ("energy", "clearance", "joint_range", "speed", "torque")


def _terminal_sets(value: object) -> tuple[str, ...]:
    value = [value] if isinstance(value, str) else value
    if not isinstance(value, list | tuple) or not value or not all(isinstance(item, str) for item in value):
        fail(f"expected a list of terminal sets ({', '.join(TERMINAL_SETS)}), got {show(value)}")
    unknown = [item for item in value if item not in TERMINAL_SETS]
    if unknown:
        fail(f"unknown terminal set {excerpt(unknown[0])}{suggest(unknown[0], TERMINAL_SETS)}")
    return tuple(dict.fromkeys(value))


TerminalSets = Annotated[tuple[str, ...], PlainValidator(_terminal_sets), PlainSerializer(list)]
"""The terminal sets that bound the arm after the horizon."""


def _term(description: str) -> Any:
    return optional(description, hint=" (give its parameters, or write {enabled: false} to drop the term)")


@spec
class ErgSpec(Spec):
    """The governor, eq. (12); disabled, it may be partial (absent terms: ``TermSpec(enabled=False)``)."""

    enabled: Flag = key("false: q_v = q_r, the raw reference goes to PD+g", True)
    update: Text(choices=("safeguarded", "literal")) = key("literal: eq. (12) as written", "safeguarded")
    eta: Positive | None = optional("rad, attraction smoothing, eq. (14)")
    max_halvings: Integer(ge=0, le=64, why=" (a step halved 64 times is below a float's precision)") = key(
        "bisection steps of the safeguarded update", 10
    )
    safeguard_dt: Positive | None = key("s, step of the safeguard's acceptance test (null: the control period)", None)
    kernel: Text(choices=("auto", "native", "python")) = key(
        "which ERG kernel computes the ticks: native (compiled), python (the reference) or auto (native where built)",
        "auto",
    )
    prediction: PredictionSpec | None = optional("the prediction", hint=" (e.g. {dt: 0.002, steps: 100})")
    terminal: TerminalSets = key(
        "energy (E_term, eq. 41, if its term is enabled), clearance (Γ), joint_range (Γ_q), speed and torque"
        " (linearised tail)",
        TERMINAL_SETS,
    )
    terminal_clearance: TerminalClearanceSpec = key("the clearance terminal set", {})
    terminal_joint_range: TerminalJointRangeSpec = key("the joint-range terminal set", {})
    terminal_speed: TerminalSpeedSpec = key("the speed terminal set", {})
    terminal_torque: TerminalTorqueSpec = key("the torque terminal set", {})
    terminal_energy: TermSpec | None = _term("terminal energy, eq. (41)")
    torque: TermSpec | None = _term("joint torques, constraint (2)")
    joint_position: TermSpec | None = _term("joint range (3)")
    joint_velocity: TermSpec | None = _term("joint speeds (4)")
    ee_velocity: TermSpec | None = _term("end-effector speeds (5)")

    @pydantic.model_validator(mode="before")
    @classmethod
    def _demand(cls, data: Any) -> Any:
        """Enabled, the ERG needs its parameters and every term, an enabled term its keys (those it
        takes); disabled, an absent term is off and nothing is demanded."""
        if not isinstance(data, dict):
            return data
        on = data.get("enabled", True) is not False
        data = {**data}
        for name in ("eta", "prediction") if on else ():
            data[name] = MISSING if data.get(name) is None else data[name]
        for name, takes in TERM_KEYS.items():
            term = data.get(name)
            term = (MISSING if on else {"enabled": False}) if term is None else term
            if isinstance(term, dict):
                term = {k: v if k in ("enabled", *takes) else NotTaken(("enabled", *takes)) for k, v in term.items()}
                if on and term.get("enabled", True) is not False:
                    term.update({k: MISSING for k in takes if k != "margin" and term.get(k) is None})
            data[name] = term
        return data

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        for name in ("torque", "joint_velocity", "ee_velocity"):
            margin = getattr(self, name).margin
            if margin is not None and not margin < 1.0:
                yield (name, "margin"), f"is a fraction of the limit, below 1, got {fmt(margin)}"
        if self.enabled and not any(getattr(self, name).enabled for name in TERM_NAMES):
            yield (), f"at least one term ({', '.join(TERM_NAMES)}) must be enabled when the ERG is"


@spec
class JointStep(Spec):
    """From time ``t`` (s) on, the reference is ``q`` (rad)."""

    t: NonNegative = key("s")
    q: JointAngles = key("rad")


@spec
class ReferenceSpec(Spec):
    """The reference q_r(t): piecewise constant joint steps (q0 until the first step), or an
    end-effector ``pose`` reference turned into q_r by IK (:mod:`ergsim.scenario.motion`)."""

    joint_steps: Items(JointStep) = key("q_r(t), piecewise constant", ())
    pose: PoseReferenceSpec = key("an end-effector pose reference instead", None)

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        if self.pose is not None and self.joint_steps:
            yield (), "give either joint_steps or pose, not both"
        yield from increasing(self.joint_steps, "joint_steps", "step times")


class _Obstacles(Spec):
    """Static obstacles, by kind (a list per obstacle kind of :mod:`ergsim.obstacles`)."""

    @property
    def all(self) -> tuple[Any, ...]:
        """Every obstacle, kind after kind (walls, spheres, cylinders, ...: the registry's order)."""
        return tuple(obstacle for kind in KINDS.values() if kind.spec for obstacle in getattr(self, kind.group))


ObstaclesSpec = spec(
    type(
        "ObstaclesSpec",
        (_Obstacles,),
        {
            "__module__": __name__,
            "__doc__": _Obstacles.__doc__,
            "__annotations__": {kind.group: Items(kind.spec) for kind in KINDS.values() if kind.spec},
            **{kind.group: key(f"the static {kind.name}s", ()) for kind in KINDS.values() if kind.spec},
        },
    )
)


def _not_dots(value: str) -> str:
    return fail("must not be '.' or '..' (it names the output folder)") if value in (".", "..") else value


FolderName = Annotated[
    Text(pattern=r"[A-Za-z0-9_.-]+", why=" (it names the output folder)"), pydantic.AfterValidator(_not_dots)
]


def folder_name_error(value: object) -> str | None:
    """Why ``value`` cannot name an output folder (a scenario's or a sweep's ``name``), or None."""
    _, found = validate(FolderName, value)
    return found[0][1] if found else None


def safety_method(safety: SafetySpec, erg: ErgSpec) -> str:
    """``safety.method``, or ``none`` for the default method with ``erg.enabled: false``."""
    return "none" if safety.method == "erg" and not erg.enabled else safety.method


def range_promise(safety: SafetySpec, erg: ErgSpec) -> str:
    """What happens to a reference outside the joint range: the ERG stops short where its
    joint-range term and terminal set (docs/terminal-limits.md) hold it, else the arm may pass the limit."""
    method = safety_method(safety, erg)
    if method == "none":
        return "the ERG is off (erg.enabled: false), so PD+g drives the arm past the limit (a Franka reflex)"
    if method != "erg":
        return f"safety.method {method} does not hold the joint range after a step; the arm may pass the limit"
    if not erg.joint_position.enabled:
        return "erg.joint_position is disabled, so nothing holds the range: the arm may pass the limit"
    if "joint_range" not in erg.terminal:
        return (
            "erg.terminal has no joint_range, so the range is held over the horizon only and the arm may "
            "pass the limit after it (a Franka reflex)"
        )
    return "the ERG will stop short"


@spec
class Document(Spec):
    """The keys of a scenario file (after includes and overrides)."""

    name: FolderName = key("names the output folder outputs/<name>/")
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

    @property
    def safety_method(self) -> str:
        """The safety layer that runs (:func:`safety_method`)."""
        return safety_method(self.safety, self.erg)

    def plain(self, data: dict[str, Any]) -> dict[str, Any]:
        """Without ``plant`` when there is none (the resolved scenario is what it was before the section existed)."""
        plain = super().plain(data)
        if plain.get("plant", True) is None:
            del plain["plant"]
        return plain


@spec
class Scenario(Document):
    """A validated scenario: the sections of :class:`Document`, the file (``source``) and its text
    before includes, ``resolved``: the merged, overridden document with defaults filled in (plain
    data), ``warnings``: problems that do not stop the run."""

    source: Path = pydantic.Field(None)
    source_text: str = ""
    resolved: dict[str, Any] = pydantic.Field(default_factory=dict)
    warnings: tuple[Problem, ...] = ()

    @property
    def windows(self) -> tuple[tuple[float, float], ...]:
        """The (from, to) times (s) of ``expect: windows:``."""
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
        """``resolved`` as YAML (vectors on one line), headed by ``include: []``: it is whole, so
        loading it again gives an equal scenario (the default configuration is not merged underneath)."""
        text = yaml.dump(self.resolved, Dumper=_Dumper, sort_keys=False, allow_unicode=True)
        return "include: []    # the resolved scenario: every key is here\n" + text


class _Dumper(yaml.SafeDumper):
    """The safe dumper, writing lists of numbers in flow style: ``q0: [0.0, -0.7854, ...]``."""

    def represent_list(self, data: list) -> yaml.Node:
        flow = all(isinstance(item, int | float | str | bool) or item is None for item in data) and bool(data)
        return self.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow or None)


_Dumper.add_representer(list, _Dumper.represent_list)


def robot_body(robot: object, source: str) -> tuple[bool, PayloadSpec | None]:
    """``hand`` and ``payload`` of the ``robot`` mapping of a resolved scenario (a run log's), as
    :class:`RobotSpec` reads them. Raises ScenarioError, citing ``source`` as the file, if invalid."""
    report = Report({(): (source, None)})
    if not isinstance(robot, dict):
        report.error(("robot",), f"expected a mapping, got {show(robot)}")
        report.raise_if_errors()
    body, found = validate(RobotBody, {name: robot[name] for name in ("hand", "payload") if name in robot})  # type: ignore[union-attr]
    for path, message, _ in found:
        report.error(("robot", *path), message)
    report.raise_if_errors()
    return body.hand, body.payload
