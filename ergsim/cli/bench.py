"""``ergsim bench``: safety-layer tick times, whole runs, the log's cost, sweep throughput."""

from __future__ import annotations

import importlib.util
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

import click

from ergsim.cli.common import Choice, fail, load

if TYPE_CHECKING:
    from ergsim.bench.report import Report


@click.command("bench")
@click.argument("scenarios", nargs=-1, type=click.Path(path_type=Path, dir_okay=False))
@click.option("--duration", type=click.FloatRange(min=0, min_open=True), help="Simulate at most this long (s).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a scenario key (repeatable).")
@click.option(
    "--kernel",
    type=Choice(["auto", "native", "python", "both"]),
    default="auto",
    show_default=True,
    help="The ERG kernel: the scenario's erg.kernel (auto), native, python, or both side by side with their ratio.",
)
@click.option(
    "--methods",
    default=None,
    metavar="LIST",
    help="Safety layers to time on each scenario (safety.method, comma-separated, e.g. erg,cbf,cbf_torque); "
    "default: each scenario's own.",
)
@click.option(
    "--sweep",
    "sweep_cases",
    type=click.IntRange(min=1),
    default=None,
    metavar="CASES",
    help="Instead: sweep throughput, CASES runs of the Exp. 3 wall per executor and worker count, "
    "and Ray's overhead per case (--duration: simulated s per case, default 1).",
)
@click.option(
    "--log",
    "log_costs",
    is_flag=True,
    help="Instead: what writing the log costs, medians in µs, this format beside the older JSON one, and in "
    "a run of the scenario (default Exp. 6; --duration: simulated s, default 3).",
)
@click.option(
    "--whole",
    is_flag=True,
    help="Instead: whole runs as `ergsim run` makes them (log written, each in a fresh process), wall time "
    "per part (start-up, ERG, physics, plant wrapper, controller, environment, recorder, log, loop, finalise) "
    "and the floor of the same run (its ERG ticks + its PyBullet calls), medians of --repeats runs "
    "(default Exp. 1 and Exp. 6 with both body models; --duration: simulated s, default the scenario's).",
)
@click.option(
    "--imports",
    "import_costs",
    is_flag=True,
    help="Instead: what `ergsim run` imports (python -X importtime, each run in a fresh process for one ERG "
    "period): the total and the largest top-level imports, medians of --repeats runs (default Exp. 6).",
)
@click.option(
    "--repeats", type=click.IntRange(min=1), default=3, show_default=True, help="--whole, --imports: runs per scenario."
)
@click.option(
    "--markdown",
    "markdown_file",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Also write the tables as Markdown to this file (replaced), headed by the command, the machine "
    "(CPU, cores, load average) and the git commit.",
)
@click.option("--whole-run-child", "child_report", type=click.Path(path_type=Path), hidden=True)
@click.option("--spawned-at", type=float, hidden=True)
@click.option("--output", "child_output", type=click.Path(path_type=Path), hidden=True)
def command(
    scenarios: tuple[Path, ...],
    duration: float | None,
    overrides: tuple[str, ...],
    kernel: str,
    methods: str | None,
    sweep_cases: int | None,
    log_costs: bool,
    whole: bool,
    import_costs: bool,
    repeats: int,
    markdown_file: Path | None,
    child_report: Path | None,
    spawned_at: float | None,
    child_output: Path | None,
) -> None:
    """Safety-layer tick time per scenario (mean, std, p50, p99, max in ms), like the paper's Fig. 14.

    Runs each scenario's closed loop without writing a log and times every tick of its safety
    layer: the ERG (split into its parts; with one kernel or both, --kernel both: the ratio
    python / native per part) or, with --methods, each layer named (nf_only, ssm, cbf,
    cbf_torque: their total per tick, at their own rate). For the ERG it measures the machine's
    floor in the same run: a 100-step rollout of bare Pinocchio calls (gravity + aba per step)
    from C++. Default: every scenario in scenarios/ with a safety layer. With --sweep, cases per
    minute of a small sweep with each executor (local processes, a local Ray instance) and 1 or
    2 workers instead.

    \b
    Examples:
      ergsim bench
      ergsim bench scenarios/exp6_human_follow_reference.yaml --kernel both
      ergsim bench scenarios/exp3_wall_with_dsm.yaml --methods erg,nf_only,ssm,cbf,cbf_torque
      ergsim bench scenarios/exp1_obstacle_free.yaml --duration 3 --set rates.erg=1000
      ergsim bench --sweep 8
      ergsim bench --kernel both --markdown outputs/bench.md
      ergsim bench --log
      ergsim bench --imports
      ergsim bench --whole scenarios/exp6_human_follow_reference.yaml --duration 10
    """
    if child_report is not None:  # one timed run of --whole, in its own process
        started = time.time()  # the interpreter and this module's imports are done
        (scenario,) = load(scenarios, overrides, quiet=True)
        loaded = time.time()
        from ergsim.bench import whole_run_child  # deferred: the child times its start-up as `ergsim run`'s

        marks = {"spawned": spawned_at, "command": started, "loaded": loaded}
        assert child_output is not None
        whole_run_child(scenario, marks, str(child_output), lambda data: child_report.write_text(json.dumps(data)))
        return
    # deferred: a --whole-run-child (above) imports no more than `ergsim run` does before its first tick
    from ergsim.bench import report as tables

    report = tables.Report(sink=click.echo)
    if whole:
        paths = list(scenarios) or [Path(p) for p in tables.WHOLE_RUN_SCENARIOS]
        extra = (*overrides, f"duration={duration:g}") if duration is not None else overrides
        load(paths, extra, quiet=True)  # bad input stops here, before any run
        tables.whole_runs(report, paths, extra, repeats)
    elif sweep_cases is not None:
        executors = ("local", "ray") if importlib.util.find_spec("ray") else ("local",)
        if executors == ("local",):
            click.echo("Ray is not installed (pip install 'ergsim[ray]'): timing the local executor only", err=True)
        tables.sweeps(report, sweep_cases, duration or 1.0, executors)
    elif import_costs:
        from ergsim.bench.imports import imports_table  # deferred: as tables

        paths = list(scenarios) or [Path("scenarios/exp6_human_follow_reference.yaml")]
        loaded = load(paths, overrides, quiet=True)
        imports_table(report, [(path, _first_tick_run(s)) for path, s in zip(paths, loaded, strict=True)], repeats)
    elif log_costs:
        paths = list(scenarios) or [Path("scenarios/exp6_human_follow_reference.yaml")]
        tables.log_costs(report, load(paths, overrides, quiet=True), duration or 3.0)
    else:
        _layers(report, scenarios, overrides, kernel, methods, duration)
    if markdown_file is not None:
        markdown_file.write_text(report.page(), encoding="utf-8")
        click.echo(f"markdown: {markdown_file}")


