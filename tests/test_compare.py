"""ergsim compare: every method's row in a table per scenario, bad methods and parameters exit 2;
``safety.method: none`` is ``erg.enabled: false``."""

import json

from click.testing import CliRunner

from ergsim.build import build_world
from ergsim.cli import main
from ergsim.scenario import load_scenario
from ergsim.scenario.safety import METHODS
from ergsim.simulation import simulate
from tests.runs import wall_scenario_text

TIMING = ("wall_time_s", "realtime_factor", "erg_compute_ms")


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def _scenes(directory):
    wall = directory / "wall.yaml"
    wall.write_text(wall_scenario_text("wall", "compare test, the Exp. 3 wall", 0.3))
    ball = directory / "ball.yaml"
    ball.write_text(
        wall_scenario_text(
            "ball",
            "compare test, a sphere by the wall",
            0.3,
            obstacles="  spheres:\n    - {name: ball, center: [0.3, 0.5, 0.5], radius: 0.1, delta: 0.01, zeta: 0.4, "
            "kappa: 150}\n",
        )
    )
    return wall, ball


def test_compare_writes_a_table_per_scenario_with_every_methods_row(tmp_path):
    wall, ball = _scenes(tmp_path)
    out = tmp_path / "out"
    result = invoke("compare", wall, ball, "-o", out, "-j", "2", "--quiet")
    assert result.exit_code == 0, result.output
    table = (out / "table.md").read_text()
    for scene in ("wall", "ball"):
        section = table.split(f"## {scene}\n")[1].split("## ")[0]
        rows = [line for line in section.splitlines() if line.startswith("| ") and "---" not in line][1:]
        assert sorted(row.split(" | ")[0].strip("| ") for row in rows) == sorted(METHODS)
        assert all("completed" in row for row in rows)
        for method in METHODS:
            assert (out / "logs" / f"{scene}_{method}" / f"{scene}_{method}.mcap").is_file()
        assert (out / "figures" / scene / "clearances.png").is_file()
        assert (out / "figures" / scene / "safety_comparison.png").is_file()
    assert table in result.output
    assert (out / "rows.parquet").is_file()
    rows = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
    assert sorted((r["scenario"], r["method"]) for r in rows) == sorted(
        (s, m) for s in ("wall", "ball") for m in METHODS
    )
    # Without a layer the step goes straight to PD + g and hits the limits; with one it does not.
    by_method = {r["method"]: r for r in rows if r["scenario"] == "wall"}
    assert by_method["none"]["limits_exceeded"] != "–"
    assert by_method["erg"]["static_violation"] == 0.0
    # The runtime column comes from ergsim bench, run after the comparison: every layer at its rate.
    assert "tick p50, bench (ms @ rate)" in table and table.startswith("### `ergsim ")
    assert " logical cores " in table.splitlines()[2] and "; commit " in table.splitlines()[2]
    section = table.split("## wall\n")[1].split("## ")[0]
    lines = [line for line in section.splitlines() if line.startswith("| ") and "---" not in line][1:]
    wall_rows = {row.split(" | ")[0].strip("| "): row for row in lines}
    assert "@ 1000 Hz" in wall_rows["cbf_torque"] and "@ 100 Hz" in wall_rows["erg"]
    assert wall_rows["none"].rstrip(" |").endswith("–")
    benches = json.loads((out / "bench.json").read_text())
    assert {(b["scenario"], b["method"]) for b in benches["benches"]} == {
        (s, m) for s in ("wall", "ball") for m in METHODS if m != "none"
    }
    assert all(b["tick_p50_ms"] > 0 and b["ticks"] > 0 for b in benches["benches"])
    assert "load average (1, 5, 15 min)" in benches["measured"]


