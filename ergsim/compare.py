"""``ergsim compare``: the safety layers side by side on the same scenarios.

Every scenario runs once per method (``safety.method``, :mod:`ergsim.safety`): the same plant,
PD + g, reference, obstacles, people and perception, only the layer between q_r and PD + g
changes. The runs are a sweep (:mod:`ergsim.sweep`): one case per (scenario, method), named
``<scenario>_<method>``, each keeping its log (``logs/<case>/<case>.mcap``), so that
``ergsim plot`` overlays the methods (compare draws each scenario's least clearance and
end-effector speed, ``safety_comparison``, and its clearances itself). Random static scenes of
the campaign (:mod:`ergsim.campaign`) and random scenes of the limits campaign
(:mod:`ergsim.limits_campaign`: no obstacle, references at and beyond the joint range, fast moves)
can be added as two more groups, whose tables aggregate over their scenes.

The table per scenario (:data:`COLUMNS`) comes from the summary's metrics (:mod:`ergsim.summary`)
and the columns :func:`derive` adds over the scenario's static obstacles and people, and its
runtime column from ``ergsim bench`` (:func:`ergsim.bench.bench_scenario`) run in the same
session after the comparison's runs, one (scenario, method) at a time (:func:`bench_rows`): the
median wall time of the layer's tick and the rate it ticks at (the layers that shape q_v at
``rates.erg``, the torque filter at ``rates.control``), so that the numbers of one table come
from one tool on one machine, measured without the other runs competing for its cores.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ergsim import limits_campaign
from ergsim.bench import bench_scenario
from ergsim.campaign import MODELS, TERMINAL_SETS, VIOLATION_TOLERANCE, generate
from ergsim.keys import suggest
from ergsim.scenario import parse_override, scenario_from_document
from ergsim.scenario.errors import OVERRIDE_FILE
from ergsim.scenario.loader import ScenarioBase
from ergsim.scenario.motion import trace_files
from ergsim.scenario.safety import METHODS
from ergsim.sim.status import COMPLETED, HALTED_BY_REFLEX, REFLEX_KINDS
from ergsim.sweep.cases import Case
from ergsim.tables import markdown_table

#: The table's columns: (header with unit, row column, scale).
COLUMNS: tuple[tuple[str, str, float], ...] = (
    ("static violation (mm)", "static_violation", 1e3),
    ("static time in violation (s)", "static_violation_time_s", 1.0),
    ("human violation (mm)", "human_violation", 1e3),
    ("human time in violation (s)", "human.violation_time_s", 1.0),
    ("least clearance (mm)", "least_clearance", 1e3),
    ("least mesh clearance (mm)", "least_mesh_clearance", 1e3),
    ("limits exceeded", "limits_exceeded", 1.0),
    ("reflexes", "reflex_count", 1.0),
    ("time to reach (s)", "time_to_reach_s", 1.0),
    ("final ‖q_r − q‖ (rad)", "final_error.qr_q", 1.0),
    ("ee speed near people, mean (m/s)", "human.near_mean_ee_speed", 1.0),
    ("ee speed near people, max (m/s)", "human.near_max_ee_speed", 1.0),
    ("time near people (s)", "human.near_time_s", 1.0),
    ("tick p50, bench (ms @ rate)", "bench_tick", 1.0),
)

#: The bench's columns added to a row (:func:`bench_rows`): the layer's tick (ms) and rate (Hz).
BENCH_COLUMNS = ("bench_tick_p50_ms", "bench_tick_p99_ms", "bench_rate_hz")
#: The groups of random scenes (their tables aggregate over the scenes; no logs, no figures).
RANDOM_GROUPS = ("campaign", "limits")


def parse_methods(text: str) -> list[str]:
    """``"erg,ssm"`` -> ``["erg", "ssm"]``; raises ValueError naming an unknown method."""
    methods = [m.strip() for m in text.split(",") if m.strip()]
    if not methods:
        raise ValueError("no method given")
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ValueError(f"unknown method {unknown[0]!r}{suggest(unknown[0], METHODS)}")
    return list(dict.fromkeys(methods))


def _case(index: int, scenario: Any, method: str, source: str, group: str) -> Case:

    document = dict(scenario.resolved)
    name = f"{scenario.name}_{method}"
    document["name"] = name
    static = [o.name for o in scenario.obstacles.all]
    meta = {"static": static, "people": list(scenario.perceived_names)}
    params = {"group": group, "scenario": scenario.name, "method": method}
    return Case(index, name, params, document, source, tuple(trace_files(document)), meta)


def scenario_cases(paths: Sequence[Path], methods: Sequence[str], overrides: Sequence[str] = ()) -> list[Case]:
    """One case per scenario file and method, each validated (ScenarioError: every problem)."""

    cases = []
    for path in paths:
        base = ScenarioBase(path, overrides)
        for method in methods:
            scenario = base.variant([(("safety", "method"), method, (OVERRIDE_FILE, None))])
            cases.append(_case(len(cases), scenario, method, str(path), scenario.name))
    return cases


def campaign_cases(
    scenes: int, seed: int, methods: Sequence[str], overrides: Sequence[str] = (), start: int = 0
) -> list[Case]:
    """The campaign's random static scenes (capsules, the default terminal sets), once per method,
    with the ``--set`` ``overrides`` (``rates.erg=100``) applied to each scene's document."""

    cases = []
    for scene_seed in range(seed, seed + scenes):
        scene = generate(scene_seed)
        for method in methods:
            document = scene.scenario(TERMINAL_SETS["default"], f"campaign_{scene_seed}", "capsules")
            source = f"<campaign case {scene_seed}>"
            scenario = _random_scenario(document, method, overrides, source)
            assert MODELS["capsules"] == scenario.resolved["robot"]["link_radii"]
            cases.append(_case(start + len(cases), scenario, method, source, "campaign"))
    return cases


