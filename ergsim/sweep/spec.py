"""Sweep files: a base scenario and the axes over its keys, expanded into cases.

A sweep file (YAML)::

    name: wall_zeta                  # names the output folder (default: the file's stem)
    description: Exp. 3's wall margin
    base: ../scenarios/exp3_wall_with_dsm.yaml   # the scenario every case starts from (relative to this file)
    set:                             # keys set in every case, as --set sets them
      duration: 6.5                  # s
    grid:                            # every combination; the first axis varies slowest
      obstacles.walls[0].zeta: {from: 0.02, to: 0.3, num: 15}   # m; or {from, to, step}, or a list
      erg.terminal: [[energy], [energy, clearance]]
    zip:                             # groups of axes that vary together (same length), crossed with the grid
      - {rates.erg: [100, 1000], erg.safeguard_dt: [null, 0.001]}
    random:                          # seeded draws, crossed with the grid and zip
      seed: 7
      samples: 50
      keys:
        erg.eta: {log_uniform: [0.001, 0.1]}     # rad
        erg.kappa: {uniform: [1.0, 10.0]}
        rates.erg: {choice: [100, 1000]}         # Hz
    repeat: {count: 3, seed: 0}      # each case 3 times, with the scenario's seed = seed + i
    metrics: [min_clearance.wall, time_to_reach_s]   # the columns of the printed table
    logs: failed                     # none | failed | all: which cases keep their MCAP log
    timeout: 300                     # s of wall time per case; a case past it ends as timed_out

An axis key is any key path ``--set`` accepts. The values themselves are checked by the
scenario's own validation, case by case, before the first case runs: a problem cites the line
of the axis (or ``set`` key) that gave the value. The file's own keys are read here by hand, not
by the scenario's pydantic models: its keys are key paths, and an axis's values are whatever the
scenario key takes.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ergsim import files
from ergsim.errors import excerpt, shorten
from ergsim.keys import fmt, plural, show, suggest
from ergsim.scenario.errors import KeyPath, Location, Problem, Report, ScenarioError

LOG_POLICIES = ("none", "failed", "all")
DISTRIBUTIONS = ("uniform", "log_uniform", "choice")
#: The most cases a sweep may have (each is validated before the first runs): split a larger one.
MAX_CASES = 10_000
TOP_KEYS = ("name", "description", "base", "set", "grid", "zip", "random", "repeat", "metrics", "logs", "timeout")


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


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file. ``fixed``: the ``set`` keys; ``grid``: axes crossed with each
    other; ``zipped``: groups of axes that vary together; ``random``: the drawn axes (their
    values already drawn, one per sample); ``repeat``: (count, first seed) or None."""

    name: str
    description: str
    source: Path
    base: Path
    fixed: tuple[Axis, ...]
    grid: tuple[Axis, ...]
    zipped: tuple[tuple[Axis, ...], ...]
    random: tuple[Axis, ...]
    repeat: tuple[int, int, Location] | None
    metrics: tuple[str, ...]
    metric_locations: tuple[Location, ...]
    logs: str
    timeout_s: float | None
    axis_keys: tuple[str, ...] = field(default=())

    @property
    def size(self) -> int:
        """The number of cases."""
        count = math.prod(len(axis.values) for axis in self.grid)
        count *= math.prod(len(group[0].values) for group in self.zipped)
        if self.random:
            count *= len(self.random[0].values)
        return count * (self.repeat[0] if self.repeat else 1)

    def describe_size(self) -> str:
        """``"30 cases: 15 x 2 (grid) x 1 repeat"``."""
        parts = [str(len(axis.values)) for axis in self.grid]
        parts += [f"{len(group[0].values)} (zip)" for group in self.zipped]
        if self.random:
            parts.append(f"{len(self.random[0].values)} (random)")
        if self.repeat:
            parts.append(f"{self.repeat[0]} (repeats)")
        return f"{plural(self.size, 'case')}: {' x '.join(parts) or '1'}"

    def parameters(self) -> Iterator[Parameters]:
        """Every case's parameters, in case order (grid, then zip groups, then random samples,
        then repeats; earlier ones vary slowest)."""
        factors = [[((axis.key, value),) for value in axis.values] for axis in self.grid]
        factors += [
            [tuple((axis.key, axis.values[i]) for axis in group) for i in range(len(group[0].values))]
            for group in self.zipped
        ]
        if self.random:
            factors.append(
                [tuple((axis.key, axis.values[i]) for axis in self.random) for i in range(len(self.random[0].values))]
            )
        repeats = range(self.repeat[0]) if self.repeat else [None]
        for *chunks, repeat in itertools.product(*factors, repeats):
            yield Parameters(tuple(pair for chunk in chunks for pair in chunk), repeat)

    def assignments(self, parameters: Parameters) -> list[tuple[KeyPath, Any, Location]]:
        """The (key path, value, location) a case sets on the base scenario: ``set`` first, then
        its axes, then the repeat's seed."""
        axes = {axis.key: axis for axis in (*self.grid, *(a for g in self.zipped for a in g), *self.random)}
        out = [(axis.path, axis.values[0], axis.location) for axis in self.fixed]
        out += [(axes[key].path, value, axes[key].location) for key, value in parameters.values]
        if parameters.repeat is not None and self.repeat is not None:
            out.append((("seed",), self.repeat[1] + parameters.repeat, self.repeat[2]))
        return out


