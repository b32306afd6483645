"""The ``ergsim`` command line.

Exit codes: 0 ok; 1 an expectation or check failed, or a run failed; 2 bad input (the
message names the file, the key path and what is wrong; nothing is written); 130 interrupted.
"""

from __future__ import annotations

import contextlib
import datetime
import os
import platform
import shlex
import signal
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import click

from ergsim import __version__
from ergsim.errors import ErgsimError, ParameterError

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_OUTPUT = Path("outputs")


def _fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(code)


def _bad_input(error) -> None:
    """Print a ScenarioError's problems (a screenful) and exit 2."""
    from ergsim.scenario.errors import report_lines

    for line in report_lines(error.problems, getattr(error, "warnings", ())):
        click.echo(line, err=True)
    sys.exit(EXIT_BAD_INPUT)


def _load(paths: Sequence[Path], overrides: Sequence[str] = (), quiet: bool = False) -> list:
    """Load every scenario, print its warnings; on any error print all problems and exit 2."""
    from ergsim.scenario import ScenarioError, load_scenario
    from ergsim.scenario.errors import report_lines

    scenarios, failed = [], False
    for path in paths:
        try:
            scenario = load_scenario(path, overrides)
        except ScenarioError as error:
            for line in report_lines(error.problems, getattr(error, "warnings", ())):  # a screenful per file
                click.echo(line, err=True)
            failed = True
            continue
        if not quiet:
            for line in report_lines((), scenario.warnings):
                click.echo(line, err=True)
        scenarios.append(scenario)
    if failed:
        sys.exit(EXIT_BAD_INPUT)
    return scenarios


def _check_outputs(scenarios: Sequence, output: Path, force: bool = False) -> None:
    """Before anything runs: exit 2 (every problem printed) if two scenarios share a name, so
    one output folder, or if an output folder may not be written. Writes nothing."""
    from ergsim.outputs import OutputError, check_output

    problems: list[str] = []
    first_of: dict[str, Path] = {}
    for scenario in scenarios:
        folder = output / scenario.name
        if scenario.name in first_of:
            first = first_of[scenario.name]
            clash = "is given twice" if first == scenario.source else f"is also the name of {first}"
            problems.append(f"{scenario.source}: name: '{scenario.name}' {clash}; both runs would write {folder}")
            continue
        first_of[scenario.name] = scenario.source
        try:
            check_output(folder, force)
        except OutputError as error:
            problems.append(str(error))
    for problem in problems:
        click.echo(f"error: {problem}", err=True)
    if problems:
        sys.exit(EXIT_BAD_INPUT)


class _Progress:
    """A progress bar over simulated time on an interactive stderr; nothing otherwise."""

    def __init__(self, scenario, enabled: bool) -> None:
        self.bar = None
        if enabled and sys.stderr.isatty():
            self.total_ms = round(scenario.duration * 1000)
            self.bar = click.progressbar(
                length=self.total_ms, label=scenario.name, file=sys.stderr, show_eta=True, width=30
            )
            self.bar.__enter__()
            self.done_ms = 0

    def __call__(self, t: float) -> None:
        if self.bar is not None:
            now = min(round(t * 1000), self.total_ms)
            self.bar.update(now - self.done_ms)
            self.done_ms = now

    def close(self) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)


def _report(result, quiet: bool, show_checks: bool) -> None:
    summary = result.summary
    if quiet and not show_checks:
        return
    rtf = summary.get("realtime_factor")
    speed = f", {rtf:.2f}x real time" if rtf else ""
    click.echo(f"{result.scenario}: {summary['status']} ({summary['sim_time_s']:.3f} s simulated{speed})")
    if not quiet:
        if "max_violation" in summary:  # not in the bare summary of a run whose metrics failed
            violated = {k: v for k, v in summary["max_violation"].items() if v > 0}
            click.echo(f"  max violation: {_format_numbers(violated) if violated else 'none'}")
            if summary["min_clearance"]:
                click.echo(f"  min clearance (m): {_format_numbers(summary['min_clearance'])}")
                click.echo(f"  min mesh clearance (m): {_format_numbers(summary['min_mesh_clearance'])}")
            if summary.get("min_dsm") is not None:
                click.echo(f"  min DSM: {summary['min_dsm']:.4g}, Δ = 0 for {100 * summary['dsm_zero_fraction']:.1f} %")
            final = summary["final_error"]
            click.echo(f"  final |q_r - q_v| = {final['qr_qv']:.4g} rad, |q_r - q| = {final['qr_q']:.4g} rad")
        if summary["reflexes"]:
            kinds = sorted({r["kind"] for r in summary["reflexes"]})
            click.echo(f"  reflexes: {len(summary['reflexes'])} ({', '.join(kinds)})")
            causes: dict[str, list] = {}  # each distinct cause once, with the reflexes it explains
            for reflex in summary["reflexes"]:
                causes.setdefault(reflex.get("cause") or "unknown", []).append(reflex)
            for cause, reflexes in causes.items():
                first = reflexes[0]
                more = f" (and {len(reflexes) - 1} more)" if len(reflexes) > 1 else ""
                click.echo(f"    {first['kind']} at t={first['t']:.3f} s{more}: {cause}")
        if "error" in summary:
            click.echo(f"  error: {summary['error']}")
        click.echo(f"  log: {result.log}")
        click.echo(f"  summary: {result.summary_path}")
    if show_checks:
        for row in summary["expectations"]:
            from ergsim.expectations import describe

            click.echo(f"  check {describe(row)}")


def _plot_run(result, quiet: bool) -> None:
    from ergsim.plot import plot_logs

    drawn = plot_logs([result.log])
    if not quiet:
        click.echo(f"  figures: {drawn.out_dir} ({len(drawn)} drawn)")


def _format_numbers(values: dict) -> str:
    return ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in values.items())


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="ergsim")
def main() -> None:
    """ergsim: simulate the trajectory-based Explicit Reference Governor on a Franka Panda.

    \b
    Examples:
      ergsim run scenarios/exp3_wall_with_dsm.yaml
      ergsim replay scenarios -j 2
    """


