"""Helpers of the scenario tests: real YAML files in tmp_path, the real configs/ files."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import pytest

from ergsim.scenario import Problem, ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"
PAPER_CONFIG = CONFIGS / "erg_paper.yaml"
PANDA_CONFIG = CONFIGS / "panda.yaml"

HEADER = f"name: t\nduration: 5\ninclude: {PAPER_CONFIG}\n"
"""Three lines: a valid scenario on the paper's configuration; a body added after it starts on line 4."""
BODY_LINE = 4


def write(directory: Path, name: str, text: str) -> Path:
    """Write ``text`` (dedented) to ``directory / name``, creating folders; returns the path."""
    path = directory / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def scenario_file(directory: Path, body: str = "", name: str = "scenario.yaml") -> Path:
    """A scenario file: :data:`HEADER` then ``body`` (dedented), whose first line is line 4."""
    return write(directory, name, HEADER + textwrap.dedent(body))


def problems_of(path: Path, overrides: Sequence[str] = ()) -> list[Problem]:
    """The problems of the ScenarioError that loading ``path`` must raise."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides)
    return info.value.problems


def problem_at(problems: list[Problem], key: str) -> Problem:
    """The only problem at ``key``."""
    found = [problem for problem in problems if problem.key == key]
    assert len(found) == 1, f"expected one problem at {key!r}, got {[str(p) for p in problems]}"
    return found[0]
