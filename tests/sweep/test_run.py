"""Sweeps run end to end on this machine: rows, Parquet, the table, logs, timeouts, resume."""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from ergsim.cli import main
from ergsim.log import read_log
from ergsim.summary import TIMING_COLUMNS
from ergsim.sweep.results import read_rows
from ergsim.sweep.runner import MACHINE_COLUMNS
from tests.runs import start_as_from_a_terminal

from .helpers import SIX_CASES, sweep_file

ERGSIM = Path(sys.executable).with_name("ergsim")
UNTIMED = set(TIMING_COLUMNS) | set(MACHINE_COLUMNS)


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def untimed(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if k not in UNTIMED} for row in rows]


def test_a_sweep_writes_its_rows_table_and_parquet(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, SIX_CASES)
    result = invoke("sweep", path, "-o", tmp_path / "out", "-j", "2", "--quiet")
    assert result.exit_code == 0, result.output
    folder = tmp_path / "out" / "small"
    rows = read_rows(folder / "rows.parquet")
    assert [row["case"] for row in rows] == list(range(6))
    assert [(row["obstacles.walls[0].zeta"], row["rates.erg"]) for row in rows] == [
        (0.05, 100.0), (0.05, 1000.0), (0.15, 100.0), (0.15, 1000.0), (0.25, 100.0), (0.25, 1000.0)
    ]  # fmt: skip
    assert all(row["status"] == "completed" for row in rows)
    assert untimed(read_rows(folder / "rows.jsonl")) == untimed(rows)
    for row in rows:  # every summary metric, flattened, and where and how long it ran
        assert {"max_violation.wall", "min_clearance.wall", "min_mesh_clearance.wall", "final_error.qr_q"} <= set(row)
        assert {"time_to_reach_s", "erg_compute_ms.p50", "case_wall_time_s", "host", "wall_time_s"} <= set(row)
    # a wider influence margin turns the arm away earlier: the clearance grows with zeta at 100 Hz
    at_100 = [row["min_clearance.wall"] for row in rows if row["rates.erg"] == 100.0]
    assert at_100 == sorted(at_100)
    table = (folder / "table.md").read_text()
    assert table.splitlines()[0] == (
        "| case | obstacles.walls[0].zeta | rates.erg | status | min_clearance.wall (m) | max_violation.wall (m) |"
    )
    assert table in result.output
    manifest = json.loads((folder / "sweep.json").read_text())
    assert manifest["status"] == "completed" and manifest["rows"] == 6 and manifest["executor"] == "local"
    assert not (folder / "logs").exists()  # logs: none
    # figures of the rows: the metric against the first axis, a line per value of the second
    drawn = invoke("plot", folder)
    assert drawn.exit_code == 0, drawn.output
    files = [Path(line) for line in drawn.output.split()]
    assert [f.name for f in files] == [
        "min_clearance.wall_vs_obstacles.walls_0_.zeta_by_rates.erg.png",
        "max_violation.wall_vs_obstacles.walls_0_.zeta_by_rates.erg.png",
    ]
    assert all(f.stat().st_size > 10_000 for f in files)
    heat = invoke("plot", folder / "rows.parquet", "--heatmap", "--y", "min_mesh_clearance.wall", "-o", tmp_path / "f")
    assert heat.exit_code == 0 and (tmp_path / "f").is_dir(), heat.output
    only = invoke("plot", folder, "--where", "rates.erg=100", "--y", "time_to_reach_s", "-o", tmp_path / "g")
    assert only.exit_code == 0, only.output
    bad = invoke("plot", folder, "--x", "erg.etaa")
    assert bad.exit_code == 2 and "the rows have no column 'erg.etaa'" in bad.output
    # the same sweep again does not overwrite it unless asked
    again = invoke("sweep", path, "-o", tmp_path / "out", "--quiet")
    assert again.exit_code == 2 and "pass --resume to continue it or --force to start over" in again.output


def test_one_worker_gives_the_rows_of_two(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, SIX_CASES.replace("[0.05, 0.15, 0.25]", "[0.05, 0.25]"))
    assert invoke("sweep", path, "-o", tmp_path / "a", "-j", "1", "-q").exit_code == 0
    assert invoke("sweep", path, "-o", tmp_path / "b", "-j", "2", "-q").exit_code == 0
    assert untimed(read_rows(tmp_path / "a" / "small")) == untimed(read_rows(tmp_path / "b" / "small"))


