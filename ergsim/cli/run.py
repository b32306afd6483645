"""``ergsim run``: simulate scenarios, each into its folder (log, summary, figures)."""

from __future__ import annotations

from pathlib import Path

import click

from ergsim.build import build_world
from ergsim.cli.common import DEFAULT_OUTPUT, Progress, check_outputs, fail, interrupted, leave, load, report
from ergsim.cli.exit_codes import FAILED, OK
from ergsim.errors import ErgsimError, ParameterError
from ergsim.log.live import DEFAULT_PORT, LiveView
from ergsim.logged_run import run_scenario
from ergsim.outputs import OutputError


@click.command("run")
@click.argument("scenarios", nargs=-1, required=True, type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "-o",
    "--output",
    type=click.Path(path_type=Path, file_okay=False),
    default=DEFAULT_OUTPUT,
    show_default=True,
    help="Output root; each run writes into OUTPUT/<scenario name>/.",
)
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a scenario key (repeatable).")
@click.option("--check", is_flag=True, help="Check the scenario's expect: block; exit 1 if any check fails.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar and no per-run report.")
@click.option("--force", is_flag=True, help="Write into an existing output folder that ergsim did not create.")
@click.option("--plot", "plot_figures", is_flag=True, help="Draw the paper's figures into OUTPUT/<name>/figures/.")
@click.option("--live", is_flag=True, help="Serve the run on Foxglove's WebSocket server (127.0.0.1) while it runs.")
@click.option(
    "--port", type=click.IntRange(0, 65535), default=None, help="--live: the server's port (default 8765; 0: any free)."
)
@click.option(
    "--pace",
    type=click.FloatRange(min=0.0),
    default=None,
    help="--live: simulated s per wall-clock s (default 1, real time; 2: twice as fast; 0: as fast as it runs).",
)
def command(
    scenarios: tuple[Path, ...],
    output: Path,
    overrides: tuple[str, ...],
    check: bool,
    quiet: bool,
    force: bool,
    plot_figures: bool,
    live: bool,
    port: int | None,
    pace: float | None,
) -> None:
    """Simulate one or more scenarios; write OUTPUT/<name>/<name>.mcap and summary.json.

    \b
    Examples:
      ergsim run scenarios/exp1_obstacle_free.yaml
      ergsim run scenarios/exp3_wall_with_dsm.yaml --set erg.update=literal -o /tmp/runs --check
      ergsim run scenarios/exp5_human_static_reference.yaml --plot
      ergsim run scenarios/exp6_human_follow_reference.yaml --live --pace 2
    """
    if not live and (port is not None or pace is not None):
        fail("--port and --pace go with --live")
    view = None
    if live:
        view = LiveView(
            port=DEFAULT_PORT if port is None else port,
            pace=1.0 if pace is None else pace,
            announce=lambda line: click.echo(line),
        )

    loaded = load(scenarios, overrides, quiet)
    check_outputs(loaded, output, force)
    worlds = []
    for scenario in loaded:  # every world before the first run: bad input stops before anything is written
        try:
            worlds.append(build_world(scenario))
            worlds[-1].start()
        except ErgsimError as error:
            fail(f"{scenario.source}: {error}")
    code = OK
    for scenario, world in zip(loaded, worlds, strict=True):
        progress = Progress(scenario, enabled=not quiet)
        try:
            result = run_scenario(  # a late Ctrl-C: read from the result below, after the run's report
                scenario, output, progress=progress, force=force, world=world, live=view, pass_on_late_stop=False
            )
        except (OutputError, ParameterError) as error:
            progress.close()
            fail(str(error))
        progress.close()
        report(result, quiet, show_checks=check)
        if plot_figures:
            from ergsim.plot import plot_logs  # deferred: matplotlib loads only to draw

            drawn = plot_logs([result.log])
            if not quiet:
                click.echo(f"  figures: {drawn.out_dir} ({len(drawn)} drawn)")
        if result.status == "interrupted" or result.stop_requested:
            interrupted()
        if result.status == "failed" or (check and not result.passed):
            code = FAILED
    leave(code)
