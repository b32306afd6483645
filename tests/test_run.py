"""A real run: its log, read back and validated message by message, and its summary."""

import base64
import copy
import dataclasses
import json
import os
import signal
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from ergsim.errors import ParameterError
from ergsim.log import read_log
from ergsim.logged_run import run_scenario
from ergsim.outputs import MARKER, OutputError
from ergsim.scenario import load_scenario
from tests.runs import short_scenario

SUMMARY_KEYS = {
    "scenario",
    "status",
    "sim_time_s",
    "wall_time_s",
    "realtime_factor",
    "max_violation",
    "min_clearance",
    "min_mesh_clearance",
    "min_dsm",
    "dsm_zero_fraction",
    "final_error",
    "erg_compute_ms",
    "reflexes",
    "expectations",
}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """One completed run, shared by the tests that only read it."""
    directory = tmp_path_factory.mktemp("run")
    scenario = load_scenario(short_scenario(directory))
    return run_scenario(scenario, directory / "out")


def test_outputs_and_summary(finished):
    assert finished.directory.name == "short"
    assert finished.log.is_file() and not finished.log.with_name("short.mcap.partial").exists()
    assert (finished.directory / MARKER).is_file()
    summary = json.loads(finished.summary_path.read_text())
    assert summary.keys() >= SUMMARY_KEYS
    assert summary["status"] == "completed"
    assert summary["sim_time_s"] == pytest.approx(0.4)
    assert set(summary["max_violation"]) >= {
        "torque",
        "joint_position",
        "joint_velocity",
        "ee_linear_velocity",
        "ee_angular_velocity",
        "wall",
        "sphere",
        "cylinder",
    }
    assert set(summary["min_clearance"]) == set(summary["min_mesh_clearance"]) == {"wall", "ball"}
    assert summary["min_mesh_clearance"]["wall"] < summary["min_clearance"]["wall"]
    assert set(summary["erg_compute_ms"]) == {"mean", "std", "p50", "p99", "max"}
    assert [row["check"] for row in summary["expectations"]] == [
        "max_violation.wall",
        "max_violation.torque",
        "min_mesh_clearance.wall",
        "status",
    ]
    assert all(row["passed"] for row in summary["expectations"])
    assert finished.passed


def test_every_message_of_a_real_log_decodes_with_its_schema(finished):
    contents = read_log(finished.log)  # decodes every message with the schema the log embeds
    assert contents.complete and contents.status == "completed"
    counts = {topic: len(messages) for topic, messages in contents.messages.items()}
    assert counts["/robot/joint_state"] == 400  # 1 kHz
    assert counts["/erg/state"] == counts["/constraints/clearance"] == counts["/tf"] == 40  # 100 Hz
    assert counts["/events"] >= 1  # the reference change at 0.1 s
    assert counts["/scene"] == 8  # 20 Hz for Foxglove's 3-D panel
    assert counts["/scene/robot"] == counts["/scene/body"] == 1  # locked to the /tf frames
    assert set(contents.encodings.values()) == {"protobuf"}
    assert contents.attachments["robot_description.urdf"].startswith(b"<?xml")
    metadata = contents.metadata["scenario"]
    assert metadata["name"] == "short" and {"ergsim", "pinocchio", "pybullet"} <= metadata.keys()
    resolved = yaml.safe_load(metadata["yaml"])  # the resolved scenario: includes merged, defaults filled
    assert resolved["include"] == [] and len(resolved["robot"]["kp"]) == 7  # whole (nothing to merge); panda.yaml's
    (wall,) = resolved["obstacles"]["walls"]
    assert wall["name"] == "wall" and wall["normal_deg"] == 310  # as the file gives it
    assert wall["eta"] == 0.001  # a default the file leaves out
    assert contents.attachments["short.yaml"].startswith(b"name: short")


