"""Reading scenario files: the Exp. 3 example with every core key, includes, YAML errors, line numbers, round trip."""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np
import pytest

from ergsim.errors import ErgsimError
from ergsim.scenario import (
    Expectation,
    Problem,
    Scenario,
    ScenarioError,
    load_scenario,
)

from .helpers import PAPER_CONFIG, ROOT, problems_of, scenario_file, write

# Exp. 3 with every core key, a wall, a sphere and a cylinder; the include path (line 3) is filled in.
EXAMPLE = """\
name: exp3_wall_dsm
description: Static wall with the wall DSM (paper Sec. V-D1, Figs. 8-9)
include: {include}   # deep-merged underneath this file; paths relative to it
duration: 6.5                        # s
seed: 0
rates: {{control: 1000, erg: 100, perception: 100}}   # Hz
robot:
  q0: [0, -0.7854, 0, -2.3562, 0, 1.5708, 0.7854]
  payload: {{mass: 2.5, com: [0.0, 0.0, 0.05]}}      # kg; m, flange frame
  kp: [120, 120, 120, 100, 50, 45, 15]
  kd: [8, 8, 8, 5, 2, 2, 1]
erg:
  enabled: true                 # false: q_v = q_r (raw reference to PD+g)
  update: safeguarded           # or literal: eq. (12) as written (see Numerical points)
  eta: 0.05
  prediction: {{dt: 0.002, steps: 100}}
  terminal_energy: {{e_term: 12.0, kappa: 7.5}}
  torque: {{kappa: 9.0}}
  joint_position: {{kappa: 115.0, delta: 0.1, zeta: 0.15}}
  joint_velocity: {{kappa: 70.0}}
  ee_velocity: {{kappa: 70.0, enabled: false}}      # any term: enabled: false drops it
reference:
  joint_steps:                  # q_r(t): piecewise constant
    - {{t: 0.5, q: [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]}}
    - {{t: 3.5, q: [0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]}}
obstacles:
  walls:
    - {{name: wall, normal_deg: 310, d: 0.55, delta: 0.01, zeta: 0.25, kappa: 100, dsm: true}}
    # or normal: [cx, cy, cz] (unit vector pointing into the forbidden side)
  spheres:
    - {{name: ball, center: [0.4, 0.3, 0.3], radius: 0.1, delta: 0.01, zeta: 0.4, kappa: 150}}
  cylinders:
    - {{name: post, p0: [0.5, -0.2, 0.0], p1: [0.5, -0.2, 0.8], radius: 0.05,
       delta: 0.01, zeta: 0.4, kappa: 150}}
expect:                          # checked by `ergsim run --check` and `ergsim replay`
  max_violation: {{wall: 0.0005}}
  min_dsm: 0.0
"""

Q0 = [0, -0.7854, 0, -2.3562, 0, 1.5708, 0.7854]
QA = [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]
QB = [0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]


def example(tmp_path: Path) -> Path:
    """:data:`EXAMPLE` in tmp_path/scenarios/, including the real configs/erg_paper.yaml relatively."""
    folder = tmp_path / "scenarios"
    folder.mkdir()
    include = os.path.relpath(PAPER_CONFIG, folder)
    path = folder / "exp3_wall_dsm.yaml"
    path.write_text(EXAMPLE.format(include=include), encoding="utf-8")
    return path


