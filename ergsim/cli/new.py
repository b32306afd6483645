"""``ergsim new``: write a commented starting scenario that validates and runs as written."""

from __future__ import annotations

from pathlib import Path

import click

from ergsim.cli.common import Choice, fail
from ergsim.scenario import ScenarioError, load_scenario
from ergsim.scenario.errors import report_lines
from ergsim.scenario.schema import folder_name_error
from ergsim.scenario.starter import OBSTACLE_KINDS, starter_scenario


@click.command("new")
@click.argument("file", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--obstacle",
    "obstacles",
    multiple=True,
    type=Choice(OBSTACLE_KINDS),
    help="A static obstacle of this kind (repeatable; default: a sphere).",
)
@click.option("--no-obstacle", is_flag=True, help="No static obstacle.")
@click.option("--person", is_flag=True, help="A person (a keyframed marker trace) reaching in.")
@click.option("--pose", is_flag=True, help="An end-effector pose reference instead of joint steps.")
@click.option("--force", is_flag=True, help="Replace FILE if it exists.")
def command(file: Path, obstacles: tuple[str, ...], no_obstacle: bool, person: bool, pose: bool, force: bool) -> None:
    """Write a commented starting scenario to FILE (its stem names it); it runs as written.

    \b
    Examples:
      ergsim new first.yaml && ergsim run first.yaml --plot
      ergsim new reach.yaml --obstacle box --obstacle wall --person --pose
    """
    if no_obstacle and obstacles:
        fail("--no-obstacle and --obstacle contradict each other")
    if file.exists() and not force:
        fail(f"{file} exists: nothing written (--force replaces it)")
    if file.suffix not in (".yaml", ".yml"):
        fail(f"{file}: a scenario file ends in .yaml")
    problem = folder_name_error(file.stem)
    if problem is not None:
        fail(f"{file}: its stem names the scenario and its output folder, and {problem}")
    kinds = () if no_obstacle else (obstacles or ("sphere",))
    text = starter_scenario(file.stem, kinds, person, pose, file.name)
    file.parent.mkdir(parents=True, exist_ok=True)
    partial = file.with_name(file.name + ".partial")
    partial.write_text(text, encoding="utf-8")
    try:
        load_scenario(partial)  # what it writes must validate (its name is the file's stem)
    except ScenarioError as error:
        partial.unlink()
        for line in report_lines(error.problems):
            click.echo(line, err=True)
        fail(f"{file}: the starting scenario did not validate (a bug: please report it); nothing written")
    partial.replace(file)
    click.echo(f"wrote {file}: run it with `ergsim run {file}`")