def test_log_series_match_the_summary(finished):
    contents = read_log(finished.log)
    summary = finished.summary
    _, clearance = contents.series("/constraints/clearance", "obstacles.wall.clearance")
    assert clearance.min() >= summary["min_clearance"]["wall"] - 1e-12  # the summary sees every control tick
    _, mesh = contents.series("/constraints/clearance", "obstacles.wall.mesh_clearance")
    assert mesh.min() == pytest.approx(summary["min_mesh_clearance"]["wall"])
    _, delta = contents.series("/erg/state", "delta")
    assert delta.min() == pytest.approx(summary["min_dsm"])
    _, q = contents.series("/robot/joint_state", "q")
    assert q.shape == (400, 7)
    events = [m["kind"] for m in contents.messages["/events"]]
    assert "reference_change" in events


def test_foreign_output_folder_is_refused(tmp_path):
    scenario = load_scenario(short_scenario(tmp_path))
    foreign = tmp_path / "out" / "short"
    foreign.mkdir(parents=True)
    (foreign / "notes.txt").write_text("my notes")
    with pytest.raises(OutputError, match="was not written by ergsim"):
        run_scenario(scenario, tmp_path / "out")
    assert (foreign / "notes.txt").read_text() == "my notes"
    assert not (foreign / "short.mcap").exists()
    result = run_scenario(scenario, tmp_path / "out", force=True)
    assert result.status == "completed" and (foreign / "notes.txt").read_text() == "my notes"


def test_rerun_replaces_its_own_outputs(tmp_path):
    scenario = load_scenario(short_scenario(tmp_path))
    first = run_scenario(scenario, tmp_path / "out")
    first.summary_path.write_text('{"sentinel": "the first run"}\n')
    first.log.write_bytes(b"sentinel: not an MCAP file")
    second = run_scenario(scenario, tmp_path / "out")
    assert second.summary_path == first.summary_path and second.log == first.log
    summary = json.loads(second.summary_path.read_text())
    assert "sentinel" not in summary
    assert summary["status"] == "completed" and summary["wall_time_s"] == second.summary["wall_time_s"]
    contents = read_log(second.log)
    assert contents.complete and json.loads(contents.metadata["run"]["summary"]) == summary


def test_ctrl_c_finalises_log_and_summary(tmp_path):
    scenario = load_scenario(short_scenario(tmp_path))

    def press_ctrl_c(t):
        if t > 0.15:
            os.kill(os.getpid(), signal.SIGINT)

    result = run_scenario(scenario, tmp_path / "out", progress=press_ctrl_c)
    assert result.status == "interrupted"
    assert 0.15 < result.summary["sim_time_s"] < 0.2
    contents = read_log(result.log)
    assert contents.status == "interrupted" and contents.complete
    assert any(m["kind"] == "interrupted" for m in contents.messages["/events"])
    assert json.loads(result.summary_path.read_text())["status"] == "interrupted"
    assert not result.passed


def test_an_exception_in_the_loop_gives_a_failed_run_with_its_log(tmp_path):
    scenario = load_scenario(short_scenario(tmp_path))

    def explode(t):
        if t > 0.2:
            raise RuntimeError("sensor on fire")

    result = run_scenario(scenario, tmp_path / "out", progress=explode)
    assert result.status == "failed"
    assert result.summary["error"] == "RuntimeError: sensor on fire"
    contents = read_log(result.log)
    assert contents.status == "failed"
    assert np.isclose(contents.messages["/robot/joint_state"][-1]["t"], 0.2, atol=0.011)


def test_a_failure_after_the_log_opened_outside_the_loop_finalises_log_and_summary(tmp_path):
    """A scenario built in code, past the loader's checks: its ERG rate (300 Hz) does not divide
    the control rate. The world builds and the log opens; then the closed loop refuses the
    rates before the first tick. The run ends failed with a finalised log and summary.json."""
    scenario = load_scenario(short_scenario(tmp_path))
    with pytest.raises(ValueError, match="whole multiple"):  # the models check objects built in code too
        dataclasses.replace(scenario.rates, erg=300.0)
    rates = copy.copy(scenario.rates)
    odd = copy.copy(scenario)
    object.__setattr__(rates, "erg", 300.0)  # past the models' checks
    object.__setattr__(odd, "rates", rates)
    result = run_scenario(odd, tmp_path / "out")
    assert result.status == "failed"
    assert result.summary["error"].startswith("ParameterError: rates: the control rate (1000 Hz)")
    assert result.log.is_file() and not result.log.with_name("short.mcap.partial").exists()
    contents = read_log(result.log)
    assert contents.complete and contents.status == "failed"
    assert not contents.messages.get("/robot/joint_state")  # it failed before the first tick
    assert [m["kind"] for m in contents.messages["/events"]] == ["failed"]
    summary = json.loads(result.summary_path.read_text())
    assert summary["status"] == "failed" and summary["error"] == result.summary["error"]
    assert summary["sim_time_s"] == 0.0 and summary["log"] == "short.mcap"
    assert json.loads(contents.metadata["run"]["summary"]) == summary
    assert not result.passed


