"""``ergsim metrics``: every summary metric that ``expect:`` can check."""

from __future__ import annotations

import click

from ergsim.obstacles import KINDS
from ergsim.summary import metric_help, metrics_markdown


@click.command("metrics")
@click.option("--markdown", is_flag=True, help="As the Markdown table of docs/scenarios.md.")
def command(markdown: bool) -> None:
    """List every summary metric that expect: can check, with its unit and bound side.

    \b
    Examples:
      ergsim metrics
      ergsim metrics --markdown
    """
    if markdown:
        click.echo(metrics_markdown(tuple(KINDS)))
        return
    rows = metric_help(tuple(KINDS))
    width = max(len(path) for path, *_ in rows)
    for path, unit, side, description in rows:
        click.echo(f"{path:<{width}}  {unit or '-':<6} {side:<12} {description}")
