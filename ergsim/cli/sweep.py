"""``ergsim sweep``: a scenario over a grid, zip or random draw of its keys, one row per case."""

from __future__ import annotations

from pathlib import Path

import click

from ergsim.cli import sweep_runs
from ergsim.cli.common import DEFAULT_OUTPUT, Choice, bad_input, fail, leave, print_problems
from ergsim.cli.exit_codes import FAILED, OK
from ergsim.scenario import ScenarioError
from ergsim.sweep.cases import file_cases
from ergsim.sweep.command import SweepFile, finish
from ergsim.sweep.engine import SweepRun
from ergsim.sweep.spec import read_sweep


@click.command("sweep")
@click.argument("sweep_file", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "-o", "--output", type=click.Path(path_type=Path, file_okay=False), default=DEFAULT_OUTPUT, show_default=True,
    help="Output root; the sweep writes into OUTPUT/<sweep name>/.",
)  # fmt: skip
@click.option("--executor", type=Choice(["local", "ray"]), default="local", show_default=True)
@click.option(
    "-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True,
    help="Cases at once: processes (local), or the CPUs of the Ray instance started here.",
)  # fmt: skip
@click.option("--address", help="Ray: join this cluster (auto, ray://host:port) instead of starting one here.")
@click.option(
    "--resume", is_flag=True, help="Keep the finished rows of an interrupted sweep in the folder; run the rest."
)
@click.option("--force", is_flag=True, help="Start over in a folder that holds an earlier sweep's rows.")
@click.option("--dry-run", is_flag=True, help="Validate every case and list them; run nothing.")
@click.option("--quiet", "-q", is_flag=True, help="No progress lines.")
def command(
    sweep_file: Path,
    output: Path,
    executor: str,
    jobs: int,
    address: str | None,
    resume: bool,
    force: bool,
    dry_run: bool,
    quiet: bool,
) -> None:
    """Run a scenario over a grid, zip or random draw of its keys; one row per case.

    Every case is validated before the first runs. Rows go to OUTPUT/<name>/rows.jsonl as cases
    finish and rows.parquet at the end; the table of the sweep's metrics is printed. Exits 1
    if a case failed or timed out.

    \b
    Examples:
      ergsim sweep sweeps/wall_zeta.yaml -j 2
      ergsim sweep sweeps/wall_zeta.yaml --executor ray -j 2
      ergsim sweep sweeps/wall_zeta.yaml --resume          # continue an interrupted sweep
      ergsim plot outputs/wall_zeta --x obstacles.walls[0].zeta --y min_clearance.wall
    """
    if address is not None and executor != "ray":
        fail("--address is for --executor ray")
    run = SweepRun(executor, jobs, address, resume)
    try:
        spec = read_sweep(sweep_file)
        click.echo(f"sweep {spec.name}: {spec.describe_size()}", err=True)
        cases, warnings = file_cases(spec)
    except ScenarioError as error:
        bad_input(error)
    if not quiet:
        print_problems((), warnings)
    if dry_run:
        for case in cases:
            click.echo(f"{case.name}: " + ", ".join(f"{k}={v}" for k, v in case.params.items()))
        return
    sweep = SweepFile(sweep_file, spec, cases, warnings)
    directory = output / spec.name
    sweep_runs.prepare(directory, spec.name, run.resume, force)
    rows = sweep_runs.run(
        cases, sweep.options, directory, run, title=f"sweep {spec.name}", manifest=sweep.manifest, quiet=quiet
    )
    outcome = finish(sweep, directory, rows)
    click.echo(outcome.table)
    click.echo(
        f"{len(rows)} row(s) in {directory / 'rows.parquet'}; {len(outcome.failed)} failed or timed out", err=True
    )
    leave(FAILED if outcome.failed else OK)