@main.command()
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
def run(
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
):
    """Simulate one or more scenarios; write OUTPUT/<name>/<name>.mcap and summary.json.

    \b
    Examples:
      ergsim run scenarios/exp1_obstacle_free.yaml
      ergsim run scenarios/exp3_wall_with_dsm.yaml --set erg.update=literal -o /tmp/runs --check
      ergsim run scenarios/exp5_human_static_reference.yaml --plot
      ergsim run scenarios/exp6_human_follow_reference.yaml --live --pace 2
    """
    from ergsim.build import build_world
    from ergsim.log.live import DEFAULT_PORT, LiveView
    from ergsim.logged_run import run_scenario
    from ergsim.outputs import OutputError

    if not live and (port is not None or pace is not None):
        _fail("--port and --pace go with --live")
    view = None
    if live:
        view = LiveView(
            port=DEFAULT_PORT if port is None else port,
            pace=1.0 if pace is None else pace,
            announce=lambda line: click.echo(line),
        )

    loaded = _load(scenarios, overrides, quiet)
    _check_outputs(loaded, output, force)
    worlds = []
    for scenario in loaded:  # every world before the first run: bad input stops before anything is written
        try:
            worlds.append(build_world(scenario))
            worlds[-1].start()
        except ErgsimError as error:
            _fail(f"{scenario.source}: {error}")
    code = EXIT_OK
    for scenario, world in zip(loaded, worlds, strict=True):
        progress = _Progress(scenario, enabled=not quiet)
        try:
            result = run_scenario(scenario, output, progress=progress, force=force, world=world, live=view)
        except (OutputError, ParameterError) as error:
            progress.close()
            _fail(str(error))
        progress.close()
        _report(result, quiet, show_checks=check)
        if plot_figures:
            _plot_run(result, quiet)
        if result.status == "interrupted" or result.stop_requested:
            click.echo("interrupted: log and summary finalised", err=True)
            sys.exit(EXIT_INTERRUPTED)
        if result.status == "failed" or (check and not result.passed):
            code = EXIT_FAILED
    sys.exit(code)


@main.command()
@click.option("--markdown", is_flag=True, help="As the Markdown table of docs/scenarios.md.")
def metrics(markdown: bool):
    """List every summary metric that expect: can check, with its unit and bound side.

    \b
    Examples:
      ergsim metrics
      ergsim metrics --markdown
    """
    from ergsim.obstacles import KINDS
    from ergsim.summary import metric_help, metrics_markdown

    if markdown:
        click.echo(metrics_markdown(tuple(KINDS)))
        return
    rows = metric_help(tuple(KINDS))
    width = max(len(path) for path, *_ in rows)
    for path, unit, side, description in rows:
        click.echo(f"{path:<{width}}  {unit or '-':<6} {side:<12} {description}")


@main.command()
@click.argument("scenarios", nargs=-1, required=True, type=click.Path(path_type=Path, dir_okay=False))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a scenario key (repeatable).")
def validate(scenarios: tuple[Path, ...], overrides: tuple[str, ...]):
    """Check scenario files without simulating; exit 2 on the first bad one.

    \b
    Example:
      ergsim validate scenarios/*.yaml
    """
    for scenario in _load(scenarios, overrides):
        obstacles = len(scenario.obstacles.all) + sum(len(human.parts) for human in scenario.humans)
        click.echo(
            f"ok: {scenario.source} ({scenario.name}: {scenario.duration:g} s, {obstacles} obstacle(s), "
            f"{len(scenario.expect)} expectation(s))"
        )


@main.command()
@click.argument("logs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option(
    "-o", "--output", type=click.Path(path_type=Path, file_okay=False), help="Folder (default: figures/ by the log)."
)
@click.option("--format", "fmt", type=click.Choice(["png", "svg", "pdf"]), default="png", show_default=True)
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
def plot(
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
):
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
    from ergsim.plot import FIGURES, plot_logs

    sweep = len(logs) == 1 and (logs[0].is_dir() or logs[0].suffix in (".parquet", ".jsonl"))
    if sweep:
        if events:
            _fail("--events is for run logs (.mcap), not a sweep's rows")
        _plot_sweep(logs[0], output, fmt, dpi, x_axis, list(metrics), by, where, heatmap)
        return
    if x_axis or metrics or by or where or heatmap:
        _fail("--x, --y, --by, --where and --heatmap are for a sweep's rows (its folder or rows.parquet)")
    folders = [str(p) for p in logs if p.is_dir()]
    if folders:
        _fail(f"{', '.join(folders)}: a folder; give run logs (.mcap) or one sweep's folder")
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        _fail(f"unknown figure {', '.join(unknown)}; expected one of {', '.join(FIGURES)}")
    try:
        drawn = plot_logs(list(logs), output, fmt, list(names) or None, dpi, events)
    except ErgsimError as error:  # an empty, corrupt or missing log
        _fail(str(error))
    for path in drawn:
        click.echo(str(path))
    for name, why in drawn.skipped.items():
        click.echo(f"skipped {name}: {why}", err=True)


def _plot_sweep(source, output, fmt, dpi, x_axis, metrics, by, where, heatmap) -> None:
    from ergsim.plot.sweep import plot_sweep
    from ergsim.scenario import ScenarioError, parse_override
    from ergsim.sweep.results import read_manifest, read_rows

    folder = source if source.is_dir() else source.parent
    try:
        rows = read_rows(source)
    except (OSError, ValueError) as error:
        _fail(f"{source}: cannot read the sweep's rows: {error}")
    manifest = read_manifest(folder) or {}
    fixed = {}
    for text in where:
        try:
            _, value = parse_override(text)
        except ScenarioError as error:
            _fail(f"--where {text}: {error.problems[0].message}")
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
        _fail(str(error))
    for path in drawn:
        click.echo(str(path))


def _replay_one(job: tuple[str, str]) -> dict:
    """Worker: load and run one scenario (path, output root), return what the table needs."""
    from ergsim.logged_run import run_scenario
    from ergsim.scenario import load_scenario

    path, output = job
    result = run_scenario(load_scenario(path), Path(output))
    return {"scenario": result.scenario, "summary": result.summary, "directory": str(result.directory)}


