"""Validation of every section: defaults, types, lengths, ranges, cross-checks, expectations."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from ergsim.scenario import Expectation, TermSpec, load_scenario

from .helpers import PANDA_CONFIG, PAPER_CONFIG, problem_at, problems_of, scenario_file, write

ROBOT = f"""\
name: t
duration: 5
include: {PANDA_CONFIG}
"""
"""A scenario on the robot of configs/panda.yaml alone: no ERG parameters, no rates."""


def write_robot(directory: Path, body: str) -> Path:
    """A scenario on :data:`ROBOT`; the body (dedented) starts on line 4."""
    return write(directory, "s.yaml", ROBOT + textwrap.dedent(body))


def lines_of(path: Path, overrides: tuple[str, ...] = ()) -> list[str]:
    """The problems of loading ``path`` as ``"line: key: message"`` (the file checked to be ``path``)."""
    problems = problems_of(path, overrides)
    assert all(p.file == str(path) for p in problems), [str(p) for p in problems]
    return [str(p).removeprefix(f"{path}:") for p in problems]


# --------------------------------------------------------------------------------------------
# Defaults
# --------------------------------------------------------------------------------------------


def test_defaults(tmp_path: Path) -> None:
    path = write_robot(
        tmp_path,
        """\
        robot:
          payload: {mass: 1.0}
        erg:
          eta: 0.05
          prediction: {dt: 0.002, steps: 100}
          terminal_energy: {e_term: 12.0, kappa: 7.5}
          torque: {enabled: false}
          joint_position: {enabled: false}
          joint_velocity: {enabled: false}
          ee_velocity: {enabled: false}
        obstacles:
          spheres:
            - {name: ball, center: [0, 0, 1], radius: 0.1, delta: 0.01, zeta: 0.4, kappa: 150}
        """,
    )
    s = load_scenario(path)
    assert (s.description, s.seed) == ("", 0)
    assert (s.rates.control, s.rates.erg, s.rates.perception) == (1000.0, 100.0, 100.0)
    np.testing.assert_array_equal(s.robot.dq0, np.zeros(7))
    assert (s.robot.hand, s.robot.halt_on_reflex) == (False, False)
    assert s.robot.payload is not None
    np.testing.assert_array_equal(s.robot.payload.com, [0.0, 0.0, 0.05])  # panda.yaml's, mass replaced
    assert s.robot.payload.mass == 1.0 and s.robot.payload.inertia is None
    erg = s.erg
    assert (erg.enabled, erg.update, erg.max_halvings, erg.safeguard_dt) == (True, "safeguarded", 10, None)
    assert erg.torque == TermSpec(enabled=False, kappa=None)
    assert erg.joint_position == TermSpec(enabled=False, kappa=None)
    assert erg.terminal_energy == TermSpec(enabled=True, kappa=7.5, e_term=12.0)
    assert s.reference.joint_steps == ()
    (ball,) = s.obstacles.spheres
    assert (ball.eta, ball.dsm) == (0.001, True)
    assert s.obstacles.walls == () and s.obstacles.cylinders == ()
    assert s.expect == ()
    # The defaults are written into resolved.
    assert s.resolved["rates"] == {"control": 1000.0, "erg": 100.0, "perception": 100.0}
    assert s.resolved["robot"]["dq0"] == [0.0] * 7
    assert s.resolved["robot"]["payload"] == {"mass": 1.0, "com": [0.0, 0.0, 0.05], "inertia": None, "radius": 0.05}
    assert s.resolved["erg"]["torque"] == {"enabled": False}
    assert s.resolved["obstacles"]["spheres"][0]["eta"] == 0.001
    assert s.resolved["reference"] == {"joint_steps": []}
    assert s.resolved["safety"]["method"] == "erg" and s.safety_method == "erg"
    assert list(s.resolved) == ["name", "description", "duration", "seed", "rates", "robot", "erg", "safety"] + [
        "reference",
        "obstacles",
        "humans",
        "perception",
        "expect",
    ]
    assert s.humans == () and s.perception.latency == 0.0 and s.reference.pose is None


def test_payload_null_and_inertia(tmp_path: Path) -> None:
    s = load_scenario(scenario_file(tmp_path, "robot: {payload: null}\n"))
    assert s.robot.payload is None
    # 6 values: ixx, iyy, izz, ixy, ixz, iyz (Payload's order), a physically valid tensor.
    s = load_scenario(scenario_file(tmp_path, "robot: {payload: {mass: 0.7, inertia: [1, 2, 3, 0.1, 0, 0]}}\n"))
    assert s.robot.payload is not None and s.robot.payload.inertia is not None
    np.testing.assert_array_equal(s.robot.payload.inertia, [1, 2, 3, 0.1, 0, 0])
    s = load_scenario(scenario_file(tmp_path, "robot: {payload: {mass: 0.7, inertia: [1, 2, 3]}}\n"))
    assert s.robot.payload is not None and s.robot.payload.inertia is not None and len(s.robot.payload.inertia) == 3
    (line,) = lines_of(scenario_file(tmp_path, "robot: {payload: {mass: 0.7, inertia: [1, 2, 3, 4]}}\n"))
    assert line == "4: robot.payload.inertia: expected 3 or 6 values, got 4"


def test_a_disabled_erg_may_be_partial(tmp_path: Path) -> None:
    path = write_robot(tmp_path, "erg: {enabled: false, torque: {kappa: 9}}\n")
    erg = load_scenario(path).erg
    assert (erg.enabled, erg.eta, erg.prediction) == (False, None, None)
    assert erg.torque == TermSpec(enabled=True, kappa=9.0)
    assert erg.terminal_energy == TermSpec(enabled=False, kappa=None)
    # What it gives is still checked.
    (line,) = lines_of(write_robot(tmp_path, "erg: {enabled: false, torque: {kappa: -9}}\n"))
    assert line == "4: erg.torque.kappa: must be > 0, got -9"


def test_an_enabled_erg_demands_its_parameters_and_every_term(tmp_path: Path) -> None:
    path = write_robot(tmp_path, "erg:\n  torque: {kappa: 9}\n  joint_position: {}\n")
    hint = " (give its parameters, or write {enabled: false} to drop the term)"
    assert lines_of(path) == [
        "4: erg.eta: required key is missing",
        "4: erg.prediction: required key is missing (e.g. {dt: 0.002, steps: 100})",
        f"4: erg.terminal_energy: required key is missing{hint}",
        f"4: erg.joint_velocity: required key is missing{hint}",
        f"4: erg.ee_velocity: required key is missing{hint}",
        "6: erg.joint_position.kappa: required key is missing",
        "6: erg.joint_position.delta: required key is missing",
        "6: erg.joint_position.zeta: required key is missing",
    ]


def test_an_enabled_erg_needs_an_enabled_term(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        """\
        erg:
          terminal_energy: {enabled: false}
          torque: {enabled: false}
          joint_position: {enabled: false}
          joint_velocity: {enabled: false}
          ee_velocity: {enabled: false}
        """,
    )
    (line,) = lines_of(path)
    assert line == (
        "4: erg: at least one term (terminal_energy, torque, joint_position, joint_velocity, ee_velocity) "
        "must be enabled when the ERG is"
    )


def test_missing_top_level_keys(tmp_path: Path) -> None:
    path = write(tmp_path, "s.yaml", f"include: {PANDA_CONFIG}\nerg: {{enabled: false}}\n")
    problems = problems_of(path)
    assert [(p.file, p.line, p.key, p.message) for p in problems] == [
        (str(path), None, "name", "required key is missing"),
        (str(path), None, "duration", "required key is missing"),
    ]


# --------------------------------------------------------------------------------------------
# Bad values, one class at a time (the body starts on line 4)
# --------------------------------------------------------------------------------------------

BAD_VALUES = {
    "wrong length": (
        "robot:\n  kp: [120, 120, 120, 100, 50, 45]\n",
        ["5: robot.kp: expected 7 values, got 6"],
    ),
    "string for a number": ("erg: {eta: abc}\n", ["4: erg.eta: expected a number, got 'abc'"]),
    "string in a vector": (
        "robot:\n  kd: [8, 8, 'abc', 5, 2, 2, 1]\n",
        ["5: robot.kd[2]: expected a number, got 'abc' (joint 3)"],
    ),
    "bool for a number": ("rates: {erg: true}\n", ["4: rates.erg: expected a number, got true"]),
    "mapping for a list": (
        "obstacles: {walls: {name: w}}\n",
        ["4: obstacles.walls: expected a list, got a mapping"],
    ),
    "mapping for a vector": (
        "robot: {q0: {a: 1}}\n",
        ["4: robot.q0: expected a list of 7 numbers, got a mapping"],
    ),
    "list for a mapping": ("rates: [1000, 100]\n", ["4: rates: expected a mapping, got a list of 2 items"]),
    "string for a bool": ("robot: {hand: yes please}\n", ["4: robot.hand: expected true or false, got 'yes please'"]),
    "nan": ("erg: {eta: .nan}\n", ["4: erg.eta: must be finite, got nan"]),
    "inf in a vector": (
        "robot:\n  q0: [0, -0.7854, 0, -2.3562, 0, 1.5708,\n       .inf]\n",
        ["6: robot.q0[6]: must be finite, got inf (joint 7)"],
    ),
    "negative gain": (
        "robot:\n  kp: [120, 120, 120, -100, 50, 45, 15]\n",
        ["5: robot.kp[3]: must be > 0, got -100 (joint 4)"],
    ),
    "zero gain": ("erg: {torque: {kappa: 0}}\n", ["4: erg.torque.kappa: must be > 0, got 0"]),
    "negative rate": ("rates: {perception: -100}\n", ["4: rates.perception: must be > 0, got -100"]),
    "negative mass": ("robot: {payload: {mass: -2.5}}\n", ["4: robot.payload.mass: must be >= 0, got -2.5"]),
    "unphysical inertia": (
        "robot: {payload: {mass: 1.0, inertia: [1, 1, 5]}}\n",
        ["4: robot.payload.inertia: violates the triangle inequality, principal moments [1. 1. 5.]"],
    ),
    "indefinite inertia": (
        "robot: {payload: {mass: 1.0, inertia: [1, 1, 1, 2, 0, 0]}}\n",
        ["4: robot.payload.inertia: must be positive semi-definite, principal moments [-1.  1.  3.]"],
    ),
    "negative limit": (
        "robot:\n  limits:\n    dq_max: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, -2.61]\n",
        ["6: robot.limits.dq_max[6]: must be > 0, got -2.61 (joint 7)"],
    ),
    "float seed": ("seed: 1.5\n", ["4: seed: expected an integer, got 1.5"]),
    "negative seed": ("seed: -1\n", ["4: seed: must be >= 0, got -1"]),
    "zero steps": ("erg: {prediction: {steps: 0}}\n", ["4: erg.prediction.steps: must be >= 1, got 0"]),
    "bad update": ("erg: {update: literall}\n", ["4: erg.update: must be 'safeguarded' or 'literal', got 'literall'"]),
    "safeguard_dt": ("erg: {safeguard_dt: 0}\n", ["4: erg.safeguard_dt: must be > 0, got 0"]),
    "rate not a multiple": (
        "rates: {erg: 300}\n",
        ["4: rates.erg: the control rate (1000 Hz) must be a whole multiple of the ERG rate (300 Hz)"],
    ),
    "erg faster than control": (
        "rates: {control: 100, erg: 1000}\n",
        ["4: rates.erg: the control rate (100 Hz) must be a whole multiple of the ERG rate (1000 Hz)"],
    ),
    "joint zeta not above delta": (
        "erg: {joint_position: {delta: 0.2, zeta: 0.15}}\n",
        ["4: erg.joint_position.zeta: must exceed delta (0.2 rad), got 0.15"],
    ),
    "q0 outside the joint range": (
        "robot:\n  q0: [0, -0.7854, 0, -3.2, 0, 1.5708, 3.0]\n",
        [
            "5: robot.q0: joint 4 is outside the joint range: -3.2 rad not in [-3.0718, -0.0698]",
            "5: robot.q0: joint 7 is outside the joint range: 3 rad not in [-2.8973, 2.8973]",
        ],
    ),
    "q_min not below q_max": (
        "robot:\n  limits:\n    q_min: [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, 3.8, -2.8973]\n"
        "    q_max: [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]\n",
        ["7: robot.limits.q_max[5]: must be > q_min (3.8 rad) at joint 6, got 3.7525"],
    ),
}


@pytest.mark.parametrize(("body", "expected"), list(BAD_VALUES.values()), ids=list(BAD_VALUES))
def test_bad_values(tmp_path: Path, body: str, expected: list[str]) -> None:
    assert lines_of(scenario_file(tmp_path, body)) == expected


@pytest.mark.parametrize(
    ("top", "expected"),
    [
        ("name: t\nduration: -1\n", "2: duration: must be > 0, got -1"),
        ("name: t\nduration: 0\n", "2: duration: must be > 0, got 0"),
        ("name: t\nduration: .inf\n", "2: duration: must be finite, got inf"),
        (
            "name: my run\nduration: 1\n",
            "1: name: must match [A-Za-z0-9_.-]+ (it names the output folder), got 'my run'",
        ),
        ("name: ..\nduration: 1\n", "1: name: must not be '.' or '..' (it names the output folder)"),
        ("name: 12\nduration: 1\n", "1: name: expected a string, got 12"),
        ("name: t\nduration: 1\ndescription: [a]\n", "3: description: expected a string, got a list of 1 item"),
    ],
)
def test_bad_top_level_values(tmp_path: Path, top: str, expected: str) -> None:
    path = write(tmp_path, "s.yaml", top + f"include: {PAPER_CONFIG}\n")
    assert lines_of(path) == [expected]


def test_every_problem_is_collected(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        """\
        seed: -1
        rates: {control: abc}
        robot:
          kp: [1, 2]
          kd: [1, 1, 1, 1, 1, 1, -1]
        erg: {eta: -0.05, max_halvings: 1.5}
        obstacles:
          spheres:
            - {name: s, center: [0, 0], radius: -0.1, delta: 0.01, zeta: 0.4, kappa: 150}
        """,
    )
    assert lines_of(path) == [
        "4: seed: must be >= 0, got -1",
        "5: rates.control: expected a number, got 'abc'",
        "7: robot.kp: expected 7 values, got 2",
        "8: robot.kd[6]: must be > 0, got -1 (joint 7)",
        "9: erg.eta: must be > 0, got -0.05",
        "9: erg.max_halvings: expected an integer, got 1.5",
        "12: obstacles.spheres[0].center: expected 3 values, got 2",
        "12: obstacles.spheres[0].radius: must be > 0, got -0.1",
    ]


# --------------------------------------------------------------------------------------------
# Reference
# --------------------------------------------------------------------------------------------


def test_reference_outside_the_joint_range_is_a_warning(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        """\
        reference:
          joint_steps:
            - {t: 0.5, q: [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]}
            - t: 1.5
              q: [0.18, 0.24, -0.85, -0.01, 0.14, 1.81, 0.85]
        """,
    )
    s = load_scenario(path)
    (warning,) = s.warnings
    assert (warning.file, warning.line, warning.key, warning.severity) == (
        str(path),
        8,
        "reference.joint_steps[1].q",
        "warning",
    )
    assert warning.message == (
        "outside the joint range at joint 4 (-0.01 rad not in [-3.0718, -0.0698]): the ERG will stop short"
    )
    assert [step.t for step in s.reference.joint_steps] == [0.5, 1.5]


@pytest.mark.parametrize(
    ("override", "promise"),
    [
        ("erg.terminal=[energy,clearance]", "erg.terminal has no joint_range, so the range is held over the horizon"),
        ("erg.joint_position.enabled=false", "erg.joint_position is disabled, so nothing holds the range"),
        ("erg.enabled=false", "the ERG is off (erg.enabled: false), so PD+g drives the arm past the limit"),
        ("safety.method=ssm", "safety.method ssm does not hold the joint range after a step"),
    ],
)
def test_the_warning_says_whether_the_range_is_held(tmp_path: Path, override: str, promise: str) -> None:
    """ "The ERG will stop short" only where it can keep that promise: its joint-range term and the
    joint-range terminal set hold the range before and after the horizon."""
    path = scenario_file(
        tmp_path,
        """\
        reference:
          joint_steps:
            - {t: 0.5, q: [0.18, 0.24, -0.85, -3.3, 0.14, 1.81, 0.85]}
        """,
    )
    (warning,) = load_scenario(path, [override]).warnings
    assert warning.message.startswith("outside the joint range at joint 4 (-3.3 rad not in [-3.0718, -0.0698]): ")
    assert promise in warning.message and "stop short" not in warning.message


@pytest.mark.parametrize(
    ("times", "expected"),
    [
        ([0.5, 5.0], ["7: reference.joint_steps[1].t: must be before the end of the run (duration 5 s), got 5"]),
        ([0.5, 7.0], ["7: reference.joint_steps[1].t: must be before the end of the run (duration 5 s), got 7"]),
        ([1.0, 0.5], ["7: reference.joint_steps[1].t: step times must increase strictly: 0.5 follows 1"]),
        ([1.0, 1.0], ["7: reference.joint_steps[1].t: step times must increase strictly: 1 follows 1"]),
        ([-0.1, 1.0], ["6: reference.joint_steps[0].t: must be >= 0, got -0.1"]),
    ],
)
def test_step_times(tmp_path: Path, times: list[float], expected: list[str]) -> None:
    q = "[0, -0.7854, 0, -2.3562, 0, 1.5708, 0.7854]"
    steps = "".join(f"    - {{t: {t}, q: {q}}}\n" for t in times)
    path = scenario_file(tmp_path, "reference:\n  joint_steps:\n" + steps)  # the steps on lines 6 and 7
    assert lines_of(path) == expected


def test_reference_step_needs_seven_joints(tmp_path: Path) -> None:
    path = scenario_file(tmp_path, "reference:\n  joint_steps:\n    - {t: 1, q: [0, 0, 0]}\n    - 3\n")
    assert lines_of(path) == [
        "6: reference.joint_steps[0].q: expected 7 values, got 3",
        "7: reference.joint_steps[1]: expected a mapping, got 3",
    ]


# --------------------------------------------------------------------------------------------
# Obstacles
# --------------------------------------------------------------------------------------------

SHAPE = "delta: 0.01, zeta: 0.25, kappa: 100"


def test_wall_normals(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        f"""\
        obstacles:
          walls:
            - {{name: a, normal: [0, 3, 4], d: 1.5, {SHAPE}}}
            - {{name: b, normal_deg: 90, d: 1.5, {SHAPE}, eta: 0.01, dsm: false}}
        """,
    )
    a, b = load_scenario(path).obstacles.walls
    np.testing.assert_allclose(a.normal, [0.0, 0.6, 0.8])
    np.testing.assert_allclose(b.normal, [math.cos(math.pi / 2), 1.0, 0.0])
    assert (b.d, b.eta, b.dsm) == (1.5, 0.01, False)


@pytest.mark.parametrize(
    ("wall", "expected"),
    [
        (
            f"normal: [1, 0, 0], normal_deg: 310, d: 0.5, {SHAPE}",
            "6: obstacles.walls[0]: give exactly one of normal (3 values) or normal_deg (degrees): "
            "both normal and normal_deg are given",
        ),
        (
            f"d: 0.5, {SHAPE}",
            "6: obstacles.walls[0]: give exactly one of normal (3 values) or normal_deg (degrees): "
            "neither normal nor normal_deg is given",
        ),
        (
            f"normal: [0, 0, 0], d: 0.5, {SHAPE}",
            "6: obstacles.walls[0].normal: must be a non-zero vector, got [0, 0, 0]",
        ),
        (f"normal: [1, 0], d: 0.5, {SHAPE}", "6: obstacles.walls[0].normal: expected 3 values, got 2"),
        (
            "normal_deg: 310, d: 0.5, delta: 0.01, zeta: 0.005, kappa: 100",
            "6: obstacles.walls[0].zeta: must exceed delta (0.01 m), got 0.005",
        ),
        (
            "normal_deg: 310, d: 0.5, delta: -0.01, zeta: 0.2, kappa: 100",
            "6: obstacles.walls[0].delta: must be >= 0, got -0.01",
        ),
        (f"normal_deg: 310, d: 0.5, {SHAPE}, eta: 0", "6: obstacles.walls[0].eta: must be > 0, got 0"),
        (f"normal_deg: 310, {SHAPE}", "6: obstacles.walls[0].d: required key is missing"),
    ],
)
def test_bad_walls(tmp_path: Path, wall: str, expected: str) -> None:
    path = scenario_file(tmp_path, f"obstacles:\n  walls:\n    - {{name: w, {wall}}}\n")
    assert lines_of(path) == [expected]


def test_bad_spheres_and_cylinders(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        f"""\
        obstacles:
          spheres:
            - {{name: s, center: [0, 0, 1], radius: -0.1, {SHAPE}}}
          cylinders:
            - {{name: c, p0: [0, 0, 0], p1: [0, 0, x], radius: 0, {SHAPE}}}
            - {{name: d, p0: [0, 0, 0], radius: 0.1, {SHAPE}, dsm: 1}}
        """,
    )
    assert lines_of(path) == [
        "6: obstacles.spheres[0].radius: must be > 0, got -0.1",
        "8: obstacles.cylinders[0].p1[2]: expected a number, got 'x'",
        "8: obstacles.cylinders[0].radius: must be > 0, got 0",
        "9: obstacles.cylinders[1].p1: required key is missing",
        "9: obstacles.cylinders[1].dsm: expected true or false, got 1",
    ]


@pytest.mark.parametrize(
    "name", ["torque", "joint_position", "joint_velocity", "ee_velocity", "ee_linear_velocity", "terminal_energy"]
)
def test_reserved_obstacle_names(tmp_path: Path, name: str) -> None:
    path = scenario_file(tmp_path, f"obstacles:\n  walls:\n    - {{name: {name}, normal_deg: 0, d: 1, {SHAPE}}}\n")
    assert lines_of(path) == [
        f"6: obstacles.walls[0].name: {name!r} is a reserved name "
        "(it names a constraint or an obstacle type in summary.json)"
    ]


def test_type_names_name_only_the_single_obstacle_of_that_type(tmp_path: Path) -> None:
    # A scenario's only wall may be called "wall": max_violation.wall means that wall either way.
    ok = scenario_file(tmp_path, f"obstacles:\n  walls:\n    - {{name: wall, normal_deg: 0, d: 1, {SHAPE}}}\n")
    assert load_scenario(ok).obstacles.walls[0].name == "wall"
    path = scenario_file(
        tmp_path,
        f"""\
        obstacles:
          walls:
            - {{name: wall, normal_deg: 0, d: 1, {SHAPE}}}
            - {{name: other, normal_deg: 90, d: 1, {SHAPE}}}
          spheres:
            - {{name: wall, center: [0, 0, 1], radius: 0.1, {SHAPE}}}
            - {{name: cylinder, center: [0, 0, 1], radius: 0.1, {SHAPE}}}
        """,
    )
    assert lines_of(path) == [
        "6: obstacles.walls[0].name: 'wall' is a reserved name "
        "(max_violation.wall is the worst over all walls; 'wall' may name the only one)",
        "9: obstacles.spheres[0].name: 'wall' is a reserved name "
        "(it names a constraint or an obstacle type in summary.json)",
        "10: obstacles.spheres[1].name: 'cylinder' is a reserved name "
        "(it names a constraint or an obstacle type in summary.json)",
    ]


def test_obstacle_names_are_unique_across_types(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path,
        f"""\
        obstacles:
          walls:
            - {{name: thing, normal_deg: 0, d: 1, {SHAPE}}}
          cylinders:
            - {{name: thing, p0: [0, 0, 0], p1: [0, 0, 1], radius: 0.1, {SHAPE}}}
            - {{name: 'a.b', p0: [0, 0, 0], p1: [0, 0, 1], radius: 0.1, {SHAPE}}}
        """,
    )
    assert lines_of(path) == [
        "8: obstacles.cylinders[0].name: 'thing' is already the name of obstacles.walls[0]",
        "9: obstacles.cylinders[1].name: must match [A-Za-z0-9_-]+ "
        "(it is used in expect paths such as min_clearance.<name>), got 'a.b'",
    ]


# --------------------------------------------------------------------------------------------
# Expectations
# --------------------------------------------------------------------------------------------

OBSTACLES = f"""\
obstacles:
  walls:
    - {{name: wall, normal_deg: 310, d: 0.55, {SHAPE}}}
  spheres:
    - {{name: head, center: [0.4, 0.3, 0.3], radius: 0.1, {SHAPE}}}