def test_a_case_past_its_timeout_is_cut_and_keeps_its_log(tmp_path: Path) -> None:
    body = "grid:\n  erg.eta: [0.05]\n  duration: [0.2, 30.0]\ntimeout: 1.0\nlogs: failed\n"
    path = sweep_file(tmp_path, body, duration=0.2)
    result = invoke("sweep", path, "-o", tmp_path / "out", "-q")
    assert result.exit_code == 1, result.output  # a case timed out
    folder = tmp_path / "out" / "small"
    short, long = read_rows(folder)
    assert short["status"] == "completed" and long["status"] == "timed_out"
    assert 0.0 < long["sim_time_s"] < 30.0
    assert not (folder / "logs" / "small_000").exists()  # completed: its log is not kept
    log = read_log(folder / "logs" / "small_001" / "small_001.mcap")
    assert log.complete and log.status == "timed_out"
    assert any(event.get("kind") == "timed_out" for event in _events(log))
    assert json.loads((folder / "logs" / "small_001" / "summary.json").read_text())["status"] == "timed_out"


def _events(log) -> list[dict]:
    return [json.loads(m["message"]) if isinstance(m.get("message"), str) and m["message"].startswith("{") else m
            for m in log.messages.get("/events", [])]  # fmt: skip


def test_a_case_that_cannot_run_is_a_failed_row(tmp_path: Path) -> None:
    """The trace file of a person disappears after validation: that case fails, the others run."""
    trace = tmp_path / "trace.csv"
    trace.write_text("time,cap_x,cap_y,cap_z\n0,2,0,1\n10,2,0,1\n")
    body = "set:\n  humans: [{name: p, trace: {csv: trace.csv}, head: {marker: cap}}]\ngrid:\n  erg.eta: [0.05, 0.06]\n"
    path = sweep_file(tmp_path, body)
    from ergsim.sweep.cases import file_cases
    from ergsim.sweep.engine import SweepRun, run_sweep
    from ergsim.sweep.runner import RunOptions
    from ergsim.sweep.spec import read_sweep

    cases, _ = file_cases(read_sweep(path))
    trace.unlink()
    rows = run_sweep(cases, RunOptions(logs="all"), tmp_path / "out", SweepRun())
    assert [row["status"] for row in rows] == ["failed", "failed"]
    assert "trace.csv" in rows[0]["error"]


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_rows_and_resume_runs_the_rest(tmp_path: Path) -> None:
    body = "grid:\n  erg.eta: [0.03, 0.04, 0.05, 0.06]\nlogs: none\n"
    path = sweep_file(tmp_path, body, duration=1.5)
    out = tmp_path / "out"
    rows_file = out / "small" / "rows.jsonl"
    returncode, stdout, stderr, _ = _stop_after_first_row([ERGSIM, "sweep", path, "-o", out], rows_file, signal.SIGINT)
    assert returncode == 130, stdout + stderr
    assert "--resume continues" in stderr
    before = [json.loads(line) for line in rows_file.read_text().splitlines()]
    assert 1 <= len(before) < 4 and all(row["status"] == "completed" for row in before)
    assert json.loads((out / "small" / "sweep.json").read_text())["status"] == "interrupted"
    resumed = invoke("sweep", path, "-o", out, "--resume", "-q")
    assert resumed.exit_code == 0, resumed.output
    rows = read_rows(out / "small")
    assert [row["case"] for row in rows] == [0, 1, 2, 3]  # none lost, none twice
    kept = {row["case"]: row for row in rows}
    for row in before:  # the finished rows were kept as they were, not run again
        assert kept[row["case"]] == row


@pytest.mark.slow
def test_sigterm_stops_a_parallel_sweep_and_its_workers(tmp_path: Path) -> None:
    """SIGTERM to the sweep alone (as kill or a scheduler sends it): its workers are told too, the
    running cases stop at a tick's end, the finished rows are kept (exit 130) and no worker
    process is left running."""
    body = "grid:\n  erg.eta: [0.03, 0.04, 0.05, 0.06, 0.07, 0.08]\nlogs: none\n"
    path = sweep_file(tmp_path, body, duration=3.0)
    out = tmp_path / "out"
    rows_file = out / "small" / "rows.jsonl"
    command = [ERGSIM, "sweep", path, "-o", out, "-j", "2"]
    returncode, stdout, stderr, workers = _stop_after_first_row(command, rows_file, signal.SIGTERM)
    assert returncode == 130, stdout + stderr
    assert "--resume continues" in stderr
    rows = [json.loads(line) for line in rows_file.read_text().splitlines()]
    assert 1 <= len(rows) < 6 and all(row["status"] == "completed" for row in rows)
    assert json.loads((out / "small" / "sweep.json").read_text())["status"] == "interrupted"
    deadline = time.monotonic() + 30
    while (alive := [pid for pid in workers if _alive(pid)]) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive, f"worker processes still running after the sweep ended: {alive}"


