"""Odd files and odd values through the command line: exit 2 with a short message, never a hang,
a flood of output or a cascade of problems that follow from one (issue 17)."""

import os
import random
from pathlib import Path

import pytest
from click.testing import CliRunner

from ergsim.cli import main
from ergsim.scenario import ScenarioError, load_scenario
from ergsim.scenario.errors import MAX_PROBLEMS
from tests.paths import CONFIGS, SCENARIOS

pytestmark = pytest.mark.timeout(60)  # a read that blocks fails the test instead of hanging the suite

EXP3 = SCENARIOS / "exp3_wall_with_dsm.yaml"
EXP5 = SCENARIOS / "exp5_human_static_reference.yaml"
EXP6 = SCENARIOS / "exp6_human_follow_reference.yaml"
C3D = SCENARIOS / "traces" / "exp5_operator.c3d"


def validate(*args) -> tuple[int, list[str]]:
    result = CliRunner().invoke(main, ["validate", *(str(a) for a in args)], catch_exceptions=False)
    return result.exit_code, result.output.splitlines()


def errors(lines: list[str]) -> list[str]:
    return [line for line in lines if line.startswith("error: ")]


def write_csv(path: Path, size: int) -> Path:
    """A marker trace of about ``size`` bytes, as a user might pass by mistake."""
    rng = random.Random(0)
    rows = ["time,a_x,a_y,a_z"]
    total = 0
    while total < size:
        row = f"{len(rows) * 0.01:.2f},{rng.random():.15f},{rng.random():.15f},{rng.random():.15f}"
        rows.append(row)
        total += len(row) + 1
    path.write_text("\n".join(rows) + "\n")
    return path


def test_a_large_csv_passed_as_a_scenario_is_refused_by_its_size(tmp_path: Path) -> None:
    data = write_csv(tmp_path / "data.csv", 9_500_000)  # 9.5 MB, as in the issue
    code, lines = validate(data)
    assert code == 2
    assert lines == [
        f"error: {data}: cannot read the scenario file: too large: 9.1 MiB, above the limit of 256 KiB "
        "for scenario, include and sweep files"
    ]


def test_a_csv_under_the_limit_is_quoted_as_an_excerpt(tmp_path: Path) -> None:
    data = write_csv(tmp_path / "data.csv", 200_000)
    code, lines = validate(data)
    assert code == 2 and len(lines) == 1
    assert lines[0].startswith(f"error: {data}: a scenario file must be a mapping of keys to values, got a string of ")
    assert "characters: 'time,a_x,a_y,a_z 0.01,0." in lines[0] and lines[0].endswith("…'")
    assert len(lines[0]) < 250


def test_include_etc_passwd_is_quoted_as_an_excerpt(tmp_path: Path) -> None:
    scenario = tmp_path / "s.yaml"
    scenario.write_text("include: /etc/passwd\nname: s\n")
    code, lines = validate(scenario)
    assert code == 2 and len(lines) == 1
    assert lines[0].startswith("error: /etc/passwd: a scenario file must be a mapping of keys to values, got ")
    assert lines[0].endswith(f"(it is included by {scenario})")
    assert len(lines[0]) < 200 + len(str(scenario))


@pytest.mark.parametrize(
    ("target", "what"),
    [
        ("/dev/zero", "a character device, not a regular file"),
        ("pipe", "a FIFO (named pipe), not a regular file"),
        ("folder", "a directory, not a regular file"),
    ],
)
def test_an_include_of_a_device_fifo_or_folder_is_refused_without_blocking(tmp_path: Path, target, what) -> None:
    os.mkfifo(tmp_path / "pipe")
    (tmp_path / "folder").mkdir()
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"name: s\ninclude: {target}\n")
    code, lines = validate(scenario)
    assert code == 2
    shown = target if target.startswith("/") else str(tmp_path / target)
    assert lines == [f"error: {scenario}:2: include: cannot read the included file '{target}' ({shown}): {what}"]


@pytest.mark.parametrize(("scenario", "key"), [(EXP6, "humans[0].trace.csv"), (EXP5, "humans[0].trace.c3d")])
def test_a_trace_that_names_a_fifo_is_refused_without_blocking(tmp_path: Path, scenario, key) -> None:
    os.mkfifo(tmp_path / "trace")
    code, lines = validate(scenario, "--set", f"{key}={tmp_path / 'trace'}")
    assert code == 2
    assert lines == [
        f"error: --set: {key}: {tmp_path / 'trace'}: cannot read the file: a FIFO (named pipe), not a regular file"
    ]


