"""Validation of a scenario document: each section by pydantic, then one semantic pass.

Each top-level key is validated alone, so that a bad section does not hide the others' problems.
The pass checks, each rule once, what reads several sections or needs the library's objects
(ζ > δ, traces, names, times, collisions, ``expect:`` against the obstacles and people).
"""

from __future__ import annotations

import copy
import functools
import operator
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ergsim.erg.constraints.base import check_margins
from ergsim.errors import ParameterError, excerpt
from ergsim.human import TraceError
from ergsim.keys import KeyPath, dump, fmt, suggest, validate
from ergsim.obstacles import KINDS
from ergsim.obstacles.kind import ObstacleName
from ergsim.scenario.collisions import base_collisions, starting_collisions, step_collisions
from ergsim.scenario.errors import OVERRIDE_FILE, Locations, Report, format_key, in_file_order
from ergsim.scenario.expect import Reader
from ergsim.scenario.motion import PART_SPECS, PARTS, HumanName, trace_files
from ergsim.scenario.schema import TERM_NAMES, TERMINAL_SETS, Document, LimitsSpec, Scenario, TermSpec, range_promise

RESERVED_NAMES = (
    *TERM_NAMES,
    "ee_linear_velocity",
    "ee_angular_velocity",
    *(f"terminal_{name}" for name in TERMINAL_SETS if name != "energy"),
    *(kind.name for kind in KINDS.values() if kind.spec),
)
"""Names an obstacle may not have: they name constraints or obstacle kinds in summary.json."""


def build_scenario(
    document: dict[str, Any], locations: Locations, source: Path, source_text: str, report: Report | None = None
) -> Scenario:
    """The :class:`Scenario` of a merged, overridden ``document`` (keys set at ``locations``).
    Raises ScenarioError with every error found (and those already in ``report``)."""
    report = Report(locations) if report is None else report
    _absolute_trace_files(document, report)
    sections = _sections(document, report)
    sections["expect"] = _Pass(report, document, sections).run()
    report.raise_if_errors()
    return Scenario(
        **sections,
        source=source,
        source_text=source_text,
        resolved=dump(Document(**sections)),
        warnings=tuple(in_file_order(report.warnings)),
    )


@functools.cache
def key_type(cls: type, name: str) -> Any:
    """The type of the key ``name`` of section ``cls``, with its metadata (what a value must be)."""
    return cls.__pydantic_fields__[name].rebuild_annotation()


def _sections(document: dict[str, Any], report: Report) -> dict[str, Any]:
    """Each top-level key validated as its section (None if invalid), every problem reported."""
    fields = Document.__pydantic_fields__
    for name in document:
        if name not in fields:
            report.error((name,), f"unknown key {excerpt(name)}{suggest(str(name), list(fields))}")
    sections: dict[str, Any] = {}
    problems = []
    for name, info in fields.items():
        if name == "expect":
            continue
        if name not in document and info.is_required():
            report.error((name,), "required key is missing")
            continue
        value = document[name] if name in document else copy.deepcopy(info.default)
        sections[name], found = (
            (None, []) if value is None and name not in document else validate(key_type(Document, name), value)
        )
        problems.extend(((name, *path), message, rank) for path, message, rank in found)
    for path, message, _ in sorted(problems, key=lambda problem: problem[2]):
        report.error(path, message)
    return sections


def _absolute_trace_files(document: dict[str, Any], report: Report) -> None:
    """Trace file names become absolute, relative to the file that gives them (--set: the working folder)."""
    for path, name in trace_files(document):
        file, _ = report.where(path)
        folder = Path(file).parent if file and file != OVERRIDE_FILE else Path.cwd()
        functools.reduce(operator.getitem, path[:-1], document)[path[-1]] = str(
            Path(os.path.normpath(folder / name)).absolute()
        )


