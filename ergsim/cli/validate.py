"""``ergsim validate``: check scenario files without simulating."""

from __future__ import annotations

from pathlib import Path

import click

from ergsim.cli.common import load


@click.command("validate")
@click.argument("scenarios", nargs=-1, required=True, type=click.Path(path_type=Path, dir_okay=False))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a scenario key (repeatable).")
def command(scenarios: tuple[Path, ...], overrides: tuple[str, ...]) -> None:
    """Check scenario files without simulating; exit 2 on the first bad one.

    \b
    Example:
      ergsim validate scenarios/*.yaml
    """
    for scenario in load(scenarios, overrides):
        obstacles = len(scenario.obstacles.all) + sum(len(human.parts) for human in scenario.humans)
        click.echo(
            f"ok: {scenario.source} ({scenario.name}: {scenario.duration:g} s, {obstacles} obstacle(s), "
            f"{len(scenario.expect)} expectation(s))"
        )