def limits_cases(
    scenes: int, seed: int, methods: Sequence[str], overrides: Sequence[str] = (), start: int = 0
) -> list[Case]:
    """The limits campaign's random scenes (ideal plant unless an override sets ``plant``; the ERG
    with the default terminal sets), once per method, with the ``--set`` ``overrides``."""

    cases = []
    for scene_seed in range(seed, seed + scenes):
        scene = limits_campaign.generate(scene_seed)
        for method in methods:
            document = scene.scenario(TERMINAL_SETS["default"], "ideal", f"limits_{scene_seed}")
            source = f"<limits campaign case {scene_seed}>"
            scenario = _random_scenario(document, method, overrides, source)
            cases.append(_case(start + len(cases), scenario, method, source, "limits"))
    return cases


def _random_scenario(document: dict, method: str, overrides: Sequence[str], source: str) -> Any:
    """A random scene's scenario with ``safety.method`` and the ``--set`` overrides applied."""
    document["safety"] = {"method": method}
    for path, value in (parse_override(text) for text in overrides):
        inner = document
        for part in path[:-1]:
            inner = inner.setdefault(part, {})
        inner[path[-1]] = value
    return scenario_from_document(document, source)


def derive(case: Case, row: dict[str, Any]) -> dict[str, Any]:
    """The columns over the case's obstacles: the deepest static and human violation (m), the
    least segment and mesh clearance (m), the limits exceeded (reflex kinds with an excess,
    comma-separated) and the number of reflexes."""
    static, people = case.meta["static"], case.meta["people"]
    names = [*static, *people]
    meshes = [row.get(f"min_mesh_clearance.{n}") for n in names]
    clearances = [row.get(f"min_clearance.{n}") for n in names]
    return {
        "static_violation": max((row.get(f"max_violation.{n}") or 0.0 for n in static), default=None),
        "human_violation": max((row.get(f"max_violation.{n}") or 0.0 for n in people), default=None),
        "least_clearance": min((c for c in clearances if c is not None), default=None),
        "least_mesh_clearance": min((m for m in meshes if m is not None), default=None),
        "limits_exceeded": ",".join(k for k in REFLEX_KINDS if (row.get(f"max_violation.{k}") or 0.0) > 0) or "–",
        "reflex_count": len([r for r in str(row.get("reflexes") or "").split(",") if r]),
    }


