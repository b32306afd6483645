"""What ``ergsim bench`` reports: its console lines and its Markdown tables, built here from the
benches' results; the command line (:mod:`ergsim.cli.bench`) prints the lines as they come
(``Report.say`` calls its sink) and writes the tables (``--markdown``) headed by
:func:`measured_on`: the command, the machine, its load and the commit."""

from __future__ import annotations

import contextlib
import datetime
import os
import platform
import shlex
import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ergsim import __version__
from ergsim.bench import PARTS, WHOLE_RUN_PARTS, bench_scenario, bench_whole_run, floor_ms
from ergsim.bench.log import encoding_costs, run_costs
from ergsim.bench.sweeps import bench_sweeps
from ergsim.scenario import Scenario
from ergsim.summary import TickStats
from ergsim.tables import markdown_lines, markdown_row


@dataclass
class Report:
    """Console lines (each handed to ``sink`` as soon as it is said) and Markdown tables."""

    sink: Callable[[str], None] = print
    lines: list[str] = field(default_factory=list)
    markdown: list[str] = field(default_factory=list)
    load_at_start: str = field(default_factory=lambda: load_average())

    def say(self, line: str) -> None:
        self.lines.append(line)
        self.sink(line)

    def table(self, *columns: str) -> None:
        """Start a Markdown table of ``columns``; :meth:`row` adds its rows."""
        self.markdown += ["", *markdown_lines(columns)]

    def row(self, *cells: object) -> None:
        self.markdown.append(markdown_row(cells))

    def page(self) -> str:
        """The Markdown tables headed by :func:`measured_on` (the load now is the end's)."""
        return "\n".join([*measured_on(self.load_at_start, load_average()), *self.markdown]) + "\n"


def load_average() -> str:
    """The machine's load average (1, 5, 15 min), ``"unknown"`` where the system has none."""
    return ", ".join(f"{value:.2f}" for value in os.getloadavg()) if hasattr(os, "getloadavg") else "unknown"


def measured_on(load_at_start: str, load_at_end: str) -> list[str]:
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


def _ms(stats: TickStats) -> list[str]:
    """A tick statistic's cells: mean, std, p50, p99, max in ms."""
    return [f"{value:.3f}" for value in (stats.mean, stats.std, stats.p50, stats.p99, stats.max)]


#: The console's layer column: wide enough for ``native, one thread``.
LAYER_WIDTH = 20


def layers(report: Report, plan: Sequence[tuple[int, str | None, dict[str, Scenario]]], kernels: list[str],
           duration: float | None) -> None:  # fmt: skip
    """Each scenario's safety layer timed (``plan``: (scenario index, layer, the scenario loaded
    per kernel), validated beforehand): a line per part, the floor for the ERG, the loop's figures.
    With both kernels the compiled one is also timed on one thread (its speculative acceptance
    rollout off), beside it in the same run, with the ratio and the speculation's counters."""
    report.say(
        f"{'scenario':<28}{'layer':<{LAYER_WIDTH}}{'part':<12}{'mean':>8}{'std':>8}{'p50':>8}{'p99':>8}{'max':>8}"
        "  ms per tick"
    )
    report.table("scenario", "layer", "part", "mean (ms)", "std (ms)", "p50 (ms)", "p99 (ms)", "max (ms)")
    loops: list[tuple[Any, ...]] = []
    independent: list[tuple[Any, ...]] = []
    speculation: list[tuple[Any, ...]] = []
    for _, _, runs in plan:
        scenario = runs[kernels[0]]
        if scenario.safety_method == "none":
            continue
        chosen = kernels if scenario.safety_method == "erg" else kernels[:1]
        _layer(report, scenario, runs, chosen, duration, loops, independent, speculation)
        floor = floor_ms(scenario)
        if floor is not None:
            stats = TickStats.of(floor)
            report.say(
                f"{'':<28}{'floor':<{LAYER_WIDTH}}{'100 steps':<12}{stats.mean:8.3f}{stats.std:8.3f}{stats.p50:8.3f}"
                f"{stats.p99:8.3f}{stats.max:8.3f}  bare aba + gravity rollout, C++"
            )
            report.row("", "floor", "100 steps of gravity + aba, C++", *_ms(stats))
    report.table(
        "scenario", "layer", "ticks", "simulated (s)", "wall time (s)", "real-time factor, no log", "layer rate (Hz)"
    )
    for loop in loops:
        report.row(*loop)
    report.table(
        "scenario",
        "kernel",
        "ERG ticks",
        "full steps onto q_r with ρ_rep = 0 (acceptance rollout independent of Δ)",
        "share",
    )
    for row in independent:
        report.row(*row)
    if speculation:
        report.table(
            "scenario",
            "kernel",
            "ERG ticks",
            "speculative acceptance rollout used",
            "discarded",
            "needed before the second thread began it",
        )
        for row in speculation:
            report.row(*row)


