"""``ergsim campaign``: random static scenes (are obstacles ever violated?) or random limits scenes
(are Franka's limits ever exceeded?), each a sweep with its table and verdict."""

from __future__ import annotations

from pathlib import Path

import click

import ergsim
from ergsim import campaign as campaigns
from ergsim import limits_campaign as limits
from ergsim.campaign import write_case_files
from ergsim.cli import sweep_runs
from ergsim.cli.common import DEFAULT_OUTPUT, Choice, bad_input, fail, interrupted, leave, report
from ergsim.cli.exit_codes import FAILED, OK
from ergsim.logged_run import run_scenario
from ergsim.outputs import OutputError, prepare_output
from ergsim.scenario import ScenarioError, load_scenario
from ergsim.sweep.engine import SweepRun
from ergsim.sweep.runner import RunOptions


@click.command("campaign")
@click.option("-n", "--scenes", type=click.IntRange(min=1), default=20, show_default=True, help="Random scenes.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the first scene.")
@click.option(
    "--kind",
    type=Choice(["static", "limits"]),
    default="static",
    show_default=True,
    help="static: random obstacles across the path; limits: no obstacle, references at and beyond the joint "
    "range and long fast moves with random payloads and gains (are Franka's limits ever exceeded?).",
)
@click.option(
    "--terminal",
    type=Choice(["both", "default", "paper"]),
    default="both",
    show_default=True,
    help="Terminal sets: default = [energy, clearance, joint_range, speed], paper = [energy], both = compare them.",
)
@click.option(
    "--plant",
    type=Choice(["ideal", "identified", "both"]),
    default="ideal",
    show_default=True,
    help="--kind limits: the plant (ideal: the model; identified: plant.preset panda_identified).",
)
@click.option(
    "--include",
    "includes",
    multiple=True,
    type=click.Path(path_type=Path, dir_okay=False, exists=True),
    help="--kind limits: merge this configuration file into every scene (repeatable), e.g. "
    "configs/tightening_identified.yaml.",
)
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="--kind limits: override a key of every scene (repeatable), e.g. erg.joint_velocity.margin=0.1.",
)
@click.option(
    "--model",
    type=Choice(["both", "capsules", "segments"]),
    default="both",
    show_default=True,
    help="The ERG's body: capsules = robot.link_radii: panda (ergsim's), segments = none (the paper's), both.",
)
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True, help="Runs at once.")
@click.option("--executor", type=Choice(["local", "ray"]), default="local", show_default=True)
@click.option("--address", help="Ray: join this cluster (auto, ray://host:port) instead of starting one here.")
@click.option(
    "-o",
    "--output",
    type=click.Path(path_type=Path, file_okay=False),
    default=DEFAULT_OUTPUT / "campaign",
    show_default=True,
    help="Folder for the rows (rows.jsonl, rows.parquet), table.md and --case runs.",
)
@click.option("--case", "case_seed", type=click.IntRange(min=0), help="Re-run one case from its seed, with a log.")
@click.option("--quiet", "-q", is_flag=True, help="No progress lines.")
@click.option("--force", is_flag=True, help="Start over in a folder that holds an earlier campaign's rows.")
@click.option(
    "--resume",
    is_flag=True,
    help="Keep the finished runs of an interrupted (or smaller) campaign in the folder; run the rest.",
)
def command(
    scenes: int,
    seed: int,
    kind: str,
    terminal: str,
    plant: str,
    includes: tuple[Path, ...],
    overrides: tuple[str, ...],
    model: str,
    jobs: int,
    executor: str,
    address: str | None,
    output: Path,
    case_seed: int | None,
    quiet: bool,
    force: bool,
    resume: bool,
) -> None:
    """Randomized scenes: are obstacles (--kind static) or Franka's limits (--kind limits) ever violated?

    A static scene (from its seed alone) puts 1-3 obstacles across the joint-space path between
    two random configurations, with a random influence margin (0.03-0.4 m) and ERG rate
    (100 Hz or 1 kHz), and runs it with the paper's terminal set [energy] and/or ergsim's
    default, with the paper's segment model of the arm and/or ergsim's capsules; the campaign
    exits 1 if a run with the default terminal set violates an obstacle by more than 0.5 mm in
    its own model, if the link meshes of a capsule run do, or if a run fails.

    A limits scene has no obstacle: a reference at, inside or beyond one joint's range, or a long
    fast move across the workspace, with a random payload (0-3 kg), PD gains and ERG rate, on the
    ideal and/or the identified plant; the campaign exits 1 if a run with the default terminal
    set exceeds a limit (torque 1e-3 Nm, joint range 1e-4 rad, speeds 1e-4 rad/s and m/s), trips
    a reflex or fails.

    Either is a sweep (as ergsim sweep): one row per run (rows.jsonl, rows.parquet) and a table.

    \b
    Examples:
      ergsim campaign -n 20 -j 2
      ergsim campaign -n 500 -j 2 --resume           # continue an interrupted campaign
      ergsim campaign --kind limits -n 500 -j 2
      ergsim campaign --kind limits -n 200 --plant identified --terminal default
      ergsim campaign -n 500 --executor ray --address auto
      ergsim campaign --case 17 --terminal paper     # re-run one case with logs to plot
    """
    terminals = ["paper", "default"] if terminal == "both" else [terminal]
    models = ["segments", "capsules"] if model == "both" else [model]
    plants = ["ideal", "identified"] if plant == "both" else [plant]
    if address is not None and executor != "ray":
        fail("--address is for --executor ray")
    options = RunOptions(logs="none", version=ergsim.__version__)
    run = SweepRun(executor, jobs, address, resume)
    if kind == "limits":
        configs = tuple(str(path.resolve()) for path in includes)
        _limits(scenes, seed, terminals, plants, configs, overrides, output, case_seed, options, run, quiet, force)
        return
    if overrides or includes:
        fail("--set and --include are for --kind limits")
    if case_seed is not None:
        _case_files(campaigns.case_documents(case_seed, terminals, models, output), (), output, force)
        return
    sweep_runs.prepare(output, "campaign", resume, force)
    cases = campaigns.sweep_cases(list(range(seed, seed + scenes)), terminals, models)
    title = f"campaign: {scenes} scene(s) x {len(terminals)} terminal set(s) x {len(models)} body model(s)"
    manifest = campaigns.manifest(scenes, seed)
    results = sweep_runs.run(
        cases, options, output, run, title=title, manifest=manifest, quiet=quiet, derive=campaigns.derive
    )
    paired = (
        {m: campaigns.paired_time_cost(results, model=m, metric="time_to_settle_s") for m in models}
        if len(terminals) == 2
        else {}
    )
    text = campaigns.markdown(campaigns.table(results), scenes, seed, paired)
    _verdict(output, text, campaigns.failures(results))


