"""Reading scenario files: YAML (safe loader only) with line numbers, includes, overrides.

A file is composed into nodes with PyYAML's safe loader and walked, so that every key path gets
the (file, line) where it was set and duplicate keys (PyYAML keeps the last silently) are
reported. ``include:`` files are deep-merged underneath, ``--set`` overrides go on top, then
:func:`ergsim.scenario.semantic.build_scenario` validates.
"""

from __future__ import annotations

import copy
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ergsim import files
from ergsim.errors import excerpt, shorten
from ergsim.keys import plural, show, suggest, walk
from ergsim.scenario.errors import (
    OVERRIDE_FILE,
    KeyPath,
    Location,
    Locations,
    Problem,
    Report,
    ScenarioError,
    format_key,
)
from ergsim.scenario.schema import Scenario
from ergsim.scenario.semantic import build_scenario

# YAML 1.2 floats that PyYAML (YAML 1.1) reads as strings: 1e-3, 1.5e3 (no dot, or no exponent sign).
_FLOAT = re.compile(r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)[eE][-+]?[0-9]+")


#: The safe loader: libyaml's where PyYAML is built with it (the same nodes and marks, about 5× faster).
SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

#: The deepest nesting of lists and mappings a YAML file may have (the scenario's is 5).
MAX_DEPTH = 50
#: The most values (mappings, lists, scalars) a YAML file may expand to, aliases included
#: (a "billion laughs" file of a few lines would otherwise expand to 10^9 values).
MAX_VALUES = 200_000
TOO_DEEP = f"nested too deeply: more than {MAX_DEPTH} levels of lists and mappings"


class _Failed(Exception):
    """The text could not be parsed (the problem is already reported)."""


@dataclass
class _Problems:
    """Problems of reading: ``hard`` ones (not YAML, bad tags, includes) stop before validation,
    ``soft`` ones (duplicate keys: the last value is kept) do not."""

    hard: list[Problem] = field(default_factory=list)
    soft: list[Problem] = field(default_factory=list)


Assignment = tuple[KeyPath, Any, Location]
"""A key set to a value by a tool (a sweep's case), with where that value was written."""


def load_scenario(path: str | Path, overrides: Sequence[str] = (), assignments: Sequence[Assignment] = ()) -> Scenario:
    """Read, merge, override and validate the scenario file at ``path``.

    ``overrides``: ``"key.path=value"`` strings (``--set``, values in YAML), applied in order after
    the includes; ``assignments``: (key path, value, (file, line)) set after them (a sweep's axes),
    their problems cited at that (file, line). Raises ScenarioError with every problem found.
    """
    return ScenarioBase(path, overrides).variant(assignments)


class ScenarioBase:
    """A scenario file read, merged and overridden once, for any number of variants of it (a
    sweep's cases): each :meth:`variant` sets its keys on a copy and validates it. Raises
    ScenarioError if the file (or an include) cannot be read or is not YAML."""

    def __init__(self, path: str | Path, overrides: Sequence[str] = (), text: str | None = None) -> None:
        self.path = Path(path)
        display = str(path)
        if text is None:
            try:
                text = files.read_text(self.path, "scenario")
            except files.FileRefused as exc:
                message = f"cannot read the scenario file: {exc.reason}"
                raise ScenarioError([Problem(display, None, "", message)]) from exc
        self.source_text = text
        problems = _Problems()
        tree = _read_tree(problems, display, self.path, self.source_text, chain=())
        if problems.hard or tree is None:
            raise ScenarioError(problems.hard + problems.soft)
        self.document, self.locations = tree
        self.duration_set = False  # by --set (a shorter run drops the later steps)
        report = Report(self.locations)
        report.problems.extend(problems.soft)  # duplicate keys: keep looking for more
        for override in overrides:
            try:
                key_path, value = parse_override(override)
            except ScenarioError as exc:
                report.problems.extend(exc.problems)
                continue
            _apply_override(report, self.document, self.locations, key_path, value)
            self.duration_set |= key_path == ("duration",)
        self.problems = tuple(report.problems)

    def variant(self, assignments: Sequence[Assignment] = ()) -> Scenario:
        """The scenario with ``assignments`` set on top (see :func:`load_scenario`), validated."""
        document, locations = copy.deepcopy(self.document), dict(self.locations)
        report = Report(locations)
        report.problems.extend(self.problems)
        for key_path, value, location in assignments:
            _apply_override(report, document, locations, tuple(key_path), copy.deepcopy(value), location)
        if self.duration_set or any(tuple(key_path) == ("duration",) for key_path, _, _ in assignments):
            _drop_steps_after_the_end(document, locations, report)
        return build_scenario(document, locations, self.path, self.source_text, report)


