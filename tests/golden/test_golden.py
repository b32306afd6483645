"""The redesigned shell reproduces the ERG's results bit for bit (to 1e-12).

The reference traces were recorded (tests/golden/record.py) before the code around the ERG
core was restructured; a change that moves any ERG tick's q_v, Δ, DSM term or the measured
state shows up here, as does any change of the summary's numbers.

They hold for one installed environment: on 2026-12-20 a fresh install of the same pinned
and unpinned dependencies moved Exp. 1's Δ by up to 2e-11 and so flipped one of Exp. 6's
safeguard decisions (tick 1733), with the code of before that day giving exactly the new
numbers; the traces were recorded again then. A dependency update that fails this test is
checked the same way (the old commit in the new environment) before the traces are recorded
again with ``python -m tests.golden.record``.

Recorded again on 2026-12-22 for one change of the method: a full step of the safeguarded update
whose attraction reaches q_r now lands on q_r exactly (q_r + T_s Δ ρ^rep, where it was
q_v + (q_r − q_v) + T_s Δ ρ^rep, which rounding leaves an ulp off). The safeguard's field test
ρ(q_v⁺)·step ≥ 0 at such a candidate was decided by that rounding: at Exp. 6's ERG tick 1064 it
was −1.3e-22, rejecting the full step, and is now exactly 0, accepting it; from tick 621 on the
candidates' last bits differ (q_v by ≤ 2e-12 rad) and after tick 1064 the run differs by up to
2 mrad (the summary's figures by ≤ 5e-8). Exp. 1's trace is unchanged (its summary gained the
metric ``static_violation_time_s``, added since). The golden runs keep the terminal sets they
were recorded with (``traces.GOLDEN_TERMINAL``).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from ergsim.obstacles import KINDS
from tests.golden.traces import GOLDEN, SCENARIOS, record_trace

TOLERANCE = 1e-12


#: Summary metrics added since the golden runs were recorded (they are not part of the oracle);
#: nested ones by their dotted path.
ADDED_METRICS = (
    "time_to_reach_s",
    "reached",
    "end_short",
    "final_error.pose_position_m",
    "final_error.pose_rotation_rad",
    "static_violation_time_s",
    "human.near_time_s",
    "human.near_mean_ee_speed",
    "human.near_max_ee_speed",
)
#: Window metrics (``windows.<i>.<metric>``) added since the golden runs were recorded.
ADDED_WINDOW_METRICS = (
    "min_error",
    "max_ee_displacement",
    "min_dsm",
    "max_qv_drift",
    "min_reference_clearance",
    "delta_zero_time_s",
    "longest_hold_s",
    "standstill_s",
    "violation_time_s",
    "hold_delay_s",
    "max_ee_speed_violated",
)


def _without_new_kinds(summary: dict, golden: dict) -> dict:
    """``summary`` without the ``max_violation`` entries of obstacle kinds added since the golden
    runs were recorded (those runs have no such obstacle, so each must be 0) and without the
    metrics (and window metrics) added since."""
    if "time_to_settle_s" not in golden:
        # the golden runs' time_to_reach_s was measured to where q_v ends: today's time_to_settle_s
        summary["time_to_reach_s"] = summary.pop("time_to_settle_s")
    for kind in KINDS:
        if kind not in golden["max_violation"]:
            assert summary["max_violation"].pop(kind) == 0.0, kind
    for path in ADDED_METRICS:
        *parents, name = path.split(".")
        inner, expected = summary, golden
        for parent in parents:
            inner, expected = inner.get(parent), (expected or {}).get(parent)
        if inner is None:  # a section this run does not have (no people)
            continue
        if name not in (expected or {}):
            inner.pop(name)
    for window, recorded in zip(summary.get("windows") or [], golden.get("windows") or [], strict=True):
        for name in ADDED_WINDOW_METRICS:
            if name not in recorded:
                window.pop(name)
    return summary


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
def test_trace_and_summary_match_the_golden_run(name: str) -> None:
    expected = dict(np.load(GOLDEN / f"{name}.npz"))
    trace, summary = record_trace(name)
    assert sorted(trace) == sorted(expected)
    assert trace["term_names"].tolist() == expected["term_names"].tolist()
    for key, values in expected.items():
        if key == "term_names":
            continue
        assert trace[key].shape == values.shape, key
        np.testing.assert_allclose(trace[key], values, rtol=TOLERANCE, atol=TOLERANCE, err_msg=key)
    golden = json.loads((GOLDEN / f"{name}.summary.json").read_text())
    assert _without_new_kinds(summary, golden) == golden


#: The compiled kernel's agreement with the golden (Python) runs: the same method to rounding,
#: through thousands of closed-loop ticks.
NATIVE_TOLERANCE = 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
def test_the_native_kernel_reproduces_the_golden_run(name: str) -> None:
    """Tick by tick to 1e-6, up to the first tick whose step fraction differs, if any: the
    safeguard's field test ρ(q_v⁺)·step ≥ 0 is decided by rounding when a full step lands on
    q_r (ρ = 0 there: the product is ±1e-19), and after such a tick the runs differ by more
    than rounding. In Exp. 6 that happens at t = 17.32 s of 30 s; the summary is then compared
    only for a run without one (Exp. 1)."""
    from ergsim.erg.native import native_module

    if native_module() is None:
        pytest.skip("the compiled kernel is not built")
    expected = dict(np.load(GOLDEN / f"{name}.npz"))
    trace, summary = record_trace(name, kernel="native")
    assert trace["term_names"].tolist() == expected["term_names"].tolist()
    assert trace["t"].shape == expected["t"].shape
    flips = np.flatnonzero(trace["step_fraction"] != expected["step_fraction"])
    end = int(flips[0]) if flips.size else len(expected["t"])
    assert end > 0.5 * len(expected["t"]), f"a step fraction differs at t = {expected['t'][end]} s"
    for key, values in expected.items():
        if key == "term_names":
            continue
        np.testing.assert_allclose(
            trace[key][:end], values[:end], rtol=NATIVE_TOLERANCE, atol=NATIVE_TOLERANCE, err_msg=key
        )
    if not flips.size:
        golden = json.loads((GOLDEN / f"{name}.summary.json").read_text())
        assert_same_summary(_without_new_kinds(summary, golden), golden, NATIVE_TOLERANCE)


def assert_same_summary(actual, expected, tolerance: float, path: str = "summary") -> None:
    """Equal JSON data, numbers to ``tolerance`` (relative where large)."""
    if isinstance(expected, dict):
        assert isinstance(actual, dict) and sorted(actual) == sorted(expected), path
        for key in expected:
            assert_same_summary(actual[key], expected[key], tolerance, f"{path}.{key}")
    elif isinstance(expected, list):
        assert isinstance(actual, list) and len(actual) == len(expected), path
        for i, (a, e) in enumerate(zip(actual, expected, strict=True)):
            assert_same_summary(a, e, tolerance, f"{path}[{i}]")
    elif isinstance(expected, float) and not isinstance(expected, bool):
        assert isinstance(actual, int | float), path
        assert abs(actual - expected) <= tolerance * max(1.0, abs(expected)), f"{path}: {actual} != {expected}"
    else:
        assert actual == expected, path