def _stop_after_first_row(command: list, rows_file: Path, stop: int) -> tuple[int, str, str, list[int]]:
    """Run ``command`` until ``rows_file`` holds a row, then send it ``stop``; its exit code,
    output, and the processes it had started by then."""
    process = start_as_from_a_terminal(command)
    try:
        deadline = time.monotonic() + 300
        while not (rows_file.exists() and rows_file.read_text().count("\n") >= 1):
            assert process.poll() is None, process.communicate()
            assert time.monotonic() < deadline, "no case finished"
            time.sleep(0.05)
        children = _descendants(process.pid)
        process.send_signal(stop)
        stdout, stderr = process.communicate(timeout=240)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    return process.returncode, stdout, stderr, children


def _descendants(pid: int) -> list[int]:
    found, todo = [], [pid]
    while todo:
        children = _children(todo.pop())
        found += children
        todo += children
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as file:
            return file.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as file:
                    fields = file.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry))
    return found


@pytest.mark.slow
def test_a_local_worker_killed_mid_case_is_replaced_and_its_case_run_again(tmp_path: Path) -> None:
    from ergsim.sweep.cases import file_cases
    from ergsim.sweep.engine import SweepRun, run_sweep
    from ergsim.sweep.runner import RunOptions
    from ergsim.sweep.spec import read_sweep

    cases, _ = file_cases(read_sweep(sweep_file(tmp_path, SIX_CASES, duration=1.0)))
    killed: list[int] = []

    def kill_one() -> None:  # the pool's workers are the fork server's children
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and not killed:
            workers = [w for server in _children(os.getpid()) for w in _children(server)]
            if workers:
                time.sleep(0.3)  # into a case
                os.kill(workers[0], signal.SIGKILL)
                killed.append(workers[0])
            time.sleep(0.05)

    killer = threading.Thread(target=kill_one, daemon=True)
    killer.start()
    rows = run_sweep(cases, RunOptions(logs="none"), tmp_path / "out", SweepRun("local", 2))
    killer.join(10)
    assert killed
    assert [row["case"] for row in rows] == list(range(6))
    assert all(row["status"] == "completed" for row in rows), [row.get("error") for row in rows]
    assert len((tmp_path / "out" / "rows.jsonl").read_text().splitlines()) == 6


def test_a_ctrl_c_that_a_library_wrapped_stops_the_sweep_not_the_case() -> None:
    """Ctrl-C while pydantic runs one of our serializers comes out as pydantic's own error with
    the KeyboardInterrupt as its cause: in-process, the case must not become a failed row (the
    sweep's Ctrl-C test saw one) but stop the sweep, its finished results kept."""
    from typing import Annotated

    import pydantic

    from ergsim.errors import interrupt_inside
    from ergsim.jobs import Interrupted, run_jobs
    from ergsim.sweep.cases import Case
    from ergsim.sweep.runner import RunOptions, run_case

    def interrupted(value):
        raise KeyboardInterrupt

    class Model(pydantic.BaseModel):
        x: Annotated[int, pydantic.PlainSerializer(interrupted)]

    def wrapped() -> Exception:
        try:
            Model(x=1).model_dump()
        except Exception as error:
            return error
        raise AssertionError("pydantic did not raise")

    error = wrapped()
    assert not isinstance(error, KeyboardInterrupt) and isinstance(interrupt_inside(error), KeyboardInterrupt)
    assert interrupt_inside(ValueError("a plain failure")) is None

    def job(n: int) -> int:
        if n == 2:
            raise wrapped()
        return n

    with pytest.raises(Interrupted) as stopped:
        run_jobs(job, [0, 1, 2, 3], on_error=lambda job, message: message)
    assert stopped.value.results == {0: 0, 1: 1}

    class Interrupting:  # a case whose building meets the wrapped Ctrl-C
        def __deepcopy__(self, memo):
            raise wrapped()

    case = Case(0, "small_000", {}, {"scenario": Interrupting()}, "test")
    with pytest.raises(KeyboardInterrupt):
        run_case(case, RunOptions(logs="none"))
