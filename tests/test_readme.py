"""The README's examples run as written: the first scenario validates, runs and passes its own
checks, and the library example prints what the README says it prints."""

import contextlib
import io
import json
import os
import re

from click.testing import CliRunner

from ergsim.cli import main
from tests.paths import CONFIGS, ROOT

README = ROOT / "README.md"


def block(name: str, language: str) -> str:
    """The fenced code block between ``<!-- name:start -->`` and ``<!-- name:end -->``."""
    text = README.read_text(encoding="utf-8")
    found = re.search(rf"<!-- {name}:start -->\n```{language}\n(.*?)```\n<!-- {name}:end -->", text, re.S)
    assert found, f"README.md has no {language} block marked {name}"
    return found.group(1)


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_the_first_scenario_validates_and_runs_and_passes_its_checks(tmp_path):
    # The README saves it at the top of the repository, where configs/ is.
    (tmp_path / "configs").symlink_to(CONFIGS, target_is_directory=True)
    scenario = tmp_path / "first.yaml"
    scenario.write_text(block("first-scenario", "yaml"), encoding="utf-8")
    validated = invoke("validate", scenario)
    assert validated.exit_code == 0, validated.output
    assert "1 obstacle(s)" in validated.output
    ran = invoke("run", scenario, "-o", tmp_path / "outputs", "--check", "--quiet")
    assert ran.exit_code == 0, ran.output
    summary = json.loads((tmp_path / "outputs" / "first" / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["ik"]["unreachable_events"] == 0
    assert all(check["passed"] for check in summary["expectations"]), summary["expectations"]


def test_the_library_example_prints_what_the_readme_says(monkeypatch):
    monkeypatch.chdir(ROOT)  # its paths are relative to the repository, as in the README
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(block("library-example", "python"), "README.md", "exec"), {"__name__": "readme"})
    lines = printed.getvalue().splitlines()
    assert len(lines) == 2 and all("completed" in line for line in lines), lines
    text = README.read_text(encoding="utf-8")
    said = re.search(r"It prints `(-?[\d.]+ mm)` .*? and `(-?[\d.]+ mm)`", text, re.S)
    assert said, "README.md no longer says what the library example prints"
    assert said.group(1) in lines[0] and said.group(2) in lines[1], (said.groups(), lines)
    assert os.getcwd() == str(ROOT)