def test_a_truncated_c3d_trace_is_one_error_not_a_cascade(tmp_path: Path) -> None:
    truncated = tmp_path / "cut.c3d"
    for size in (1000, 5000, 100_000):  # ezc3d never returned on the first and read garbage from the others
        truncated.write_bytes(C3D.read_bytes()[:size])
        code, lines = validate(EXP5, "--set", f"humans[0].trace.c3d={truncated}")
        assert code == 2
        assert lines == [
            f"error: --set: humans[0].trace.c3d: {truncated}: not a readable C3D file: cut short: its header "
            f"gives 3001 frames of 4 points, 193600 bytes, but the file holds {size}"
        ]


@pytest.mark.parametrize(
    ("scenario", "override", "message"),
    [
        (EXP3, "obstacles.walls[0].name=a b", "obstacles.walls[0].name: must match [A-Za-z0-9_-]+"),
        (EXP3, "obstacles.walls[0].name=torque", "obstacles.walls[0].name: 'torque' is a reserved name"),
        (EXP3, "obstacles.walls=5", "obstacles.walls: expected a list, got 5"),
        (EXP5, "humans[0].name=a_b", "humans[0].name: must match [A-Za-z0-9-]+"),
        (EXP5, "humans[0]=5", "humans[0]: expected a mapping, got 5"),
        (EXP5, "humans[0].head=5", "humans[0].head: expected a mapping, got 5"),
    ],
)
def test_a_rejected_obstacle_or_person_does_not_make_its_checks_unknown(scenario, override, message) -> None:
    code, lines = validate(scenario, "--set", override)
    assert code == 2
    assert [line.split(": ", 2)[2] for line in errors(lines)] == [message] or (
        len(errors(lines)) == 1 and message in errors(lines)[0]
    ), lines


def test_an_unknown_check_is_still_reported_when_nothing_else_failed() -> None:
    code, lines = validate(EXP5, "--set", "expect.min_clearance.nobody=0")
    assert code == 2
    assert errors(lines) == [
        "error: --set: expect.min_clearance.nobody: unknown check 'min_clearance.nobody'; "
        "expected one of: operator_head, operator_upper_arm, operator_lower_arm"
    ]
    code, lines = validate(EXP5, "--set", "humans[0].name=5", "--set", "expect.maxx_error=1")
    assert [line.split(": ")[2] for line in errors(lines)] == ["humans[0].name", "expect.maxx_error"]


def test_a_report_is_a_screenful_per_file_with_a_count_of_the_rest(tmp_path: Path) -> None:
    many = tmp_path / "many.yaml"
    many.write_text(
        f"name: many\ninclude: {CONFIGS / 'erg_paper.yaml'}\nduration: 1\n"
        + "".join(f"k{i}: 1\n" for i in range(5000))
        + "".join(f"robot.x{i}: 1\n" for i in range(3))
    )
    other = tmp_path / "other.yaml"
    other.write_text("name: other\nduration: -1\n")
    code, lines = validate(many, other)
    assert code == 2
    mine = [line for line in lines if str(many) in line or "not shown" in line]
    assert len(mine) == MAX_PROBLEMS + 1
    assert mine[-1] == f"error: ... and {5003 - MAX_PROBLEMS} more errors not shown"
    assert any(f"{other}:2: duration: must be > 0, got -1" in line for line in lines)
    assert max(len(line) for line in lines) <= 410