class _Pass:
    """The semantic pass over the valid sections (``sections``; None where invalid) and the raw
    ``document`` (for the names of obstacles whose other keys are invalid)."""

    def __init__(self, report: Report, document: dict[str, Any], sections: dict[str, Any]) -> None:
        self.report = report
        self.error = report.error
        self.document = document
        self.s = sections
        self.names: list[str] = []
        self.perceived: list[str] = []
        self.limits = self._limits()

    def failed(self, *tops: str) -> bool:
        return any(problem.key.split(".")[0].split("[")[0] in tops for problem in self.report.errors)

    def run(self) -> Any:
        self.obstacle_names()
        self.human_names()
        self.library_rules()
        self.times_and_traces()
        self.governor()
        self.collisions()
        reader = Reader(self.report, tuple(self.names), tuple(self.perceived), self.failed("obstacles", "humans"))
        return reader.read(("expect",), self.document.get("expect", {}))

    def _limits(self) -> LimitsSpec | None:
        """The joint limits, also when another key of the robot is invalid."""
        if self.s.get("robot") is not None:
            return self.s["robot"].limits
        robot = self.document.get("robot")
        return validate(LimitsSpec, robot.get("limits", {}))[0] if isinstance(robot, dict) else None

    def obstacle_names(self) -> None:
        """Unique, not reserved; each valid one is known to expect (also if the rest of its obstacle is not)."""
        first: dict[str, KeyPath] = {}
        for kind, here, items, item in self.raw_obstacles():
            name = item.get("name") if isinstance(item, dict) else None
            if name is None or validate(ObstacleName, name)[1]:
                continue
            if name in first:
                self.error((*here, "name"), f"{excerpt(name)} is already the name of {format_key(first[name])}")
            elif name in RESERVED_NAMES and not (name == kind.name and len(items) == 1):
                why = "it names a constraint or an obstacle type in summary.json"
                if name == kind.name:
                    why = f"max_violation.{kind.name} is the worst over all {kind.group}; "
                    why += f"{excerpt(name)} may name the only one"
                self.error((*here, "name"), f"{excerpt(name)} is a reserved name ({why})")
            else:
                first[name] = here
        self.names.extend(first)

    def raw_obstacles(self) -> Iterator[tuple[Any, KeyPath, list, object]]:
        """(kind, key path, the kind's entries, entry) of every static obstacle as written."""
        obstacles = self.document.get("obstacles")
        for kind in (k for k in KINDS.values() if k.spec and isinstance(obstacles, dict)):
            items = obstacles.get(kind.group)
            items = items if isinstance(items, list) else []
            for i, item in enumerate(items):
                yield kind, ("obstacles", kind.group, i), items, item

    def raw_humans(self) -> list:
        humans = self.document.get("humans")
        return humans if isinstance(humans, list) else []

    def human_names(self) -> None:
        """A person's body parts are obstacles: their names are unique among all."""
        for i, human in enumerate(self.raw_humans()):
            name = human.get("name") if isinstance(human, dict) else None
            if name is None or validate(HumanName, name)[1]:
                continue
            for obstacle in (f"{name}_{p}" for p in PARTS if isinstance(human.get(p), dict)):
                if obstacle in self.names:
                    self.error(
                        ("humans", i, "name"), f"obstacle name {excerpt(obstacle)} (human {excerpt(name)}) is taken"
                    )
                else:
                    self.names.append(obstacle)
                    self.perceived.append(obstacle)

    def margins(self, path: KeyPath, section: type, raw: object, unit: str = "m") -> None:
        """ζ > δ (:func:`ergsim.erg.constraints.base.check_margins`) of the entry ``raw`` at
        ``path``, if its ``delta`` and ``zeta`` are valid (the rest of it may not be)."""
        if not isinstance(raw, dict):
            return
        values = []
        for name in ("delta", "zeta"):
            info = section.__pydantic_fields__[name]
            value = raw.get(name, None if info.is_required() else info.default)
            values.append(None if value is None else validate(key_type(section, name), value)[0])
        if None not in values:
            try:
                check_margins(path[-1], *values, unit)
            except ParameterError as error:
                self.error((*path, "zeta"), error.reason)

    def library_rules(self) -> None:
        for kind, here, _, item in self.raw_obstacles():
            self.margins(here, kind.spec, item)
        for i, human in enumerate(self.raw_humans()):
            for part, section in PART_SPECS.items() if isinstance(human, dict) else ():
                self.margins(("humans", i, part), section, human.get(part))
        erg = self.document.get("erg")
        if isinstance(erg, dict):
            self.margins(("erg", "joint_position"), TermSpec, erg.get("joint_position"), "rad")

    def times_and_traces(self) -> None:
        duration, reference = self.s.get("duration"), self.s.get("reference")
        if duration is not None and reference is not None:
            for i, step in enumerate(reference.joint_steps):
                if not step.t < duration:
                    message = f"must be before the end of the run (duration {fmt(duration)} s), got {fmt(step.t)}"
                    self.error(("reference", "joint_steps", i, "t"), message)
        for i, human in enumerate(self.s.get("humans") or ()):
            markers = {("humans", i, p.part, k): getattr(p.block, k) for p in human.parts for k in p.block.MARKERS}
            self.trace(("humans", i, "trace"), human.trace, duration, markers)
        plate = reference.pose.plate if reference is not None and reference.pose is not None else None
        if plate is not None:
            where = ("reference", "pose", "plate")
            markers = {(*where, "markers", j): name for j, name in enumerate(plate.markers)}
            self.trace((*where, "trace"), plate.trace, duration, markers)

    def trace(self, path: KeyPath, spec: Any, duration: float | None, markers: dict[KeyPath, str]) -> None:
        """Read the trace (once: it is cached for the run), check that it lasts the run and has the markers."""

        try:
            trace = spec.load()
        except TraceError as error:
            self.error((*path, spec.kind), str(error))
            return
        if duration is not None and trace.end_time < duration - 1e-9:
            end = fmt(trace.end_time)
            played = f" started {fmt(spec.start)} s in" if spec.start else ""
            played += f" played at speed {fmt(spec.speed)}" if spec.speed != 1.0 else ""
            message = f"the trace{played} ends at {end} s, before the end of the run (duration {fmt(duration)} s)"
            self.error((*path, spec.kind), message)
            return
        for where, marker in markers.items():
            if marker not in trace.markers:
                self.error(where, f"marker {excerpt(marker)} is not in the trace{suggest(marker, list(trace.markers))}")

    def governor(self) -> None:
        erg, safety, limits = self.s.get("erg"), self.s.get("safety"), self.limits
        term = erg.joint_position if erg is not None else None
        if term is not None and term.margin and limits is not None:  # valid limits: q_min < q_max
            half = float(np.min(limits.q_max - limits.q_min)) / 2.0
            if not term.margin < half:
                message = f"must leave a joint range (below {fmt(half)} rad), got {fmt(term.margin)}"
                self.error(("erg", "joint_position", "margin"), message)
        if erg is not None and erg.enabled and erg.kernel == "native":
            from ergsim.erg.native import unavailable_reason  # only when the compiled kernel is asked for

            reason = unavailable_reason()
            if reason is not None:
                self.error(
                    ("erg", "kernel"), f"native was asked for, but {reason} (auto or python run the Python kernel)"
                )
        if erg is not None and safety is not None and safety.method == "nf_only" and not erg.enabled:
            self.error(("safety", "method"), "nf_only uses the ERG's navigation field: erg.enabled must be true")
        reference = self.s.get("reference")
        if reference is not None and erg is not None and safety is not None and limits is not None:
            for i, step in enumerate(reference.joint_steps):
                for joint in limits.outside(step.q):
                    self.report.warning(
                        ("reference", "joint_steps", i, "q"),
                        f"outside the joint range at joint {joint + 1} ({fmt(step.q[joint])} rad not in "
                        f"[{fmt(limits.q_min[joint])}, {fmt(limits.q_max[joint])}]): {range_promise(safety, erg)}",
                    )
        plant = self.s.get("plant")
        for name in plant.friction.unused if plant is not None else ():
            self.report.warning(("plant", "friction", name), "has no effect with model: none (write model: gaz2019)")

    def collisions(self) -> None:
        """The robot must not start inside a static obstacle or its static margin δ (with the
        scenario's body model); a reference step there is a warning (the ERG stops short). No
        static obstacle may cut into the robot's fixed base (link 0)."""
        robot, obstacles, reference = self.s.get("robot"), self.s.get("obstacles"), self.s.get("reference")
        if robot is None or obstacles is None or not obstacles.all or self.failed("robot", "obstacles"):
            return

        for group, i, message in base_collisions(obstacles):
            self.error(("obstacles", group, i), message)
        for message in starting_collisions(robot, obstacles):
            self.error(("robot", "q0"), message)
        for i, message in step_collisions(robot, obstacles, reference.joint_steps if reference is not None else ()):
            self.report.warning(("reference", "joint_steps", i, "q"), message)
