"""RunLog writes a finalised MCAP that reads back exactly, with valid schemas and metadata."""

from __future__ import annotations

import json
import math

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from ergsim.errors import ParameterError
from ergsim.log import CHUNK_SIZE, LogError, RunLog, partial_path, read_log
from tests.log.helpers import RESOLVED_YAML, SOURCE_YAML, VERSIONS, write_sample

TOPICS = ("/robot/joint_state", "/erg/state", "/constraints/clearance", "/events")
SCHEMA_NAMES = {
    "/robot/joint_state": "ergsim.JointState",
    "/erg/state": "ergsim.ErgState",
    "/constraints/clearance": "ergsim.Clearance",
    "/events": "foxglove.Log",
}


def test_round_trip_every_message_metadata_and_attachment(new_log) -> None:
    log = new_log()
    assert log.partial_path.name == "sample.mcap.partial" and log.partial_path.exists()
    sample = write_sample(log, ticks=300)
    final = log.close("completed", summary={"scenario": "sample", "min_dsm": np.float64(0.0), "n": 3})

    assert final == log.path and final.name == "sample.mcap" and final.exists()
    assert not partial_path(final).exists()
    contents = read_log(final)
    assert contents.complete and contents.status == "completed" and contents.damage is None
    assert set(contents.messages) == set(TOPICS)
    for topic in TOPICS:
        # == on floats is exact: every float must come back with its exact repr.
        assert contents.messages[topic] == sample.expected[topic], topic
    assert len(contents.messages["/robot/joint_state"]) == 300 and len(contents.messages["/events"]) == 6
    assert contents.metadata["scenario"] == {"name": "sample", "yaml": RESOLVED_YAML, **VERSIONS}
    assert contents.metadata["run"] == {"status": "completed", "summary": '{"scenario":"sample","min_dsm":0.0,"n":3}'}
    assert contents.summary == {"scenario": "sample", "min_dsm": 0.0, "n": 3}
    assert contents.attachments == {"sample.yaml": SOURCE_YAML}
    assert contents.schema_names == SCHEMA_NAMES


def test_every_message_valid_against_its_embedded_schema(new_log) -> None:
    log = new_log()
    write_sample(log, ticks=300, nonfinite=True)
    contents = read_log(log.close("completed"))
    for topic in TOPICS:
        schema = contents.schemas[topic]
        jsonschema.Draft202012Validator.check_schema(schema)
        validator = jsonschema.Draft202012Validator(schema)
        assert contents.messages[topic]
        for message in contents.messages[topic]:
            validator.validate(message)


def test_events_valid_against_foxglove_log_schema(new_log, foxglove_log_schema: dict) -> None:
    log = new_log()
    write_sample(log, ticks=300, nonfinite=True)
    contents = read_log(log.close("completed"))
    validator = jsonschema.Draft202012Validator(foxglove_log_schema)
    events = contents.messages["/events"]
    assert len(events) == 6
    for message in events:
        validator.validate(message)
    assert contents.schemas["/events"] == foxglove_log_schema


def test_mcap_records_times_encodings_and_zstd_chunks(new_log, source_file) -> None:
    """Checked with mcap's own readers: log/publish time = round(t·1e9) ns, JSON channels with
    jsonschema schemas registered once, zstd chunks, the attachment's times, summary present."""
    log = new_log()
    ticks = 3000  # more than one chunk of joint states
    write_sample(log, ticks=ticks)
    final = log.close("halted_by_reflex")
    with final.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == 3 * ticks + ticks // 50
        assert len(summary.schemas) == 4
        assert {s.name: s.encoding for s in summary.schemas.values()} == dict.fromkeys(
            SCHEMA_NAMES.values(), "jsonschema"
        )
        assert {
            c.topic: (c.message_encoding, summary.schemas[c.schema_id].name) for c in summary.channels.values()
        } == {topic: ("json", name) for topic, name in SCHEMA_NAMES.items()}
        assert len(summary.chunk_indexes) > 1
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        assert max(c.uncompressed_size for c in summary.chunk_indexes) < 2 * CHUNK_SIZE
        for _, channel, message in reader.iter_messages():
            t = json.loads(message.data)["t"]
            assert message.log_time == message.publish_time == round(t * 1e9), channel.topic
        (attachment,) = reader.iter_attachments()
        assert (attachment.name, attachment.media_type, attachment.data) == (
            "sample.yaml",
            "application/yaml",
            SOURCE_YAML,
        )
        assert attachment.log_time == attachment.create_time == 0
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        assert metadata["run"] == {"status": "halted_by_reflex"}
    with final.open("rb") as f:  # schemas registered once in the data section
        schemas = [r for r in StreamReader(f).records if type(r).__name__ == "Schema"]
    assert len(schemas) == 2 * 4  # once in the data section, repeated once in the summary