def _layer(
    report: Report,
    scenario: Scenario,
    runs: dict[str, Scenario],
    kernels: list[str],
    duration: float | None,
    loops: list[tuple[Any, ...]],
    independent: list[tuple[Any, ...]],
    speculation: list[tuple[Any, ...]],
) -> None:
    """The lines of one scenario and layer (both kernels and their ratio for the ERG's ``both``,
    and the compiled kernel on one thread, its ratio to the speculative one); each run's loop
    figures appended to ``loops``, for the ERG its full steps onto q_r (acceptance rollouts
    independent of Δ) to ``independent`` and the compiled kernel's speculation counters to
    ``speculation``."""
    results = {}
    # (the key of the results, the kernel, the speculation on): the one-thread row beside both
    variants = [(k, k, True) for k in kernels]
    if len(kernels) == 2 and runs[kernels[0]].safety_method == "erg":
        variants.append(("one thread", "native", False))
    for key, k, speculative in variants:
        result = bench_scenario(runs[k], duration, speculative_safeguard=speculative)
        results[key] = result
        if not len(result.ticks_ms["total"]):
            what = "ERG" if result.method == "erg" else result.method
            report.say(f"{scenario.name:<28}{result.label:<12}no {what} tick in {result.sim_time:g} s")
            continue
        shown = [part for part in PARTS if result.stats(part) is not None]
        for part in shown:
            stats = result.stats(part)
            assert stats is not None
            label = scenario.name if part == shown[0] and key == kernels[0] else ""
            layer_label = result.label if part == shown[0] else ""
            report.say(
                f"{label:<28}{layer_label:<{LAYER_WIDTH}}{part:<12}{stats.mean:8.3f}{stats.std:8.3f}{stats.p50:8.3f}"
                f"{stats.p99:8.3f}{stats.max:8.3f}"
            )
            report.row(label, layer_label, part, *_ms(stats))
        ticks = len(result.ticks_ms["total"])
        loops.append(
            (scenario.name, result.label, ticks, f"{result.sim_time:g}", f"{result.wall_time:.2f}")
            + (f"{result.sim_time / result.wall_time:.2f}", f"{result.rate_hz:g}")
        )
        total = result.stats("total")
        assert total is not None
        load = total.mean * result.rate_hz / 1e3
        report.say(
            f"{'':<40}{ticks} ticks at {result.rate_hz:g} Hz ({load:.3f} s of layer per simulated s), "
            f"{result.sim_time:g} s simulated in {result.wall_time:.2f} s "
            f"({result.sim_time / result.wall_time:.2f}x real time)"
        )
        if result.method == "erg":
            onto = int(result.onto_target.sum())
            report.say(
                f"{'':<40}{onto} ticks ({100 * onto / ticks:.0f} %) accepted a full step onto q_r with ρ_rep = 0: "
                "their acceptance rollout did not depend on the prediction"
            )
            if key == k:  # the same ticks as the one-thread run: counted once
                independent.append((scenario.name, result.kernel, ticks, onto, f"{100 * onto / ticks:.0f} %"))
        if result.speculation and result.speculative:  # (the one-thread run counts none)
            counts = result.speculation
            used = counts["used"]
            report.say(
                f"{'':<40}{used} ticks ({100 * used / ticks:.0f} %) used the acceptance rollout of q_r run on the "
                f"second thread, {counts['discarded']} discarded it, {counts['unstarted']} needed it before "
                "that thread began it"
            )
            speculation.append((scenario.name, result.label, ticks, used, counts["discarded"], counts["unstarted"]))
    timed = all(len(r.ticks_ms["total"]) for r in results.values())
    if {"python", "native"} <= set(results) and timed:
        _ratios(report, results["python"], results["native"], ("nf", "prediction", "safeguard", "total"), ".1f")
    if "one thread" in results and timed:
        _ratios(report, results["one thread"], results["native"], ("prediction", "safeguard", "total"), ".2f")
        _speculated_ticks(report, results["native"], results["one thread"])


def _speculated_ticks(report: Report, speculative, one_thread) -> None:
    """The ticks whose safeguard used the speculative rollout, timed with it and on one thread:
    the same ticks (both runs compute them bit for bit alike), so their totals compare tick by tick."""
    used = speculative.speculated
    if len(used) != len(one_thread.ticks_ms["total"]) or not used.any():
        return
    with_it = TickStats.of(speculative.ticks_ms["total"][used])
    without = TickStats.of(one_thread.ticks_ms["total"][used])
    report.say(
        f"{'':<40}the {int(used.sum())} ticks that used it: total p50 {with_it.p50:.3f} ms (mean {with_it.mean:.3f}), "
        f"the same ticks on one thread p50 {without.p50:.3f} ms (mean {without.mean:.3f})"
    )
    report.row("", "native, its speculated ticks", "total", *_ms(with_it))
    report.row("", "native, one thread, the same ticks", "total", *_ms(without))


