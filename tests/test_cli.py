"""The command line, end to end on real scenarios: outputs, tables and exit codes."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from ergsim.cli import main
from ergsim.log import read_log
from tests.paths import CONFIGS
from tests.runs import short_scenario, start_as_from_a_terminal

ERGSIM = Path(sys.executable).with_name("ergsim")


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_help_on_every_command_has_an_example():
    for command in ("run", "validate", "replay", "bench", "plot", "campaign"):
        result = invoke(command, "--help")
        assert result.exit_code == 0
        assert "Example" in result.output and f"ergsim {command}" in result.output


def test_run_writes_outputs_and_reports(tmp_path):
    result = invoke("run", short_scenario(tmp_path), "-o", tmp_path / "out", "--check")
    assert result.exit_code == 0, result.output
    assert "short: completed" in result.output
    assert "check max_violation.wall = 0 (<= 0.0005) ok" in result.output
    summary = json.loads((tmp_path / "out" / "short" / "summary.json").read_text())
    assert summary["status"] == "completed"


def test_check_failure_exits_1(tmp_path):
    path = short_scenario(tmp_path, "strict", "  min_dsm: 1000.0\n")
    result = invoke("run", path, "-o", tmp_path / "out", "--check", "--quiet")
    assert result.exit_code == 1
    assert "min_dsm" in result.output and "FAILED" in result.output
    # Without --check the same run is not a failure.
    assert invoke("run", path, "-o", tmp_path / "out", "--quiet").exit_code == 0


def test_several_scenarios_and_overrides(tmp_path):
    a, b = short_scenario(tmp_path, "a"), short_scenario(tmp_path, "b")
    result = invoke("run", a, b, "-o", tmp_path / "out", "--set", "erg.update=literal", "--quiet")
    assert result.exit_code == 0, result.output
    for name in ("a", "b"):
        text = (tmp_path / "out" / name / "summary.json").read_text()
        assert json.loads(text)["status"] == "completed"


def test_a_foreign_folder_of_a_later_scenario_stops_before_the_first_run(tmp_path):
    a, b = short_scenario(tmp_path, "a"), short_scenario(tmp_path, "b")
    (tmp_path / "out" / "b").mkdir(parents=True)
    (tmp_path / "out" / "b" / "mine.txt").write_text("keep me")
    result = invoke("run", a, b, "-o", tmp_path / "out", "--quiet")
    assert result.exit_code == 2
    assert f"error: {tmp_path / 'out' / 'b'}: exists and was not written by ergsim" in result.output
    assert not (tmp_path / "out" / "a").exists()  # a was not simulated first
    assert [p.name for p in (tmp_path / "out" / "b").iterdir()] == ["mine.txt"]


def test_two_scenarios_with_one_name_are_refused(tmp_path):
    a = short_scenario(tmp_path, "a")
    other = tmp_path / "other"
    other.mkdir()
    clash = short_scenario(other, "a")  # another file, the same name: the same output folder
    result = invoke("run", a, clash, "-o", tmp_path / "out")
    assert result.exit_code == 2
    assert f"error: {clash}: name: 'a' is also the name of {a}; both runs would write {tmp_path / 'out' / 'a'}" in (
        result.output
    )
    result = invoke("run", a, a, "-o", tmp_path / "out")
    assert result.exit_code == 2 and f"error: {a}: name: 'a' is given twice" in result.output
    assert not (tmp_path / "out").exists()


def test_replay_refuses_one_name_twice_and_foreign_folders_before_writing(tmp_path):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    first, second = short_scenario(folder, "one"), short_scenario(folder, "two")
    second.write_text(second.read_text().replace("name: two", "name: one"))
    result = invoke("replay", folder, "-o", tmp_path / "out")
    assert result.exit_code == 2
    assert f"error: {second}: name: 'one' is also the name of {first}" in result.output
    assert not (tmp_path / "out").exists()
    second.write_text(second.read_text().replace("name: one", "name: two"))
    (tmp_path / "out" / "two").mkdir(parents=True)
    (tmp_path / "out" / "two" / "mine.txt").write_text("keep me")
    result = invoke("replay", folder, "-o", tmp_path / "out")
    assert result.exit_code == 2 and "not written by ergsim" in result.output
    assert not (tmp_path / "out" / "one").exists()  # the check writes nothing, not even a marker


def test_bad_input_exits_2_naming_file_line_and_key(tmp_path):
    path = short_scenario(tmp_path)
    text = path.read_text().replace("radius: 0.1", "radius: -0.1")
    path.write_text(text)
    result = invoke("run", path, "-o", tmp_path / "out")
    assert result.exit_code == 2
    line = next(i for i, row in enumerate(text.splitlines(), start=1) if "radius: -0.1" in row)
    assert f"{path}:{line}: obstacles.spheres[0].radius: must be > 0" in result.output
    assert not (tmp_path / "out").exists()  # nothing written


def test_bad_override_and_missing_file_exit_2(tmp_path):
    path = short_scenario(tmp_path)
    result = invoke("run", path, "--set", "erg.etta=0.1", "-o", tmp_path / "out")
    assert result.exit_code == 2 and "--set" in result.output and "eta" in result.output
    result = invoke("validate", tmp_path / "missing.yaml")
    assert result.exit_code == 2 and "missing.yaml" in result.output


def test_validate(tmp_path):
    result = invoke("validate", short_scenario(tmp_path))
    assert result.exit_code == 0
    assert "ok:" in result.output and "2 obstacle(s), 4 expectation(s)" in result.output


def test_foreign_output_folder_exits_2(tmp_path):
    (tmp_path / "out" / "short").mkdir(parents=True)
    (tmp_path / "out" / "short" / "mine.txt").write_text("keep me")
    result = invoke("run", short_scenario(tmp_path), "-o", tmp_path / "out")
    assert result.exit_code == 2 and "not written by ergsim" in result.output
    assert (tmp_path / "out" / "short" / "mine.txt").read_text() == "keep me"


@pytest.mark.slow
def test_replay_table_and_exit_codes(tmp_path):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    short_scenario(folder, "good")
    short_scenario(folder, "bad", "  final_error: {qr_q: 0.0}\n")
    (folder / "notes.yaml").write_text(f"name: notes\nduration: 1\ninclude: {CONFIGS}/erg_paper.yaml\n")  # no expect
    result = invoke("replay", folder, "-j", "2", "-o", tmp_path / "out")
    assert result.exit_code == 1, result.output
    rows = [line.split() for line in result.output.splitlines()]
    assert ["good", "max_violation.wall", "0", "<=", "0.0005", "ok"] in rows
    assert any(row[:2] == ["bad", "final_error.qr_q"] and row[-1] == "FAILED" for row in rows)
    assert "some checks FAILED" in result.output
    assert not (tmp_path / "out" / "notes").exists()
    (folder / "bad.yaml").unlink()
    assert invoke("replay", folder, "-o", tmp_path / "out").exit_code == 0


def test_bench_prints_tick_times(tmp_path):
    result = invoke("bench", short_scenario(tmp_path), "--duration", "0.2", "--kernel", "python")
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].split()[:8] == ["scenario", "layer", "part", "mean", "std", "p50", "p99", "max"]
    assert lines[1].split()[:3] == ["short", "python", "nf"]
    assert any(line.split()[0] == "total" for line in lines[2:])
    assert "20 ticks" in result.output


def test_bench_compares_both_kernels_and_the_floor(tmp_path):
    from ergsim.erg.native import native_module

    if native_module() is None:
        pytest.skip("the compiled kernel is not built")
    result = invoke("bench", short_scenario(tmp_path), "--duration", "0.2", "--kernel", "both")
    assert result.exit_code == 0, result.output
    rows = [line.split() for line in result.output.splitlines()]
    assert rows[1][:3] == ["short", "python", "nf"]
    assert any(row[:2] == ["native", "nf"] for row in rows)
    assert any(row[:2] == ["ratio", "total"] for row in rows)
    assert any(row[:3] == ["floor", "100", "steps"] for row in rows)
    # the compiled kernel on one thread too (its speculative acceptance rollout off), its ratio
    # to the speculative one and the speculation's counters
    assert any(row[:4] == ["native,", "one", "thread", "nf"] for row in rows)
    one_thread = ["native,", "one", "thread", "/", "native"]
    assert any(row[:2] == ["ratio", "total"] and row[-5:] == one_thread for row in rows)
    assert "used the acceptance rollout of q_r run on the second thread" in result.output


@pytest.mark.skipif(not ERGSIM.exists(), reason="the ergsim console script is not installed next to this Python")
def test_console_script_exit_codes_and_clean_stdout(tmp_path):
    ok = subprocess.run([ERGSIM, "validate", short_scenario(tmp_path)], capture_output=True, text=True)
    assert ok.returncode == 0 and ok.stdout.startswith("ok: ")
    assert "pybullet build time" not in ok.stdout + ok.stderr
    bad = subprocess.run([ERGSIM, "validate", tmp_path / "nope.yaml"], capture_output=True, text=True)
    assert bad.returncode == 2 and "nope.yaml" in bad.stderr


@pytest.mark.skipif(not ERGSIM.exists(), reason="the ergsim console script is not installed next to this Python")
def test_bench_writes_markdown_headed_by_the_machine_and_commit(tmp_path):
    page = tmp_path / "bench.md"
    args = [ERGSIM, "bench", short_scenario(tmp_path), "--duration", "0.2", "--kernel", "python", "--markdown", page]
    done = subprocess.run(args, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = page.read_text().splitlines()
    assert lines[0].startswith("### `ergsim bench ") and lines[0].endswith(f"--markdown {page}`")
    assert " logical cores " in lines[2] and "load average (1, 5, 15 min) " in lines[2] and "; commit " in lines[2]
    assert "| short | python | nf |" in page.read_text()
    assert any(line.startswith("| short | python | 20 | 0.2 |") for line in lines), lines


def test_bench_log_times_both_paths_side_by_side(tmp_path):
    """``ergsim bench --log``: each channel's write with the compiled path, the Python path alone
    and the older JSON one, and a run of the scenario written both ways with their ratio."""
    from ergsim.erg.native import native_module

    if native_module() is None:
        pytest.skip("the compiled kernel is not built")
    result = invoke("bench", "--log", short_scenario(tmp_path), "--duration", "0.3")
    assert result.exit_code == 0, result.output
    rows = {line.split()[0]: line.split() for line in result.output.splitlines() if line.startswith(("erg", "clear"))}
    for channel in ("erg_state", "clearance"):
        compiled, python, older = (float(v) for v in rows[channel][2:5])
        assert min(compiled, python, older) > 0, rows[channel]
    assert "in a run of short (0.3 s simulated" in result.output
    for path in ("compiled", "Python path"):
        assert f"  {path}: joint state queued (1 kHz) " in result.output
        assert f"every channel per 1 kHz tick, {path}: " in result.output
    assert "  Python path / compiled: " in result.output


def test_bench_shorter_than_an_erg_tick(tmp_path):
    result = invoke("bench", short_scenario(tmp_path), "--duration", "0.0001")
    assert result.exit_code == 0, result.output
    assert "short" in result.output and "no ERG tick" in result.output


@pytest.mark.skipif(not ERGSIM.exists(), reason="the ergsim console script is not installed next to this Python")
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl_c", "sigterm"])
def test_ctrl_c_on_the_console_script_exits_130_with_finalised_outputs(tmp_path, stop):
    """SIGINT (Ctrl-C) or SIGTERM (kill, a scheduler) once the run writes its log: the loop stops
    at the end of a tick, the log and summary.json are finalised as interrupted and the exit
    code is 130."""
    path = short_scenario(tmp_path)
    out = tmp_path / "out"
    partial = out / "short" / "short.mcap.partial"
    command = [ERGSIM, "run", path, "-o", out, "--set", "duration=120", "--quiet"]
    process = start_as_from_a_terminal(command)
    try:
        deadline = time.monotonic() + 120
        while not partial.exists():
            assert process.poll() is None, process.communicate()
            assert time.monotonic() < deadline, "the run never started writing its log"
            time.sleep(0.02)
        process.send_signal(stop)
        stdout, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 130, stdout + stderr
    assert "interrupted: log and summary finalised" in stderr
    assert not partial.exists()
    contents = read_log(out / "short" / "short.mcap")
    assert contents.complete and contents.status == "interrupted"
    summary = json.loads((out / "short" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 0.0 < summary["sim_time_s"] < 120.0


def test_bench_runs_the_moving_world(tmp_path):
    """A pose reference moves q_r: the benchmark must drive it (and so run the safeguard)."""
    from ergsim.bench import bench_scenario
    from ergsim.scenario import load_scenario

    text = f"""\
