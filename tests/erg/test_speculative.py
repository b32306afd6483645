"""The compiled kernel's speculative acceptance rollout (``speculative_safeguard``) changes no bit.

With ρ_rep = 0 at q_v the safeguard's full-step candidate is q_r whatever Δ is, so the kernel
rolls q_r out on its second thread during the main prediction and uses that result only for a
candidate bitwise equal to q_r. These tests run the same ticks on the kernel with the
speculation on and off (the random ticks of test_native.py: walls, spheres, cylinders, boxes,
people's parts moved between ticks, payloads, capsules, both update modes; and ticks made to
land on q_r) and whole runs of Exp. 1 and Exp. 6, and require identical outputs, bit for bit,
with both the used and the discarded speculation counted (so the comparison is not vacuous).
"""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest

from ergsim.erg import native as native_erg
from ergsim.summary import TIMING_COLUMNS, flatten
from tests.erg.test_native import _case, _setup
from tests.paths import SCENARIOS

native = native_erg.native_module()
pytestmark = pytest.mark.skipif(native is None, reason=f"{native_erg.unavailable_reason()}")

TICKS_PER_SETUP = 150


@pytest.fixture(scope="module")
def pairs(limits) -> list:
    """Each setup of test_native.py with a second compiled twin, its speculation off."""
    configurations = [
        ("segments-100Hz", False, False, "safeguarded", 100.0, True, True),
        ("capsules-payload-100Hz", True, True, "safeguarded", 100.0, True, True),
        ("capsules-literal-1kHz", True, False, "literal", 1000.0, False, False),
        ("segments-1kHz-dsm-off", False, True, "safeguarded", 1000.0, True, False),
    ]
    made = []
    for name, capsules, sized, update, rate, terminal, box in configurations:
        setup = _setup(
            name, limits, capsules=capsules, sized_payload=sized, update=update, rate=rate, terminal=terminal, box=box
        )
        sequential = native_erg.NativeGovernor(setup.governor, speculative_safeguard=False)
        made.append((setup, sequential))
    return made


def _landing_case(setup, rng: np.random.Generator, limits):
    """A tick whose full step can land on q_r with ρ_rep = 0: every obstacle far away and q_r
    near q_v (or q_v itself), the arm at rest or slow."""
    span = limits.q_max - limits.q_min
    q = rng.uniform(limits.q_min + 0.2 * span, limits.q_max - 0.2 * span)
    dq = rng.normal(size=7) * rng.choice([0.0, 0.0, 0.02])
    q_v = q + rng.normal(size=7) * rng.choice([0.0, 0.005])
    q_r = q_v + rng.normal(size=7) * rng.choice([0.0, 1e-4, 1e-3, 0.01])
    wall, ball, arm, table = setup.moving
    far = np.array([4.0, 4.0, 4.0])
    wall.set_plane(np.array([1.0, 0.0, 0.0]), 4.0)
    ball.move(far, 0.05)
    arm.move(far, far + 0.2, 0.05)
    table.center = far
    return q, dq, q_v, q_r


def test_ticks_are_bitwise_those_without_the_speculation(pairs, limits) -> None:
    """Δ, every term, ρ_att, ρ_rep, the step fraction, the predictions, validity and the new q_v
    of the speculative kernel equal the sequential kernel's exactly, tick by tick."""
    rng = np.random.default_rng(23)
    for setup, sequential in pairs:
        speculative = setup.twin
        for index in range(TICKS_PER_SETUP):
            make = _landing_case if index % 3 == 0 else _case
            q, dq, q_v, q_r = make(setup, rng, limits)
            a = speculative.update(q, dq, q_v, q_r)
            b = sequential.update(q, dq, q_v, q_r)
            what = f"{setup.name}: q={q.tolist()}, dq={dq.tolist()}, q_v={q_v.tolist()}, q_r={q_r.tolist()}"
            assert np.array_equal(a.q_v, b.q_v), what
            assert np.array_equal(np.array([a.delta]), np.array([b.delta])), what
            assert list(a.terms) == list(b.terms)
            assert np.array_equal(np.array(list(a.terms.values())), np.array(list(b.terms.values()))), what
            assert np.array_equal(a.rho_att, b.rho_att), what
            assert np.array_equal(a.rho_rep, b.rho_rep), what
            assert a.step_fraction == b.step_fraction, what
            assert a.predictions == b.predictions, what
            assert a.prediction_valid == b.prediction_valid, what
    used = sum(setup.twin.speculation["used"] for setup, _ in pairs)
    discarded = sum(setup.twin.speculation["discarded"] for setup, _ in pairs)
    # Both ways a speculation ends were exercised; the sequential kernels never speculate, nor
    # does the literal update (no safeguard).
    assert used > 0 and discarded > 0, (used, discarded)
    assert all(sequential.speculation == {"used": 0, "discarded": 0, "unstarted": 0} for _, sequential in pairs)
    literal = next(setup for setup, _ in pairs if setup.name == "capsules-literal-1kHz")
    assert literal.twin.speculation == {"used": 0, "discarded": 0, "unstarted": 0}