def _ratios(report: Report, slow_run, fast_run, parts: tuple[str, ...], digits: str) -> None:
    """The lines and rows ``slow / fast`` of each part's mean and p50 (ratios > 1: ``fast`` is faster)."""
    what = f"{slow_run.label} / {fast_run.label}"
    for part in parts:
        fast, slow = fast_run.stats(part), slow_run.stats(part)
        assert fast is not None and slow is not None
        ratio = [a / b if b > 0 else float("nan") for a, b in ((slow.mean, fast.mean), (slow.p50, fast.p50))]
        cells = [format(value, digits) for value in ratio]
        report.say(f"{'':<28}{'ratio':<{LAYER_WIDTH}}{part:<12}{cells[0]:>8}{'':8}{cells[1]:>8}  {what}")
        report.row("", what, part, cells[0], "", cells[1], "", "")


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


def whole_runs(report: Report, paths: Sequence[Path], overrides: tuple[str, ...], repeats: int) -> None:
    """Whole runs as ``ergsim run`` makes them (each in a fresh process, the scenarios validated
    beforehand): wall time per part, the floor, their ratio and the real-time factor against
    their targets."""
    load = load_average()
    report.say(measured_on(load, load)[-1])
    report.say(f"whole runs as `ergsim run` makes them (log written), medians of {repeats} runs each, s")
    summary_rows = []
    for path in paths:
        run = bench_whole_run(path, overrides, repeats)
        ticks = max(run.control_ticks, 1)
        report.say(
            f"{run.scenario} ({run.sim_time:g} s simulated, {run.control_ticks} control ticks, "
            f"{run.erg_ticks} ERG ticks, kernel {run.kernel}):"
        )
        report.say(f"  {'part':<16}{'s':>8}{'µs/tick':>10}{'share':>8}")
        report.table(f"{run.scenario}: part", "s", "µs per control tick", "share of the wall time")
        for part in WHOLE_RUN_PARTS:
            seconds = run.parts[part]
            share = f"{100 * seconds / run.wall:.0f} %"
            report.say(f"  {part:<16}{seconds:8.3f}{1e6 * seconds / ticks:10.1f}{share:>8}")
            report.row(part, f"{seconds:.3f}", f"{1e6 * seconds / ticks:.1f}", share)
        report.say(
            f"  wall {run.wall:.2f} s (loop {run.loop_wall:.2f} s), floor {run.floor:.3f} s (ERG + physics): "
            f"run / floor {run.ratio:.2f} (loop / floor {run.loop_ratio:.2f}); "
            f"{run.sim_time / run.wall:.2f}x real time ({run.sim_time / run.loop_wall:.2f}x for the loop)"
        )
        report.say("  start-up: " + ", ".join(f"{stage} {seconds:.3f} s" for stage, seconds in run.startup.items()))
        report.row("**wall (start to exit)**", f"{run.wall:.3f}", f"{1e6 * run.wall / ticks:.1f}", "100 %")
        for stage, seconds in run.startup.items():
            report.row(f"start-up: {stage}", f"{seconds:.3f}", "", "")
        report.row("**floor (ERG + physics)**", f"{run.floor:.3f}", f"{1e6 * run.floor / ticks:.1f}", "")
        summary_rows.append(run)
    report.table(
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
        report.row(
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


def log_costs(report: Report, scenarios: Sequence[Scenario], duration: float) -> None:
    """What writing the log costs: per message in both formats, then per call in a run of each scenario."""
    load = load_average()
    report.say(measured_on(load, load)[-1])  # the machine, its load and the commit
    costs = encoding_costs()
    report.say(
        "log writing, median µs per message (Exp. 6's shapes): this format with the compiled block and "
        "encoders, with its Python path alone, and the older JSON + Python mcap writer"
    )
    rates = {
        "joint_state": "1 kHz",
        "joint_state_queued": "1 kHz, blocks of 10",
        "erg_state": "ERG",
        "clearance": "ERG",
        "tf": "ERG, 10 frames",
    }
    width = 2 + max(len(f"{name} ({rate})") for name, rate in rates.items())
    report.say(
        f"{'channel':<{width}}{'compiled':>10}{'Python':>9}{'older':>9}{'Python/compiled':>17}{'older/compiled':>16}"
    )
    report.table(
        "channel", "compiled (µs)", "Python path (µs)", "older JSON (µs)", "Python / compiled", "older / compiled"
    )
    for name, value in costs.protobuf.items():
        python, old = costs.python[name], costs.json.get(name)
        label = f"{name} ({rates[name]})"
        ratios = f"{python / value:.1f}", f"{old / value:.1f}" if old else ""
        older = old if old else float("nan")
        report.say(f"{label:<{width}}{value:10.2f}{python:9.2f}{older:9.2f}{ratios[0]:>17}{ratios[1]:>16}")
        report.row(label, f"{value:.2f}", f"{python:.2f}", f"{old:.2f}" if old else "", *ratios)
    for scenario in scenarios:
        runs = {"compiled": run_costs(scenario, duration), "Python path": run_costs(scenario, duration, compiled=False)}
        medians = {
            path: {
                "joint state queued (1 kHz)": run.median("queue_joint_state"),
                "ERG state, with the queued joint states": run.median("erg_state"),
                "clearance": run.median("clearance"),
                "/tf (ERG rate)": run.median("transforms"),
                "/scene (20 Hz)": run.median("scene"),
            }
            for path, run in runs.items()
        }
        run, python = runs["compiled"], runs["Python path"]
        report.say(f"in a run of {scenario.name} ({run.sim_time:g} s simulated, its log written), median µs per call:")
        for path, values in medians.items():
            report.say(f"  {path}: " + ", ".join(f"{name} {value:.2f}" for name, value in values.items()))
        for path, each in runs.items():
            report.say(
                f"  every channel per 1 kHz tick, {path}: {each.amortised_median_us:.2f} µs (calls × medians), "
                f"{each.amortised_mean_us:.2f} µs (all the time spent, preemptions and chunk compression included)"
            )
        report.say(
            f"  Python path / compiled: {python.amortised_median_us / run.amortised_median_us:.2f} (calls × medians), "
            f"{python.amortised_mean_us / run.amortised_mean_us:.2f} (all the time spent)"
        )
        report.say(
            f"  building the messages (medians): /tf {run.build_us['tf']:.2f} µs per ERG tick, "
            f"/scene {run.build_us['scene']:.2f} µs per 20 Hz tick"
        )
        report.table(f"in a run of {scenario.name} ({run.sim_time:g} s)", "compiled (µs)", "Python path (µs)")
        for name, value in medians["compiled"].items():
            report.row(f"{name}, median per call", f"{value:.2f}", f"{medians['Python path'][name]:.2f}")
        report.row(
            "every channel per 1 kHz tick (calls × medians)",
            f"{run.amortised_median_us:.2f}",
            f"{python.amortised_median_us:.2f}",
        )
        report.row(
            "every channel per 1 kHz tick (all the time spent)",
            f"{run.amortised_mean_us:.2f}",
            f"{python.amortised_mean_us:.2f}",
        )
        report.row("building /tf, per ERG tick (median)", f"{run.build_us['tf']:.2f}", "")
        report.row("building /scene, per 20 Hz tick (median)", f"{run.build_us['scene']:.2f}", "")


def sweeps(report: Report, cases: int, duration: float, executors: tuple[str, ...]) -> None:
    """Sweep throughput per executor and worker count, and Ray's overhead per case."""
    report.say(f"sweep throughput: {cases} cases of {duration:g} s simulated each, no logs")
    result = bench_sweeps(cases, duration, executors)
    report.say(f"{'executor':<10}{'workers':>8}{'wall s':>9}{'cases/min':>11}{'start s':>9}")
    report.table("executor", "workers", "wall time (s)", "cases per minute", "Ray start (s)")
    for timing in result["timings"]:
        report.say(
            f"{timing.executor:<10}{timing.workers:>8}{timing.wall_s:>9.1f}"
            f"{timing.cases_per_minute:>11.1f}{timing.startup_s:>9.1f}"
        )
        start = f"{timing.startup_s:.1f}" if timing.executor == "ray" else "–"
        report.row(timing.executor, timing.workers, f"{timing.wall_s:.1f}", f"{timing.cases_per_minute:.0f}", start)
    report.table("one-tick cases", "local (s per case)", "ray (s per case)", "Ray's overhead (s per case)")
    for workers, overhead in result["overhead"].items():
        report.say(
            f"one-tick cases, {workers} worker(s): local {overhead['local_s_per_case']:.3f} s/case, "
            f"ray {overhead['ray_s_per_case']:.3f} s/case, Ray's overhead "
            f"{overhead['ray_overhead_s_per_case']:+.3f} s/case"
        )
        report.row(
            f"{workers} worker(s)",
            f"{overhead['local_s_per_case']:.3f}",
            f"{overhead['ray_s_per_case']:.3f}",
            f"{overhead['ray_overhead_s_per_case']:+.3f}",
        )