def bench_rows(
    rows: list[dict[str, Any]],
    cases: Sequence[Case],
    duration: float | None = None,
    campaign_scenes: int = 3,
    report: Any = None,
) -> list[dict[str, Any]]:
    """Time each (scenario, method) of ``cases`` with ``ergsim bench``'s :func:`bench_scenario`
    (for ``duration`` s, default the whole scenario; of the campaign's scenes, the first
    ``campaign_scenes``), one after the other, and add :data:`BENCH_COLUMNS` to the matching
    ``rows``; ``none`` has no layer to time. Returns one record per bench (the full statistics)."""

    by_key = {(row.get("group"), row.get("scenario"), row.get("method")): row for row in rows}
    scenes: dict[str, list[str]] = {}
    records = []
    for case in cases:
        method, scenario_name = case.params["method"], case.params["scenario"]
        key = (case.params["group"], scenario_name, method)
        if method == "none" or key not in by_key:
            continue
        if case.params["group"] in RANDOM_GROUPS:
            chosen = scenes.setdefault(f"{case.params['group']}/{method}", [])
            if scenario_name not in chosen and len(chosen) >= campaign_scenes:
                continue
            chosen.append(scenario_name)
        scenario = scenario_from_document(case.document, case.source)
        result = bench_scenario(scenario, duration)
        stats = result.stats("total")
        row = by_key[key]
        if stats is not None:
            row.update(bench_tick_p50_ms=stats.p50, bench_tick_p99_ms=stats.p99, bench_rate_hz=result.rate_hz)
        records.append(
            {
                "scenario": scenario_name,
                "method": method,
                "rate_hz": result.rate_hz,
                "ticks": len(result.ticks_ms["total"]),
                "sim_time_s": result.sim_time,
                "wall_time_s": result.wall_time,
                **({f"tick_{k}_ms": v for k, v in stats.to_json().items()} if stats is not None else {}),
            }
        )
        if report is not None and stats is not None:
            report(f"bench {case.name}: tick p50 {stats.p50:.3f} ms at {result.rate_hz:g} Hz")
    return records


def _bench_cell(p50: Any, rate: Any) -> str:
    if p50 is None or rate is None or (isinstance(p50, float) and not math.isfinite(p50)):
        return "–"
    return f"{p50:.3g} @ {rate:g} Hz"


def _cell(value: Any, scale: float) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int | float):
        return f"{value * scale:.4g}" if scale != 1.0 or isinstance(value, float) else str(value)
    return str(value)


def scenario_table(rows: Sequence[dict[str, Any]]) -> str:
    """The markdown table of one scenario's rows: one line per method."""
    present = {c[1]: any(row.get(c[1]) is not None for row in rows) for c in COLUMNS}
    present["bench_tick"] = any(row.get("bench_tick_p50_ms") is not None for row in rows)
    columns = [c for c in COLUMNS if present[c[1]]]
    lines = []
    for row in rows:
        cells = [
            _bench_cell(row.get("bench_tick_p50_ms"), row.get("bench_rate_hz"))
            if column == "bench_tick"
            else _cell(row.get(column), scale)
            for _, column, scale in columns
        ]
        lines.append([row["method"], row.get("status"), *cells])
    return markdown_table(["method", "status", *(header for header, _, _ in columns)], lines)


def campaign_table(rows: Sequence[dict[str, Any]]) -> str:
    """Per method over the random scenes: runs, those that failed (an error, a time limit, an
    interruption) and those a Franka reflex halted, violations beyond :data:`VIOLATION_TOLERANCE`
    (segment model and meshes), the worst, limits exceeded, the scenes whose robot settled (a
    time to reach: q came and stayed within 0.02 rad of where q_v ended) and the median time
    to reach, the median least clearance and the bench's tick (the median of the benched
    scenes' medians, and the rate)."""
    columns = (
        "method", "scenes", "failed", "halted by a reflex", "violations", "worst violation (mm)", "mesh violations",
        "runs exceeding a limit", "settled", "median time to reach (s)", "median least clearance (mm)",
        "tick p50, bench (ms @ rate)",
    )  # fmt: skip
    lines = []
    for method in dict.fromkeys(row["method"] for row in rows):
        mine = [r for r in rows if r["method"] == method]
        done = [r for r in mine if r.get("static_violation") is not None]
        violations = [r["static_violation"] for r in done]
        meshes = [-(r["least_mesh_clearance"]) for r in done if r.get("least_mesh_clearance") is not None]
        reached = [r["time_to_reach_s"] for r in done if r.get("time_to_reach_s") is not None]
        clearances = [r["least_clearance"] for r in done if r.get("least_clearance") is not None]
        p50 = [r["bench_tick_p50_ms"] for r in done if r.get("bench_tick_p50_ms") is not None]
        rates = [r["bench_rate_hz"] for r in done if r.get("bench_rate_hz") is not None]
        cells = [
            len(mine),
            sum(r.get("status") not in (COMPLETED, HALTED_BY_REFLEX) for r in mine),
            sum(r.get("status") == HALTED_BY_REFLEX for r in mine),
            sum(v > VIOLATION_TOLERANCE for v in violations),
            _cell(max(violations, default=0.0), 1e3),
            sum(m > VIOLATION_TOLERANCE for m in meshes),
            sum(r.get("limits_exceeded") not in (None, "–", "") for r in done),
            len(reached),
            _cell(float(np.median(reached)) if reached else None, 1.0),
            _cell(float(np.median(clearances)) if clearances else None, 1e3),
            _bench_cell(float(np.median(p50)) if p50 else None, rates[0] if len(set(rates)) == 1 else None),
        ]
        lines.append([method, *cells])
    return markdown_table(columns, lines)