def test_huge_values_are_excerpts(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        f"name: {'x ' * 50_000}\ninclude: {CONFIGS / 'erg_paper.yaml'}\nduration: {'9' * 4000}\n"
        f"seed: -{'9' * 4000}\n{'y' * 1000}: 1\n"  # 1000: PyYAML's longest key
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    messages = [str(problem) for problem in info.value.problems]
    assert max(len(message) for message in messages) < 400
    assert any("got a string of 99999 characters: 'x x x" in message for message in messages)
    assert any("unknown key a string of 1000 characters: 'yyy" in message for message in messages)
    assert any("number too large, got an integer of 4000 digits" in message for message in messages)
    assert any("must be >= 0, got a negative integer of 4000 digits" in message for message in messages)
    path.write_text(f"name: s\nduration: 1\nseed: -{'9' * 5000}\n")  # more digits than Python reads
    with pytest.raises(
        ScenarioError, match=r"s.yaml:3: seed: bad value: a number too long to read \(5001 characters\)"
    ):
        load_scenario(path)


def test_a_huge_integer_among_the_link_radii_is_an_error_not_a_traceback(tmp_path: Path) -> None:
    huge = "1" + "0" * 400
    for sign in ("", "-"):
        with pytest.raises(ScenarioError) as info:
            load_scenario(
                SCENARIOS / "exp1_obstacle_free.yaml",
                [f"robot.link_radii=[{sign}{huge}, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]"],
            )
        (problem,) = info.value.problems
        got = "a negative integer" if sign else "an integer"
        assert str(problem) == f"--set: robot.link_radii: number too large, got {got} of 401 digits (segment p1→p2)"


def test_deep_nesting_and_alias_bombs_are_errors_not_crashes(tmp_path: Path) -> None:
    deep = tmp_path / "deep.yaml"
    deep.write_text(f"name: deep\nduration: 1\nrobot: {'[' * 5000}{']' * 5000}\n")
    code, lines = validate(deep)
    assert code == 2 and len(lines) <= MAX_PROBLEMS + 1
    assert any("nested" in line for line in lines), lines
    bomb = tmp_path / "bomb.yaml"
    levels = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    levels += [f"a{i}: &a{i} [*a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}]" for i in range(1, 12)]
    bomb.write_text("name: bomb\nduration: 1\nextra:\n" + "".join(f"  {level}\n" for level in levels))
    code, lines = validate(bomb)
    assert code == 2 and len(lines) <= MAX_PROBLEMS + 1
    assert any("aliases" in line for line in lines), lines


def test_a_sweep_of_too_many_cases_is_refused_at_once(tmp_path: Path) -> None:
    sweep = tmp_path / "huge.yaml"
    base = SCENARIOS / "exp3_wall_with_dsm.yaml"
    sweep.write_text(f"base: {base}\ngrid:\n  erg.eta: {{from: 0.01, to: 0.1, num: {10**30}}}\n")
    result = CliRunner().invoke(main, ["sweep", str(sweep), "--dry-run"], catch_exceptions=False)
    assert result.exit_code == 2
    assert f"{sweep}:3: grid.erg.eta.num: must be <= 10000 (a sweep has at most 10000 cases)" in result.output
    sweep.write_text(
        f"base: {base}\ngrid:\n  erg.eta: {{from: 0.01, to: 0.1, num: 200}}\n  seed: [{', '.join(['1'] * 60)}]\n"
    )
    result = CliRunner().invoke(main, ["sweep", str(sweep), "--dry-run"], catch_exceptions=False)
    assert result.exit_code == 2
    assert f"error: {sweep}: the sweep has 12000 cases, more than 10000: split it into smaller sweeps" in result.output


def test_a_sweep_base_that_is_a_fifo_is_refused(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe")
    sweep = tmp_path / "s.yaml"
    sweep.write_text("base: pipe\ngrid:\n  erg.eta: [0.01, 0.02]\n")
    result = CliRunner().invoke(main, ["sweep", str(sweep), "--dry-run"], catch_exceptions=False)
    assert result.exit_code == 2
    assert f"{sweep}:1: base: cannot read {tmp_path / 'pipe'}: a FIFO (named pipe), not a regular file" in result.output


def test_plotting_a_log_that_is_a_fifo_or_a_device_is_refused(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "run.mcap")
    for log, what in ((tmp_path / "run.mcap", "a FIFO (named pipe)"), ("/dev/zero", "a character device")):
        result = CliRunner().invoke(main, ["plot", str(log), "-o", str(tmp_path / "figures")], catch_exceptions=False)
        assert result.exit_code == 2
        assert result.output == f"error: {log}: cannot read the log: {what}, not a regular file\n"


def test_keys_that_would_make_a_short_run_endless_are_bounded() -> None:
    code, lines = validate(
        EXP6,
        *("--set", "rates.control=1e30", "--set", "erg.prediction.steps=100000000"),
        *("--set", "erg.max_halvings=1000", "--set", "reference.pose.ik.iterations=10000000"),
    )
    assert code == 2
    assert sorted(line.split(": ")[2] for line in errors(lines)) == [
        "erg.max_halvings",
        "erg.prediction.steps",
        "rates.control",
        "reference.pose.ik.iterations",
    ], lines


def test_a_sweep_name_that_cannot_name_a_folder_is_refused(tmp_path: Path) -> None:
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"name: '../x'\nbase: {EXP3}\ngrid:\n  erg.eta: [0.01]\n")
    result = CliRunner().invoke(main, ["sweep", str(sweep), "--dry-run"], catch_exceptions=False)
    assert result.exit_code == 2
    assert result.output == (
        f"error: {sweep}:1: name: must match [A-Za-z0-9_.-]+ (it names the output folder), got '../x'\n"
    )
