"""``ergsim plot``: the paper's figures from run logs, or a sweep's metrics against its axes."""

from __future__ import annotations

from pathlib import Path

import click

from ergsim.cli.common import Choice, fail
from ergsim.errors import ErgsimError
from ergsim.keys import suggest
from ergsim.plot import FIGURES, plot_logs
from ergsim.plot.sweep import plot_sweep
from ergsim.scenario import ScenarioError, parse_override
from ergsim.sweep.results import read_manifest, read_rows


@click.command("plot")
@click.argument("logs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option(
    "-o", "--output", type=click.Path(path_type=Path, file_okay=False), help="Folder (default: figures/ by the log)."
)
@click.option("--format", "fmt", type=Choice(["png", "svg", "pdf"]), default="png", show_default=True)
@click.option("--figure", "names", multiple=True, help="Only these figures (repeatable); default all.")
@click.option("--dpi", type=click.IntRange(20, 600), help="Resolution of png files (default 120).")
@click.option("--x", "x_axis", help="Sweep: the axis on the horizontal (default: its first).")
@click.option("--y", "metrics", multiple=True, help="Sweep: a metric to draw (repeatable; default: the sweep's).")
@click.option("--by", help="Sweep: one line per value of this axis (default: its second).")
@click.option("--where", "where", multiple=True, metavar="AXIS=VALUE", help="Sweep: only these rows (repeatable).")
@click.option("--heatmap", is_flag=True, help="Sweep: a heatmap over --x and --by instead of lines.")
@click.option(
    "--events", is_flag=True, help="Mark the events the scenario's expect windows name (at, label) on the time axes."
)
def command(
    logs: tuple[Path, ...],
    output: Path | None,
    fmt: str,
    names: tuple[str, ...],
    dpi: int | None,
    x_axis: str | None,
    metrics: tuple[str, ...],
    by: str | None,
    where: tuple[str, ...],
    heatmap: bool,
    events: bool,
) -> None:
    """Draw the paper's figures from run logs (several logs are overlaid), or a sweep's rows.

    Figures: joint_references, reference_errors, dsm, end_effector, clearances, compute_time
    (cf. the paper's Figs. 4-9, 12, 14), safety_comparison (least clearance and end-effector
    speed, for ergsim compare's logs). A figure with nothing to show is skipped. Given a
    sweep's folder (or its rows.parquet / rows.jsonl): each metric against an axis, one line per
    value of a second axis (or a heatmap over both), with units.

    \b
    Examples:
      ergsim plot outputs/exp3_wall_with_dsm/exp3_wall_with_dsm.mcap
      ergsim plot outputs/exp2_wall_without_dsm/*.mcap outputs/exp3_wall_with_dsm/*.mcap -o /tmp/compare
      ergsim plot outputs/exp6_human_follow_reference/*.mcap --events --figure clearances
      ergsim plot outputs/wall_zeta --x obstacles.walls[0].zeta --y min_clearance.wall --by erg.terminal
    """
    sweep = len(logs) == 1 and (logs[0].is_dir() or logs[0].suffix in (".parquet", ".jsonl"))
    if sweep:
        if events:
            fail("--events is for run logs (.mcap), not a sweep's rows")
        _plot_sweep(logs[0], output, fmt, dpi, x_axis, list(metrics), by, where, heatmap)
        return
    if x_axis or metrics or by or where or heatmap:
        fail("--x, --y, --by, --where and --heatmap are for a sweep's rows (its folder or rows.parquet)")
    folders = [str(p) for p in logs if p.is_dir()]
    if folders:
        fail(f"{', '.join(folders)}: a folder; give run logs (.mcap) or one sweep's folder")
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        fail(f"unknown figure {unknown[0]!r}{suggest(unknown[0], list(FIGURES))}")
    try:
        drawn = plot_logs(list(logs), output, fmt, list(names) or None, dpi, events)
    except ErgsimError as error:  # an empty, corrupt or missing log
        fail(str(error))
    for path in drawn:
        click.echo(str(path))
    for name, why in drawn.skipped.items():
        click.echo(f"skipped {name}: {why}", err=True)


def _plot_sweep(
    source: Path,
    output: Path | None,
    fmt: str,
    dpi: int | None,
    x_axis: str | None,
    metrics: list[str],
    by: str | None,
    where: tuple[str, ...],
    heatmap: bool,
) -> None:
    folder = source if source.is_dir() else source.parent
    try:
        rows = read_rows(source)
    except (OSError, ValueError) as error:
        fail(f"{source}: cannot read the sweep's rows: {error}")
    manifest = read_manifest(folder) or {}
    fixed = {}
    for text in where:
        try:
            _, value = parse_override(text)
        except ScenarioError as error:
            fail(f"--where {text}: {error.problems[0].message}")
        fixed[text.partition("=")[0].strip()] = value
    axes = manifest.get("axes") or []
    try:
        drawn = plot_sweep(
            rows,
            axes,
            metrics or manifest.get("metrics") or [],
            output or folder / "figures",
            x=x_axis,
            by=by,
            where=fixed,
            heatmap=heatmap,
            title=manifest.get("name") or "",
            fmt=fmt,
            dpi=dpi,
        )
    except ErgsimError as error:
        fail(str(error))
    for path in drawn:
        click.echo(str(path))
