"""Parity: the compiled ERG kernel (ergsim._native) is the same method as the Python one.

Random states, references and obstacle sets (walls, spheres, cylinders, boxes, people's parts
moved between ticks, the paper's payload and a sized one, capsules, both update modes, 100 Hz
and 1 kHz): the predictions, every DSM term, Δ, ρ_att, ρ_rep, the steady-state margins, the
step fraction and the new q_v of both kernels agree to 1e-9 (relative where large).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from ergsim.erg import Governor
from ergsim.erg import native as native_erg
from ergsim.erg.constraints import (
    TerminalClearanceConstraint,
    TerminalJointRangeConstraint,
    TerminalSpeedConstraint,
    TerminalTorqueConstraint,
)
from ergsim.erg.constraints.terminal_limits import LinearisedTail
from ergsim.erg.geometry import point_segment, segment_segment
from ergsim.obstacles.box import BoxConstraint, segment_box
from ergsim.obstacles.cylinder import CylinderConstraint
from ergsim.obstacles.sphere import SphereConstraint
from ergsim.obstacles.wall import WallConstraint
from ergsim.robot import PandaDescription, Payload, RobotModel
from ergsim.robot.capsules import panda_link_radii
from ergsim.rotations import rotation_from_rpy_deg
from tests.conftest import KD, KP, exp1_constraints

native = native_erg.native_module()
pytestmark = pytest.mark.skipif(native is None, reason=f"{native_erg.unavailable_reason()}")

TOLERANCE = 1e-9


def close(actual, expected, what: str) -> None:
    np.testing.assert_allclose(actual, expected, rtol=TOLERANCE, atol=TOLERANCE, err_msg=what)


@dataclass
class Setup:
    """A Python governor, its compiled twin and the obstacles the cases move."""

    name: str
    governor: Governor
    twin: native_erg.NativeGovernor
    moving: list


def _obstacles(body, dsm_off: bool = False) -> list:
    """One of each kind, parked far away (each case moves them near the arm)."""
    far = np.array([5.0, 5.0, 5.0])
    return [
        WallConstraint("wall", [1.0, 0.0, 0.0], 5.0, kappa=100.0, delta=0.01, zeta=0.08, body=body),
        SphereConstraint("ball", far, 0.06, kappa=150.0, delta=0.02, zeta=0.1, body=body),
        CylinderConstraint("arm", far, far + 0.3, 0.05, kappa=150.0, delta=0.02, zeta=0.1, body=body, dsm=not dsm_off),
        BoxConstraint(
            "table", far, [0.3, 0.2, 0.1], rotation_from_rpy_deg([10.0, -20.0, 35.0]), 150.0, 0.01, 0.06, body=body
        ),
    ]


def _setup(
    name: str, limits, *, capsules: bool, sized_payload: bool, update: str, rate: float, terminal: bool, box: bool
):
    payload = Payload(2.5, [0.0, 0.0, 0.05], radius=0.06 if sized_payload else 0.0)
    robot = RobotModel(PandaDescription(hand=False, payload=payload), panda_link_radii(False) if capsules else None)
    obstacles = _obstacles(robot.body, dsm_off=name.endswith("dsm-off"))
    constraints = [*exp1_constraints(limits)]
    static = [obstacles[0], obstacles[3]] if box else [obstacles[0]]
    if terminal:
        constraints.append(TerminalClearanceConstraint(robot, KP, static, kappa=7.5))
        constraints.append(TerminalJointRangeConstraint(limits.q_min, limits.q_max, KP, kappa=7.5))
        tail = LinearisedTail(robot, KP, KD)
        constraints.append(
            TerminalSpeedConstraint(tail, limits.dq_max, limits.ee_linear_speed_max, limits.ee_angular_speed_max, 70.0)
        )
        constraints.append(TerminalTorqueConstraint(tail, limits.tau_max, 9.0))
    constraints += obstacles if box else obstacles[:3]  # (Python's box margins are slow: half the setups)
    governor = Governor(robot, KP, KD, constraints, rate=rate, update=update, safeguard_dt=0.001, prediction_dt=0.002)
    return Setup(name, governor, native_erg.NativeGovernor(governor), obstacles)


@pytest.fixture(scope="module")
def setups(limits) -> list[Setup]:
    return [
        _setup(
            "segments-100Hz",
            limits,
            capsules=False,
            sized_payload=False,
            update="safeguarded",
            rate=100.0,
            terminal=True,
            box=True,
        ),
        _setup(
            "capsules-payload-100Hz",
            limits,
            capsules=True,
            sized_payload=True,
            update="safeguarded",
            rate=100.0,
            terminal=True,
            box=True,
        ),
        _setup(
            "capsules-literal-1kHz",
            limits,
            capsules=True,
            sized_payload=False,
            update="literal",
            rate=1000.0,
            terminal=False,
            box=False,
        ),
        _setup(
            "segments-1kHz-dsm-off",
            limits,
            capsules=False,
            sized_payload=True,
            update="safeguarded",
            rate=1000.0,
            terminal=True,
            box=False,
        ),
    ]


def _place(setup: Setup, rng: np.random.Generator, q_v: np.ndarray) -> None:
    """Move each obstacle near a random point of the arm at q_v, or (one time in two) far away,
    as people's parts move every tick, so that repulsion and margins are active in many cases
    and Δ > 0 in many others."""
    points = setup.governor.robot.create_data().body_points(q_v)
    radius = float(setup.governor.robot.body.radii.max())
    wall, ball, arm, table = setup.moving

    def near() -> np.ndarray:
        if rng.uniform() < 0.5:
            return np.array([4.0, 4.0, 4.0])
        direction = rng.normal(size=3)
        distance = radius + rng.uniform(0.0, 0.35)
        return points[rng.integers(2, points.shape[0])] + direction / np.linalg.norm(direction) * distance

    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    wall.set_plane(normal, float(normal @ near()))
    ball.move(near(), rng.uniform(0.03, 0.1))
    start = near()
    arm.move(start, start + rng.normal(size=3) * 0.2, rng.uniform(0.03, 0.07))
    table.center = near()


def _case(setup: Setup, rng: np.random.Generator, limits):
    span = limits.q_max - limits.q_min
    q = rng.uniform(limits.q_min + 0.1 * span, limits.q_max - 0.1 * span)
    dq = rng.normal(size=7) * rng.choice([0.0, 0.0, 0.1, 0.5])
    q_v = q + rng.normal(size=7) * rng.choice([0.0, 0.0, 0.02, 0.1])
    q_r = q_v + rng.normal(size=7) * rng.choice([0.01, 0.3, 1.0])
    _place(setup, rng, q_v)
    return q, dq, q_v, q_r


CASES_PER_SETUP = 130  # 4 setups: 520 random cases


def _box_face_tie(setup: Setup, q_v: np.ndarray) -> bool:
    """Whether a link within the box's influence has its nearest point inside the box where two
    faces are equally near (of two axes, or both of one axis on its centre plane). Inside, the
    signed distance along a link is piecewise linear, so its least value lies at such a kink, and
    the repulsion's direction (out through "the" nearest face) is decided there by the last bit
    of the box-frame coordinates (NumPy's matrix product and the C++ loop round differently):
    both kernels are right, and may differ."""
    table = setup.moving[3]
    if table not in setup.governor.constraints:
        return False
    config = setup.governor.configuration(q_v)
    body = table.body_for(config.points)
    starts, ends = body.segments(config.points)
    lam, clearance, _, _ = table._nearest(config.points)
    for i in np.flatnonzero(clearance < table.zeta):
        local = (starts[i] + lam[i] * (ends[i] - starts[i]) - table.center) @ table.rotation
        beyond = np.abs(local) - table.half
        depth = np.sort(beyond)
        face = int(np.argmax(beyond))
        # two axes' faces equally near, or the two faces of one axis (on its centre plane)
        if depth[-1] <= 1e-12 and (depth[-1] - depth[-2] < 1e-9 or abs(local[face]) < 1e-9):
            return True
    return False


def test_ticks_agree_with_the_python_governor(setups, limits) -> None:
    """Governor.update and its compiled twin: Δ, every term, ρ_att, ρ_rep, the step fraction, the
    number of predictions and the new q_v."""
    rng = np.random.default_rng(12)
    seen = {"delta>0": 0, "halved": 0, "held": 0, "repelled": 0}
    ties = 0  # cases whose repulsion differs at a box face tie (then rho_rep and q_v are not compared)
    for setup in setups:
        for _ in range(CASES_PER_SETUP):
            q, dq, q_v, q_r = _case(setup, rng, limits)
            expected = setup.governor.update(q, dq, q_v, q_r)
            actual = setup.twin.update(q, dq, q_v, q_r)
            what = f"{setup.name}: q={q.tolist()}, dq={dq.tolist()}, q_v={q_v.tolist()}, q_r={q_r.tolist()}"
            assert list(actual.terms) == list(expected.terms)
            close(list(actual.terms.values()), list(expected.terms.values()), f"terms, {what}")
            close(actual.delta, expected.delta, f"delta, {what}")
            close(actual.rho_att, expected.rho_att, f"rho_att, {what}")
            agree = np.allclose(actual.rho_rep, expected.rho_rep, rtol=TOLERANCE, atol=TOLERANCE)
            if not agree and _box_face_tie(setup, q_v):
                ties += 1
                continue
            close(actual.rho_rep, expected.rho_rep, f"rho_rep, {what}")
            assert actual.step_fraction == expected.step_fraction, what
            assert actual.predictions == expected.predictions, what
            assert actual.prediction_valid == expected.prediction_valid, what
            close(actual.q_v, expected.q_v, f"q_v, {what}")
            seen["delta>0"] += expected.delta > 0
            seen["halved"] += 0 < expected.step_fraction < 1
            seen["held"] += expected.delta > 0 and expected.step_fraction == 0
            seen["repelled"] += bool(np.any(expected.rho_rep))
    # The cases reach every branch of the update; ties are rare.
    assert all(count >= 5 for key, count in seen.items() if key in ("delta>0", "halved", "repelled")), seen
    assert ties <= 0.05 * CASES_PER_SETUP * len(setups), ties


def test_predictions_and_margins_agree(setups, limits) -> None:
    """The rollout (31)-(32) at both steps, the terms of every DSM constraint and the steady-state
    margins, and a batch of candidates in one call."""
    rng = np.random.default_rng(3)
    for setup in setups:
        governor, kernel = setup.governor, setup.twin.kernel
        for _ in range(6):
            q, dq, q_v, _ = _case(setup, rng, limits)
            setup.twin.sync()
            for safeguard, predictor in ((False, governor.predictor), (True, governor.safeguard_predictor)):
                expected = predictor.predict(q, dq, q_v)
                actual = kernel.predict(q, dq, q_v, safeguard)
                assert actual["valid"] == expected.valid
                for key in ("q", "dq", "tau", "points", "ee_twist"):
                    close(actual[key], getattr(expected, key), f"{setup.name} {key}")
                close(actual["terminal_energy"], expected.terminal_energy, "terminal energy")
                delta, terms = governor.dsm(expected)
                close(actual["terms"], list(terms.values()), f"{setup.name} terms")
                close(actual["delta"], delta, f"{setup.name} delta")
            config = governor.configuration(q_v)
            ssm = [c.steady_state_margin(config) for c in governor.dsm_constraints]
            close(kernel.steady_state_margins(q_v), ssm, f"{setup.name} steady-state margins")
            candidates = q_v + rng.normal(size=(3, 7)) * 0.1
            deltas, terms, _, stopped = kernel.dsm(q, dq, candidates, True, False)
            early, _, _, _ = kernel.dsm(q, dq, candidates, True, True)
            for k, candidate in enumerate(candidates):
                delta, expected_terms = governor.dsm(governor.safeguard_predictor.predict(q, dq, candidate))
                close(deltas[k], delta, "batched delta")
                close(terms[k], list(expected_terms.values()), "batched terms")
                assert not stopped[k]
                close(early[k], delta, "delta of a rollout that may stop at the first margin <= 0")


def test_the_linearised_tail_agrees(setups, limits) -> None:
    """LinearisedTail.bounds and the kernel's (the speeds and the torques): the modes at q_v
    (numpy's eig and inverse against Eigen's EigenSolver and LU) give the same bounds whatever
    their order and scaling."""
    rng = np.random.default_rng(31)
    for setup in setups[:2]:
        tail = LinearisedTail(setup.governor.robot, KP, KD)
        kernel = setup.twin.kernel
        for _ in range(40):
            q, dq, q_v, _ = _case(setup, rng, limits)
            q = q_v + rng.normal(size=7) * rng.choice([0.0, 0.01, 0.2])
            close(kernel.tail_bounds(q_v, q, dq), tail.bounds(q_v, q, dq), f"{setup.name} tail bounds")


def test_a_diverging_prediction_gives_zero_delta(setups) -> None:
    setup = setups[0]
    q = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.5])
    dq = np.full(7, 1e6)
    expected = setup.governor.update(q, dq, q, q + 0.1)
    actual = setup.twin.update(q, dq, q, q + 0.1)
    assert actual.delta == expected.delta == 0.0
    assert actual.terms == expected.terms
    assert actual.prediction_valid is expected.prediction_valid is False


def test_geometry_agrees(limits) -> None:
    """The free functions: point-segment, segment-segment (degenerate and parallel cases too),
    segment-box (inside, outside, parallel to a face)."""
    rng = np.random.default_rng(5)
    for k in range(300):
        a, b, c, d, p = (rng.normal(size=3) * 0.3 for _ in range(5))
        if k % 10 == 0:
            b = a.copy()  # a zero-length link
        if k % 10 == 1:
            d = c + (b - a) * 0.7  # parallel segments
        if k % 10 == 2:
            d = c.copy()
        lam, closest = point_segment(a, b, p)
        n_lam, n_closest = native.point_segment(a, b, p)
        close(n_lam, lam, "point_segment lambda")
        close(n_closest, closest, "point_segment point")
        expected = segment_segment(a, b, c, d)
        for got, want in zip(native.segment_segment(a, b, c, d), expected, strict=True):
            close(got, want, "segment_segment")
        rotation = rotation_from_rpy_deg(rng.uniform(-180, 180, size=3))
        if k % 7 == 0:
            rotation = np.eye(3)
            b = a + np.array([0.2, 0.0, 0.0])  # parallel to faces
        half = rng.uniform(0.02, 0.2, size=3)
        center = (a + b) / 2 + rng.normal(size=3) * 0.1
        expected = segment_box(a, b, center, rotation, half)
        for got, want in zip(native.segment_box(a, b, center, rotation, half), expected, strict=True):
            close(got, want, "segment_box")


def test_no_workspace_allocation_after_the_first_tick(setups, limits) -> None:
    """The kernel's workspaces are allocated when it is built; a tick never (re)allocates one."""
    rng = np.random.default_rng(8)
    for setup in setups:
        kernel = setup.twin.kernel
        q, dq, q_v, q_r = _case(setup, rng, limits)
        setup.twin.update(q, dq, q_v, q_r)
        after_first = kernel.workspace_allocations
        assert after_first >= 1
        for _ in range(20):
            q, dq, q_v, q_r = _case(setup, rng, limits)
            setup.twin.update(q, dq, q_v, q_r)
            kernel.dsm(q, dq, np.stack([q_v, q_r]), True, True)
        assert kernel.workspace_allocations == after_first


def test_resolving_the_kernel() -> None:
    assert native_erg.resolve_kernel("python") == "python"
    assert native_erg.resolve_kernel("native") == "native"
    assert native_erg.resolve_kernel("auto") == "native"
    with pytest.raises(native_erg.ParameterError, match=r"erg\.kernel"):
        native_erg.resolve_kernel("fortran")


def test_the_recorders_compiled_clearances_agree(setups, limits) -> None:
    """Measure's true and perceived clearances (every control tick of a run) with the compiled
    geometry, against the Python constraints' ``clearance``."""
    from ergsim.observers.measure import CompiledClearances

    rng = np.random.default_rng(21)
    for setup in setups[:2]:
        robot = setup.governor.robot
        compiled = CompiledClearances(setup.moving, robot.body.n_points)
        data = robot.create_data()
        for _ in range(60):
            _, _, q_v, _ = _case(setup, rng, limits)
            points = data.body_points(q_v)
            close(compiled(points), [o.clearance(points) for o in setup.moving], f"{setup.name} clearances")


def test_without_the_compiled_kernel(monkeypatch, capsys, tmp_path) -> None:
    """Where ergsim._native is not built (no compiler): auto runs the Python kernel and says so
    once on stderr; a scenario asking for native is bad input (exit 2, its file and key)."""
    from click.testing import CliRunner

    from ergsim import _compiled
    from ergsim.cli import main
    from tests.paths import SCENARIOS

    monkeypatch.setattr(_compiled, "_loaded", True)
    monkeypatch.setattr(_compiled, "_module", None)
    monkeypatch.setattr(_compiled, "_unavailable", "the compiled kernel ergsim._native is not built (test)")
    monkeypatch.setattr(native_erg, "_told", False)
    assert native_erg.resolve_kernel("auto") == "python"
    assert native_erg.resolve_kernel("auto") == "python"
    assert capsys.readouterr().err.count("using the Python ERG kernel: the compiled kernel") == 1
    with pytest.raises(native_erg.ParameterError, match="native was asked for"):
        native_erg.resolve_kernel("native")
    scenario = SCENARIOS / "exp1_obstacle_free.yaml"
    result = CliRunner().invoke(main, ["validate", str(scenario), "--set", "erg.kernel=native"])
    assert result.exit_code == 2
    assert "erg.kernel" in result.output and "native was asked for" in result.output


@pytest.mark.parametrize("kernel", ["native", "python"])
def test_a_run_records_its_kernel(tmp_path, kernel) -> None:
    """summary.json's ``kernel`` and the log's ``erg_kernel`` metadata name the kernel that ran."""
    import json

    from ergsim.log.reader import read_log
    from ergsim.logged_run import run_scenario
    from ergsim.scenario import load_scenario
    from tests.runs import short_scenario

    scenario = load_scenario(short_scenario(tmp_path), [f"erg.kernel={kernel}"])
    result = run_scenario(scenario, tmp_path / "out")
    folder = tmp_path / "out" / scenario.name
    assert json.loads((folder / "summary.json").read_text())["kernel"] == kernel
    assert read_log(folder / f"{scenario.name}.mcap").metadata["scenario"]["erg_kernel"] == kernel
    assert result.status == "completed"