def _drop_steps_after_the_end(document: dict, locations: Locations, report: Report) -> None:
    """A duration set from outside the file (``--set duration=3``, a sweep's) drops the joint steps
    at or after the new end, with a warning, so a shorter run needs one key (unless no step would
    remain: then the error stays)."""
    duration, reference = document.get("duration"), document.get("reference")
    steps = reference.get("joint_steps") if isinstance(reference, dict) else None
    if isinstance(duration, bool) or not isinstance(duration, int | float) or not isinstance(steps, list):
        return
    times = [step.get("t") if isinstance(step, dict) else None for step in steps]
    late = [i for i, t in enumerate(times) if isinstance(t, int | float) and not isinstance(t, bool) and t >= duration]
    if not late or len(late) == len(steps):
        return
    first = late[0]
    report.warning(
        ("reference", "joint_steps", first),
        f"dropped {plural(len(late), 'step')} at or after the end of the run (duration {duration:g} s, set by "
        f"{locations.get(('duration',), (OVERRIDE_FILE, None))[0]}): " + ", ".join(f"t = {times[i]:g} s" for i in late),
    )
    kept = [i for i in range(len(steps)) if i not in late]
    prefix = ("reference", "joint_steps")
    steps_at = {path: locations.pop(path) for path in [p for p in locations if p[:2] == prefix and len(p) > 2]}
    # the kept steps keep their file:line under their new index
    locations.update({(*prefix, kept.index(p[2]), *p[3:]): at for p, at in steps_at.items() if p[2] in kept})
    reference["joint_steps"] = [steps[i] for i in kept]


def read_yaml(path: str | Path) -> tuple[Any, Locations]:
    """A YAML file (a sweep file) with the (file, line) of each key path, read as scenarios are
    (no includes). Raises ScenarioError if unreadable, not YAML, or with bad keys."""
    display = str(path)
    try:
        text = files.read_text(path, "scenario")
    except files.FileRefused as exc:
        raise ScenarioError([Problem(display, None, "", f"cannot read the file: {exc.reason}")]) from exc
    locations: Locations = {(): (display, None)}
    data, found = _parse_all(text, display, locations)
    if found:
        raise ScenarioError(found)
    return data, locations


def scenario_from_document(document: dict[str, Any], source: str | Path, overrides: Sequence[str] = ()) -> Scenario:
    """Validate a scenario given as data (the campaign's), exactly as if read from a file at
    ``source`` holding its YAML (``Scenario.source_text``; the lines are that text's).
    ``overrides`` apply as ``--set``. Raises ScenarioError with every problem found."""
    text = yaml.safe_dump(document, sort_keys=False, allow_unicode=True)
    return ScenarioBase(source, overrides, text).variant()


def parse_override(text: str) -> tuple[tuple[str | int, ...], object]:
    """``"obstacles.walls[0].d=0.5"`` -> ``(("obstacles", "walls", 0, "d"), 0.5)``: the value is YAML
    (empty: null). Raises ScenarioError (file ``"--set"``) if malformed."""
    key, equals, value_text = text.partition("=")
    key = key.strip()
    if not equals or not key:
        raise ScenarioError([Problem(OVERRIDE_FILE, None, key, f"expected KEY.PATH=VALUE, got {excerpt(text)}")])
    path = parse_key_path(key)
    value, found = _parse_all(value_text, OVERRIDE_FILE, {}, base=path)
    if found:
        raise ScenarioError([Problem(OVERRIDE_FILE, None, key, problem.message) for problem in found])
    return path, value


