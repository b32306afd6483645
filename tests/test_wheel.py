"""The installed package stands alone: a wheel built from this tree, installed into a fresh
virtual environment, runs a ten-line scenario from a folder outside the repository, on the
configuration shipped in the package (no ``include:``, no ``configs/`` next to it).

The wheel is built without isolation into the build folder that ``make setup`` compiled
(pyproject.toml's ``build-dir``), so it compiles nothing again (seconds). pip installs it into
a fresh virtual environment with its dependencies from the package index (about a minute and
1.4 GB here, most of it from pip's cache), and its own ``ergsim`` script runs the scenario.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from tests.paths import ROOT

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("wheel")]

FIRST = """\
name: first
duration: 2.0                      # s
reference:                         # q_r(t): one step at t = 0.5 s, angles in rad
  joint_steps: [{t: 0.5, q: [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]}]
obstacles:                         # a ball near the way: centre and radius in m
  spheres:
    - {name: ball, center: [0.45, 0.25, 0.55], radius: 0.08,
       delta: 0.02, zeta: 0.2, kappa: 100}   # m, m, DSM gain
expect: {max_violation: {ball: 0.0}, status: completed}
"""


def run(command: list[str], cwd: Path, timeout: float) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert done.returncode == 0, f"{' '.join(command)}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The bin/ folder of a fresh environment into which pip installed the wheel of this tree."""
    base = tmp_path_factory.mktemp("wheel")
    wheels = base / "dist"
    run(
        [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-build-isolation", "--no-deps", "-w", str(wheels), "."],
        cwd=ROOT,
        timeout=1800,
    )
    [wheel] = wheels.glob("ergsim-*.whl")
    fresh = base / "fresh"
    run([sys.executable, "-m", "venv", str(fresh)], cwd=base, timeout=300)
    run([str(fresh / "bin" / "python"), "-m", "pip", "install", "--quiet", str(wheel)], cwd=base, timeout=1800)
    yield fresh / "bin"
    shutil.rmtree(fresh, ignore_errors=True)  # 1.4 GB: not kept with pytest's last temporary folders


def test_the_wheel_runs_a_ten_line_scenario_outside_the_repo(installed: Path, tmp_path: Path) -> None:
    folder = tmp_path / "elsewhere"
    folder.mkdir()
    assert len(FIRST.splitlines()) <= 10
    (folder / "first.yaml").write_text(FIRST, encoding="utf-8")
    where = run([str(installed / "python"), "-c", "import ergsim, ergsim._native; print(ergsim.__file__)"],
                cwd=folder, timeout=120).stdout.strip()  # fmt: skip
    assert not Path(where).resolve().is_relative_to(ROOT.resolve()), where  # the wheel's ergsim, not this tree's
    run([str(installed / "ergsim"), "run", "first.yaml", "-o", "out", "--check", "--quiet"], cwd=folder, timeout=600)
    summary = json.loads((folder / "out" / "first" / "summary.json").read_text(encoding="utf-8"))
    assert summary["status"] == "completed" and summary["max_violation"]["ball"] == 0.0
    read = "import ergsim; print(ergsim.read_log('out/first/first.mcap').metadata['scenario']['yaml'])"
    resolved = yaml.safe_load(run([str(installed / "python"), "-c", read], cwd=folder, timeout=120).stdout)
    assert resolved["robot"]["link_radii"] == "panda"  # ergsim's default body, from the package's default
    assert resolved["erg"]["terminal"] == [
        "energy",
        "clearance",
        "joint_range",
        "speed",
        "torque",
    ]  # ... its terminal sets


def test_the_wheel_carries_the_named_configurations(installed: Path, tmp_path: Path) -> None:
    (tmp_path / "paper.yaml").write_text(
        textwrap.dedent("""\
            include: paper
            name: paper
            duration: 1.0
            """),
        encoding="utf-8",
    )
    done = run([str(installed / "ergsim"), "validate", "paper.yaml"], cwd=tmp_path, timeout=300)
    assert "ok: paper.yaml" in done.stdout
