"""What ``ergsim sweep`` (and the campaigns and compare, sweeps too) do between the command line
and the engine: the sweep's folder, its cases run with progress, its table. Nothing here prints
or exits: the command line (:mod:`ergsim.cli`) does, from what these return or raise."""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import ergsim
from ergsim.outputs import OutputError, prepare_output
from ergsim.scenario.errors import Problem
from ergsim.sweep.cases import Case, params_columns
from ergsim.sweep.engine import Derive, Progress, SweepRun, run_sweep
from ergsim.sweep.results import ROWS, default_columns, markdown_table, resumable_rows
from ergsim.sweep.runner import RunOptions
from ergsim.sweep.spec import SweepSpec


def prepare_folder(directory: Path, name: str, resume: bool, force: bool) -> None:
    """Make ``directory`` the sweep's folder: an earlier sweep's rows are continued
    (``resume``), replaced (``force``) or, neither asked for, :class:`OutputError` (bad input);
    nothing a user wrote is overwritten."""
    rows = directory / ROWS
    if rows.exists() and not (resume or force):
        raise OutputError(
            f"{directory}: holds the rows of an earlier sweep; pass --resume to continue it or --force to start over"
        )
    prepare_output(directory, name, force)
    if force and not resume:
        for stale in (rows, directory / "rows.parquet", directory / "table.md"):
            stale.unlink(missing_ok=True)
        shutil.rmtree(directory / "logs", ignore_errors=True)


def announcement(cases: Sequence[Case], directory: Path, run: SweepRun, title: str) -> str:
    """The line said before a sweep runs: its cases, those kept from an earlier run, where."""
    kept = len(resumable_rows(directory, cases)) if run.resume else 0
    where = run.executor if run.address is None else f"{run.executor} at {run.address}"
    resumed = f", {kept} kept from the earlier run" if kept else ""
    return f"{title}: {len(cases)} case(s){resumed}; {run.workers} worker(s) ({where}) -> {directory}"


def execute(
    cases: Sequence[Case],
    options: RunOptions,
    directory: Path,
    run: SweepRun,
    *,
    manifest: dict[str, Any],
    progress: TextIO | None,
    derive: Derive | None = None,
) -> list[dict[str, Any]]:
    """Run the cases, a progress line per case on ``progress`` (None: none); on Ctrl-C
    :class:`ergsim.jobs.Interrupted` with every finished row kept in ``directory``."""
    kept = len(resumable_rows(directory, cases)) if run.resume else 0
    lines = Progress(len(cases), kept, progress)
    return run_sweep(cases, options, directory, run, manifest=manifest, derive=derive, progress=lines)


@dataclass(frozen=True)
class SweepFile:
    """A sweep file read and expanded: its spec, its validated cases, their warnings."""

    path: Path
    spec: SweepSpec
    cases: list[Case]
    warnings: Sequence[Problem]

    @property
    def options(self) -> RunOptions:
        return RunOptions(logs=self.spec.logs, timeout_s=self.spec.timeout_s, version=ergsim.__version__)

    @property
    def manifest(self) -> dict[str, Any]:
        return {
            "sweep": str(self.path),
            "name": self.spec.name,
            "description": self.spec.description,
            "ergsim": ergsim.__version__,
            "axes": params_columns(self.cases),
            "metrics": list(self.spec.metrics),
        }


@dataclass(frozen=True)
class SweepOutcome:
    """A finished sweep: its rows, its Markdown table (also in ``table.md``), the failed rows."""

    rows: list[dict[str, Any]]
    table: str
    failed: list[dict[str, Any]]


def finish(sweep: SweepFile, directory: Path, rows: list[dict[str, Any]]) -> SweepOutcome:
    """Write the sweep's table (``table.md``) of its metrics; the rows that failed or timed out."""
    metrics = list(sweep.spec.metrics) or default_columns(rows)
    text = markdown_table(rows, params_columns(sweep.cases), metrics)
    (directory / "table.md").write_text(text + "\n", encoding="utf-8")
    failed = [row for row in rows if row.get("status") in ("failed", "timed_out")]
    return SweepOutcome(rows, text, failed)