def parse_key_path(key: str) -> tuple[str | int, ...]:
    """``"obstacles.walls[0].d"`` or ``"obstacles.walls.0.d"`` -> ``("obstacles", "walls", 0, "d")``."""
    path: list[str | int] = []
    for segment in key.split("."):
        match = re.fullmatch(r"([^\[\]]*)((?:\[[0-9]+\])*)", segment.strip())
        name = match.group(1) if match else ""
        if not match or (not name and not match.group(2)) or (not name and not path):
            message = f"malformed key path: bad part {excerpt(segment)} (write a.b[0].c or a.b.0.c)"
            raise ScenarioError([Problem(OVERRIDE_FILE, None, key, message)])
        if name:
            path.append(int(name) if name.isdigit() else name)
        path.extend(int(index) for index in re.findall(r"\[([0-9]+)\]", match.group(2)))
    return tuple(path)


def _apply_override(
    report: Report,
    document: dict,
    locations: Locations,
    path: KeyPath,
    value: object,
    location: Location = (OVERRIDE_FILE, None),
) -> None:
    """Set ``path`` in ``document`` to ``value``, creating missing mappings; the locations of
    what it sets become ``location`` (``"--set"``, or where a tool's value was written)."""
    key = format_key(path)

    def fail(message: str) -> None:
        report.problems.append(Problem(*location, key, message))

    if path[0] == "include":
        fail("includes are read before the overrides: change the file instead")
        return
    container: Any = document
    done: list[str | int] = []
    for depth, part in enumerate(path):
        if isinstance(container, list):
            if not isinstance(part, int):
                fail(f"{format_key(done)} is a list: index it, e.g. {format_key([*done, 0])}")
                return
            if part >= len(container):
                fail(f"index {part} is out of range: {format_key(done)} has {plural(len(container), 'item')}")
                return
        elif isinstance(container, dict):
            part = str(part)
        else:
            fail(f"{format_key(done)} is {show(container)}, not a mapping or a list")
            return
        done.append(part)
        if depth == len(path) - 1:  # it and everything in its value now set at ``location``
            _forget(locations, tuple(done))
            locations.update((here, location) for here, _ in walk(value, tuple(done)))
            container[part] = value
        else:
            if isinstance(container, dict) and container.get(part) is None:
                container[part] = {}
                locations[tuple(done)] = location
            container = container[part]


def _forget(locations: Locations, path: KeyPath) -> None:
    """Drop the locations of ``path`` and of everything under it."""
    for old in [p for p in locations if p[: len(path)] == path]:
        del locations[old]


def _read_tree(
    problems: _Problems, display: str, path: Path, text: str, chain: tuple[tuple[Path, str], ...]
) -> tuple[dict, Locations] | None:
    """One file and its includes: (merged data, locations), or None if unreadable. ``display``
    names the file; ``chain``: the files including it (resolved path, display name), for cycles."""
    locations: Locations = {}
    try:
        data = _parse_yaml(text, display, locations, problems)
    except _Failed:
        return None
    if not isinstance(data, dict):
        got = "an empty document" if data is None else show(data)
        message = f"a scenario file must be a mapping of keys to values, got {got}"
        message += f" (it is included by {chain[-1][1]})" if chain else ""
        problems.hard.append(Problem(display, None, "", message))
        return None
    chain = (*chain, (path.resolve(), display))
    merged: dict[str, Any] = {}
    merged_locations: Locations = {(): (display, None)}
    # A scenario without include: runs on ergsim's default configuration (include: [] for none).
    implicit = [(files.DEFAULT_CONFIG, ("include",))] if len(chain) == 1 else []
    names = _include_names(problems, locations, data.pop("include")) if "include" in data else implicit
    for name, key in names:
        where = (display, locations.get(key, (display, None))[1], format_key(key))
        included = _read_include(problems, where, path, name, chain)
        if included is not None:
            _merge(merged, merged_locations, *included)
    _forget(locations, ("include",))
    _merge(merged, merged_locations, data, locations)
    return merged, merged_locations


