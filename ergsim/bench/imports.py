"""What ``ergsim run`` imports (``ergsim bench --imports``): Python's own import timer, never asserted.

Each measurement is a fresh interpreter running ``ergsim run SCENARIO`` to its first ERG tick
with ``python -X importtime`` (every import of the run, also those deferred to the command or the
run, until the process ends); the figure is the sum of the modules' own import times (their
``self`` column), the median over the repeats, and that sum per package (third-party packages by
their top-level name, ergsim's by subpackage), the largest first. PyBullet's own line is missing:
``ergsim._pybullet`` imports it with standard error pointed at /dev/null (its build-time banner),
and the timer's line goes there too. The run's other start-up stages (the scenario validated,
the world built, PyBullet loaded) are ``ergsim bench --whole``'s.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ergsim.bench.report import Report, load_average, measured_on

#: A line of ``-X importtime``'s report: self µs, cumulative µs, the module (indented by depth).
_LINE = re.compile(r"import time:\s+(\d+) \|\s+\d+ \| *(\S+)")


@dataclass(frozen=True)
class ImportTimes:
    """The imports of one scenario's run: each repeat's total (ms) and, for the repeat of median
    total, the time per package (ms), largest first."""

    scenario: str
    totals_ms: list[float]
    packages_ms: dict[str, float]

    @property
    def median_ms(self) -> float:
        return float(np.median(self.totals_ms))


def package_of(module: str) -> str:
    """The package a module's import time is counted under: its top-level package, and for
    ergsim's own modules the subpackage (``ergsim.scenario``, ``ergsim.log``, ...)."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "ergsim" and len(parts) > 1 else parts[0]


def parse(report: str) -> tuple[float, dict[str, float]]:
    """The total import time (ms, the sum of the modules' own times) of a ``python -X importtime``
    report (its standard error) and that sum per package (:func:`package_of`), largest first."""
    total_us, packages = 0, {}
    for line in report.splitlines():
        match = _LINE.match(line)
        if match:
            own = int(match[1])
            total_us += own
            package = package_of(match[2])
            packages[package] = packages.get(package, 0) + own
    return total_us / 1e3, {name: us / 1e3 for name, us in sorted(packages.items(), key=lambda item: -item[1])}


def import_times(scenario: Path, period: float, repeats: int, cwd: Path | None = None) -> ImportTimes:
    """Run ``ergsim run scenario`` for ``period`` s (to its first ERG tick) ``repeats`` times in fresh
    interpreters under ``-X importtime``; RuntimeError if a run fails."""
    runs = []
    with tempfile.TemporaryDirectory(prefix="ergsim-imports-") as out:
        argv = ["ergsim", "run", str(scenario), "--set", f"duration={period!r}", "-o", out, "--quiet", "--force"]
        code = f"import sys; sys.argv = {argv!r}; from ergsim.cli import main; main()"
        for _ in range(repeats):
            done = subprocess.run(
                [sys.executable, "-X", "importtime", "-c", code],
                cwd=cwd,
                env=dict(os.environ, PYTHONWARNINGS="ignore"),
                capture_output=True,
                text=True,
                check=False,
            )
            if done.returncode != 0:
                errors = [line for line in done.stderr.splitlines() if not line.startswith("import time:")]
                raise RuntimeError(f"{scenario}: the run failed (exit code {done.returncode}): {errors[-3:]}")
            runs.append(parse(done.stderr))
    runs.sort(key=lambda run: run[0])
    return ImportTimes(Path(scenario).stem, [total for total, _ in runs], runs[len(runs) // 2][1])


def imports_table(report: Report, runs: list[tuple[Path, float]], repeats: int, top: int = 10) -> None:
    """``ergsim bench --imports``: for each (scenario file, duration s reaching its first ERG
    tick), the median total import
    time of its run and the largest top-level imports, into ``report``."""
    load = load_average()
    report.say(measured_on(load, load)[-1])
    for path, period in runs:
        times = import_times(path, period, repeats)
        spread = ", ".join(f"{total:.0f}" for total in times.totals_ms)
        report.say(f"imports of `ergsim run {path}`: {times.median_ms:.0f} ms (median of {repeats}: {spread} ms)")
        report.table(f"{times.scenario}: imports by package", "ms")
        report.row("**every import (sum of the modules' own times)**", f"{times.median_ms:.0f}")
        for name, ms in list(times.packages_ms.items())[:top]:
            report.say(f"  {name:<32}{ms:8.0f} ms")
            report.row(f"`{name}`", f"{ms:.0f}")