def test_a_world_that_cannot_be_built_writes_nothing(tmp_path):
    """Bad input found while building the world (here kp of 6 values, set in code past the
    loader's checks) stops the run before the output folder exists."""
    scenario = load_scenario(short_scenario(tmp_path))
    robot = copy.copy(scenario.robot)
    bad = copy.copy(scenario)
    object.__setattr__(robot, "kp", np.ones(6))  # past the models' checks
    object.__setattr__(bad, "robot", robot)
    with pytest.raises(ParameterError, match="kp"):
        run_scenario(bad, tmp_path / "out")
    assert not (tmp_path / "out").exists()


FOXGLOVE = Path(__file__).resolve().parents[1].parent / "shared" / "foxglove-schemas"


@pytest.mark.skipif(not FOXGLOVE.is_dir(), reason=f"Foxglove's published schemas are not at {FOXGLOVE}")
def test_scene_and_tf_of_a_real_run_validate_against_foxglove_schemas(finished):
    contents = read_log(finished.log)

    def json_form(value):  # as Foxglove's JSON encoding writes it: bytes in base64
        if isinstance(value, bytes):
            return base64.b64encode(value).decode()
        if isinstance(value, dict):
            return {k: json_form(v) for k, v in value.items()}
        return [json_form(v) for v in value] if isinstance(value, list) else value

    for topic, name in (
        ("/scene", "SceneUpdate"),
        ("/scene/robot", "SceneUpdate"),
        ("/scene/body", "SceneUpdate"),
        ("/tf", "FrameTransforms"),
        ("/events", "Log"),
    ):
        validator = jsonschema.Draft202012Validator(json.loads((FOXGLOVE / f"{name}.json").read_text()))
        for message in contents.messages[topic]:  # without the keys read_log adds
            validator.validate(json_form({k: v for k, v in message.items() if k not in ("t", "kind", "data")}))
    scene = contents.messages["/scene"][-1]
    ids = {entity["id"] for entity in scene["entities"]}
    assert {"wall", "ball", "distances"} <= ids
    robot = {entity["id"] for entity in contents.messages["/scene/robot"][0]["entities"]}
    assert {f"robot/panda_link{i}" for i in range(8)} <= robot
    distances = next(e for e in scene["entities"] if e["id"] == "distances")
    assert len(distances["lines"][0]["points"]) == 4  # one magenta segment per obstacle
    frames = {t["child_frame_id"] for t in contents.messages["/tf"][-1]["transforms"]}
    assert {f"panda_link{i}" for i in range(8)} <= frames


@pytest.mark.parametrize(("seen", "pass_on"), [(True, True), (False, True), (False, False)])
def test_a_stop_the_loop_did_not_see_is_passed_on(seen: bool, pass_on: bool) -> None:
    """Ctrl-C after a run's last tick (while its summary is made) is not lost: when the request
    ends, the signal goes to the handler that was there before (the command's, or a pool
    worker's), unless the loop saw it and stopped, or the caller reads it itself (``ergsim run``:
    RunResult.stop_requested)."""
    import signal

    from ergsim.simulation import StopRequest

    calls = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: calls.append(signum))
    try:
        with StopRequest(pass_on=pass_on) as stop:
            signal.raise_signal(signal.SIGINT)
            assert stop.requested and not calls
            if seen:
                assert stop()
        assert calls == ([signal.SIGINT] if pass_on and not seen else [])
    finally:
        signal.signal(signal.SIGINT, previous)