def limits_table(rows: Sequence[dict[str, Any]]) -> str:
    """Per method over the limits campaign's scenes: the limits campaign's own columns
    (:func:`ergsim.limits_campaign.table`: per limit the runs exceeding it beyond its tolerance
    and the worst excess, the runs with reflexes, time to reach) and the bench's tick."""
    lines = []
    for row in limits_campaign.table(rows, by=("method",)):
        mine = [r for r in rows if r["method"] == row["method"]]
        p50 = [r["bench_tick_p50_ms"] for r in mine if r.get("bench_tick_p50_ms") is not None]
        rates = [r["bench_rate_hz"] for r in mine if r.get("bench_rate_hz") is not None]
        bench = _bench_cell(float(np.median(p50)) if p50 else None, rates[0] if len(set(rates)) == 1 else None)
        lines.append([row["method"], *limits_campaign.limit_cells(row), bench])
    return markdown_table(["method", *limits_campaign.LIMIT_HEADERS, "tick p50, bench (ms @ rate)"], lines)


def tables(rows: Sequence[dict[str, Any]]) -> list[tuple[str, str]]:
    """(group, markdown table) per scenario group, in the rows' order: a table per scenario
    and one aggregated over each group of random scenes."""
    out = []
    for group in dict.fromkeys(row["group"] for row in rows):
        mine = [row for row in rows if row["group"] == group]
        table = {"campaign": campaign_table, "limits": limits_table}.get(group, scenario_table)
        out.append((group, table(mine)))
    return out


def overlay_figures(directory: Path, rows: Sequence[dict[str, Any]], dpi: int | None = None) -> list[Path]:
    """The least clearance and end-effector speed figure and the clearances of each scenario,
    the methods' logs overlaid,
    into ``directory/figures/<scenario>/``; the written files."""
    # deferred: matplotlib loads only to draw (ergsim bench imports this module too)
    from ergsim.plot import plot_logs

    written: list[Path] = []
    for group in dict.fromkeys(row["group"] for row in rows if row["group"] not in RANDOM_GROUPS):
        logs = [
            directory / "logs" / f"{row['scenario']}_{row['method']}" / f"{row['scenario']}_{row['method']}.mcap"
            for row in rows
            if row["group"] == group
        ]
        logs = [log for log in logs if log.exists()]
        if logs:
            figures = ["safety_comparison", "clearances"]
            written.extend(plot_logs(logs, directory / "figures" / group, "png", figures, dpi))
    return written


def groups(
    paths: Sequence[Path],
    methods: Sequence[str],
    overrides: Sequence[str],
    scenes: int,
    seed: int,
    limit_scenes: int = 0,
) -> list[tuple[str, list[Case], str]]:
    """The comparison's sweeps, each validated (ScenarioError: every problem): (name, cases,
    logs kept) for the scenario files (``compare``, every log), the random static scenes
    (``campaign``, no log) and the random limits scenes (``limits``, no log), both from ``seed``."""
    found = []
    if paths:
        found.append(("compare", scenario_cases(paths, methods, overrides), "all"))
    if scenes:
        found.append(("campaign", campaign_cases(scenes, seed, methods, overrides), "none"))
    if limit_scenes:
        found.append(("limits", limits_cases(limit_scenes, seed, methods, overrides), "none"))
    return found


def report(measured: Sequence[str], rows: Sequence[dict[str, Any]]) -> str:
    """``table.md``: the machine's header (``measured``, :func:`ergsim.bench.report.measured_on`),
    then a table per scenario group."""
    text = ["\n".join(measured) + "\n"]
    for group, table in tables(rows):
        text.append(f"## {group}\n\n{table}\n")
    return "\n".join(text)