@main.command()
@click.argument("directory", required=False, default="scenarios", type=click.Path(path_type=Path, file_okay=False))
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True, help="Scenarios run at once.")
@click.option(
    "-o", "--output", type=click.Path(path_type=Path, file_okay=False), default=DEFAULT_OUTPUT, show_default=True
)
def replay(directory: Path, jobs: int, output: Path):
    """Re-run every scenario of DIRECTORY that has an expect: block and check its claims.

    Prints one row per check (measured value and bound); exits 1 if any check fails.

    \b
    Example:
      ergsim replay scenarios -j 2
    """
    if not directory.is_dir():
        _fail(f"{directory}: no such folder")
    files = sorted(directory.glob("*.yaml"))
    scenarios = [s for s in _load(files) if s.expect]
    if not scenarios:
        _fail(f"{directory}: no scenario with an expect: block")
    _check_outputs(scenarios, output)
    from ergsim.jobs import Interrupted, run_jobs

    click.echo(f"replaying {len(scenarios)} scenario(s) from {directory} with {jobs} job(s)", err=True)
    names = {(str(s.source), str(output)): s.name for s in scenarios}

    def failed(job: tuple[str, str], error: str) -> dict:
        return {"scenario": names[job], "error": error}

    def shown(job: tuple[str, str], done: dict) -> None:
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
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    sys.exit(_print_replay_table([results[job] for job in names]))


def _print_replay_table(results: list[dict]) -> int:
    from ergsim.expectations import shown_bound, shown_value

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
    return EXIT_FAILED if failed else EXIT_OK


