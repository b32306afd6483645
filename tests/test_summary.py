"""The typed summary: every path expect: accepts resolves in a real run's summary.json, and
the metric list of docs/scenarios.md is the one the declarations give."""

from __future__ import annotations

import numpy as np
import pytest

from ergsim.expectations import lookup
from ergsim.obstacles import KINDS
from ergsim.scenario import load_scenario
from ergsim.simulation import simulate
from ergsim.summary import (
    Summary,
    is_lower_bound,
    metric_help,
    metric_paths,
    metrics_markdown,
    window_metric_paths,
)
from tests.paths import ROOT, SCENARIOS


@pytest.fixture(scope="module")
def full_summary() -> tuple[dict, object]:
    """1 s of Exp. 6 (a person, a plate's pose reference through IK, expect windows) with a
    wall added and the identified plant (model_error): every section of the summary is there."""
    scenario = load_scenario(
        SCENARIOS / "exp6_human_follow_reference.yaml",
        [
            "duration=1.0",
            "expect.windows=[{from: 0.2, to: 0.6, max_error: {qr_q: 1.0}}]",
            "obstacles.walls=[{name: back, normal: [-1, 0, 0], d: 0.6, delta: 0.01, zeta: 0.2, kappa: 100}]",
            "plant.preset=panda_identified",
        ],
    )
    summary = simulate(scenario, mesh=True)
    assert isinstance(summary, Summary) and summary.status == "completed", summary
    return summary.to_json(), scenario


@pytest.mark.slow
def test_every_expect_path_resolves_in_a_real_summary(full_summary) -> None:
    data, scenario = full_summary
    obstacles = ["back", *(part.name for human in scenario.humans for part in human.parts)]
    perceived = [part.name for human in scenario.humans for part in human.parts]
    paths = metric_paths(obstacles, perceived, tuple(KINDS))
    assert "max_violation.back" in paths and "min_perceived_clearance.operator_head" in paths
    assert "min_perceived_clearance.back" not in paths  # only people are perceived
    missing = []
    for path in paths:
        container, _, key = path.rpartition(".")
        parent = lookup(data, container) if container else data
        if not isinstance(parent, dict) or key not in parent:
            missing.append(path)
            continue
        value = parent[key]
        if path == "status":
            assert value == "completed"
        elif path == "reflexes":
            assert isinstance(value, list)
        else:
            assert value is None or isinstance(value, int | float), (path, value)
    assert missing == []
    for window_path in window_metric_paths(obstacles):
        container, _, key = f"windows.0.{window_path}".rpartition(".")
        parent = lookup(data, container)
        assert isinstance(parent, dict) and key in parent, window_path
        if key not in ("hold_delay_s", "max_ee_speed_violated"):  # null without a violation (none here)
            assert isinstance(parent[key], int | float), window_path


def test_bound_sides_follow_the_declarations() -> None:
    assert is_lower_bound("min_clearance.wall") and is_lower_bound("final_clearance.post")
    assert is_lower_bound("human.delta_zero_fraction") and is_lower_bound("windows.2.min_clearance.wall")
    assert not is_lower_bound("max_violation.wall") and not is_lower_bound("windows.0.max_error.qr_q")
    assert not is_lower_bound("no.such.metric")
    sides = {path: side for path, _, side, _ in metric_help(tuple(KINDS))}
    assert sides["status"] == sides["reflexes"] == "equals"
    assert sides["min_dsm"] == "lower bound" and sides["dsm_zero_fraction"] == "upper bound"


def test_the_scenario_page_lists_the_declared_metrics() -> None:
    text = (ROOT / "docs" / "scenarios.md").read_text()
    block = text.split("<!-- metrics:start -->\n", 1)[1].split("<!-- metrics:end -->", 1)[0]
    assert block.strip() == metrics_markdown(tuple(KINDS)).strip(), "update it with: ergsim metrics --markdown"


def test_non_finite_numbers_are_null_in_json() -> None:
    from ergsim.summary import MaxError, TickStats

    assert MaxError(np.inf, 0.5).to_json() == {"qr_q": None, "qr_qv": 0.5}
    assert TickStats.of([]) is None
    assert TickStats.of([1.0, 3.0]).to_json() == {"mean": 2.0, "std": 1.0, "p50": 2.0, "p99": 2.98, "max": 3.0}