def read_sweep(path: str | Path) -> SweepSpec:
    """Read and validate the sweep file at ``path`` (its own keys; the cases are validated
    against the scenario by :func:`ergsim.sweep.cases.file_cases`).

    Raises:
        ScenarioError: every problem found, with file, line and key path.
    """
    from ergsim.scenario.loader import read_yaml

    source = Path(path)
    data, locations = read_yaml(source)
    report = Report(locations)
    reader = _Reader(report, source)
    spec = reader.read(data)
    report.raise_if_errors()
    assert spec is not None
    return spec


class _Reader:
    def __init__(self, report: Report, source: Path) -> None:
        self.report = report
        self.source = source

    def error(self, path: KeyPath, message: str) -> None:
        self.report.error(path, message)

    def read(self, data: Any) -> SweepSpec | None:
        if not isinstance(data, dict):
            self.error((), f"a sweep file must be a mapping of keys to values, got {show(data)}")
            return None
        for name in data:
            if name not in TOP_KEYS:
                self.error((name,), f"unknown key {excerpt(name)}{suggest(str(name), TOP_KEYS)}")
        name = self._text(data, "name", self.source.stem)
        self._folder_name(name, given="name" in data and data["name"] is not None)
        description = self._text(data, "description", "")
        base = self._base(data.get("base"))
        fixed = self._axes(data.get("set"), ("set",), fixed=True)
        grid = self._axes(data.get("grid"), ("grid",))
        zipped = self._zip(data.get("zip"))
        random = self._random(data.get("random"))
        repeat = self._repeat(data.get("repeat"))
        seen: dict[str, str] = {}
        for where, axes in (("set", fixed), ("grid", grid), ("random", random), *(("zip", g) for g in zipped)):
            for axis in axes:
                if axis.key in seen:
                    message = f"set twice in the sweep (also in {seen[axis.key]})"
                    self.report.add(Problem(axis.location[0], axis.location[1], axis.key, message))
                seen[axis.key] = where
                if repeat is not None and axis.path == ("seed",):
                    self.error(("repeat",), f"repeat sets the scenario's seed, which {where} also sets")
        if not any(name in data for name in ("grid", "zip", "random")):
            self.error((), "the sweep has no axes (grid, zip or random): for one run use `ergsim run`")
        metrics, metric_locations = self._metrics(data.get("metrics"))
        logs = self._text(data, "logs", "failed", LOG_POLICIES)
        timeout = data.get("timeout")
        timeout_s = None
        if timeout is not None:
            timeout_s = self._number(("timeout",), timeout)
            if timeout_s is not None and timeout_s <= 0:
                self.error(("timeout",), f"must be > 0 (s), got {fmt(timeout_s)}")
        if self.report.errors or base is None:
            return None
        spec = SweepSpec(
            name=name,
            description=description,
            source=self.source,
            base=base,
            fixed=fixed,
            grid=grid,
            zipped=zipped,
            random=random,
            repeat=repeat,
            metrics=metrics,
            metric_locations=metric_locations,
            logs=logs,
            timeout_s=timeout_s,
            axis_keys=tuple(a.key for a in (*grid, *(a for g in zipped for a in g), *random)),
        )
        if spec.size == 0:
            self.error((), "the sweep has 0 cases")
        elif spec.size > MAX_CASES:
            self.error(
                (), f"the sweep has {excerpt(spec.size)} cases, more than {MAX_CASES}: split it into smaller sweeps"
            )
        return spec

    def _folder_name(self, name: str, given: bool) -> None:
        """The sweep's name names its output folder and its cases' scenarios (``<name>_<i>``)."""
        from ergsim.scenario.schema import folder_name_error

        reason = folder_name_error(name)
        if reason is not None and given:
            self.error(("name",), reason)
        elif reason is not None:
            self.error((), f"the sweep's name, the file's stem {excerpt(name)}, {reason}: give a name")

    def _where(self, path: KeyPath) -> Location:
        return self.report.where(path)

    def _text(self, data: dict, name: str, default: str, choices: Sequence[str] = ()) -> str:
        value = data.get(name, default)
        if value is None:
            value = default
        if not isinstance(value, str):
            self.error((name,), f"expected a string, got {show(value)}")
            return default
        if choices and value not in choices:
            self.error((name,), f"must be {' or '.join(repr(c) for c in choices)}, got {excerpt(value)}")
            return default
        return value

    def _number(self, path: KeyPath, value: Any) -> float | None:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self.error(path, f"expected a finite number, got {show(value)}")
            return None
        return float(value)

    def _integer(self, path: KeyPath, value: Any, least: int, most: int | None = None) -> int | None:
        if isinstance(value, bool) or not isinstance(value, int):
            self.error(path, f"expected an integer, got {show(value)}")
            return None
        if value < least:
            self.error(path, f"must be >= {least}, got {excerpt(value)}")
            return None
        if most is not None and value > most:
            self.error(path, f"must be <= {most} (a sweep has at most {MAX_CASES} cases), got {excerpt(value)}")
            return None
        return value

    def _base(self, value: Any) -> Path | None:
        if value is None:
            self.error(("base",), "required key is missing: the scenario file the cases start from")
            return None
        if not isinstance(value, str):
            self.error(("base",), f"expected a path, got {show(value)}")
            return None
        path = Path(value)
        path = path if path.is_absolute() else self.source.parent / path
        try:
            files.check_file(path, "scenario")
        except files.FileRefused as error:
            missing = not os.path.lexists(path) if "\0" not in value else False
            reason = f"no such scenario file: {shorten(str(path), 200)}" if missing else f"cannot read {error}"
            self.error(("base",), reason)
            return None
        return path

    def _key(self, path: KeyPath, key: Any) -> KeyPath | None:
        from ergsim.scenario.loader import parse_key_path

        if not isinstance(key, str):
            self.error(path, f"an axis is a key path such as erg.eta, got {show(key)}")
            return None
        try:
            return parse_key_path(key)
        except ScenarioError as error:
            self.error(path, error.problems[0].message)
            return None

    def _axes(self, value: Any, where: KeyPath, fixed: bool = False) -> tuple[Axis, ...]:
        if value is None:
            return ()
        if not isinstance(value, dict):
            self.error(where, f"expected a mapping of key paths to {'values' if fixed else 'axes'}, got {show(value)}")
            return ()
        axes = []
        for key, item in value.items():
            here = (*where, key)
            path = self._key(here, key)
            values = (item,) if fixed else self._values(here, item)
            if path is not None and values is not None:
                axes.append(Axis(key, path, values, self._where(here)))
        return tuple(axes)

    def _values(self, here: KeyPath, item: Any) -> tuple[Any, ...] | None:
        if isinstance(item, list):
            if not item:
                self.error(here, "an axis needs at least one value, got an empty list")
                return None
            return tuple(item)
        if isinstance(item, dict):
            return self._range(here, item)
        self.error(here, f"expected a list of values or {{from, to, num}} / {{from, to, step}}, got {show(item)}")
        return None

    def _range(self, here: KeyPath, item: dict) -> tuple[float, ...] | None:
        for name in item:
            if name not in ("from", "to", "num", "step"):
                self.error(
                    (*here, name), f"unknown key {excerpt(name)}{suggest(str(name), ['from', 'to', 'num', 'step'])}"
                )
        start = self._number((*here, "from"), item.get("from")) if "from" in item else None
        stop = self._number((*here, "to"), item.get("to")) if "to" in item else None
        for name in ("from", "to"):
            if name not in item:
                self.error(here, f"a range needs {excerpt(name)}")
        if ("num" in item) == ("step" in item):
            self.error(here, "a range needs exactly one of 'num' (how many values) and 'step'")
            return None
        if start is None or stop is None:
            return None
        if "num" in item:
            num = self._integer((*here, "num"), item["num"], 1, MAX_CASES)
            if num is None:
                return None
            if num == 1 and start != stop:
                self.error((*here, "num"), f"one value cannot span from {fmt(start)} to {fmt(stop)}: use num >= 2")
                return None
            return tuple(float(round(v, 12)) for v in np.linspace(start, stop, num))
        step = self._number((*here, "step"), item["step"])
        if step is None:
            return None
        if step == 0 or (stop - start) * step < 0:
            self.error((*here, "step"), f"the range from {fmt(start)} to {fmt(stop)} is empty with step {fmt(step)}")
            return None
        span = (stop - start) / step
        if not span < MAX_CASES:
            self.error((*here, "step"), f"the range from {fmt(start)} to {fmt(stop)} has over {MAX_CASES} values")
            return None
        count = math.floor(span + 1e-9) + 1
        return tuple(float(round(start + i * step, 12)) for i in range(count))

    def _zip(self, value: Any) -> tuple[tuple[Axis, ...], ...]:
        if value is None:
            return ()
        if not isinstance(value, list):
            self.error(("zip",), f"expected a list of groups of axes, got {show(value)}")
            return ()
        groups = []
        for i, group in enumerate(value):
            axes = self._axes(group, ("zip", i))
            if not axes:
                if isinstance(group, dict) and not group:
                    self.error(("zip", i), "a zip group needs at least one axis")
                continue
            lengths = {axis.key: len(axis.values) for axis in axes}
            if len(set(lengths.values())) > 1:
                listed = ", ".join(f"{key}: {n}" for key, n in lengths.items())
                self.error(("zip", i), f"the axes of a zip group vary together and need the same length, got {listed}")
                continue
            groups.append(axes)
        return tuple(groups)

    def _random(self, value: Any) -> tuple[Axis, ...]:
        if value is None:
            return ()
        here = ("random",)
        if not isinstance(value, dict):
            self.error(here, f"expected a mapping with seed, samples and keys, got {show(value)}")
            return ()
        for name in value:
            if name not in ("seed", "samples", "keys"):
                self.error(
                    (*here, name), f"unknown key {excerpt(name)}{suggest(str(name), ['seed', 'samples', 'keys'])}"
                )
        if "seed" not in value:
            self.error(here, "random needs a seed (an integer), so that the sweep draws the same cases every time")
        seed = self._integer((*here, "seed"), value["seed"], 0) if "seed" in value else None
        if "samples" not in value:
            self.error(here, "random needs samples (how many cases to draw)")
        samples = self._integer((*here, "samples"), value["samples"], 1, MAX_CASES) if "samples" in value else None
        keys = value.get("keys")
        if not isinstance(keys, dict) or not keys:
            self.error((*here, "keys"), f"expected a mapping of key paths to distributions, got {show(keys)}")
            return ()
        if seed is None or samples is None:
            return ()
        rng = np.random.default_rng(seed)
        axes = []
        for key, distribution in keys.items():
            where = (*here, "keys", key)
            path = self._key(where, key)
            draw = self._distribution(where, distribution)
            if draw is None or path is None:
                continue
            axes.append(Axis(key, path, tuple(draw(rng, samples)), self._where(where)))
        return tuple(axes)

    def _distribution(self, where: KeyPath, item: Any):
        if not isinstance(item, dict) or len(item) != 1:
            self.error(
                where,
                "expected one of {uniform: [low, high]}, {log_uniform: [low, high]}, {choice: [...]}, "
                f"got {show(item)}",
            )
            return None
        ((kind, args),) = item.items()
        here = (*where, kind)
        if kind not in DISTRIBUTIONS:
            self.error(here, f"unknown distribution {excerpt(kind)}{suggest(str(kind), DISTRIBUTIONS)}")
            return None
        if kind == "choice":
            if not isinstance(args, list) or not args:
                self.error(here, f"expected a non-empty list of values, got {show(args)}")
                return None
            return lambda rng, n: [args[int(i)] for i in rng.integers(len(args), size=n)]
        if not isinstance(args, list) or len(args) != 2:
            self.error(here, f"expected [low, high], got {show(args)}")
            return None
        low, high = (self._number((*here, i), v) for i, v in enumerate(args))
        if low is None or high is None:
            return None
        if not low < high:
            self.error(here, f"low must be below high, got [{fmt(low)}, {fmt(high)}]")
            return None
        if kind == "log_uniform":
            if low <= 0:
                self.error(here, f"a log-uniform range must be above 0, got [{fmt(low)}, {fmt(high)}]")
                return None
            return lambda rng, n: [float(v) for v in np.exp(rng.uniform(math.log(low), math.log(high), size=n))]
        return lambda rng, n: [float(v) for v in rng.uniform(low, high, size=n)]

    def _repeat(self, value: Any) -> tuple[int, int, Location] | None:
        if value is None:
            return None
        here = ("repeat",)
        if not isinstance(value, dict):
            self.error(here, f"expected {{count, seed}}, got {show(value)}")
            return None
        for name in value:
            if name not in ("count", "seed"):
                self.error((*here, name), f"unknown key {excerpt(name)}{suggest(str(name), ['count', 'seed'])}")
        if "count" not in value:
            self.error(here, "repeat needs count (runs of each case)")
            return None
        count = self._integer((*here, "count"), value["count"], 1, MAX_CASES)
        seed = self._integer((*here, "seed"), value.get("seed", 0), 0)
        if count is None or seed is None:
            return None
        return count, seed, self._where(here)

    def _metrics(self, value: Any) -> tuple[tuple[str, ...], tuple[Location, ...]]:
        if value is None:
            return (), ()
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            self.error(("metrics",), f"expected a list of metric paths (as in expect:), got {show(value)}")
            return (), ()
        return tuple(value), tuple(self._where(("metrics", i)) for i in range(len(value)))