def _include_names(problems: _Problems, locations: Locations, raw: object) -> list[tuple[str, KeyPath]]:
    """The file names of an ``include:`` value (a string or a list of strings) with their key paths."""
    report = Report(locations)
    names = []
    if isinstance(raw, str):
        names.append((raw, ("include",)))
    elif isinstance(raw, list):
        for i, item in enumerate(raw):
            if isinstance(item, str):
                names.append((item, ("include", i)))
            else:
                report.error(("include", i), f"expected a file name, got {show(item)}")
    else:
        report.error(("include",), f"expected a file name or a list of file names, got {show(raw)}")
    problems.hard.extend(report.problems)
    return names


def _read_include(
    problems: _Problems,
    where: tuple[str, int | None, str],
    parent: Path,
    name: str,
    chain: tuple[tuple[Path, str], ...],
) -> tuple[dict, Locations] | None:
    """An included file (relative to the including one, or a shipped configuration's name) with its
    includes; ``where``: (file, line, key) of its name."""
    target = parent.parent / name
    display = name if os.path.isabs(name) else os.path.normpath(os.path.join(os.path.dirname(where[0]), name))
    shipped = files.named_config(name) if not target.exists() else None
    if shipped is not None:
        target, display = shipped, f"ergsim/configs/{shipped.name}"
    elif not target.exists() and files.is_config_name(name):
        names = files.config_names()
        message = f"no file {excerpt(name)} here and no shipped configuration of that name{suggest(name, names)}"
        problems.hard.append(Problem(*where, message))
        return None
    try:
        text = files.read_text(target, "scenario")
    except files.FileRefused as exc:
        message = (
            f"cannot read the included file {excerpt(name)} ({shorten(os.path.abspath(target), 200)}): {exc.reason}"
        )
        problems.hard.append(Problem(*where, message))
        return None
    if any(target.resolve() == seen for seen, _ in chain):
        cycle = " -> ".join([*(shown for _, shown in chain), display])
        problems.hard.append(Problem(*where, f"include cycle: {cycle}"))
        return None
    return _read_tree(problems, display, target, text, chain)


def _merge(base: dict, base_locations: Locations, over: dict, over_locations: Locations, path: KeyPath = ()) -> None:
    """Deep-merge ``over`` into ``base``: mappings merge, lists and scalars replace, locations follow."""
    for key, value in over.items():
        here = (*path, key)
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            _merge(base[key], base_locations, value, over_locations, here)
        else:
            _forget(base_locations, here)
            base[key] = value
            base_locations.update({p: loc for p, loc in over_locations.items() if p[: len(here)] == here})
        if here in over_locations:
            base_locations[here] = over_locations[here]


def _parse_all(text: str, file: str, locations: Locations, base: KeyPath = ()) -> tuple[Any, list[Problem]]:
    """(the data of a YAML text or None, every problem of reading it)."""
    problems = _Problems()
    try:
        data = _parse_yaml(text, file, locations, problems, base)
    except _Failed:
        data = None
    return data, problems.hard + problems.soft


