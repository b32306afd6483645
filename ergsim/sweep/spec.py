"""Sweep files (docs/sweeps.md): a base scenario and the axes over its keys, expanded into cases.

The file is a pydantic model, :class:`SweepFile`, its problems cited at file:line. An axis key
is any key path ``--set`` accepts; its values are checked by the scenario's own validation, case
by case, before the first case runs (citing the line of the key that gave the value).
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import AfterValidator, PlainValidator

from ergsim import files
from ergsim.errors import excerpt, shorten
from ergsim.keys import (
    Integer,
    Items,
    KeyPath,
    Names,
    Positive,
    Real,
    Spec,
    Text,
    fail,
    fmt,
    key,
    plural,
    reject,
    show,
    suggest,
    validate,
)
from ergsim.keys import spec as section
from ergsim.scenario.errors import Location, Problem, Report, ScenarioError
from ergsim.scenario.loader import parse_key_path, read_yaml
from ergsim.scenario.schema import folder_name_error

DISTRIBUTIONS = ("uniform", "log_uniform", "choice")
#: The most cases a sweep may have (each is validated before the first runs): split a larger one.
MAX_CASES = 10_000
WHY_MAX = f" (a sweep has at most {MAX_CASES} cases)"


@dataclass(frozen=True)
class Axis:
    """One scenario key and its values, with where the sweep file wrote it."""

    key: str
    path: KeyPath
    values: tuple[Any, ...]
    location: Location


@dataclass(frozen=True)
class Parameters:
    """What one case sets: (axis key, value) in column order, and the repeat index."""

    values: tuple[tuple[str, Any], ...]
    repeat: int | None = None

    def as_dict(self) -> dict[str, Any]:
        return dict(self.values) | ({} if self.repeat is None else {"repeat": self.repeat})


@section
class RangeSpec(Spec):
    """Evenly spaced values from ``from`` to ``to``: ``num`` of them, or ``step`` apart (``to``
    included when a step lands on it)."""

    start: Real = key("the first value", alias="from")
    stop: Real = key("the last value", alias="to")
    num: Integer(ge=1, le=MAX_CASES, why=WHY_MAX) = key("how many values", None)
    step: Real = key("the step between values", None)

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        start, stop, span = fmt(self.start), fmt(self.stop), f"the range from {fmt(self.start)} to {fmt(self.stop)}"
        if (self.num is None) == (self.step is None):
            yield (), "a range needs exactly one of 'num' (how many values) and 'step'"
        elif self.num == 1 and self.start != self.stop:
            yield ("num",), f"one value cannot span from {start} to {stop}: use num >= 2"
        elif self.step is not None and (self.step == 0 or (self.stop - self.start) * self.step < 0):
            yield ("step",), f"{span} is empty with step {fmt(self.step)}"
        elif self.step is not None and not (self.stop - self.start) / self.step < MAX_CASES:
            yield ("step",), f"{span} has over {MAX_CASES} values"

    @property
    def values(self) -> tuple[float, ...]:
        if self.num is not None:
            return tuple(float(round(v, 12)) for v in np.linspace(self.start, self.stop, self.num))
        count = math.floor((self.stop - self.start) / self.step + 1e-9) + 1
        return tuple(float(round(self.start + i * self.step, 12)) for i in range(count))


def _values(value: object) -> tuple[Any, ...]:
    """An axis: a list of values or a range."""
    if isinstance(value, list):
        return tuple(value) if value else fail("an axis needs at least one value, got an empty list")
    if isinstance(value, dict):
        found, problems = validate(RangeSpec, value)
        return reject(problems) if problems else found.values
    return fail(f"expected a list of values or {{from, to, num}} / {{from, to, step}}, got {show(value)}")


def _distribution(value: object) -> Any:
    """``{uniform: [low, high]}``, ``{log_uniform: [low, high]}`` or ``{choice: [...]}``: a draw(rng, n)."""
    if not isinstance(value, dict) or len(value) != 1:
        fail(
            "expected one of {uniform: [low, high]}, {log_uniform: [low, high]}, {choice: [...]}, "
            f"got {show(value)}"
        )
    ((kind, args),) = value.items()
    if kind not in DISTRIBUTIONS:
        problem = f"unknown distribution {excerpt(kind)}{suggest(str(kind), DISTRIBUTIONS)}"
    elif kind == "choice":
        if isinstance(args, list) and args:
            return lambda rng, n: [args[int(i)] for i in rng.integers(len(args), size=n)]
        problem = f"expected a non-empty list of values, got {show(args)}"
    elif not isinstance(args, list) or len(args) != 2:
        problem = f"expected [low, high], got {show(args)}"
    else:
        bounds, problems = validate(tuple[Real, Real], args)
        low, high = reject([((kind, *p), m, r) for p, m, r in problems]) if problems else bounds
        if not low < high:
            problem = f"low must be below high, got [{fmt(low)}, {fmt(high)}]"
        elif kind == "log_uniform" and low <= 0:
            problem = f"a log-uniform range must be above 0, got [{fmt(low)}, {fmt(high)}]"
        elif kind == "log_uniform":
            return lambda rng, n: [float(v) for v in np.exp(rng.uniform(math.log(low), math.log(high), size=n))]
        else:
            return lambda rng, n: [float(v) for v in rng.uniform(low, high, size=n)]
    return reject([((kind,), problem, 2)])


Values = Annotated[tuple[Any, ...], PlainValidator(_values)]
Distribution = Annotated[Any, PlainValidator(_distribution)]
ZipGroup = Annotated[dict[str, Values], AfterValidator(lambda g: g or fail("a zip group needs at least one axis"))]


@section
class RandomSpec(Spec):
    """Seeded draws: ``samples`` cases, each key drawn from its distribution."""

    seed: Integer(ge=0) = key("the draws' seed (the same cases every time)", None)
    samples: Integer(ge=1, le=MAX_CASES, why=WHY_MAX) = key("how many cases to draw", None)
    keys: Annotated[dict[str, Distribution], AfterValidator(lambda k: k or fail(_NO_KEYS))] = key(
        "key path: {uniform: [low, high]}, {log_uniform: [low, high]} or {choice: [...]}"
    )

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        if self.seed is None:
            yield (), "random needs a seed (an integer), so that the sweep draws the same cases every time"
        if self.samples is None:
            yield (), "random needs samples (how many cases to draw)"


_NO_KEYS = "expected a mapping of key paths to distributions, got an empty mapping"


@section
class RepeatSpec(Spec):
    """Each case ``count`` times, the scenario's seed ``seed + i`` in the i-th."""

    count: Integer(ge=1, le=MAX_CASES, why=WHY_MAX) = key("runs of each case", hint=" (runs of each case)")
    seed: Integer(ge=0) = key("the first run's seed", 0)