@main.command()
@click.argument("scenarios", nargs=-1, type=click.Path(path_type=Path, dir_okay=False))
@click.option("--duration", type=click.FloatRange(min=0, min_open=True), help="Simulate at most this long (s).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a scenario key (repeatable).")
@click.option(
    "--kernel",
    type=click.Choice(["auto", "native", "python", "both"]),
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
@click.option("--repeats", type=click.IntRange(min=1), default=3, show_default=True, help="--whole: runs per scenario.")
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
def bench(
    scenarios: tuple[Path, ...],
    duration: float | None,
    overrides: tuple[str, ...],
    kernel: str,
    methods: str | None,
    sweep_cases: int | None,
    log_costs: bool,
    whole: bool,
    repeats: int,
    markdown_file: Path | None,
    child_report: Path | None,
    spawned_at: float | None,
    child_output: Path | None,
):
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
      ergsim bench --whole scenarios/exp6_human_follow_reference.yaml --duration 10
    """
    if child_report is not None:  # one timed run of --whole, in its own process
        import json
        import time

        started = time.time()  # the interpreter and this module's imports are done
        (scenario,) = _load(scenarios, overrides, quiet=True)
        loaded = time.time()
        from ergsim.bench import whole_run_child

        marks = {"spawned": spawned_at, "command": started, "loaded": loaded}
        whole_run_child(scenario, marks, str(child_output), lambda data: child_report.write_text(json.dumps(data)))
        return None
    markdown = _BenchMarkdown(markdown_file)
    if whole:
        _bench_whole(scenarios, overrides, duration, repeats, markdown)
        return markdown.write()
    if sweep_cases is not None:
        _bench_sweeps(sweep_cases, duration or 1.0, markdown)
        return markdown.write()
    if log_costs:
        _bench_log(scenarios, overrides, duration or 3.0, markdown)
        return markdown.write()
    from ergsim.bench import floor_ms
    from ergsim.summary import TickStats

    paths = list(scenarios) or sorted(Path("scenarios").glob("*.yaml"))
    if not paths:
        _fail("no scenario given and none found in scenarios/")
    layers: list[str | None] = [None]
    if methods is not None:
        from ergsim.compare import parse_methods

        try:
            layers = [m for m in parse_methods(methods) if m != "none"]
        except ValueError as error:
            _fail(f"--methods: {error}")
        if not layers:
            _fail("--methods: none has no layer to time")
    kernels = ["python", "native"] if kernel == "both" else [kernel]
    plan = []  # every scenario and layer validated before the first runs
    for layer in layers:
        chosen = () if layer is None else (f"safety.method={layer}",)
        loaded = {k: _load(paths, (*overrides, *chosen, f"erg.kernel={k}"), quiet=True) for k in kernels}
        plan.extend((index, layer, {k: loaded[k][index] for k in kernels}) for index in range(len(paths)))
    plan.sort(key=lambda entry: entry[0])  # scenario by scenario, its layers in the order given
    click.echo(
        f"{'scenario':<28}{'layer':<12}{'part':<12}{'mean':>8}{'std':>8}{'p50':>8}{'p99':>8}{'max':>8}  ms per tick"
    )
    markdown.table("scenario", "layer", "part", "mean (ms)", "std (ms)", "p50 (ms)", "p99 (ms)", "max (ms)")
    loops: list[tuple] = []
    independent: list[tuple] = []
    for _, _, runs in plan:
        scenario = runs[kernels[0]]
        if scenario.safety_method == "none":
            continue
        chosen = kernels if scenario.safety_method == "erg" else kernels[:1]
        _bench_layer(scenario, runs, chosen, duration, markdown, loops, independent)
        floor = floor_ms(scenario)
        if floor is not None:
            stats = TickStats.of(floor)
            click.echo(
                f"{'':<28}{'floor':<12}{'100 steps':<12}{stats.mean:8.3f}{stats.std:8.3f}{stats.p50:8.3f}"
                f"{stats.p99:8.3f}{stats.max:8.3f}  bare aba + gravity rollout, C++"
            )
            markdown.row("", "floor", "100 steps of gravity + aba, C++", *_ms(stats))
    markdown.table(
        "scenario", "layer", "ticks", "simulated (s)", "wall time (s)", "real-time factor, no log", "layer rate (Hz)"
    )
    for loop in loops:
        markdown.row(*loop)
    markdown.table(
        "scenario",
        "kernel",
        "ERG ticks",
        "full steps onto q_r with ρ_rep = 0 (acceptance rollout independent of Δ)",
        "share",
    )
    for row in independent:
        markdown.row(*row)
    markdown.write()


def _bench_layer(
    scenario, runs: dict, kernels: list[str], duration: float | None, markdown, loops: list, independent: list
) -> None:
    """The lines of one scenario and layer (both kernels and their ratio for the ERG's ``both``),
    printed and added to ``markdown``; each run's loop figures appended to ``loops``, and for the
    ERG its full steps onto q_r (acceptance rollouts independent of Δ) to ``independent``."""
    from ergsim.bench import PARTS, bench_scenario

    results = {}
    for k in kernels:
        result = bench_scenario(runs[k], duration)
        results[k] = result
        if not len(result.ticks_ms["total"]):
            what = "ERG" if result.method == "erg" else result.method
            click.echo(f"{scenario.name:<28}{result.label:<12}no {what} tick in {result.sim_time:g} s")
            continue
        shown = [part for part in PARTS if result.stats(part) is not None]
        for part in shown:
            stats = result.stats(part)
            label = scenario.name if part == shown[0] and k == kernels[0] else ""
            layer_label = result.label if part == shown[0] else ""
            click.echo(
                f"{label:<28}{layer_label:<12}{part:<12}{stats.mean:8.3f}{stats.std:8.3f}{stats.p50:8.3f}"
                f"{stats.p99:8.3f}{stats.max:8.3f}"
            )
            markdown.row(label, layer_label, part, *_ms(stats))
        ticks = len(result.ticks_ms["total"])
        loops.append(
            (scenario.name, result.label, ticks, f"{result.sim_time:g}", f"{result.wall_time:.2f}")
            + (f"{result.sim_time / result.wall_time:.2f}", f"{result.rate_hz:g}")
        )
        load = result.stats("total").mean * result.rate_hz / 1e3
        click.echo(
            f"{'':<40}{ticks} ticks at {result.rate_hz:g} Hz ({load:.3f} s of layer per simulated s), "
            f"{result.sim_time:g} s simulated in {result.wall_time:.2f} s "
            f"({result.sim_time / result.wall_time:.2f}x real time)"
        )
        if result.method == "erg":
            onto = int(result.onto_target.sum())
            click.echo(
                f"{'':<40}{onto} ticks ({100 * onto / ticks:.0f} %) accepted a full step onto q_r with ρ_rep = 0: "
                "their acceptance rollout did not depend on the prediction"
            )
            independent.append((scenario.name, result.kernel, ticks, onto, f"{100 * onto / ticks:.0f} %"))
    if len(results) == 2 and all(len(r.ticks_ms["total"]) for r in results.values()):
        python, native = results["python"], results["native"]
        for part in ("nf", "prediction", "safeguard", "total"):
            fast, slow = native.stats(part), python.stats(part)
            ratio = [a / b if b > 0 else float("nan") for a, b in ((slow.mean, fast.mean), (slow.p50, fast.p50))]
            click.echo(f"{'':<28}{'ratio':<12}{part:<12}{ratio[0]:8.1f}{'':8}{ratio[1]:8.1f}  python / native")
            markdown.row("", "python / native", part, f"{ratio[0]:.1f}", "", f"{ratio[1]:.1f}", "", "")


class _BenchMarkdown:
    """The tables ``ergsim bench --markdown FILE`` writes, headed by how and where they were measured."""

    def __init__(self, path: Path | None) -> None:
        self.path = path
        self.load_at_start = _load_average()
        self.lines: list[str] = []

    def table(self, *columns: str) -> None:
        self.lines += ["", "| " + " | ".join(columns) + " |", "|" + " --- |" * len(columns)]

    def row(self, *cells: object) -> None:
        self.lines.append("| " + " | ".join(str(cell) for cell in cells) + " |")

    def write(self) -> None:
        if self.path is not None:
            header = _measured_on(self.load_at_start, _load_average())
            self.path.write_text("\n".join([*header, *self.lines]) + "\n", encoding="utf-8")
            click.echo(f"markdown: {self.path}")


def _ms(stats) -> list[str]:
    """A tick statistic's cells: mean, std, p50, p99, max in ms."""
    return [f"{value:.3f}" for value in (stats.mean, stats.std, stats.p50, stats.p99, stats.max)]


def _load_average() -> str:
    return ", ".join(f"{value:.2f}" for value in os.getloadavg()) if hasattr(os, "getloadavg") else "unknown"


def _measured_on(load_at_start: str, load_at_end: str) -> list[str]:
    """The header of a machine-dependent table: the command, the date, the machine and the commit."""
    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError, StopIteration):  # Linux names the model there
        cpu = next(
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        )

    def git(*args: str) -> str:
        try:
            where = Path(__file__).resolve().parent
            return subprocess.run(["git", *args], cwd=where, capture_output=True, text=True, timeout=10).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    commit = git("rev-parse", "--short=12", "HEAD") or "unknown (not a git checkout)"
    if git("status", "--porcelain", "--untracked-files=no"):
        commit += " with uncommitted changes"
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return [
        f"### `ergsim {shlex.join(sys.argv[1:])}`",
        "",
        f"Measured {when} on {cpu}, {os.cpu_count()} logical cores ({platform.system()} {platform.release()}); "
        f"load average (1, 5, 15 min) {load_at_start} at the start, {load_at_end} at the end; commit {commit}; "
        f"ergsim {__version__}, Python {platform.python_version()}.",
    ]


#: ``ergsim bench --whole``'s scenarios by default: Exp. 1 and Exp. 6 with both body models.
WHOLE_RUN_SCENARIOS = (
    "scenarios/exp1_obstacle_free.yaml",
    "scenarios/exp6_human_follow_reference.yaml",
    "scenarios/exp6_human_follow_reference_capsules.yaml",
)
#: The targets of issue 23 for whole runs with the log written: wall time over the floor of the
#: same run, and real-time factors (the scenario's name prefix: the least real-time factor).
WHOLE_RUN_TARGET_RATIO = 1.3
WHOLE_RUN_TARGET_RTF = {"exp1": 15.0, "exp6": 8.0}
#: The same with the ERG at the control rate (1 kHz, the literal update).
WHOLE_RUN_TARGET_RTF_EVERY_TICK = {"exp1": 3.0}


def _bench_whole(
    scenarios: tuple[Path, ...], overrides: tuple[str, ...], duration: float | None, repeats: int, markdown
) -> None:
    from ergsim.bench import WHOLE_RUN_PARTS, bench_whole_run

    paths = list(scenarios) or [Path(p) for p in WHOLE_RUN_SCENARIOS]
    extra = (*overrides, f"duration={duration:g}") if duration is not None else overrides
    _load(paths, extra, quiet=True)  # bad input stops here, before any run
    load = _load_average()
    click.echo(_measured_on(load, load)[-1])
    click.echo(f"whole runs as `ergsim run` makes them (log written), medians of {repeats} runs each, s")
    summary_rows = []
    for path in paths:
        run = bench_whole_run(path, extra, repeats)
        ticks = max(run.control_ticks, 1)
        click.echo(
            f"{run.scenario} ({run.sim_time:g} s simulated, {run.control_ticks} control ticks, "
            f"{run.erg_ticks} ERG ticks, kernel {run.kernel}):"
        )
        click.echo(f"  {'part':<16}{'s':>8}{'µs/tick':>10}{'share':>8}")
        markdown.table(f"{run.scenario}: part", "s", "µs per control tick", "share of the wall time")
        for part in WHOLE_RUN_PARTS:
            seconds = run.parts[part]
            share = f"{100 * seconds / run.wall:.0f} %"
            click.echo(f"  {part:<16}{seconds:8.3f}{1e6 * seconds / ticks:10.1f}{share:>8}")
            markdown.row(part, f"{seconds:.3f}", f"{1e6 * seconds / ticks:.1f}", share)
        click.echo(
            f"  wall {run.wall:.2f} s (loop {run.loop_wall:.2f} s), floor {run.floor:.3f} s (ERG + physics): "
            f"run / floor {run.ratio:.2f} (loop / floor {run.loop_ratio:.2f}); "
            f"{run.sim_time / run.wall:.2f}x real time ({run.sim_time / run.loop_wall:.2f}x for the loop)"
        )
        click.echo("  start-up: " + ", ".join(f"{stage} {seconds:.3f} s" for stage, seconds in run.startup.items()))
        markdown.row("**wall (start to exit)**", f"{run.wall:.3f}", f"{1e6 * run.wall / ticks:.1f}", "100 %")
        for stage, seconds in run.startup.items():
            markdown.row(f"start-up: {stage}", f"{seconds:.3f}", "", "")
        markdown.row("**floor (ERG + physics)**", f"{run.floor:.3f}", f"{1e6 * run.floor / ticks:.1f}", "")
        summary_rows.append(run)
    markdown.table(
        "scenario",
        "simulated (s)",
        "wall (s)",
        "floor (s)",
        "run / floor",
        f"target ≤ {WHOLE_RUN_TARGET_RATIO}",
        "real-time factor",
        "target",
    )
    for run in summary_rows:
        targets = WHOLE_RUN_TARGET_RTF_EVERY_TICK if run.erg_ticks == run.control_ticks else WHOLE_RUN_TARGET_RTF
        target_rtf = next((v for k, v in targets.items() if run.scenario.startswith(k)), None)
        rtf = run.sim_time / run.wall
        missed = run.ratio / WHOLE_RUN_TARGET_RATIO
        markdown.row(
            run.scenario,
            f"{run.sim_time:g}",
            f"{run.wall:.2f}",
            f"{run.floor:.3f}",
            f"{run.ratio:.2f}",
            "met" if missed <= 1 else f"missed, {missed:.1f}x over",
            f"{rtf:.2f}",
            ""
            if target_rtf is None
            else (
                f"≥ {target_rtf:g}: met"
                if rtf >= target_rtf
                else f"≥ {target_rtf:g}: missed, {target_rtf / rtf:.1f}x short"
            ),
        )


def _bench_log(scenarios: tuple[Path, ...], overrides: tuple[str, ...], duration: float, markdown) -> None:
    from ergsim.log.bench import encoding_costs, run_costs

    paths = list(scenarios) or [Path("scenarios/exp6_human_follow_reference.yaml")]
    loaded = _load(paths, overrides, quiet=True)
    load = _load_average()
    click.echo(_measured_on(load, load)[-1])  # the machine, its load and the commit
    costs = encoding_costs()
    click.echo("log writing, median µs per message (Exp. 6's shapes); older = JSON + Python mcap writer")
    click.echo(f"{'channel':<26}{'this format':>12}{'older':>10}{'older/this':>12}")
    markdown.table("channel", "this format (µs)", "older JSON (µs)", "older / this")
    rates = {"joint_state": "1 kHz", "erg_state": "ERG", "clearance": "ERG", "tf": "ERG, 10 frames"}
    for name, value in costs.protobuf.items():
        old = costs.json.get(name)
        label = f"{name} ({rates[name]})"
        ratio = f"{old / value:.1f}" if old else ""
        click.echo(f"{label:<26}{value:12.2f}{old if old else float('nan'):10.2f}{ratio:>12}")
        markdown.row(label, f"{value:.2f}", f"{old:.2f}" if old else "", ratio)
    for scenario in loaded:
        run = run_costs(scenario, duration)
        medians = {
            "joint state (1 kHz)": run.median("joint_state"),
            "ERG state": run.median("erg_state"),
            "clearance": run.median("clearance"),
            "/tf (ERG rate)": run.median("transforms"),
            "/scene (20 Hz)": run.median("scene"),
        }
        click.echo(f"in a run of {scenario.name} ({run.sim_time:g} s simulated, its log written), median µs per call:")
        click.echo("  " + ", ".join(f"{name} {value:.2f}" for name, value in medians.items()))
        click.echo(
            f"  every channel per 1 kHz tick: {run.amortised_median_us:.2f} µs (calls × medians), "
            f"{run.amortised_mean_us:.2f} µs (all the time spent, preemptions and chunk compression included)"
        )
        click.echo(
            f"  building the messages (medians): /tf {run.build_us['tf']:.2f} µs per ERG tick, "
            f"/scene {run.build_us['scene']:.2f} µs per 20 Hz tick"
        )
        markdown.table(f"in a run of {scenario.name} ({run.sim_time:g} s)", "µs")
        for name, value in medians.items():
            markdown.row(f"{name}, median per call", f"{value:.2f}")
        markdown.row("every channel per 1 kHz tick (calls × medians)", f"{run.amortised_median_us:.2f}")
        markdown.row("every channel per 1 kHz tick (all the time spent)", f"{run.amortised_mean_us:.2f}")
        markdown.row("building /tf, per ERG tick (median)", f"{run.build_us['tf']:.2f}")
        markdown.row("building /scene, per 20 Hz tick (median)", f"{run.build_us['scene']:.2f}")


def _bench_sweeps(cases: int, duration: float, markdown: _BenchMarkdown) -> None:
    import importlib.util

    from ergsim.sweep.bench import bench_sweeps

    executors = ("local", "ray") if importlib.util.find_spec("ray") else ("local",)
    if executors == ("local",):
        click.echo("Ray is not installed (pip install 'ergsim[ray]'): timing the local executor only", err=True)
    click.echo(f"sweep throughput: {cases} cases of {duration:g} s simulated each, no logs")
    result = bench_sweeps(cases, duration, executors)
    click.echo(f"{'executor':<10}{'workers':>8}{'wall s':>9}{'cases/min':>11}{'start s':>9}")
    markdown.table("executor", "workers", "wall time (s)", "cases per minute", "Ray start (s)")
    for timing in result["timings"]:
        click.echo(
            f"{timing.executor:<10}{timing.workers:>8}{timing.wall_s:>9.1f}"
            f"{timing.cases_per_minute:>11.1f}{timing.startup_s:>9.1f}"
        )
        start = f"{timing.startup_s:.1f}" if timing.executor == "ray" else "–"
        markdown.row(timing.executor, timing.workers, f"{timing.wall_s:.1f}", f"{timing.cases_per_minute:.0f}", start)
    markdown.table("one-tick cases", "local (s per case)", "ray (s per case)", "Ray's overhead (s per case)")
    for workers, overhead in result["overhead"].items():
        click.echo(
            f"one-tick cases, {workers} worker(s): local {overhead['local_s_per_case']:.3f} s/case, "
            f"ray {overhead['ray_s_per_case']:.3f} s/case, Ray's overhead "
            f"{overhead['ray_overhead_s_per_case']:+.3f} s/case"
        )
        markdown.row(
            f"{workers} worker(s)",
            f"{overhead['local_s_per_case']:.3f}",
            f"{overhead['ray_s_per_case']:.3f}",
            f"{overhead['ray_overhead_s_per_case']:+.3f}",
        )


@main.command()
@click.option("-n", "--scenes", type=click.IntRange(min=1), default=20, show_default=True, help="Random scenes.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the first scene.")
@click.option(
    "--kind",
    type=click.Choice(["static", "limits"]),
    default="static",
    show_default=True,
    help="static: random obstacles across the path; limits: no obstacle, references at and beyond the joint "
    "range and long fast moves with random payloads and gains (are Franka's limits ever exceeded?).",
)
@click.option(
    "--terminal",
    type=click.Choice(["both", "default", "paper"]),
    default="both",
    show_default=True,
    help="Terminal sets: default = [energy, clearance, joint_range, speed], paper = [energy], both = compare them.",
)
@click.option(
    "--plant",
    type=click.Choice(["ideal", "identified", "both"]),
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
    type=click.Choice(["both", "capsules", "segments"]),
    default="both",
    show_default=True,
    help="The ERG's body: capsules = robot.link_radii: panda (ergsim's), segments = none (the paper's), both.",
)
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True, help="Runs at once.")
@click.option("--executor", type=click.Choice(["local", "ray"]), default="local", show_default=True)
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
def campaign(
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
):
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
    import ergsim
    from ergsim import campaign as campaigns
    from ergsim.outputs import OutputError, prepare_output
    from ergsim.sweep.command import execute, prepare_folder
    from ergsim.sweep.engine import SweepRun
    from ergsim.sweep.runner import RunOptions

    terminals = ["paper", "default"] if terminal == "both" else [terminal]
    models = ["segments", "capsules"] if model == "both" else [model]
    plants = ["ideal", "identified"] if plant == "both" else [plant]
    if address is not None and executor != "ray":
        _fail("--address is for --executor ray")
    if kind == "limits":
        options = RunOptions(logs="none", version=ergsim.__version__)
        run = SweepRun(executor, jobs, address, resume)
        configs = tuple(str(path.resolve()) for path in includes)
        _limits_campaign(
            scenes, seed, terminals, plants, configs, overrides, output, case_seed, options, run, quiet, force, resume
        )
        return
    if overrides or includes:
        _fail("--set and --include are for --kind limits")
    if case_seed is not None:
        try:
            prepare_output(output, "campaign", force)
        except OutputError as error:
            _fail(str(error))
        _campaign_case(case_seed, terminals, models, output)
        return
    prepare_folder(output, "campaign", resume, force)
    seeds = list(range(seed, seed + scenes))
    cases = campaigns.sweep_cases(seeds, terminals, models)
    title = f"campaign: {scenes} scene(s) x {len(terminals)} terminal set(s) x {len(models)} body model(s)"
    manifest = {
        "name": "campaign",
        "description": f"campaign: {scenes} random static scenes from seed {seed}",
        "scenes": scenes,
        "first_seed": seed,
        "ergsim": ergsim.__version__,
        "axes": ["zeta", "terminal", "model", "erg_rate", "seed"],
        "metrics": ["max_violation", "min_clearance", "max_mesh_violation", "time_to_reach_s"],
    }
    options = RunOptions(logs="none", version=ergsim.__version__)
    run = SweepRun(executor, jobs, address, resume)
    results = execute(cases, options, output, run, title=title, manifest=manifest, quiet=quiet, derive=campaigns.derive)
    rows = campaigns.table(results)
    paired = {m: campaigns.paired_time_cost(results, model=m) for m in models} if len(terminals) == 2 else {}
    text = _campaign_table(rows, scenes, seed, paired)
    (output / "table.md").write_text(text + "\n")
    click.echo(text)
    problems = campaigns.failures(results)
    for problem in problems:
        click.echo(problem, err=True)
    sys.exit(EXIT_FAILED if problems else EXIT_OK)


