"""``ergsim compare``: the safety layers side by side on the same scenarios."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

import ergsim
from ergsim import compare
from ergsim.bench.report import load_average, measured_on
from ergsim.cli import sweep_runs
from ergsim.cli.common import DEFAULT_OUTPUT, bad_input, fail, leave
from ergsim.cli.exit_codes import FAILED, OK
from ergsim.scenario import ScenarioError
from ergsim.sweep.engine import SweepRun
from ergsim.sweep.runner import RunOptions


@click.command("compare")
@click.argument("scenarios", nargs=-1, type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--methods", default="erg,nf_only,ssm,cbf,cbf_torque,none", show_default=True,
    help="Safety layers to compare (safety.method), comma-separated.",
)  # fmt: skip
@click.option(
    "--set", "overrides", multiple=True, metavar="KEY=VALUE",
    help="Override a key of every scenario and random scene (repeatable).",
)  # fmt: skip
@click.option("--campaign", "scenes", type=click.IntRange(min=0), default=0, help="Add N random static scenes.")
@click.option(
    "--limits", "limit_scenes", type=click.IntRange(min=0), default=0,
    help="Add N random limits scenes (ergsim campaign --kind limits's: no obstacle, references at and beyond the "
    "joint range, fast moves with payloads).",
)  # fmt: skip
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the first scene.")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True, help="Runs at once.")
@click.option(
    "-o", "--output", type=click.Path(path_type=Path, file_okay=False), default=DEFAULT_OUTPUT / "compare",
    show_default=True, help="Folder for the rows, logs, tables and figures.",
)  # fmt: skip
@click.option("--resume", is_flag=True, help="Keep the finished runs of an interrupted comparison; run the rest.")
@click.option("--force", is_flag=True, help="Start over in a folder that holds an earlier comparison's rows.")
@click.option("--quiet", "-q", is_flag=True, help="No progress lines.")
@click.option(
    "--bench/--no-bench", default=True, show_default=True,
    help="After the runs, time each scenario's layers with ergsim bench, one at a time (the tables' runtime column).",
)  # fmt: skip
@click.option(
    "--bench-duration", type=click.FloatRange(min=0, min_open=True), default=None,
    help="Simulated s per bench (default: the whole scenario).",
)  # fmt: skip
@click.option(
    "--bench-scenes", type=click.IntRange(min=0), default=3, show_default=True,
    help="How many of the random scenes to bench per method.",
)  # fmt: skip
def command(
    scenarios: tuple[Path, ...],
    methods: str,
    overrides: tuple[str, ...],
    scenes: int,
    limit_scenes: int,
    seed: int,
    jobs: int,
    output: Path,
    resume: bool,
    force: bool,
    quiet: bool,
    bench: bool,
    bench_duration: float | None,
    bench_scenes: int,
) -> None:
    """Run each scenario with each safety layer (erg, nf_only, ssm, cbf, cbf_torque, none) and print
    a table per scenario: violations, clearances, limits, time to reach, speed near people, and
    the layer's tick time measured by ``ergsim bench`` in the same session.

    Writes OUTPUT/rows.parquet, OUTPUT/logs/<scenario>_<method>/, OUTPUT/table.md, the bench's
    numbers with the machine (OUTPUT/bench.json) and the methods' least clearance and
    end-effector speed overlaid (safety_comparison.png) and their clearances in
    OUTPUT/figures/<scenario>/. Exits 1 if a run failed, 2 for bad input.

    \b
    Examples:
      ergsim compare scenarios/exp3_wall_with_dsm.yaml scenarios/exp5_human_static_reference.yaml -j 2
      ergsim compare --campaign 20 --methods erg,ssm,cbf --set rates.erg=100 -o outputs/compare-campaign
      ergsim compare --limits 100 -j 2 --no-bench --set plant.preset=panda_identified -o outputs/compare-limits
      ergsim plot outputs/compare/logs/exp3_wall_with_dsm_*/*.mcap --figure safety_comparison
    """
    try:
        chosen = compare.parse_methods(methods)
    except ValueError as error:
        fail(f"--methods: {error}")
    if not scenarios and not scenes and not limit_scenes:
        fail("give scenario files, --campaign N or --limits N")
    try:
        groups = compare.groups(list(scenarios), chosen, overrides, scenes, seed, limit_scenes)
    except ScenarioError as error:
        bad_input(error)
    load_at_start = load_average()
    rows: list[dict[str, Any]] = []
    for name, cases, logs in groups:
        directory = output if name == "compare" else output / name
        sweep_runs.prepare(directory, name, resume, force)
        manifest = {"name": name, "ergsim": ergsim.__version__, "axes": ["scenario", "method"], "methods": chosen}
        options = RunOptions(logs=logs, version=ergsim.__version__)
        rows.extend(
            sweep_runs.run(
                cases, options, directory, SweepRun("local", jobs, None, resume),
                title=f"compare {name}", manifest=manifest, quiet=quiet, derive=compare.derive,
            )
        )  # fmt: skip
    if bench:
        every_case = [case for _, cases, _ in groups for case in cases]
        echo = None if quiet else (lambda line: click.echo(line, err=True))
        records = compare.bench_rows(rows, every_case, bench_duration, bench_scenes, echo)
        measured = measured_on(load_at_start, load_average())
        document = {"ergsim": ergsim.__version__, "measured": measured[-1], "benches": records}
        (output / "bench.json").write_text(json.dumps(document, indent=1), encoding="utf-8")
    text = compare.report(measured_on(load_at_start, load_average()), rows)
    (output / "table.md").write_text(text, encoding="utf-8")
    click.echo(text)
    if scenarios:
        for path in compare.overlay_figures(
            output, [r for r in rows if r["group"] not in compare.RANDOM_GROUPS], dpi=80
        ):
            click.echo(str(path), err=True)
    failed = [row for row in rows if row.get("status") in ("failed", "timed_out")]
    click.echo(f"{len(rows)} run(s) in {output}; {len(failed)} failed or timed out", err=True)
    leave(FAILED if failed else OK)