name: moving
duration: 0.6
include: {CONFIGS}/erg_paper.yaml
reference:
  pose:
    keyframes:
      - {{t: 0.0, position: [0.31, 0.0, 0.59], rpy_deg: [180, 0, -45]}}
      - {{t: 0.5, position: [0.40, 0.15, 0.45], rpy_deg: [180, 0, -45]}}
"""
    (tmp_path / "moving.yaml").write_text(text)
    result = bench_scenario(load_scenario(tmp_path / "moving.yaml"))
    assert len(result.predictions) == 60
    assert result.predictions.max() >= 2  # steps were checked: q_r moved


@pytest.mark.slow
def test_run_with_plot_and_the_plot_command(tmp_path):
    result = invoke("run", short_scenario(tmp_path), "-o", tmp_path / "out", "--plot")
    assert result.exit_code == 0, result.output
    figures = tmp_path / "out" / "short" / "figures"
    assert "figures:" in result.output
    assert {p.name for p in figures.iterdir()} >= {"joint_references.png", "dsm.png", "clearances.png"}
    log = tmp_path / "out" / "short" / "short.mcap"
    result = invoke("plot", log, log, "-o", tmp_path / "overlay", "--format", "svg", "--figure", "dsm")
    assert result.exit_code == 0, result.output
    assert result.output.strip() == str(tmp_path / "overlay" / "dsm.svg")


def test_plot_of_an_empty_or_corrupt_log_exits_2(tmp_path):
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"not an mcap file at all" * 10)
    for bad in (empty, garbage):
        result = invoke("plot", bad)
        assert result.exit_code == 2
        assert str(bad) in result.output and "error:" in result.output
    assert invoke("plot", empty, "--figure", "nope").exit_code == 2


def test_plot_events_is_for_run_logs(tmp_path):
    result = CliRunner().invoke(main, ["plot", str(tmp_path / "rows.parquet"), "--events"])
    assert result.exit_code == 2 and "--events is for run logs (.mcap), not a sweep's rows" in result.output


def test_bench_whole_runs_time_every_part_and_the_floor(tmp_path):
    """--whole: each run in its own process as `ergsim run` makes it (log written); the parts add
    up to the wall time, the floor is the ERG's ticks and PyBullet's calls of the same run."""
    page = tmp_path / "whole.md"
    result = invoke(
        "bench", "--whole", short_scenario(tmp_path), "--duration", "0.3", "--repeats", "1", "--markdown", page
    )
    assert result.exit_code == 0, result.output
    rows = {line.split()[0]: line.split()[1:] for line in result.output.splitlines() if line.startswith("  ")}
    parts = ("start-up", "erg", "physics", "controller", "environment", "recorder", "log", "loop", "finalise")
    assert all(part in rows for part in parts), result.output
    seconds = {part: float(rows[part][0]) for part in parts}
    assert seconds["erg"] > 0 and seconds["physics"] > 0 and seconds["recorder"] > 0 and seconds["log"] > 0
    assert "300 control ticks, 30 ERG ticks" in result.output
    wall = float(result.output.split("  wall ")[1].split()[0])
    floor = float(result.output.split("floor ")[1].split()[0])
    assert floor == pytest.approx(seconds["erg"] + seconds["physics"], abs=2e-3)
    assert sum(seconds.values()) + float(rows["plant"][1]) == pytest.approx(wall, abs=0.02)
    text = page.read_text()
    assert "| short: part | s | µs per control tick | share of the wall time |" in text
    assert "| **floor (ERG + physics)** |" in text and "run / floor" in text


def test_bench_imports_sums_python_s_import_timer_by_package(tmp_path):
    """--imports: a fresh `ergsim run` under -X importtime; the total is the sum of the modules'
    own times, split by package (ergsim's by subpackage), and a run imports neither matplotlib,
    Ray, pyarrow nor foxglove's layouts."""
    from ergsim.bench.imports import import_times, package_of, parse

    assert package_of("ergsim.scenario.schema") == "ergsim.scenario" and package_of("numpy.linalg") == "numpy"
    total, packages = parse(
        "import time: self [us] | cumulative | imported package\n"
        "import time:       100 |        100 |     numpy.linalg\n"
        "import time:       400 |        500 |   numpy\n"
        "import time:      2000 |       2500 | ergsim.scenario.schema\n"
    )
    assert total == 2.5 and packages == {"ergsim.scenario": 2.0, "numpy": 0.5}
    result = invoke("bench", "--imports", short_scenario(tmp_path), "--repeats", "1")
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert "imports of `ergsim run " in result.output and " ms (median of 1: " in result.output
    names = [line.split()[0] for line in lines if line.startswith("  ")]
    assert "pinocchio" in names and "ergsim.scenario" in names
    # every package the run imported (the table lists the largest ten only)
    imported = import_times(short_scenario(tmp_path), 0.2, 1).packages_ms
    assert {"numpy", "pinocchio", "ergsim._pybullet", "foxglove"} <= imported.keys()
    assert not {"matplotlib", "ray", "pyarrow"} & imported.keys()
    assert not {"ergsim.plot", "ergsim.jobs", "ergsim.compare"} & imported.keys()