def test_timestamp_equals_t_and_numpy_types_become_json_numbers(new_log) -> None:
    log = new_log()
    t = np.float64(12.345678912)
    log.joint_state(t, np.arange(7, dtype=np.float32), list(range(7)), np.zeros(7), [np.float64(1.5)] * 7)
    log.erg_state(
        2.5, [0] * 7, np.ones(7), np.float32(0.25), {"torque": np.float32(0.5)}, np.zeros(7), np.zeros(7),
        {"total": np.float64(1.25)}, np.float64(1.0), np.int32(7),
    )  # fmt: skip
    contents = read_log(log.close("completed"))
    (js,) = contents.messages["/robot/joint_state"]
    assert js["timestamp"] == {"sec": 12, "nsec": 345678912}
    assert js["t"] == 12.345678912
    assert js["q"] == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0] and all(type(v) is float for v in js["q"] + js["dq"])
    (erg,) = contents.messages["/erg/state"]
    assert erg["delta"] == 0.25 and erg["delta_terms"] == {"torque": 0.5} and erg["predictions"] == 7
    assert type(erg["predictions"]) is int and all(type(v) is float for v in erg["q_r"])


def test_non_finite_values_are_null_in_json_and_nan_in_series(new_log) -> None:
    log = new_log()
    log.joint_state(0.0, [np.nan, np.inf, -np.inf, 1.0], [0.0] * 4, [0.0] * 4, [0.0] * 4)
    log.joint_state(0.001, [1.0, 2.0, 3.0, 4.0], [0.0] * 4, [0.0] * 4, [0.0] * 4)
    terms = {"torque": -np.inf, "joint_position": 2.0}
    log.erg_state(0.0, [0.0], [0.0], 0.0, terms, [0.0], [0.0], {"total": 1.0}, math.nan, 1)
    log.clearance(0.0, {"wall": {"clearance": None, "mesh_clearance": math.inf}}, {"torque": -math.inf})
    log.event(0.0, "dsm_zero", "Δ hit 0", data={"terms": terms})
    final = log.close("completed")
    contents = read_log(final)

    def reject(token: str) -> None:
        raise AssertionError(f"non-JSON constant {token} in a message")

    with final.open("rb") as f:
        for _, _, message in make_reader(f).iter_messages():
            json.loads(message.data, parse_constant=reject)  # strict JSON: no NaN / Infinity
    assert contents.messages["/robot/joint_state"][0]["q"] == [None, None, None, 1.0]
    erg = contents.messages["/erg/state"][0]
    assert erg["delta_terms"] == {"torque": None, "joint_position": 2.0} and erg["step_fraction"] is None
    clearance = contents.messages["/constraints/clearance"][0]
    assert clearance["obstacles"] == {"wall": {"clearance": None, "mesh_clearance": None}}
    assert clearance["limits"] == {"torque": None}
    assert contents.messages["/events"][0]["data"] == {"terms": {"torque": None, "joint_position": 2.0}}

    t, q = contents.series("/robot/joint_state", "q")
    np.testing.assert_array_equal(t, [0.0, 0.001])
    np.testing.assert_array_equal(q, [[np.nan, np.nan, np.nan, 1.0], [1.0, 2.0, 3.0, 4.0]])
    _, torque = contents.series("/erg/state", "delta_terms.torque")
    assert torque.shape == (1,) and np.isnan(torque[0])
    _, mesh = contents.series("/constraints/clearance", "obstacles.wall.mesh_clearance")
    assert np.isnan(mesh[0])


