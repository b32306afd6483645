"""Running a sweep from the command line (``ergsim sweep``, the campaigns, compare): its folder
prepared, its cases run with progress on stderr, Ctrl-C ending with exit 130 and the finished
rows kept."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import click

from ergsim.cli.common import fail, interrupted
from ergsim.jobs import Interrupted
from ergsim.outputs import OutputError
from ergsim.sweep.cases import Case
from ergsim.sweep.command import announcement, execute, prepare_folder
from ergsim.sweep.engine import Derive, SweepRun
from ergsim.sweep.results import ROWS
from ergsim.sweep.runner import RunOptions


def prepare(directory: Path, name: str, resume: bool, force: bool) -> None:
    """:func:`ergsim.sweep.command.prepare_folder`, exit 2 if it may not be used."""
    try:
        prepare_folder(directory, name, resume, force)
    except OutputError as error:
        fail(str(error))


def run(
    cases: Sequence[Case],
    options: RunOptions,
    directory: Path,
    sweep_run: SweepRun,
    *,
    title: str,
    manifest: dict[str, Any],
    quiet: bool,
    derive: Derive | None = None,
) -> list[dict[str, Any]]:
    """Run the cases with a progress line per case (unless ``quiet``); on Ctrl-C exit 130
    with every finished row kept."""
    click.echo(announcement(cases, directory, sweep_run, title), err=True)
    try:
        return execute(
            cases, options, directory, sweep_run, manifest=manifest, derive=derive,
            progress=None if quiet else sys.stderr,
        )  # fmt: skip
    except Interrupted as stopped:
        interrupted(
            f"\ninterrupted: {len(stopped.results)} finished row(s) kept in {directory / ROWS} (--resume continues)"
        )
