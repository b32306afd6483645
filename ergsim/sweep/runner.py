"""One case of a sweep, run where a worker is (this machine's process, or a Ray node).

:func:`run_case` is the only function a worker runs: from a :class:`~ergsim.sweep.cases.Case`
(its resolved scenario) to a :class:`CaseResult` (the row, and the MCAP log if the sweep keeps
it). It never raises for a problem of the case: a case that cannot be built or whose run fails
is a row with status ``failed`` and its error.
"""

from __future__ import annotations

import copy
import hashlib
import os
import socket
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import ergsim
from ergsim.errors import interrupt_inside
from ergsim.log import jsonable
from ergsim.logged_run import run_scenario
from ergsim.scenario import scenario_from_document
from ergsim.simulation import simulate
from ergsim.summary import flatten
from ergsim.sweep.cases import Case

#: Row columns a re-run on another machine or executor may change: when and where it ran.
MACHINE_COLUMNS = ("host", "case_wall_time_s")


@dataclass(frozen=True)
class RunOptions:
    """How every case of a sweep runs: ``logs`` (none, failed, all: which cases keep their log),
    ``timeout_s`` (wall time per case, s; None: no limit), the driver's ergsim ``version`` (a
    worker with another one fails the case rather than give rows of other code)."""

    logs: str = "failed"
    timeout_s: float | None = None
    version: str = ""


@dataclass
class CaseResult:
    """What a case gives back: its ``row`` (parameters added by the driver), and ``log`` (the
    MCAP file's bytes) with its ``summary`` (summary.json) when the sweep keeps its log."""

    index: int
    row: dict[str, Any]
    log: bytes | None = None
    summary: dict[str, Any] | None = None


def shipped_name(file: str) -> str:
    """The name a trace file has in the bundle the Ray executor ships: unique per path."""

    digest = hashlib.sha1(file.encode("utf-8")).hexdigest()[:12]
    return f"{digest}_{Path(file).name}"


def failed_row(case: Case, error: str) -> dict[str, Any]:
    """The row of a case that gave no summary."""
    return {"status": "failed", "error": error, "host": socket.gethostname()}


def run_case(case: Case, options: RunOptions, shipped_root: str | None = None) -> CaseResult:
    """Run ``case`` and return its row: status, every summary metric flattened
    (:func:`ergsim.summary.flatten`), ``case_wall_time_s`` (building and running it, s) and
    ``host``. ``shipped_root``: the folder holding the case's trace files under
    :func:`shipped_name` (a Ray worker's working directory); None: the case's own paths."""

    start = time.perf_counter()
    if options.version and options.version != ergsim.__version__:
        message = f"this worker has ergsim {ergsim.__version__}, the sweep was started with {options.version}"
        return CaseResult(case.index, failed_row(case, message))
    try:
        result = _run(case, options, shipped_root)
    except Exception as error:  # a case that cannot be built is a failed row, never a lost sweep
        interrupt = interrupt_inside(error)
        if interrupt is not None:  # Ctrl-C while pydantic (say) ran our code: the sweep stops
            raise interrupt from None
        return CaseResult(case.index, failed_row(case, f"{type(error).__name__}: {error}"))
    result.row["case_wall_time_s"] = time.perf_counter() - start
    return result


def _run(case: Case, options: RunOptions, shipped_root: str | None) -> CaseResult:

    document = copy.deepcopy(case.document)
    for path, file in case.files:
        if shipped_root is not None:
            _set(document, path, os.path.join(shipped_root, shipped_name(file)))
    scenario = scenario_from_document(document, f"{case.source} (case {case.index})")
    log = summary = None
    if options.logs == "none":
        data = simulate(scenario, mesh=True, time_limit_s=options.timeout_s).to_json()
    else:
        with tempfile.TemporaryDirectory(prefix="ergsim-case-") as folder:
            result = run_scenario(scenario, Path(folder), time_limit_s=options.timeout_s)
            data = jsonable(result.summary)
            if options.logs == "all" or data.get("status") != "completed":
                log, summary = result.log.read_bytes(), data
    row = flatten(data)
    row["host"] = socket.gethostname()
    return CaseResult(case.index, row, log, summary)


def _set(document: Any, path: tuple, value: Any) -> None:
    for part in path[:-1]:
        document = document[part]
    document[path[-1]] = value