def test_bad_method_names_and_parameters_exit_2(tmp_path):
    wall, _ = _scenes(tmp_path)
    result = invoke("compare", wall, "--methods", "erg,ssn", "-o", tmp_path / "out")
    assert result.exit_code == 2
    assert "unknown method 'ssn'; did you mean 'ssm'?" in result.output
    result = invoke("compare", wall, "--set", "safety.cbf.gamma=-1", "-o", tmp_path / "out")
    assert result.exit_code == 2
    assert "safety.cbf.gamma: must be > 0, got -1" in result.output
    result = invoke("run", wall, "--set", "safety.method=barrier", "-o", tmp_path / "out")
    assert result.exit_code == 2
    assert (
        "safety.method: must be 'erg' or 'nf_only' or 'ssm' or 'cbf' or 'cbf_torque' or 'none', got 'barrier'"
        in result.output
    )
    result = invoke("validate", wall, "--set", "safety.ssm.reaction_tme=0.1")
    assert result.exit_code == 2
    assert "did you mean 'reaction_time'?" in result.output
    result = invoke("validate", wall, "--set", "erg.enabled=false", "--set", "safety.method=nf_only")
    assert result.exit_code == 2
    assert "nf_only uses the ERG's navigation field" in result.output


def test_method_none_is_erg_disabled(tmp_path):
    wall, _ = _scenes(tmp_path)
    disabled = load_scenario(wall, ["erg.enabled=false"])
    none = load_scenario(wall, ["safety.method=none"])
    assert disabled.safety_method == none.safety_method == "none"
    assert build_world(none).start().governor is None
    first, second = simulate(disabled).to_json(), simulate(none).to_json()
    for key in TIMING:
        first.pop(key), second.pop(key)
    assert first == second


def test_compare_runs_the_limits_campaigns_scenes_per_method(tmp_path):
    """--limits: the limits campaign's scene 1 (a reference beyond a joint's range) per method, in
    one table with the limits campaign's columns; the raw reference passes the range, the ERG
    does not."""
    out = tmp_path / "out"
    result = invoke("compare", "--limits", "1", "--seed", "1", "--methods", "erg,none", "--no-bench", "-o", out, "-q")
    assert result.exit_code == 0, result.output
    table = (out / "table.md").read_text()
    section = table.split("## limits\n")[1]
    assert "| method | runs | torque > 0.001 (runs, worst Nm) | joint_position > 0.0001 (runs, worst rad) |" in section
    lines = {line.split(" | ")[0].strip("| "): line.split(" | ") for line in section.splitlines() if line[:3] == "| e"}
    lines |= {line.split(" | ")[0].strip("| "): line.split(" | ") for line in section.splitlines() if line[:3] == "| n"}
    assert lines["erg"][1] == "1" and lines["erg"][3] == "0 (0)" and lines["erg"][7] == "0 (0)"
    assert lines["none"][3].startswith("1 (") and not lines["none"][7].startswith("0 ")
    rows = [json.loads(line) for line in (out / "limits" / "rows.jsonl").read_text().splitlines()]
    assert sorted((r["scenario"], r["method"]) for r in rows) == [("limits_1", "erg"), ("limits_1", "none")]


def test_the_campaign_table_counts_reflex_halts_apart_from_failures():
    """A run a Franka reflex halted (robot.halt_on_reflex) is its own column, not a failure."""
    from ergsim.compare import campaign_table

    base = {"method": "erg", "static_violation": 0.0, "least_clearance": 0.1}
    rows = [
        {**base, "status": "completed"},
        {**base, "status": "halted_by_reflex"},
        {**base, "status": "halted_by_reflex"},
        {"method": "erg", "status": "failed"},
        {"method": "erg", "status": "timed_out"},
    ]
    header, _, row = campaign_table(rows).splitlines()[:3]
    names, values = ([c.strip() for c in line.strip("|").split("|")] for line in (header, row))
    cells = dict(zip(names, values, strict=True))
    assert (cells["scenes"], cells["failed"], cells["halted by a reflex"]) == ("5", "2", "2")
