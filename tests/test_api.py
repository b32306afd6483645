"""The Python API (``ergsim.load``, ``ergsim.run``, ``ergsim.simulate``, ``ergsim.read_log``):
real runs, real files; docs/library.md's example runs as written."""

import contextlib
import io
import os
import re
import shutil
import subprocess
import sys

import pytest

import ergsim
from ergsim.logged_run import RunResult
from ergsim.scenario import ScenarioError
from tests.paths import ROOT
from tests.runs import QA, wall_scenario_text

LIBRARY = ROOT / "docs" / "library.md"


def write_scenario(directory, name="api_wall", duration=0.4):
    path = directory / f"{name}.yaml"
    path.write_text(wall_scenario_text(name, "A short step next to a wall (API test)", duration, step=QA))
    return path


def test_load_applies_a_mapping_of_overrides_as_set_does(tmp_path):
    path = write_scenario(tmp_path)
    by_mapping = ergsim.load(
        path, set={"duration": 0.3, "erg.terminal": ["energy", "clearance"], "obstacles.walls[0].zeta": 0.05}
    )
    strings = ["duration=0.3", "erg.terminal=[energy, clearance]", "obstacles.walls[0].zeta=0.05"]
    by_strings = ergsim.load(path, set=strings)
    assert by_mapping.duration == by_strings.duration == 0.3
    assert by_mapping.erg.terminal == by_strings.erg.terminal == ("energy", "clearance")
    assert by_mapping.obstacles.walls[0].zeta == by_strings.obstacles.walls[0].zeta == 0.05
    assert ergsim.load(path).duration == 0.4  # the file itself is not changed


def test_load_reports_a_bad_key_with_its_path_and_a_suggestion(tmp_path):
    path = write_scenario(tmp_path)
    with pytest.raises(ScenarioError) as raised:
        ergsim.load(path, set={"duraton": 1.0})
    assert "duraton" in str(raised.value) and "duration" in str(raised.value)
    with pytest.raises(TypeError):
        ergsim.load(path, set="duration=1")  # one string, not a list of them


def test_run_writes_the_log_and_summary_and_read_log_reads_them(tmp_path):
    scenario = ergsim.load(write_scenario(tmp_path))
    result = ergsim.run(scenario, output=tmp_path / "out")
    assert isinstance(result, RunResult)
    assert result.status == "completed" and result.summary["status"] == "completed"
    assert result.log == tmp_path / "out" / "api_wall" / "api_wall.mcap" and result.log.is_file()
    assert result.summary_path.is_file()
    t, delta = ergsim.read_log(result.log).series("/erg/state", "delta")
    assert len(t) == len(delta) and 0.39 <= t[-1] <= 0.4  # 100 Hz over 0.4 s
    # a path is loaded as it is; the same run again replaces ergsim's own folder
    again = ergsim.run(write_scenario(tmp_path), output=tmp_path / "out")
    assert again.summary["min_clearance"] == result.summary["min_clearance"]


def test_simulate_writes_nothing_and_gives_the_run_s_figures(tmp_path):
    scenario = ergsim.load(write_scenario(tmp_path))
    written = ergsim.run(scenario, output=tmp_path / "out").summary
    before = sorted(p.name for p in tmp_path.iterdir())
    summary = ergsim.simulate(scenario)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert summary.status == "completed"
    assert summary.min_clearance["wall"] == pytest.approx(written["min_clearance"]["wall"], abs=1e-12)


def test_the_api_is_not_imported_with_the_package():
    code = "import sys, ergsim, ergsim.robot; print('ergsim.api' in sys.modules, 'pybullet' in sys.modules)"
    printed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert printed.split() == ["False", "False"]
    assert set(ergsim.API) <= set(dir(ergsim))
    with pytest.raises(AttributeError):
        ergsim.no_such_function  # noqa: B018


def test_the_library_page_s_example_runs_as_written(tmp_path, monkeypatch):
    text = LIBRARY.read_text(encoding="utf-8")
    found = re.search(r"<!-- api-example:start -->\n```python\n(.*?)```\n<!-- api-example:end -->", text, re.S)
    assert found, "docs/library.md has no python block marked api-example"
    # its paths are relative to the repository, as on the page; its outputs go to a copy
    shutil.copytree(ROOT / "scenarios", tmp_path / "scenarios")
    shutil.copytree(ROOT / "configs", tmp_path / "configs")
    monkeypatch.chdir(tmp_path)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(found.group(1), "docs/library.md", "exec"), {"__name__": "library"})
    lines = printed.getvalue().splitlines()
    assert lines[0] == "completed exp3_wall_with_dsm.mcap", lines
    assert re.fullmatch(r"200 clearance samples, least [\d.]+ mm; Δ = 0 on \d+% of ERG ticks", lines[1]), lines
    assert lines[2] == "0.0 []", lines  # no wall violation, no reflex
    assert (tmp_path / "outputs" / "api-example" / "exp3_wall_with_dsm" / "summary.json").is_file()
    assert os.getcwd() == str(tmp_path)
