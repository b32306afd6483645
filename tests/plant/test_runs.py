"""The plant in whole runs: with every effect off a run's log is today's; the effects are
seeded, recorded in the log's metadata and measured by the summary's model_error; the
controller and the ERG see the measured state; bad plant input exits 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from ergsim.build import build_world
from ergsim.cli import main
from ergsim.log import read_log
from ergsim.logged_run import run_scenario
from ergsim.scenario import load_scenario
from ergsim.sim.status import COMMUNICATION_REFLEX
from ergsim.simulation import simulate
from tests.runs import short_scenario

ALL_OFF = """\
plant:
  preset: ideal
  friction: {model: gaz2019, scale: 0.0}
  link_inertials: {relative: 0.0}
  torque_interface: {lowpass_cutoff_hz: null, rate_limit: false, delay_ticks: 0, packet_loss: 0.0}
  sensing: {q_noise: [0, 0, 0, 0, 0, 0, 0], quantization: 0.0, dq: true_state}
"""


def _run(tmp_path: Path, name: str, extra: str = "", overrides: tuple[str, ...] = ()):
    path = short_scenario(tmp_path, name)
    path.write_text(path.read_text() + extra)
    return run_scenario(load_scenario(path, overrides), tmp_path / f"out-{name}")


def _messages_without_time_fields(contents) -> dict[str, list[dict]]:
    """Every channel's messages, without the ERG's wall-clock compute times."""
    out = {}
    for topic, messages in contents.messages.items():
        out[topic] = [{k: v for k, v in m.items() if k != "compute_ms"} for m in messages]
    return out


@pytest.mark.slow
def test_with_every_effect_off_the_log_is_the_one_without_a_plant(tmp_path) -> None:
    plain = _run(tmp_path, "plain")
    off = _run(tmp_path, "alloff", ALL_OFF)
    before, after = read_log(plain.log), read_log(off.log)
    assert _messages_without_time_fields(before) == _messages_without_time_fields(after)
    assert "plant" not in before.metadata and "plant:" not in before.metadata["scenario"]["yaml"]
    assert after.metadata["plant"]["effects"] == "" and after.metadata["plant"]["preset"] == "ideal"
    summary = dict(off.summary)
    model_error = summary.pop("model_error")
    untimed = ("wall_time_s", "realtime_factor", "erg_compute_ms", "scenario", "log")
    assert {k: v for k, v in summary.items() if k not in untimed} == {
        k: v for k, v in plain.summary.items() if k not in untimed
    }
    assert "model_error" not in plain.summary
    # the plant is the model: the torque it needed is the model's, to round-off
    assert model_error["max_torque_rms"] < 1e-6 and model_error["max_q_rms"] == model_error["max_dq_rms"] == 0.0
    assert model_error["effects"] == [] and model_error["lost_packets"] == 0


@pytest.mark.slow
def test_the_identified_plant_is_seeded_recorded_and_measured(tmp_path) -> None:
    body = "plant: {preset: panda_identified, seed: 4}\n"
    first, again = _run(tmp_path, "first", body), _run(tmp_path, "again", body)
    other = _run(tmp_path, "other", "plant: {preset: panda_identified, seed: 5}\n")
    a, b, c = (_messages_without_time_fields(read_log(r.log)) for r in (first, again, other))
    assert a == b  # same seed, same log
    assert a["/robot/joint_state"] != c["/robot/joint_state"]
    record = read_log(first.log).metadata["plant"]
    assert record["effects"].split(",") == [
        "friction",
        "link_inertials",
        "lowpass",
        "rate_limit",
        "delay",
        "q_noise",
        "dq_finite_difference",
    ]
    assert record["seed"] == "4" and json.loads(record["torque_interface"])["lowpass_cutoff_hz"] == 100.0
    assert len(json.loads(record["friction"])["phi1"]) == 7 and "panda_link4" in json.loads(record["link_inertials"])
    error = first.summary["model_error"]
    assert 0.1 < error["max_torque_rms"] < 20.0  # friction and inertials: Nm, not round-off
    assert 0.5e-5 < error["max_q_rms"] < 2e-5  # the preset's 1e-5 rad noise
    assert error["max_dq_rms"] > 0.005  # q̇ by finite difference of a noisy q
    assert first.summary["min_clearance"] != other.summary["min_clearance"]


@pytest.mark.slow
def test_the_controller_and_erg_read_the_measured_state_the_metrics_the_true_one(tmp_path) -> None:
    """A quantisation coarser than the motion: the logged joint state is the true one (off the
    grid), and the torque PD+g commanded is eq. (9) at the measured (quantised) q."""
    result = _run(tmp_path, "coarse", "plant: {sensing: {quantization: 0.01}}\n")
    contents = read_log(result.log)
    world = build_world(load_scenario(result.directory.parent.parent / "coarse.yaml"))
    controller = world.start().controller
    q_v = {m["t"]: np.array(m["q_v"]) for m in contents.messages["/erg/state"]}
    checked = 0
    for message in contents.messages["/robot/joint_state"]:
        if message["t"] not in q_v:
            continue
        q, dq, tau_cmd = (np.array(message[name]) for name in ("q", "dq", "tau_cmd"))
        measured = 0.01 * np.round(q / 0.01)
        np.testing.assert_allclose(tau_cmd, controller.torque(measured, dq, q_v[message["t"]]), atol=1e-9)
        if not np.allclose(q, measured, atol=1e-6):
            assert not np.allclose(tau_cmd, controller.torque(q, dq, q_v[message["t"]]), atol=1e-6)
            checked += 1
    assert checked > 10
    assert result.summary["model_error"]["max_q_rms"] > 0.001
    assert result.summary["model_error"]["effects"] == ["quantization"]


def test_a_real_payload_heavier_than_configured_changes_only_the_plant(tmp_path) -> None:
    path = short_scenario(tmp_path)
    scenario = load_scenario(path, ["plant.payload.mass=3.75"])
    world = build_world(scenario)
    assert world.plant_description.payload.mass == 3.75
    assert world.description.payload.mass == 2.5 == world.robot.description.payload.mass
    assert np.array_equal(world.plant_description.payload.com, world.description.payload.com)
    summary = simulate(scenario.__class__(**{**scenario.__dict__, "duration": 0.05})).to_json()
    assert summary["model_error"]["effects"] == ["payload"] and summary["model_error"]["max_torque_rms"] > 1.0


def test_lost_packets_raise_the_communication_reflex_in_a_run(tmp_path) -> None:
    path = short_scenario(tmp_path)
    overrides = ["plant.torque_interface.packet_loss=0.9", "robot.halt_on_reflex=true", "duration=0.2"]
    overrides.append(f"expect.reflexes={{any_of: [{COMMUNICATION_REFLEX}]}}")
    summary = simulate(load_scenario(path, overrides)).to_json()
    assert summary["status"] == "halted_by_reflex"
    assert summary["reflexes"][0]["kind"] == COMMUNICATION_REFLEX and summary["reflexes"][0]["value"] == 21
    assert COMMUNICATION_REFLEX not in summary["max_violation"]
    assert summary["model_error"]["lost_packets"] >= 21
    assert all(check["passed"] for check in summary["expectations"] if check["check"] == "reflexes")


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("plant: {preset: panda_real}", "plant.preset: must be 'ideal' or 'panda_identified', got 'panda_real'"),
        ("plant: {friction: {model: gaz2019, scale: -1}}", "plant.friction.scale: must be >= 0, got -1"),
        ("plant: {friction: {phi1: [1, 1, 1, -1, 1, 1, 1]}}", "plant.friction.phi1[3]: must be >= 0, got -1 (joint 4)"),
        ("plant: {friction: {viscous: [0, 0, 0, 0, 0, 0, -0.1]}}", "plant.friction.viscous[6]: must be >= 0"),
        ("plant: {friction: coulomb}", "plant.friction.model: must be 'none' or 'gaz2019', got 'coulomb'"),
        ("plant: {torque_interface: {lowpass_cutoff_hz: 2000}}", "lowpass_cutoff_hz: must be < 1000 Hz"),
        ("plant: {torque_interface: {packet_loss: 1.0}}", "plant.torque_interface.packet_loss: must be < 1"),
        ("plant: {torque_interface: {delay_ticks: -1}}", "plant.torque_interface.delay_ticks: must be >= 0"),
        ("plant: {link_inertials: {relative: -0.1}}", "plant.link_inertials.relative: must be >= 0"),
        ("plant: {sensing: {dq: estimated}}", "plant.sensing.dq: must be 'true_state' or 'finite_difference'"),
        ("plant: {payload: {mass: -1}}", "plant.payload.mass: must be >= 0, got -1"),
        ("plant: {frictoin: gaz2019}", "plant.frictoin: unknown key 'frictoin'; did you mean 'friction'?"),
    ],
)
def test_bad_plant_input_exits_2_naming_file_line_and_key(tmp_path, line: str, message: str) -> None:
    path = short_scenario(tmp_path)
    text = path.read_text() + line + "\n"
    path.write_text(text)
    result = CliRunner().invoke(main, ["run", str(path), "-o", str(tmp_path / "out")], catch_exceptions=False)
    assert result.exit_code == 2, result.output
    number = len(text.splitlines())
    assert f"{path}:{number}: {message}" in result.output or (
        f"{path}:{number}:" in result.output and message in result.output
    ), result.output
    assert not (tmp_path / "out").exists()
