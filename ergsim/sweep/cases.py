"""A sweep's cases: each one complete scenario, validated before the first case runs.

A :class:`Case` carries its scenario as the resolved document (includes merged, defaults filled
in, trace paths absolute), so a worker on another machine needs nothing but that document and
the trace files it names (:attr:`Case.files`, which the Ray executor ships). Where cases come
from is a generator: a sweep file (:func:`file_cases`) or the static campaign
(:mod:`ergsim.campaign`).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from ergsim.errors import excerpt
from ergsim.keys import suggest
from ergsim.obstacles import KINDS
from ergsim.scenario.errors import KeyPath, Problem, ScenarioError, bounded, in_file_order
from ergsim.scenario.loader import ScenarioBase
from ergsim.scenario.motion import trace_files
from ergsim.summary import TIMING_COLUMNS, metric_paths, window_metric_paths
from ergsim.sweep.spec import SweepSpec


@dataclass(frozen=True)
class Case:
    """One run of a sweep.

    Attributes:
        index: its place in the sweep (rows are in this order), from 0.
        name: the scenario name it runs under (``<sweep>_<index>``), which names its log.
        params: its parameter columns (axis key: value, ``repeat``), as the row shows them.
        document: the resolved scenario (plain data; trace paths absolute on this machine).
        source: where the scenario came from, for messages and the log.
        files: (key path in ``document``, file) of each trace file it reads.
        meta: what a generator needs later to derive its own columns from the row (JSON data).
    """

    index: int
    name: str
    params: dict[str, Any]
    document: dict[str, Any]
    source: str
    files: tuple[tuple[KeyPath, str], ...] = ()
    meta: dict[str, Any] = field(default_factory=dict)

    def key(self) -> tuple[int, str]:
        """What identifies a finished row of this case in a resumed sweep: its index and its
        parameters (a changed sweep file does not resume into other cases' rows)."""

        return self.index, json.dumps(self.params, sort_keys=True, default=str)


def case_name(sweep: str, index: int, total: int) -> str:
    """``wall_zeta_007`` for case 7 of a sweep of up to 999 cases."""
    return f"{sweep}_{index:0{max(3, len(str(max(total - 1, 0))))}d}"


def file_cases(spec: SweepSpec) -> tuple[list[Case], list[Problem]]:
    """The cases of a sweep file, every one validated as a scenario; and the warnings.

    Raises:
        ScenarioError: the problems of every case (each distinct problem once, the first case
            that has it named), at the line of the axis or ``set`` key that gave the value; and
            metric names in ``metrics:`` that no row has.
    """

    base = ScenarioBase(spec.base)
    cases: list[Case] = []
    errors: dict[str, Problem] = {}
    warnings: dict[str, Problem] = {}
    total = spec.size
    first = None
    for index, parameters in enumerate(spec.parameters()):
        try:
            scenario = base.variant(spec.assignments(parameters))
        except ScenarioError as error:
            shown = ", ".join(f"{k}={v if len(str(v)) <= 60 else excerpt(v)}" for k, v in parameters.as_dict().items())
            for problem in error.problems:
                errors.setdefault(str(problem), _with_case(problem, index, shown))
            continue
        for problem in scenario.warnings:
            warnings.setdefault(str(problem), problem)
        first = first or scenario
        document = dict(scenario.resolved)
        name = case_name(spec.name, index, total)
        document["name"] = name
        files = tuple(trace_files(document))
        cases.append(Case(index, name, parameters.as_dict(), document, str(spec.source), files))
    if errors:
        raise ScenarioError(bounded(in_file_order(list(errors.values()))))
    assert first is not None
    check_metrics(spec, first)
    return cases, in_file_order(list(warnings.values()))


def _with_case(problem: Problem, index: int, shown: str) -> Problem:
    return Problem(problem.file, problem.line, problem.key, f"{problem.message} (case {index}: {shown})")


def check_metrics(spec: SweepSpec, scenario: Any) -> None:
    """The sweep's ``metrics:`` must be columns its rows have (summary metrics of the base
    scenario's obstacles, or timing columns). Raises ScenarioError naming the line."""
    known = row_columns(scenario)
    problems = []
    for name, (file, line) in zip(spec.metrics, spec.metric_locations, strict=True):
        if name not in known:
            problems.append(
                Problem(file, line, "metrics", f"no such column {excerpt(name)}{suggest(name, sorted(known))}")
            )
    if problems:
        raise ScenarioError(problems)


def row_columns(scenario: Any) -> set[str]:
    """Every column a row of ``scenario`` can have: its summary metrics, the window metrics, the
    timing and identity columns."""

    names = scenario.obstacle_names
    columns = set(metric_paths(names, scenario.perceived_names, tuple(KINDS)))
    for i in range(len(scenario.windows)):
        columns.update(f"windows.{i}.{path}" for path in window_metric_paths(names))
    columns.update(TIMING_COLUMNS)
    columns.update(("sim_time_s", "host", "case_wall_time_s", "reflexes", "expectations_failed", "kernel"))
    return columns


def params_columns(cases: Iterable[Case]) -> list[str]:
    """The parameter columns of ``cases``, in first-seen order."""
    return list(dict.fromkeys(key for case in cases for key in case.params))
