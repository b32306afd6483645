"""What the commands share: printing a file's problems, loading scenarios, checking output
folders, the progress bar, the per-run report, and leaving with an exit code
(:mod:`ergsim.cli.exit_codes`). Only :mod:`ergsim.cli` prints and exits."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import click

from ergsim.cli.exit_codes import BAD_INPUT, INTERRUPTED, ExitCode
from ergsim.expectations import describe
from ergsim.keys import suggest
from ergsim.outputs import OutputError, check_output
from ergsim.scenario import Scenario, ScenarioError, load_scenario
from ergsim.scenario.errors import Problem, report_lines


class Choice(click.Choice):
    """click's closed choice, with a did-you-mean (as the scenario keys have) when the value
    is close to one of the choices."""

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        try:
            return super().convert(value, param, ctx)
        except click.BadParameter:
            self.fail(f"{value!r}{suggest(str(value), [str(c) for c in self.choices])}", param, ctx)


#: Where runs write unless -o says otherwise.
DEFAULT_OUTPUT = Path("outputs")


def leave(code: ExitCode) -> NoReturn:
    """End the command with ``code``."""
    sys.exit(int(code))


def fail(message: str, code: ExitCode = BAD_INPUT) -> NoReturn:
    """Print ``error: message`` on stderr and end with ``code`` (bad input unless told)."""
    click.echo(f"error: {message}", err=True)
    leave(code)


def print_problems(problems: Sequence[Problem], warnings: Sequence[Problem] = ()) -> None:
    """A file's problems and warnings on stderr (a screenful, the rest counted)."""
    for line in report_lines(problems, warnings):
        click.echo(line, err=True)


def bad_input(error: ScenarioError) -> NoReturn:
    """Print a ScenarioError's problems (a screenful) and end with exit 2."""
    print_problems(error.problems, getattr(error, "warnings", ()))
    leave(BAD_INPUT)


def interrupted(message: str = "interrupted: log and summary finalised") -> NoReturn:
    click.echo(message, err=True)
    leave(INTERRUPTED)


def load(paths: Sequence[Path], overrides: Sequence[str] = (), quiet: bool = False) -> list[Scenario]:
    """Load every scenario, print its warnings; on any error print all problems and exit 2."""
    scenarios, failed = [], False
    for path in paths:
        try:
            scenario = load_scenario(path, overrides)
        except ScenarioError as error:
            print_problems(error.problems, getattr(error, "warnings", ()))  # a screenful per file
            failed = True
            continue
        if not quiet:
            print_problems((), scenario.warnings)
        scenarios.append(scenario)
    if failed:
        leave(BAD_INPUT)
    return scenarios


def check_outputs(scenarios: Sequence[Scenario], output: Path, force: bool = False) -> None:
    """Before anything runs: exit 2 (every problem printed) if two scenarios share a name, so
    one output folder, or if an output folder may not be written. Writes nothing."""
    problems: list[str] = []
    first_of: dict[str, Path] = {}
    for scenario in scenarios:
        folder = output / scenario.name
        if scenario.name in first_of:
            first = first_of[scenario.name]
            clash = "is given twice" if first == scenario.source else f"is also the name of {first}"
            problems.append(f"{scenario.source}: name: '{scenario.name}' {clash}; both runs would write {folder}")
            continue
        first_of[scenario.name] = scenario.source
        try:
            check_output(folder, force)
        except OutputError as error:
            problems.append(str(error))
    for problem in problems:
        click.echo(f"error: {problem}", err=True)
    if problems:
        leave(BAD_INPUT)


class Progress:
    """A progress bar over simulated time on an interactive stderr; nothing otherwise."""

    def __init__(self, scenario: Scenario, enabled: bool) -> None:
        self.bar: Any = None
        if enabled and sys.stderr.isatty():
            self.total_ms = round(scenario.duration * 1000)
            self.bar = click.progressbar(
                length=self.total_ms, label=scenario.name, file=sys.stderr, show_eta=True, width=30
            )
            self.bar.__enter__()
            self.done_ms = 0

    def __call__(self, t: float) -> None:
        if self.bar is not None:
            now = min(round(t * 1000), self.total_ms)
            self.bar.update(now - self.done_ms)
            self.done_ms = now

    def close(self) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)


def format_numbers(values: dict[str, Any]) -> str:
    return ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in values.items())


def report(result: Any, quiet: bool, show_checks: bool) -> None:
    """What a finished run prints: its status, violations, clearances, reflexes and where its files are."""
    summary = result.summary
    if quiet and not show_checks:
        return
    rtf = summary.get("realtime_factor")
    speed = f", {rtf:.2f}x real time" if rtf else ""
    click.echo(f"{result.scenario}: {summary['status']} ({summary['sim_time_s']:.3f} s simulated{speed})")
    if not quiet:
        if "max_violation" in summary:  # not in the bare summary of a run whose metrics failed
            violated = {k: v for k, v in summary["max_violation"].items() if v > 0}
            click.echo(f"  max violation: {format_numbers(violated) if violated else 'none'}")
            if summary["min_clearance"]:
                click.echo(f"  min clearance (m): {format_numbers(summary['min_clearance'])}")
                click.echo(f"  min mesh clearance (m): {format_numbers(summary['min_mesh_clearance'])}")
            if summary.get("min_dsm") is not None:
                click.echo(f"  min DSM: {summary['min_dsm']:.4g}, Δ = 0 for {100 * summary['dsm_zero_fraction']:.1f} %")
            final = summary["final_error"]
            click.echo(f"  final |q_r - q_v| = {final['qr_qv']:.4g} rad, |q_r - q| = {final['qr_q']:.4g} rad")
            if final.get("pose_position_m") is not None:
                click.echo(
                    f"  final pose error: {final['pose_position_m']:.4g} m, {final['pose_rotation_rad']:.4g} rad"
                )
            if summary.get("reached"):
                click.echo(f"  reached q_r after {summary['time_to_reach_s']:.3f} s")
            elif summary.get("end_short"):
                click.echo(f"  ended short of q_r: {summary['end_short']['reason']}")
        if summary["reflexes"]:
            kinds = sorted({r["kind"] for r in summary["reflexes"]})
            click.echo(f"  reflexes: {len(summary['reflexes'])} ({', '.join(kinds)})")
            causes: dict[str, list[dict[str, Any]]] = {}  # each distinct cause once, with the reflexes it explains
            for reflex in summary["reflexes"]:
                causes.setdefault(reflex.get("cause") or "unknown", []).append(reflex)
            for cause, reflexes in causes.items():
                first = reflexes[0]
                more = f" (and {len(reflexes) - 1} more)" if len(reflexes) > 1 else ""
                click.echo(f"    {first['kind']} at t={first['t']:.3f} s{more}: {cause}")
        if "error" in summary:
            click.echo(f"  error: {summary['error']}")
        click.echo(f"  log: {result.log}")
        click.echo(f"  summary: {result.summary_path}")
    if show_checks:
        for row in summary["expectations"]:
            click.echo(f"  check {describe(row)}")