def test_the_speculation_allocates_nothing_per_tick(pairs, limits) -> None:
    """The second workspace is allocated when the kernel is built; ticks that use or discard
    the speculation never (re)allocate one."""
    rng = np.random.default_rng(9)
    setup, _ = pairs[0]
    kernel = setup.twin.kernel
    setup.twin.update(*_landing_case(setup, rng, limits))
    before, used = kernel.workspace_allocations, setup.twin.speculation["used"]
    for index in range(30):
        make = _landing_case if index % 2 == 0 else _case
        setup.twin.update(*make(setup, rng, limits))
    assert kernel.workspace_allocations == before
    assert setup.twin.speculation["used"] > used


def test_the_switch_is_a_kernel_parameter() -> None:
    parameters = native.KernelParameters()
    assert parameters.speculative_safeguard is True
    parameters.speculative_safeguard = False
    assert parameters.speculative_safeguard is False


def _run(scenario, folder, speculative: bool) -> tuple[dict, list, dict]:
    """One logged run with the compiled kernel, its speculation on or off: the summary, every
    ERG step's (q_v, Δ, terms, fraction, predictions) and the speculation's counters."""
    from ergsim.logged_run import run_scenario

    steps: list = []
    counters: dict = {}

    class Steps:
        def on_control(self, tick) -> None:
            pass

        def on_erg(self, t, step) -> None:
            terms = tuple(step.terms.values())
            steps.append((step.q_v.copy(), step.delta, terms, step.step_fraction, step.predictions))

    def instrument(loop, observers):
        governor = loop.governor
        assert isinstance(governor, native_erg.NativeGovernor)
        if not speculative:
            loop.governor = native_erg.NativeGovernor(governor.reference, speculative_safeguard=False)
        counters["governor"] = loop.governor
        return (*observers, Steps())

    result = run_scenario(scenario, folder, force=True, instrument=instrument)
    assert result.status == "completed"
    summary = json.loads((folder / scenario.name / "summary.json").read_text())
    return summary, steps, counters["governor"].speculation


@pytest.mark.slow
@pytest.mark.parametrize("name", ["exp1_obstacle_free", "exp6_human_follow_reference"])
def test_a_run_is_the_same_with_and_without_the_speculation(tmp_path, name) -> None:
    """1 s of the scenario, speculation on and off: every ERG step and the summary (less its
    wall-time columns) identical."""
    from ergsim.scenario import load_scenario

    scenario = load_scenario(SCENARIOS / f"{name}.yaml", ["duration=1", "erg.kernel=native"])
    on, on_steps, on_counts = _run(scenario, tmp_path / "on", True)
    off, off_steps, off_counts = _run(scenario, tmp_path / "off", False)
    assert len(on_steps) == len(off_steps) > 0
    for k, (a, b) in enumerate(zip(on_steps, off_steps, strict=True)):
        assert np.array_equal(a[0], b[0]), k
        assert a[1:] == b[1:], k
    drop = {*TIMING_COLUMNS, "log"}
    assert {key: value for key, value in flatten(on).items() if key not in drop} == {
        key: value for key, value in flatten(off).items() if key not in drop
    }
    assert on_counts["used"] + on_counts["discarded"] > 0
    assert off_counts == {"used": 0, "discarded": 0, "unstarted": 0}


def test_a_forked_child_ticks_on_one_thread_with_the_same_results(pairs, limits) -> None:
    """A kernel carried into a child by fork() (multiprocessing's default on Linux) has no worker
    thread there: the child's ticks run the acceptance rollout themselves, bit for bit the
    parent's, and the child exits without joining the parent's thread (it used to hang)."""
    setup, _ = pairs[0]
    rng = np.random.default_rng(31)
    cases = [_landing_case(setup, rng, limits) for _ in range(12)]
    expected = np.concatenate([setup.twin.update(*case).q_v for case in cases])
    read, write = os.pipe()
    child = os.fork()
    if child == 0:  # the child: tick, send q_v back, leave without Python's clean-up
        code = 1
        try:
            os.close(read)
            got = np.concatenate([setup.twin.update(*case).q_v for case in cases])
            os.write(write, got.tobytes())
            code = 0
        finally:
            os._exit(code)
    os.close(write)
    deadline, status = time.monotonic() + 60, None
    while status is None and time.monotonic() < deadline:
        pid, code = os.waitpid(child, os.WNOHANG)
        status = code if pid else None
        time.sleep(0.05)
    if status is None:
        os.kill(child, 9)
        os.waitpid(child, 0)
    data = b""
    while chunk := os.read(read, 1 << 16):
        data += chunk
    os.close(read)
    assert status == 0, "the forked child hung or failed"
    assert np.array_equal(np.frombuffer(data), expected)
    assert setup.twin.speculation["used"] > 0  # the parent's ticks did use the second thread