def _first_tick_run(scenario) -> float:
    """A run's duration (s) that reaches its first ERG tick: one ERG period, after the first joint
    step of a stepped reference (the steps after the end are dropped, never all of them)."""
    period = 1.0 / scenario.rates.erg
    steps = scenario.reference.joint_steps
    return min(scenario.duration, (steps[0].t if steps else 0.0) + period)


def _layers(
    report: Report,
    scenarios: tuple[Path, ...],
    overrides: tuple[str, ...],
    kernel: str,
    methods: str | None,
    duration: float | None,
) -> None:
    """The default bench: every scenario and layer validated, then each timed."""
    from ergsim.bench import report as tables  # deferred: as in command
    from ergsim.compare import parse_methods

    paths = list(scenarios) or sorted(Path("scenarios").glob("*.yaml"))
    if not paths:
        fail("no scenario given and none found in scenarios/")
    layers: list[str | None] = [None]
    if methods is not None:
        try:
            layers = [m for m in parse_methods(methods) if m != "none"]
        except ValueError as error:
            fail(f"--methods: {error}")
        if not layers:
            fail("--methods: none has no layer to time")
    kernels = ["python", "native"] if kernel == "both" else [kernel]
    plan = []  # every scenario and layer validated before the first runs
    for layer in layers:
        chosen = () if layer is None else (f"safety.method={layer}",)
        loaded = {k: load(paths, (*overrides, *chosen, f"erg.kernel={k}"), quiet=True) for k in kernels}
        plan.extend((index, layer, {k: loaded[k][index] for k in kernels}) for index in range(len(paths)))
    plan.sort(key=lambda entry: entry[0])  # scenario by scenario, its layers in the order given
    tables.layers(report, plan, kernels, duration)