@section
class SweepFile(Spec):
    """The keys of a sweep file."""

    name: Text() = key("names the output folder (default: the file's stem)", None)
    description: Text() = key("free text", "")
    base: Text() = key(
        "the scenario file the cases start from, relative to this file", hint=": the scenario file the cases start from"
    )
    set: dict[str, Any] = key("key path: value, set in every case", {})
    grid: dict[str, Values] = key("key path: values (a list, or {from, to, num} / {from, to, step}), crossed", {})
    zip: Items(ZipGroup) = key("groups of axes that vary together", ())
    random: RandomSpec = key("seeded draws", None)
    repeat: RepeatSpec = key("each case several times", None)
    metrics: Names(0, "metric paths (as in expect:)") = key("the columns of the printed table", ())
    logs: Text(choices=("none", "failed", "all")) = key("which cases keep their MCAP log", "failed")
    timeout: Positive = key("s of wall time per case (past it: timed_out)", None)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file. ``fixed``: the ``set`` keys; ``groups``: (label, axes that vary
    together) in case order: each grid axis alone (label ""), each zip group, the random axes
    (their values drawn, one per sample); ``repeat``: (count, first seed, location) or None."""

    name: str
    description: str
    source: Path
    base: Path
    fixed: tuple[Axis, ...]
    groups: tuple[tuple[str, tuple[Axis, ...]], ...]
    repeat: tuple[int, int, Location] | None
    metrics: tuple[str, ...]
    metric_locations: tuple[Location, ...]
    logs: str
    timeout_s: float | None

    @property
    def size(self) -> int:
        """The number of cases."""
        return math.prod(len(axes[0].values) for _, axes in self.groups) * (self.repeat[0] if self.repeat else 1)

    def describe_size(self) -> str:
        """``"30 cases: 15 x 2 (grid) x 1 repeat"``."""
        parts = [f"{len(axes[0].values)}{f' ({label})' if label else ''}" for label, axes in self.groups]
        parts += [f"{self.repeat[0]} (repeats)"] if self.repeat else []
        return f"{plural(self.size, 'case')}: {' x '.join(parts) or '1'}"

    def parameters(self) -> Iterator[Parameters]:
        """Every case's parameters, in case order (earlier groups vary slowest, repeats fastest)."""
        factors = [
            [tuple((axis.key, axis.values[i]) for axis in axes) for i in range(len(axes[0].values))]
            for _, axes in self.groups
        ]
        repeats = range(self.repeat[0]) if self.repeat else [None]
        for *chunks, repeat in itertools.product(*factors, repeats):
            yield Parameters(tuple(pair for chunk in chunks for pair in chunk), repeat)

    def assignments(self, parameters: Parameters) -> list[tuple[KeyPath, Any, Location]]:
        """The (key path, value, location) a case sets: ``set`` first, then its axes, then the repeat's seed."""
        axes = {axis.key: axis for _, group in self.groups for axis in group}
        out = [(axis.path, axis.values[0], axis.location) for axis in self.fixed]
        out += [(axes[key].path, value, axes[key].location) for key, value in parameters.values]
        if parameters.repeat is not None and self.repeat is not None:
            out.append((("seed",), self.repeat[1] + parameters.repeat, self.repeat[2]))
        return out