def _parse_yaml(
    text: str, file: str, locations: Locations, problems: _Problems, base: KeyPath = (), loader_class: Any = None
) -> Any:
    """One YAML document as plain data, each key path (under ``base``) located; a text that is not
    YAML is parsed again by PyYAML's own parser (its messages say more than libyaml's). Raises
    _Failed on a syntax error (reported with its line)."""
    loader = (loader_class or SAFE_LOADER)(text)
    try:
        try:
            node = loader.get_single_node()
        except yaml.YAMLError:
            if loader_class is not None or SAFE_LOADER is yaml.SafeLoader:
                raise
            return _parse_yaml(text, file, locations, problems, base, yaml.SafeLoader)
        if node is None:
            return None
        return _Walker(loader, file, locations, problems).build(node, base)
    except (yaml.YAMLError, RecursionError) as exc:
        if isinstance(exc, yaml.MarkedYAMLError):
            mark = exc.problem_mark or exc.context_mark
            what = f"{exc.problem} ({exc.context})" if exc.context else str(exc.problem)
            problem = Problem(file, None if mark is None else mark.line + 1, "", f"YAML syntax error: {what}")
        elif isinstance(exc, yaml.YAMLError):
            problem = Problem(file, None, "", f"not valid YAML: {excerpt(str(exc), 200)}")
        else:  # a RecursionError: PyYAML composes nodes recursively
            problem = Problem(file, None, "", TOO_DEEP)
        problems.hard.append(problem)
        raise _Failed from exc
    finally:
        loader.dispose()


class _Walker:
    """Turns composed YAML nodes into plain data, recording where each key was set."""

    def __init__(self, loader: Any, file: str, locations: Locations, problems: _Problems) -> None:
        self.loader = loader
        self.file = file
        self.locations = locations
        self.problems = problems
        self.active: set[int] = set()
        self.values = 0

    def hard(self, node: yaml.Node, path: KeyPath, message: str, soft: bool = False) -> None:
        problem = Problem(self.file, _line(node), format_key(path), message)
        (self.problems.soft if soft else self.problems.hard).append(problem)

    def build(self, node: yaml.Node, path: KeyPath) -> Any:
        if id(node) in self.active:
            self.hard(node, path, "recursive alias")
            return None
        self.values += 1
        if self.values > MAX_VALUES:
            self.hard(node, path, f"the document expands to more than {MAX_VALUES} values (through aliases?)")
            raise _Failed
        if len(path) > MAX_DEPTH:
            self.hard(node, path[:MAX_DEPTH], TOO_DEEP)
            raise _Failed
        if not isinstance(node, yaml.ScalarNode) and node.tag not in ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"):
            self.hard(node, path, f"unsupported YAML tag {excerpt(node.tag)} (plain mappings, lists and scalars only)")
            return None
        self.active.add(id(node))
        try:
            if isinstance(node, yaml.MappingNode):
                return self.mapping(node, path)
            if isinstance(node, yaml.SequenceNode):
                self.locations.update({(*path, i): (self.file, _line(item)) for i, item in enumerate(node.value)})
                return [self.build(item, (*path, i)) for i, item in enumerate(node.value)]
            return self.scalar(node, path)
        finally:
            self.active.discard(id(node))

    def mapping(self, node: yaml.MappingNode, path: KeyPath) -> dict[str, Any]:
        first: dict[str, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, yaml.ScalarNode):
                continue
            key = key_node.value
            if key in first:
                message = (
                    f"duplicate key {excerpt(key)} (first on line {first[key]}); YAML would keep only the last value"
                )
                self.hard(key_node, (*path, key), message, soft=True)
            else:
                first[key] = _line(key_node)
        self.loader.flatten_mapping(node)  # `<<: *anchor` merge keys; the mapping's own keys come last and win
        result: dict[str, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                self.hard(key_node, path, "keys must be plain strings")
                continue
            key = key_node.value  # the key as written: `on`, `1` stay strings
            here = (*path, key)
            self.locations[here] = (self.file, _line(key_node))
            result[key] = self.build(value_node, here)
        return result

    def scalar(self, node: yaml.ScalarNode, path: KeyPath) -> Any:
        try:
            value = self.loader.construct_object(node, deep=True)
        except yaml.YAMLError as exc:
            reason = getattr(exc, "problem", None) or str(exc)
            self.hard(node, path, f"bad value: {reason}")
            return None
        except ValueError:  # an integer of more digits than Python converts (4300)
            self.hard(node, path, f"bad value: a number too long to read ({len(node.value)} characters)")
            return None
        if isinstance(value, str) and not node.style and _FLOAT.fullmatch(value):
            return float(value)
        return value


def _line(node: yaml.Node) -> int:
    return node.start_mark.line + 1