"""
"""Five lines; an expect block after it starts on line 9."""


def obstacles_and(directory: Path, body: str) -> Path:
    """A scenario with :data:`OBSTACLES` (lines 4-8), then ``body`` (dedented) from line 9."""
    return scenario_file(directory, OBSTACLES + textwrap.dedent(body))


def test_expectations_in_every_form(tmp_path: Path) -> None:
    path = obstacles_and(
        tmp_path,
        """\
        expect:
          max_violation: {wall: 0.0005, torque: 0.0, head: {max: 0.001}}
          max_violation.joint_velocity: 0.01
          min_clearance: {head: 0.02, wall: {min: -0.01, max: 0.3}}
          min_mesh_clearance.head: 0.01
          min_dsm: 0.0
          dsm_zero_fraction: 0.1
          final_error: {qr_qv: 0.001, qr_q: {max: 0.002}}
          max_speed_when_delta_zero: 0.05
          status: completed
          reflexes: none
        """,
    )
    assert load_scenario(path).expect == (
        Expectation("max_violation.wall", max=0.0005),
        Expectation("max_violation.torque", max=0.0),
        Expectation("max_violation.head", max=0.001),
        Expectation("max_violation.joint_velocity", max=0.01),
        Expectation("min_clearance.head", min=0.02),
        Expectation("min_clearance.wall", min=-0.01, max=0.3),
        Expectation("min_mesh_clearance.head", min=0.01),
        Expectation("min_dsm", min=0.0),
        Expectation("dsm_zero_fraction", max=0.1),
        Expectation("final_error.qr_qv", max=0.001),
        Expectation("final_error.qr_q", max=0.002),
        Expectation("max_speed_when_delta_zero", max=0.05),
        Expectation("status", equals="completed"),
        Expectation("reflexes", equals="none"),
    )


def test_reflexes_any_of(tmp_path: Path) -> None:
    path = scenario_file(
        tmp_path, "expect:\n  status: halted_by_reflex\n  reflexes: {any_of: [torque, ee_linear_velocity]}\n"
    )
    assert load_scenario(path).expect == (
        Expectation("status", equals="halted_by_reflex"),
        Expectation("reflexes", any_of=("torque", "ee_linear_velocity")),
    )


def test_bad_expectations(tmp_path: Path) -> None:
    path = obstacles_and(
        tmp_path,
        """\
        expect:
          max_violaton: {wall: 0.0005}
          max_violation: {walls: 0.1, wall: abc}
          min_clearance: {box: 0.01, head: {min: 0.2, max: 0.1}}
          min_dsm: {minimum: 0}
          final_error: 0.1
          status: complete
          reflexes: {any_of: [torque, joint_pos]}
          max_violation.wall: 0.1
        """,
    )
    assert lines_of(path) == [
        "10: expect.max_violaton: unknown check 'max_violaton'; did you mean 'max_violation'?",
        "11: expect.max_violation.walls: unknown check 'max_violation.walls'; did you mean 'wall'?",
        "11: expect.max_violation.wall: expected a number, got 'abc' (or a mapping {min: ..., max: ...})",
        "12: expect.min_clearance.box: unknown check 'min_clearance.box'; expected one of: wall, head",
        "12: expect.min_clearance.head: min (0.2) must not exceed max (0.1)",
        "13: expect.min_dsm.minimum: unknown key 'minimum'; did you mean 'min'?",
        "13: expect.min_dsm: expected a bound: a number or a mapping {min: ..., max: ...}",
        "14: expect.final_error: expected a mapping of checks under 'final_error' (e.g. {qr_qv: ...}), got 0.1",
        "15: expect.status: must be one of completed, interrupted, failed, halted_by_reflex, timed_out, got 'complete'",
        "16: expect.reflexes.any_of[1]: unknown reflex kind 'joint_pos'; did you mean 'joint_position' or "
        "'joint_velocity'?",
        "17: expect.max_violation.wall: check 'max_violation.wall' is given twice: as max_violation.wall: ... "
        "and on line 11 as max_violation: {wall: ...}",
    ]


def test_a_check_given_twice_names_where_each_spelling_is(tmp_path: Path) -> None:
    """The other spelling may come from an include or from --set: the message says where."""
    write(tmp_path, "checks.yaml", "expect:\n  max_error: {qr_q: 0.1}\n")
    path = write(
        tmp_path,
        "s.yaml",
        f"name: t\nduration: 5\ninclude: [{PAPER_CONFIG}, checks.yaml]\nexpect:\n  max_error.qr_q: 0.2\n",
    )
    (problem,) = problems_of(path)
    assert (problem.file, problem.line, problem.key) == (str(path), 5, "expect.max_error.qr_q")
    assert problem.message == (
        f"check 'max_error.qr_q' is given twice: as max_error.qr_q: ... and at {tmp_path / 'checks.yaml'}:2 "
        "as max_error: {qr_q: ...}"
    )
    path = scenario_file(tmp_path, "expect:\n  max_error.qr_q: 0.2\n")
    (problem,) = problems_of(path, ["expect.max_error.qr_q=0.1"])  # --set spells it nested
    assert (problem.file, problem.key) == ("--set", "expect.max_error.qr_q")
    assert problem.message == (
        f"check 'max_error.qr_q' is given twice: as max_error: {{qr_q: ...}} and at {path}:5 as max_error.qr_q: ..."
    )


def test_expect_must_be_a_mapping(tmp_path: Path) -> None:
    assert lines_of(scenario_file(tmp_path, "expect: [min_dsm]\n")) == [
        "4: expect: expected a mapping, got a list of 1 item"
    ]


def test_problem_at_helper_finds_a_single_problem(tmp_path: Path) -> None:
    problems = problems_of(scenario_file(tmp_path, "seed: -1\nrates: {erg: 0}\n"))
    assert problem_at(problems, "rates.erg").message == "must be > 0, got 0"