def read_sweep(path: str | Path) -> SweepSpec:
    """Read and validate the sweep file at ``path`` (its own keys; the cases are validated by
    :func:`ergsim.sweep.cases.file_cases`). Raises ScenarioError with every problem found."""

    source = Path(path)
    data, locations = read_yaml(source)
    report = Report(locations)
    if not isinstance(data, dict):
        report.error((), f"a sweep file must be a mapping of keys to values, got {show(data)}")
        report.raise_if_errors()
    if not any(name in data for name in ("grid", "zip", "random")):
        report.error((), "the sweep has no axes (grid, zip or random): for one run use `ergsim run`")
    sweep, problems = validate(SweepFile, {k: v for k, v in data.items() if v is not None})
    for where, message, _ in problems:
        report.error(where, message)
    if sweep is None:
        report.raise_if_errors()
    name = source.stem if sweep.name is None else sweep.name
    reason = folder_name_error(name)
    if reason is not None and sweep.name is not None:
        report.error(("name",), reason)
    elif reason is not None:
        report.error((), f"the sweep's name, the file's stem {excerpt(name)}, {reason}: give a name")
    base = _base(report, source, sweep.base)
    fixed = _axes(report, ("set",), {k: (v,) for k, v in sweep.set.items()})
    grid = _axes(report, ("grid",), sweep.grid)
    zipped = tuple(_axes(report, ("zip", i), group) for i, group in enumerate(sweep.zip))
    for i, group in enumerate(zipped):
        if len({len(axis.values) for axis in group}) > 1:
            listed = ", ".join(f"{axis.key}: {len(axis.values)}" for axis in group)
            message = "the axes of a zip group vary together and need the same length"
            report.error(("zip", i), f"{message}, got {listed}")
    random = ()
    if sweep.random is not None:
        rng = np.random.default_rng(sweep.random.seed)
        draws = {key: tuple(draw(rng, sweep.random.samples)) for key, draw in sweep.random.keys.items()}
        random = _axes(report, ("random", "keys"), draws)
    repeat = None if sweep.repeat is None else (sweep.repeat.count, sweep.repeat.seed, report.where(("repeat",)))
    seen: dict[str, str] = {}
    for where, axes in (("set", fixed), ("grid", grid), ("random", random), *(("zip", g) for g in zipped)):
        for axis in axes:
            if axis.key in seen:
                message = f"set twice in the sweep (also in {seen[axis.key]})"
                report.problems.append(Problem(*axis.location, axis.key, message))
            seen[axis.key] = where
            if repeat is not None and axis.path == ("seed",):
                report.error(("repeat",), f"repeat sets the scenario's seed, which {where} also sets")
    report.raise_if_errors()
    assert base is not None  # else an error was reported
    spec = SweepSpec(
        name=name,
        description=sweep.description,
        source=source,
        base=base,
        fixed=fixed,
        groups=(
            *(("", (axis,)) for axis in grid),
            *(("zip", g) for g in zipped),
            *((("random", random),) if random else ()),
        ),
        repeat=repeat,
        metrics=sweep.metrics,
        metric_locations=tuple(report.where(("metrics", i)) for i in range(len(sweep.metrics))),
        logs=sweep.logs,
        timeout_s=sweep.timeout,
    )
    if spec.size == 0:
        report.error((), "the sweep has 0 cases")
    elif spec.size > MAX_CASES:
        message = f"the sweep has {excerpt(spec.size)} cases, more than {MAX_CASES}: split it into smaller sweeps"
        report.error((), message)
    report.raise_if_errors()
    return spec


def _base(report: Report, source: Path, value: str) -> Path | None:
    """The base scenario file (relative to the sweep file), or None (and its problem reported)."""
    path = Path(value)
    path = path if path.is_absolute() else source.parent / path
    try:
        files.check_file(path, "scenario")
    except files.FileRefused as error:
        missing = not os.path.lexists(path) if "\0" not in value else False
        reason = f"no such scenario file: {shorten(str(path), 200)}" if missing else f"cannot read {error}"
        report.error(("base",), reason)
        return None
    return path


def _axes(report: Report, where: KeyPath, values: dict[str, tuple[Any, ...]]) -> tuple[Axis, ...]:
    """The axes of a mapping of key paths to values, each key path parsed (as --set parses it)."""
    axes = []
    for key_text, items in values.items():
        try:
            axes.append(Axis(key_text, parse_key_path(key_text), items, report.where((*where, key_text))))
        except ScenarioError as error:
            report.error((*where, key_text), error.problems[0].message)
    return tuple(axes)