def _limits_campaign(
    scenes: int,
    seed: int,
    terminals: list[str],
    plants: list[str],
    includes: tuple[str, ...],
    overrides: tuple[str, ...],
    output: Path,
    case_seed: int | None,
    options,
    run,
    quiet: bool,
    force: bool,
    resume: bool,
) -> None:
    """``ergsim campaign --kind limits``: the limits scenes as a sweep, their table and verdict."""
    import ergsim
    from ergsim import limits_campaign as limits
    from ergsim.outputs import OutputError, prepare_output
    from ergsim.scenario import ScenarioError
    from ergsim.sweep.command import execute, prepare_folder

    if case_seed is not None:
        try:
            prepare_output(output, "campaign", force)
        except OutputError as error:
            _fail(str(error))
        _limits_case(case_seed, terminals, plants, includes, overrides, output)
        return
    seeds = list(range(seed, seed + scenes))
    try:  # every scene validated before anything is written
        cases = limits.sweep_cases(seeds, terminals, plants, overrides, includes)
    except ScenarioError as error:
        _bad_input(error)
    prepare_folder(output, "campaign", resume, force)
    title = f"limits campaign: {scenes} scene(s) x {len(terminals)} terminal set(s) x {len(plants)} plant(s)"
    manifest = {
        "name": "campaign",
        "description": f"limits campaign: {scenes} random scenes from seed {seed}",
        "kind": "limits",
        "scenes": scenes,
        "first_seed": seed,
        "includes": list(includes),
        "overrides": list(overrides),
        "ergsim": ergsim.__version__,
        "axes": ["shape", "terminal", "plant", "erg_rate", "gain_scale", "payload_mass", "seed"],
        "metrics": [f"max_violation.{limit}" for limit in limits.LIMIT_TOLERANCES] + ["time_to_reach_s"],
    }
    results = execute(cases, options, output, run, title=title, manifest=manifest, quiet=quiet, derive=limits.derive)
    text = _limits_campaign_table(limits.table(results), scenes, seed, results, terminals, plants)
    (output / "table.md").write_text(text + "\n")
    click.echo(text)
    problems = limits.failures(results)
    for problem in problems:
        click.echo(problem, err=True)
    sys.exit(EXIT_FAILED if problems else EXIT_OK)