def test_existing_final_file_is_replaced(new_log) -> None:
    first = new_log()
    write_sample(first, ticks=10)
    path = first.close("completed")
    second = new_log()
    assert path.exists()  # the old log stays in place while the new run goes
    write_sample(second, ticks=20, seed=1)
    assert second.close("interrupted") == path
    contents = read_log(path)
    assert contents.status == "interrupted" and len(contents.messages["/robot/joint_state"]) == 20


def test_context_manager_on_exception_closes_failed_and_reraises(new_log) -> None:
    with pytest.raises(RuntimeError, match="plant diverged"), new_log() as log:
        write_sample(log, ticks=20)
        raise RuntimeError("plant diverged")
    assert log.closed and log.path.exists() and not log.partial_path.exists()
    contents = read_log(log.path)
    assert contents.complete and contents.status == "failed"
    assert contents.metadata["run"]["error"] == "RuntimeError: plant diverged"
    assert len(contents.messages["/robot/joint_state"]) == 20


def test_context_manager_keyboard_interrupt_and_normal_exit(new_log) -> None:
    with pytest.raises(KeyboardInterrupt), new_log("a.mcap") as log:
        raise KeyboardInterrupt
    assert read_log(log.path).status == "interrupted"

    with new_log("b.mcap") as log:
        write_sample(log, ticks=5)
    assert read_log(log.path).status == "completed"

    with new_log("c.mcap") as log:  # closed explicitly inside: __exit__ leaves it alone
        log.close("halted_by_reflex")
    assert read_log(log.path).status == "halted_by_reflex"

    with pytest.raises(ValueError, match="late"), new_log("d.mcap") as log:
        log.close("completed")
        raise ValueError("late")
    assert read_log(log.path).status == "completed"


def test_misuse_is_reported(new_log, tmp_path) -> None:
    log = new_log()
    with pytest.raises(ParameterError, match=r"^t:"):
        log.joint_state(-0.001, [0.0], [0.0], [0.0], [0.0])
    with pytest.raises(ParameterError, match=r"^t:"):
        log.joint_state(math.nan, [0.0], [0.0], [0.0], [0.0])
    with pytest.raises(ParameterError, match=r"^level:"):
        log.event(0.0, "x", "y", level="loud")
    with pytest.raises(ParameterError, match=r"^obstacles\.wall: unknown keys distance"):
        log.clearance(0.0, {"wall": {"distance": 0.1}}, {})
    with pytest.raises(ParameterError, match=r"^data:"):
        log.event(0.0, "x", "y", data={"obj": object()})
    with pytest.raises(ParameterError, match=r"^status:"):
        log.close("done")
    log.close("completed")
    with pytest.raises(LogError, match="closed"):
        log.joint_state(0.0, [0.0], [0.0], [0.0], [0.0])
    with pytest.raises(LogError, match="already closed"):
        log.close("completed")
    with pytest.raises(ParameterError, match=r"^versions:"):
        RunLog(tmp_path / "v.mcap", "s", "", None, {"yaml": "1"})
    with pytest.raises(LogError, match=r"missing\.yaml"):
        RunLog(tmp_path / "w.mcap", "s", "", tmp_path / "missing.yaml", {})
    assert not (tmp_path / "w.mcap.partial").exists()


def test_no_source_file_no_attachment(tmp_path) -> None:
    log = RunLog(tmp_path / "deep" / "er" / "x.mcap", "x", "name: x\n", None, {})
    contents = read_log(log.close("completed"))
    assert contents.attachments == {} and contents.metadata["scenario"] == {"name": "x", "yaml": "name: x\n"}
    assert contents.messages == {topic: [] for topic in TOPICS}
