"""``ergsim new``: the starting scenario of every choice validates, runs as written with its checks
passing, and never replaces a file unasked."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from ergsim.cli import main
from ergsim.scenario import load_scenario
from ergsim.scenario.starter import OBSTACLE_KINDS, starter_scenario


def new(*args: str | Path) -> tuple[int, str]:
    result = CliRunner().invoke(main, ["new", *map(str, args)])
    return result.exit_code, result.output


@pytest.mark.parametrize(("person", "pose"), list(itertools.product([False, True], repeat=2)))
def test_every_choice_validates(tmp_path: Path, person: bool, pose: bool) -> None:
    for kinds in [(), *((kind,) for kind in OBSTACLE_KINDS), OBSTACLE_KINDS]:
        path = tmp_path / "start.yaml"
        path.write_text(starter_scenario("start", kinds, person, pose), encoding="utf-8")
        scenario = load_scenario(path)
        assert len(scenario.obstacles.all) == len(kinds)
        assert len(scenario.humans) == int(person)
        assert (scenario.reference.pose is not None) == pose and bool(scenario.reference.joint_steps) != pose
        assert not scenario.warnings, [w.message for w in scenario.warnings]


@pytest.mark.slow
@pytest.mark.parametrize("extra", [(), ("--obstacle", "box", "--obstacle", "wall", "--person", "--pose")])
def test_it_runs_as_written_and_its_checks_pass(tmp_path: Path, extra: tuple[str, ...]) -> None:
    path = tmp_path / "first.yaml"
    code, output = new(path, *extra)
    assert code == 0 and f"wrote {path}" in output
    text = path.read_text(encoding="utf-8")
    assert "include:" not in text.split("# the paper's method exactly")[-1]  # on ergsim's defaults
    result = CliRunner().invoke(main, ["run", str(path), "-o", str(tmp_path / "out"), "--check", "--quiet"])
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "first" / "summary.json").read_text(encoding="utf-8"))
    assert summary["status"] == "completed" and not summary["reflexes"]
    assert all(value == 0.0 for value in summary["max_violation"].values()), summary["max_violation"]


def test_it_never_replaces_a_file_unasked(tmp_path: Path) -> None:
    path = tmp_path / "mine.yaml"
    path.write_text("# my own work\n", encoding="utf-8")
    code, output = new(path)
    assert code == 2 and "exists: nothing written (--force replaces it)" in output
    assert path.read_text(encoding="utf-8") == "# my own work\n"
    code, _ = new(path, "--force", "--obstacle", "cylinder")
    assert code == 0 and "cylinders:" in path.read_text(encoding="utf-8")


def test_bad_choices_are_refused(tmp_path: Path) -> None:
    code, output = new(tmp_path / "a.yaml", "--obstacle", "sphre")
    assert code == 2 and "did you mean 'sphere'?" in output
    code, output = new(tmp_path / "my start.yaml")
    assert code == 2 and "its stem names the scenario" in output
    code, output = new(tmp_path / "a.yaml", "--no-obstacle", "--obstacle", "box")
    assert code == 2 and "contradict" in output
    assert not list(tmp_path.iterdir())