def _limits(
    scenes: int,
    seed: int,
    terminals: list[str],
    plants: list[str],
    includes: tuple[str, ...],
    overrides: tuple[str, ...],
    output: Path,
    case_seed: int | None,
    options: RunOptions,
    run: SweepRun,
    quiet: bool,
    force: bool,
) -> None:
    """``ergsim campaign --kind limits``: the limits scenes as a sweep, their table and verdict."""
    if case_seed is not None:
        _case_files(limits.case_documents(case_seed, terminals, plants, includes, output), overrides, output, force)
        return
    seeds = list(range(seed, seed + scenes))
    try:  # every scene validated before anything is written
        cases = limits.sweep_cases(seeds, terminals, plants, overrides, includes)
    except ScenarioError as error:
        bad_input(error)
    sweep_runs.prepare(output, "campaign", run.resume, force)
    title = f"limits campaign: {scenes} scene(s) x {len(terminals)} terminal set(s) x {len(plants)} plant(s)"
    manifest = limits.manifest(scenes, seed, includes, overrides)
    results = sweep_runs.run(
        cases, options, output, run, title=title, manifest=manifest, quiet=quiet, derive=limits.derive
    )
    text = limits.markdown(limits.table(results), scenes, seed, results, terminals, plants)
    _verdict(output, text, limits.failures(results))


def _case_files(documents: dict[Path, dict], overrides: tuple[str, ...], output: Path, force: bool) -> None:
    """``--case``: write one case's scenario files into ``output`` and run them with logs."""
    try:
        prepare_output(output, "campaign", force)
        write_case_files(documents)
    except OutputError as error:
        fail(str(error))
    for path in documents:
        try:
            result = run_scenario(load_scenario(path, overrides), output)
        except OutputError as error:
            fail(str(error))
        except ScenarioError as error:
            bad_input(error)
        report(result, quiet=False, show_checks=False)
        if result.status == "interrupted" or result.stop_requested:
            interrupted()


def _verdict(output: Path, text: str, problems: list[str]) -> None:
    """Write and print the campaign's table, print its problems; exit 1 if there are any."""
    (output / "table.md").write_text(text + "\n")
    click.echo(text)
    for problem in problems:
        click.echo(problem, err=True)
    leave(FAILED if problems else OK)