def _limits_campaign_table(
    rows: list[dict], scenes: int, seed: int, results: list[dict], terminals: list[str], plants: list[str]
) -> str:
    from ergsim import campaign as campaigns
    from ergsim import limits_campaign as limits

    units = {"torque": "Nm", "joint_position": "rad", "joint_velocity": "rad/s", "ee_linear_velocity": "m/s"}
    names = list(limits.LIMIT_TOLERANCES)
    header = (
        "| plant | terminal set | runs | "
        + " | ".join(
            f"{name} > {limits.LIMIT_TOLERANCES[name]:g} (runs, worst {units.get(name, 'rad/s')})" for name in names
        )
        + " | runs with reflexes (reflexes) | reached | time to reach, median / p90 (s) | failed |"
    )
    lines = [f"Limits campaign: {scenes} scenes from seed {seed}.", "", header, "|" + " --- |" * (len(names) + 7)]
    for row in rows:
        cells = " | ".join(f"{row[f'{name}_runs']} ({row[f'{name}_worst']:.4g})" for name in names)
        lines.append(
            f"| {row['plant']} | {row['sets']} | {row['runs']} | {cells} | {row['reflex_runs']} ({row['reflexes']}) "
            f"| {row['reached']} | {row['median_time_to_reach_s']:.2f} / {row['p90_time_to_reach_s']:.2f} "
            f"| {row['failed']} |"
        )
    if len(terminals) == 2:
        for plant in plants:
            pair = campaigns.paired_time_cost(results, group=("plant", plant))
            if pair["scenes"]:
                lines += [
                    "",
                    f"Same scenes ({plant} plant), ergsim's default set against [energy]: of {pair['scenes']} scenes "
                    f"both reached {pair['both_reached']}, taking a median {pair['median_extra_time_s']:+.2f} s longer "
                    f"(90th percentile {pair['p90_extra_time_s']:+.2f} s; "
                    f"median ratio {pair['median_time_ratio']:.2f}); "
                    f"{pair['only_default_reached']} reached only with the default set, "
                    f"{pair['only_paper_reached']} only with the paper's.",
                ]
    return "\n".join(lines)


