"""``ergsim replay``: re-run every scenario of a folder that has claims, and check them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ergsim.cli.common import DEFAULT_OUTPUT, check_outputs, fail, interrupted, leave, load
from ergsim.cli.exit_codes import FAILED, OK, ExitCode
from ergsim.expectations import shown_bound, shown_value
from ergsim.jobs import Interrupted, run_jobs
from ergsim.logged_run import run_scenario
from ergsim.scenario import load_scenario


def _replay_one(job: tuple[str, str]) -> dict[str, Any]:
    """Worker: load and run one scenario (path, output root), return what the table needs."""
    path, output = job
    result = run_scenario(load_scenario(path), Path(output))
    return {"scenario": result.scenario, "summary": result.summary, "directory": str(result.directory)}


@click.command("replay")
@click.argument("directory", required=False, default="scenarios", type=click.Path(path_type=Path, file_okay=False))
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True, help="Scenarios run at once.")
@click.option(
    "-o", "--output", type=click.Path(path_type=Path, file_okay=False), default=DEFAULT_OUTPUT, show_default=True
)
def command(directory: Path, jobs: int, output: Path) -> None:
    """Re-run every scenario of DIRECTORY that has an expect: block and check its claims.

    Prints one row per check (measured value and bound); exits 1 if any check fails.

    \b
    Example:
      ergsim replay scenarios -j 2
    """
    if not directory.is_dir():
        fail(f"{directory}: no such folder")
    files = sorted(directory.glob("*.yaml"))
    scenarios = [s for s in load(files) if s.expect]
    if not scenarios:
        fail(f"{directory}: no scenario with an expect: block")
    check_outputs(scenarios, output)

    click.echo(f"replaying {len(scenarios)} scenario(s) from {directory} with {jobs} job(s)", err=True)
    names = {(str(s.source), str(output)): s.name for s in scenarios}

    def failed(job: tuple[str, str], error: str) -> dict[str, Any]:
        return {"scenario": names[job], "error": error}

    def shown(job: tuple[str, str], done: dict[str, Any]) -> None:
        status = done["summary"]["status"] if "summary" in done else "failed"
        click.echo(f"  {names[job]}: {status}", err=True)

    try:
        results = run_jobs(
            _replay_one,
            list(names),
            jobs,
            on_error=failed,
            on_result=shown,
            interrupted=lambda done: done.get("summary", {}).get("status") == "interrupted",
        )
    except Interrupted:
        interrupted("interrupted")
    leave(_print_table([results[job] for job in names]))


def _print_table(results: list[dict[str, Any]]) -> ExitCode:
    rows = []
    failed = False
    for done in results:
        name = done["scenario"]
        if "summary" not in done:
            rows.append((name, "run", done["error"], "", "FAILED"))
            failed = True
            continue
        summary = done["summary"]
        rtf = summary.get("realtime_factor") or 0.0
        rows.append((name, "(run)", summary["status"], f"{rtf:.2f}x real time", ""))
        if summary["status"] == "failed":
            failed = True
        for row in summary["expectations"]:
            rows.append((name, row["check"], shown_value(row), shown_bound(row), "ok" if row["passed"] else "FAILED"))
            failed |= not row["passed"]
    headers = ("scenario", "check", "value", "bound", "result")
    widths = [max(len(str(r[i])) for r in [headers, *rows]) for i in range(5)]
    line = "  ".join(f"{{:<{w}}}" for w in widths)
    click.echo(line.format(*headers))
    click.echo("  ".join("-" * w for w in widths))
    for row in rows:
        click.echo(line.format(*row))
    click.echo("all checks passed" if not failed else "some checks FAILED")
    return FAILED if failed else OK