def test_the_example_loads_with_the_papers_numbers(tmp_path: Path) -> None:
    path = example(tmp_path)
    s = load_scenario(path)

    assert s.name == "exp3_wall_dsm"
    assert s.description == "Static wall with the wall DSM (paper Sec. V-D1, Figs. 8-9)"
    assert (s.duration, s.seed) == (6.5, 0)
    assert (s.rates.control, s.rates.erg, s.rates.perception) == (1000.0, 100.0, 100.0)
    # The robot: this file's values, the rest from configs/panda.yaml (Sec. V-A).
    robot = s.robot
    np.testing.assert_array_equal(robot.q0, Q0)
    np.testing.assert_array_equal(robot.dq0, np.zeros(7))
    np.testing.assert_array_equal(robot.kp, [120, 120, 120, 100, 50, 45, 15])
    np.testing.assert_array_equal(robot.kd, [8, 8, 8, 5, 2, 2, 1])
    assert robot.payload is not None and robot.payload.mass == 2.5 and robot.payload.inertia is None
    np.testing.assert_array_equal(robot.payload.com, [0.0, 0.0, 0.05])
    assert robot.hand is False and robot.halt_on_reflex is False
    np.testing.assert_array_equal(robot.limits.tau_max, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_array_equal(robot.limits.q_min, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    np.testing.assert_array_equal(robot.limits.q_max, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    np.testing.assert_array_equal(robot.limits.dq_max, [2.175] * 4 + [2.61] * 3)
    assert (robot.limits.ee_linear_speed_max, robot.limits.ee_angular_speed_max) == (1.7, 2.5)
    # The ERG of Exp. 1 (Sec. V-C), the Cartesian-speed term dropped.
    erg = s.erg
    assert (erg.enabled, erg.update, erg.eta, erg.max_halvings, erg.safeguard_dt) == (
        True,
        "safeguarded",
        0.05,
        10,
        None,
    )
    assert (erg.prediction.dt, erg.prediction.steps) == (0.002, 100)
    assert (erg.terminal_energy.enabled, erg.terminal_energy.e_term, erg.terminal_energy.kappa) == (True, 12.0, 7.5)
    assert (erg.torque.enabled, erg.torque.kappa) == (True, 9.0)
    jp = erg.joint_position
    assert (jp.enabled, jp.kappa, jp.delta, jp.zeta) == (True, 115.0, 0.1, 0.15)
    assert (erg.joint_velocity.enabled, erg.joint_velocity.kappa) == (True, 70.0)
    assert (erg.ee_velocity.enabled, erg.ee_velocity.kappa) == (False, 70.0)
    # Reference steps qA at 0.5 s, qB at 3.5 s.
    steps = s.reference.joint_steps
    assert [step.t for step in steps] == [0.5, 3.5]
    np.testing.assert_array_equal(steps[0].q, QA)
    np.testing.assert_array_equal(steps[1].q, QB)
    # Obstacles: the wall of Exp. 2/3, c = [cos 310°, sin 310°, 0].
    (wall,) = s.obstacles.walls
    np.testing.assert_allclose(wall.normal, [math.cos(math.radians(310)), math.sin(math.radians(310)), 0.0])
    assert (wall.name, wall.d, wall.delta, wall.zeta, wall.kappa, wall.eta, wall.dsm) == (
        "wall",
        0.55,
        0.01,
        0.25,
        100.0,
        0.001,
        True,
    )
    (ball,) = s.obstacles.spheres
    np.testing.assert_array_equal(ball.center, [0.4, 0.3, 0.3])
    assert (ball.name, ball.radius, ball.delta, ball.zeta, ball.kappa, ball.eta, ball.dsm) == (
        "ball",
        0.1,
        0.01,
        0.4,
        150.0,
        0.001,
        True,
    )
    (post,) = s.obstacles.cylinders
    np.testing.assert_array_equal(post.p0, [0.5, -0.2, 0.0])
    np.testing.assert_array_equal(post.p1, [0.5, -0.2, 0.8])
    assert (post.name, post.radius, post.zeta, post.kappa) == ("post", 0.05, 0.4, 150.0)
    assert [o.name for o in s.obstacles.all] == ["wall", "ball", "post"]
    assert s.expect == (Expectation("max_violation.wall", max=0.0005), Expectation("min_dsm", min=0.0))
    # qA puts the hand into the ball and qB into the wall: the ERG will stop short (warnings).
    assert [(w.key, w.message.split(" m from ")[1].split(" ")[1]) for w in s.warnings] == [
        ("reference.joint_steps[0].q", "'ball'"),
        ("reference.joint_steps[1].q", "'wall'"),
    ]
    assert s.source == path
    assert s.source_text == path.read_text()
    assert "include" not in s.resolved


def test_include_by_absolute_path_gives_the_same_scenario(tmp_path: Path) -> None:
    relative = load_scenario(example(tmp_path))
    absolute = write(tmp_path, "abs.yaml", EXAMPLE.format(include=PAPER_CONFIG))
    again = load_scenario(absolute)
    moved = dataclasses.replace(
        again, source=relative.source, source_text=relative.source_text, warnings=relative.warnings
    )
    assert moved == relative
    assert [(w.key, w.message) for w in again.warnings] == [(w.key, w.message) for w in relative.warnings]


def test_the_paper_config_alone_supplies_robot_and_erg(tmp_path: Path) -> None:
    s = load_scenario(scenario_file(tmp_path))
    assert s.erg.ee_velocity.enabled and s.erg.ee_velocity.kappa == 70.0
    assert s.robot.payload is not None and s.robot.payload.mass == 2.5
    np.testing.assert_array_equal(s.robot.q0, Q0)


def test_resolved_yaml_round_trip(tmp_path: Path) -> None:
    original = load_scenario(example(tmp_path), ["reference.joint_steps[0].q[3]=-3.1"])
    assert len(original.warnings) == 2  # qA outside the joint range, qB in the wall
    text = original.resolved_yaml()
    assert text.startswith("include: []") and text.count("include") == 1  # whole: nothing merged underneath
    again = load_scenario(write(tmp_path, "resolved.yaml", text))
    assert again.resolved == original.resolved
    assert again.resolved_yaml() == text
    same_origin = dataclasses.replace(
        again, source=original.source, source_text=original.source_text, warnings=original.warnings
    )
    assert same_origin == original
    assert [(w.key, w.message) for w in again.warnings] == [(w.key, w.message) for w in original.warnings]


def test_round_trip_of_a_disabled_erg_and_a_disabled_term(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        """\
        erg: {enabled: false}
        """,
    )
    # The include fills the terms; --set them away to leave a partial block.
    original = load_scenario(path, ["erg={enabled: false, torque: {enabled: false}}"])
    again = load_scenario(write(tmp_path, "resolved.yaml", original.resolved_yaml()))
    assert dataclasses.replace(again, source=original.source, source_text=original.source_text) == original
    assert again.erg.prediction is None and again.erg.eta is None


# --------------------------------------------------------------------------------------------
# Includes
# --------------------------------------------------------------------------------------------


def test_include_deep_merge_order_and_relative_paths(tmp_path: Path) -> None:
    # scenario.yaml includes [inc/first.yaml, inc/second.yaml]; first includes the paper's
    # configuration, second includes deeper/base.yaml (relative to inc/). Later includes win over
    # earlier ones (second with everything beneath it wins over first), the file itself wins over all.
    write(
        tmp_path,
        "inc/first.yaml",
        f"""\
        include: {PAPER_CONFIG}
        seed: 2
        description: from first
        rates: {{erg: 200, perception: 50}}
        robot: {{kd: [1, 1, 1, 1, 1, 1, 1]}}
        """,
    )
    write(
        tmp_path,
        "inc/second.yaml",
        """\
        include: deeper/base.yaml
        seed: 3
        robot:
          kp: [1, 2, 3, 4, 5, 6, 7]
          payload: {mass: 1.0}
        """,
    )
    write(tmp_path, "inc/deeper/base.yaml", "description: from base\nrates: {control: 2000}\n")
    path = write(
        tmp_path,
        "scenario.yaml",
        """\
        name: merged
        duration: 2
        include: [inc/first.yaml, inc/second.yaml]
        robot:
          kp: [9, 9, 9, 9, 9, 9, 9]
        """,
    )
    s = load_scenario(path)
    assert s.seed == 3  # second (later) wins over first
    assert s.description == "from base"  # second's own include is part of second
    assert (s.rates.control, s.rates.erg, s.rates.perception) == (2000.0, 200.0, 50.0)  # mappings merge
    np.testing.assert_array_equal(s.robot.kp, [9] * 7)  # the file itself wins; lists replace
    np.testing.assert_array_equal(s.robot.kd, [1] * 7)  # first's, over the paper's
    assert s.robot.payload is not None and s.robot.payload.mass == 1.0  # second's
    np.testing.assert_array_equal(s.robot.payload.com, [0.0, 0.0, 0.05])  # panda.yaml's, merged beneath
    np.testing.assert_array_equal(s.robot.limits.tau_max, [87, 87, 87, 87, 12, 12, 12])  # panda.yaml, 3 deep
    assert s.resolved["rates"] == {"control": 2000, "erg": 200, "perception": 50}


def test_problems_cite_the_file_that_supplied_the_final_value(tmp_path: Path) -> None:
    write(
        tmp_path,
        "base.yaml",
        f"""\
        include: {PAPER_CONFIG}
        seed: -1
        rates: {{erg: -5, perception: -6}}
        """,
    )
    path = write(
        tmp_path,
        "scenario.yaml",
        """\
        name: t
        duration: 1
        include: base.yaml
        rates:
          erg: 100
        """,
    )
    problems = problems_of(path)
    base = str(tmp_path / "base.yaml")
    assert [str(p) for p in problems] == [
        f"{base}:2: seed: must be >= 0, got -1",
        f"{base}:3: rates.perception: must be > 0, got -6",
    ]


def test_q0_error_cites_panda_yaml_when_it_comes_from_there(tmp_path: Path) -> None:
    # The scenario narrows joint 4's range so that panda.yaml's q0 falls outside it.
    path = scenario_file(
        tmp_path,
        """\
        robot:
          limits:
            q_max: [2.8973, 1.7628, 2.8973, -2.5, 2.8973, 3.7525, 2.8973]
        """,
    )
    (problem,) = problems_of(path)
    panda = os.path.normpath(os.path.join(os.path.dirname(str(PAPER_CONFIG)), "panda.yaml"))
    panda_lines = Path(panda).read_text().splitlines()
    q0_line = next(i for i, line in enumerate(panda_lines, 1) if line.strip().startswith("q0:"))
    assert (problem.file, problem.line, problem.key) == (panda, q0_line, "robot.q0")
    assert problem.message == "joint 4 is outside the joint range: -2.3562 rad not in [-3.0718, -2.5]"


def test_include_cycle_names_the_chain(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "a.yaml", "name: a\nduration: 1\ninclude: b.yaml\n")
    write(tmp_path, "b.yaml", "seed: 1\ninclude: [a.yaml]\n")
    (problem,) = problems_of(Path("a.yaml"))
    assert str(problem) == "b.yaml:2: include[0]: include cycle: a.yaml -> b.yaml -> a.yaml"


def test_a_file_including_itself_is_a_cycle(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "sub/self.yaml", "include: ./self.yaml\nname: a\n")
    (problem,) = problems_of(Path("sub/self.yaml"))
    assert str(problem) == "sub/self.yaml:1: include: include cycle: sub/self.yaml -> sub/self.yaml"


def test_the_same_file_included_twice_is_not_a_cycle(tmp_path: Path) -> None:
    write(tmp_path, "common.yaml", "seed: 4\n")
    write(tmp_path, "left.yaml", "include: common.yaml\n")
    write(tmp_path, "right.yaml", "include: common.yaml\n")
    path = write(tmp_path, "s.yaml", f"name: t\nduration: 1\ninclude: [{PAPER_CONFIG}, left.yaml, right.yaml]\n")
    assert load_scenario(path).seed == 4


def test_missing_include(tmp_path: Path) -> None:
    path = write(tmp_path, "s.yaml", f"name: t\nduration: 1\ninclude:\n  - {PAPER_CONFIG}\n  - nope.yaml\n")
    (problem,) = problems_of(path)
    assert (problem.file, problem.line, problem.key) == (str(path), 5, "include[1]")
    assert problem.message == (
        f"cannot read the included file 'nope.yaml' ({tmp_path / 'nope.yaml'}): No such file or directory"
    )


def test_include_must_name_files(tmp_path: Path) -> None:
    path = write(tmp_path, "s.yaml", "name: t\nduration: 1\ninclude: {a: 1}\n")
    (problem,) = problems_of(path)
    assert str(problem) == f"{path}:3: include: expected a file name or a list of file names, got a mapping"


def test_missing_scenario_file(tmp_path: Path) -> None:
    path = tmp_path / "absent.yaml"
    (problem,) = problems_of(path)
    assert str(problem) == f"{path}: cannot read the scenario file: No such file or directory"


def test_scenario_error_is_an_ergsim_error() -> None:
    error = ScenarioError([Problem("a.yaml", 3, "x", "bad"), Problem("--set", None, "y", "worse")])
    assert isinstance(error, ErgsimError)
    assert str(error) == "a.yaml:3: x: bad\n--set: y: worse"


def test_problem_str() -> None:
    problem = Problem("scenarios/x.yaml", 12, "obstacles.walls[0].zeta", "must exceed delta (0.01 m), got 0.005")
    assert str(problem) == "scenarios/x.yaml:12: obstacles.walls[0].zeta: must exceed delta (0.01 m), got 0.005"
    assert str(Problem("x.yaml", None, "seed", "bad")) == "x.yaml: seed: bad"
    assert str(Problem("x.yaml", 2, "q", "odd", "warning")) == "x.yaml:2: q: odd"  # the printer says "warning:"


# --------------------------------------------------------------------------------------------
# YAML itself
# --------------------------------------------------------------------------------------------


def test_yaml_syntax_error_with_line(tmp_path: Path) -> None:
    path = write(tmp_path, "s.yaml", "name: t\nrobot:\n  q0: [1, 2\n  kp: 3\n")
    (problem,) = problems_of(path)
    assert (problem.file, problem.line, problem.key) == (str(path), 4, "")
    assert problem.message == "YAML syntax error: expected ',' or ']', but got ':' (while parsing a flow sequence)"


def test_yaml_syntax_error_in_an_included_file(tmp_path: Path) -> None:
    write(tmp_path, "inc.yaml", "seed: 1\nrates: {control: 1000\n")
    path = write(tmp_path, "s.yaml", "name: t\nduration: 1\ninclude: inc.yaml\n")
    (problem,) = problems_of(path)
    assert problem.file == str(tmp_path / "inc.yaml")
    assert problem.line == 3
    assert problem.message.startswith("YAML syntax error: ")


@pytest.mark.parametrize(
    ("text", "got"),
    [("- 1\n- 2\n", "a list of 2 items"), ("", "an empty document"), ("just words\n", "'just words'")],
)
def test_a_document_that_is_not_a_mapping(tmp_path: Path, text: str, got: str) -> None:
    path = write(tmp_path, "s.yaml", text)
    (problem,) = problems_of(path)
    assert str(problem) == f"{path}: a scenario file must be a mapping of keys to values, got {got}"


def test_an_included_document_that_is_not_a_mapping(tmp_path: Path) -> None:
    write(tmp_path, "inc.yaml", "[1, 2]\n")
    path = write(tmp_path, "s.yaml", "name: t\nduration: 1\ninclude: inc.yaml\n")
    (problem,) = problems_of(path)
    assert problem.file == str(tmp_path / "inc.yaml")
    assert "must be a mapping" in problem.message


def test_duplicate_key_is_an_error_and_the_rest_is_still_checked(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        """\
        erg:
          eta: 0.05
          max_halvings: 3
          eta: 0.06
        seed: -2
        """,
    )
    problems = problems_of(path)
    assert [str(p) for p in problems] == [
        f"{path}:7: erg.eta: duplicate key 'eta' (first on line 5); YAML would keep only the last value",
        f"{path}:8: seed: must be >= 0, got -2",
    ]


def test_duplicate_key_in_a_flow_mapping_of_an_included_file(tmp_path: Path) -> None:
    write(tmp_path, "inc.yaml", "rates: {control: 1000, erg: 100, control: 500}\n")
    path = write(tmp_path, "s.yaml", f"name: t\nduration: 1\ninclude: [{PAPER_CONFIG}, inc.yaml]\n")
    (problem,) = problems_of(path)
    assert (problem.file, problem.line, problem.key) == (str(tmp_path / "inc.yaml"), 1, "rates.control")


def test_merge_keys_are_not_duplicates(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        """\
        obstacles:
          spheres:
            - &ball {name: a, center: [0, 0, 1], radius: 0.1, delta: 0.01, zeta: 0.4, kappa: 150}
            - <<: *ball
              name: b
              radius: 0.2
        """,
    )
    a, b = load_scenario(path).obstacles.spheres
    assert (a.name, a.radius, b.name, b.radius) == ("a", 0.1, "b", 0.2)
    np.testing.assert_array_equal(b.center, [0, 0, 1])


def test_unknown_key_with_did_you_mean_and_line(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        """\
        duraton: 3
        obstacles:
          walls:
            - name: w
              normal: [1, 0, 0]
              d: 0.5
              delta: 0.01
              zeta: 0.2
              kapa: 100
        """,
    )
    problems = problems_of(path)
    assert [str(p) for p in problems] == [
        f"{path}:4: duraton: unknown key 'duraton'; did you mean 'duration'?",
        f"{path}:7: obstacles.walls[0].kappa: required key is missing",  # cites the wall
        f"{path}:12: obstacles.walls[0].kapa: unknown key 'kapa'; did you mean 'kappa'?",
    ]


def test_unknown_key_without_a_close_match_lists_the_valid_keys(tmp_path: Path) -> None:
    path = scenario_file(tmp_path, "rates: {xyz: 1}\n")
    (problem,) = problems_of(path)
    assert str(problem) == f"{path}:4: rates.xyz: unknown key 'xyz'; expected one of: control, erg, perception"


def test_yaml_1_2_floats_are_numbers(tmp_path: Path) -> None:
    # PyYAML reads 1e-3 and 1.5e3 as strings (YAML 1.1); the loader reads them as numbers.
    path = scenario_file(tmp_path, "erg: {eta: 1e-3, torque: {kappa: 1.5e3}}\n")
    s = load_scenario(path)
    assert (s.erg.eta, s.erg.torque.kappa) == (0.001, 1500.0)
    # A quoted one stays a string.
    (problem,) = problems_of(scenario_file(tmp_path, "erg: {eta: '1e-3'}\n"))
    assert problem.message == "expected a number, got '1e-3'"


def test_only_the_safe_loader_is_used(tmp_path: Path) -> None:
    marker = tmp_path / "marker"
    path = scenario_file(
        tmp_path,
        f"""\
        description: !!python/object/apply:os.system ['touch {marker}']
        seed: !!python/object/new:int 3
        """,
    )
    problems = problems_of(path)
    assert [(p.line, p.key) for p in problems] == [(4, "description"), (5, "seed")]
    assert problems[0].message.startswith("unsupported YAML tag 'tag:yaml.org,2002:python/object/apply:os.system'")
    assert problems[1].message.startswith("bad value: could not determine a constructor")
    assert not marker.exists()


def test_scenario_is_frozen_with_read_only_arrays(tmp_path: Path) -> None:
    s = load_scenario(scenario_file(tmp_path))
    assert isinstance(s, Scenario)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.duration = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        s.robot.q0[0] = 1.0


def test_the_c_loader_reads_every_shipped_file_as_the_python_loader_does(monkeypatch: pytest.MonkeyPatch) -> None:
    """libyaml's loader (used where PyYAML has it) gives the same values, line marks and problems."""
    import yaml

    from ergsim.scenario import loader

    assert loader.SAFE_LOADER is getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    shipped = sorted({*ROOT.glob("scenarios/**/*.yaml"), *ROOT.glob("configs/*.yaml"), *ROOT.glob("sweeps/*.yaml")})
    assert len(shipped) > 20
    for path in shipped:
        read = []
        for cls in (yaml.SafeLoader, loader.SAFE_LOADER):
            monkeypatch.setattr(loader, "SAFE_LOADER", cls)
            locations, problems = {}, loader._Problems()
            data = loader._parse_yaml(path.read_text(encoding="utf-8"), str(path), locations, problems)
            read.append((data, locations, problems.hard + problems.soft))
        assert read[0] == read[1], path


def test_objects_built_in_code_are_checked_as_loaded_ones_are() -> None:
    from pydantic import ValidationError

    from ergsim.keys import problems
    from ergsim.scenario import Rates

    with pytest.raises(ValidationError) as error:
        Rates(control=1000.0, erg=300.0)
    assert problems(Rates, error.value) == [
        (("erg",), "the control rate (1000 Hz) must be a whole multiple of the ERG rate (300 Hz)", 2)
    ]
    with pytest.raises(ValidationError):
        Rates(erg="100")  # strict: a string is not a number