def _limits_case(
    case_seed: int,
    terminals: list[str],
    plants: list[str],
    includes: tuple[str, ...],
    overrides: tuple[str, ...],
    output: Path,
) -> None:
    """Write one limits case's scenario files and run them with logs, so they can be plotted."""
    import yaml as yaml_module

    from ergsim import limits_campaign as limits
    from ergsim.logged_run import run_scenario
    from ergsim.outputs import OutputError
    from ergsim.scenario import ScenarioError, load_scenario

    case = limits.generate(case_seed)
    for terminal, plant in ((t, p) for p in plants for t in terminals):
        name = f"limits_case_{case_seed}_{terminal}_{plant}"
        path = output / f"{name}.yaml"
        if path.exists() and not _read_head(path).startswith("# ergsim campaign case"):
            _fail(f"{path}: exists and was not written by ergsim campaign; choose another -o")
        document = case.scenario(limits.TERMINAL_SETS[terminal], plant, name, includes)
        path.write_text("# ergsim campaign case\n" + yaml_module.safe_dump(document, sort_keys=False))
        try:
            result = run_scenario(load_scenario(path, overrides), output)
        except OutputError as error:
            _fail(str(error))
        except ScenarioError as error:
            _bad_input(error)
        _report(result, quiet=False, show_checks=False)
        if result.status == "interrupted" or result.stop_requested:
            click.echo("interrupted: log and summary finalised", err=True)
            sys.exit(EXIT_INTERRUPTED)


def _campaign_table(rows: list[dict], scenes: int, seed: int, paired: dict[str, dict] | None = None) -> str:
    header = (
        "| body model | terminal set | runs | violations > 0.5 mm (model) | worst (mm) | mesh violations > 0.5 mm "
        "| worst mesh (mm) | reached | median time to reach (s) | median Δ = 0 share | runs with limit violations "
        "| failed |"
    )
    lines = [f"Campaign: {scenes} scenes from seed {seed}.", "", header, "|" + " --- |" * 12]
    for row in rows:
        lines.append(
            f"| {row['model']} | {row['sets']} | {row['runs']} | {row['violations']} | {row['worst_violation_mm']:.2f} "
            f"| {row['mesh_violations']} | {row['worst_mesh_violation_mm']:.2f} "
            f"| {row['reached']} | {row['median_time_to_reach_s']:.2f} | {row['median_dsm_zero_fraction']:.3f} "
            f"| {row['limit_violations']} | {row['failed']} |"
        )
    for model, pair in (paired or {}).items():
        if not pair["scenes"]:
            continue
        lines += [
            "",
            f"Same scenes ({model}), ergsim's default set against [energy]: of {pair['scenes']} scenes both reached "
            f"{pair['both_reached']}, taking a median {pair['median_extra_time_s']:+.2f} s longer "
            f"(90th percentile {pair['p90_extra_time_s']:+.2f} s; median ratio {pair['median_time_ratio']:.2f}); "
            f"{pair['only_default_reached']} reached only with the default set, "
            f"{pair['only_paper_reached']} only with the paper's.",
        ]
    return "\n".join(lines)


def _read_head(path: Path) -> str:
    """The start of a file ergsim may overwrite ("" if it is not a regular file: never blocks)."""
    from ergsim import files

    try:
        return files.read_bytes(path, "scenario", head=64).decode("utf-8", "replace")
    except files.FileRefused:
        return ""


def _campaign_case(case_seed: int, terminals: list[str], models: list[str], output: Path) -> None:
    """Write one case's scenario files and run them with logs, so they can be plotted."""
    import yaml as yaml_module

    from ergsim import campaign as campaigns
    from ergsim.logged_run import run_scenario
    from ergsim.outputs import OutputError
    from ergsim.scenario import load_scenario

    case = campaigns.generate(case_seed)
    for terminal, model in ((t, m) for m in models for t in terminals):
        name = f"case_{case_seed}_{terminal}" if len(models) == 1 else f"case_{case_seed}_{terminal}_{model}"
        path = output / f"{name}.yaml"
        if path.exists() and not _read_head(path).startswith("# ergsim campaign case"):
            _fail(f"{path}: exists and was not written by ergsim campaign; choose another -o")
        document = case.scenario(campaigns.TERMINAL_SETS[terminal], name, model)
        path.write_text("# ergsim campaign case\n" + yaml_module.safe_dump(document, sort_keys=False))
        try:
            result = run_scenario(load_scenario(path), output)
        except OutputError as error:
            _fail(str(error))
        _report(result, quiet=False, show_checks=False)
        if result.status == "interrupted" or result.stop_requested:
            click.echo("interrupted: log and summary finalised", err=True)
            sys.exit(EXIT_INTERRUPTED)


@main.command()
@click.argument("sweep_file", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "-o", "--output", type=click.Path(path_type=Path, file_okay=False), default=DEFAULT_OUTPUT, show_default=True,
    help="Output root; the sweep writes into OUTPUT/<sweep name>/.",
)  # fmt: skip
@click.option("--executor", type=click.Choice(["local", "ray"]), default="local", show_default=True)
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
def sweep(
    sweep_file: Path,
    output: Path,
    executor: str,
    jobs: int,
    address: str | None,
    resume: bool,
    force: bool,
    dry_run: bool,
    quiet: bool,
):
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
    from ergsim.sweep.command import sweep_command
    from ergsim.sweep.engine import SweepRun

    if address is not None and executor != "ray":
        _fail("--address is for --executor ray")
    sweep_command(sweep_file, output, SweepRun(executor, jobs, address, resume), quiet, force, dry_run)


@main.command()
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
def compare(
    scenarios: tuple[Path, ...],
    methods: str,
    overrides: tuple[str, ...],
    scenes: int,
    seed: int,
    jobs: int,
    output: Path,
    resume: bool,
    force: bool,
    quiet: bool,
    bench: bool,
    bench_duration: float | None,
    bench_scenes: int,
):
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
      ergsim plot outputs/compare/logs/exp3_wall_with_dsm_*/*.mcap --figure safety_comparison
    """
    from ergsim.compare import compare_command

    sys.exit(
        compare_command(
            list(scenarios), methods, overrides, output, jobs, scenes, seed, resume, force, quiet,
            bench, bench_duration, bench_scenes,
        )
    )  # fmt: skip


@main.command()
@click.argument("log", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--ros2",
    "ros2_dir",
    required=True,
    type=click.Path(path_type=Path, file_okay=False),
    help="Write a ROS 2 bag (rosbag2: metadata.yaml and an MCAP file) into this new folder.",
)
def export(log: Path, ros2_dir: Path):
    """Export a run log (either format) as a ROS 2 bag: joint states, /tf, /robot_description,
    markers, the ERG's state and clearances (ergsim_msgs), the events (/rosout).

    \b
    Examples:
      ergsim export outputs/exp6_human_follow_reference/exp6_human_follow_reference.mcap --ros2 outputs/exp6_bag
    """
    from ergsim.log.export import export_ros2

    try:
        result = export_ros2(log, ros2_dir)
    except ErgsimError as error:  # the folder exists, the log cannot be read
        _fail(str(error))
    for note in result.notes:
        click.echo(f"note: {note}", err=True)
    counts = ", ".join(f"{topic} {n}" for topic, n in result.counts.items())
    click.echo(f"{result.path}: a ROS 2 bag of {sum(result.counts.values())} messages ({counts})")


def entry() -> None:
    """Console entry point: library errors that escape become exit code 2 with their message;
    SIGTERM is handled as Ctrl-C (runs stop at a tick's end with finalised logs, exit 130)."""
    from ergsim.jobs import terminate_as_interrupt

    signal.signal(signal.SIGTERM, terminate_as_interrupt)
    try:
        main()
    except ErgsimError as error:
        _fail(str(error))


if __name__ == "__main__":
    entry()
