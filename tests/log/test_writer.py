"""RunLog writes a finalised MCAP of protobuf channels that reads back exactly, with its metadata
and attachments; independent readers decode every message (mcap's protobuf decoder, Foxglove's
own descriptors and JSON Schemas); non-finite numbers are left out, or refused. Every test runs
with the compiled block and encoders and with the Python path alone (the ``compiled`` fixture)."""

from __future__ import annotations

import base64
import json
import math

import jsonschema
import numpy as np
import pytest
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms as FoxgloveFrameTransforms
from foxglove_schemas_protobuf.Log_pb2 import Log as FoxgloveLog
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate as FoxgloveSceneUpdate
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from ergsim.errors import ParameterError
from ergsim.log import CHUNK_SIZE, SCHEMA_NAMES, LogError, RunLog, partial_path, read_log
from ergsim.log.messages import DESCRIPTOR_SET
from ergsim.log.reader import as_dict
from ergsim.log.scene import frame_transforms
from ergsim.log.schemas import COMPUTE_PARTS, LIMIT_NAMES, MAX_TIME, sec_nsec, time_stamp
from ergsim.log.writer import ROBOT_DESCRIPTION
from ergsim.scenario import ScenarioError, load_scenario
from ergsim.sim.status import STATUSES
from tests.log.helpers import (
    NAMES,
    OBSTACLES,
    PERCEIVED,
    RESOLVED_YAML,
    SOURCE_YAML,
    TERMS,
    VERSIONS,
    write_sample,
)
from tests.paths import CONFIGS

pytestmark = pytest.mark.usefixtures("compiled")

WRITTEN = ("/robot/joint_state", "/erg/state", "/constraints/clearance", "/events", "/scene", "/tf")
TOPICS = (*WRITTEN, "/scene/robot", "/scene/body")
#: Foxglove's own protobuf classes (the foxglove-schemas-protobuf package), by schema name.
FOXGLOVE_CLASSES = {
    "foxglove.Log": FoxgloveLog,
    "foxglove.SceneUpdate": FoxgloveSceneUpdate,
    "foxglove.FrameTransforms": FoxgloveFrameTransforms,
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
    for topic in WRITTEN:
        # == on floats is exact: every float must come back with its exact value.
        assert contents.messages[topic] == sample.expected[topic], topic
    assert contents.messages["/scene/robot"] == contents.messages["/scene/body"] == []
    assert len(contents.messages["/robot/joint_state"]) == 300
    assert len(contents.messages["/events"]) == len(contents.messages["/scene"]) == len(contents.messages["/tf"]) == 6
    assert contents.metadata["scenario"] == {"name": "sample", "yaml": RESOLVED_YAML, **VERSIONS}
    assert contents.metadata["run"] == {"status": "completed", "summary": '{"scenario":"sample","min_dsm":0.0,"n":3}'}
    assert contents.summary == {"scenario": "sample", "min_dsm": 0.0, "n": 3}
    assert contents.attachments == {"sample.yaml": SOURCE_YAML}
    assert contents.schema_names == SCHEMA_NAMES
    assert contents.encodings == dict.fromkeys(TOPICS, "protobuf")


def test_mcap_s_protobuf_decoder_reads_every_message(new_log) -> None:
    """The Python mcap reader with mcap-protobuf-support's decoder (its own descriptor handling)
    decodes every message of the file, to the values written."""
    log = new_log()
    sample = write_sample(log, ticks=300, nonfinite=True)
    final = log.close("completed")
    decoded: dict[str, list[dict]] = {}
    with final.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, _, proto in reader.iter_decoded_messages(log_time_order=True):
            assert schema.encoding == channel.message_encoding == "protobuf"
            assert proto.DESCRIPTOR.full_name == schema.name == SCHEMA_NAMES[channel.topic]
            decoded.setdefault(channel.topic, []).append(as_dict(proto))
    assert {topic: len(m) for topic, m in decoded.items()} == {topic: len(sample.expected[topic]) for topic in WRITTEN}
    for topic in ("/robot/joint_state", "/erg/state", "/constraints/clearance"):
        assert decoded[topic] == sample.expected[topic], topic
    for topic in ("/scene", "/tf"):
        assert decoded[topic] == [{k: v for k, v in m.items() if k != "t"} for m in sample.expected[topic]]


def test_foxglove_s_descriptors_decode_every_foxglove_message(new_log) -> None:
    """Every foxglove.* message parses with Foxglove's published protobuf classes (the
    foxglove-schemas-protobuf package) to what read_log gives, and its Schema record is a
    FileDescriptorSet of that type."""
    log = new_log()
    write_sample(log, ticks=300, nonfinite=True)
    contents = read_log(log.close("completed"))
    with contents.path.open("rb") as f:
        reader = make_reader(f)
        counts: dict[str, int] = {}
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            if not schema.name.startswith("foxglove."):
                assert schema.data == DESCRIPTOR_SET  # ours, compiled from ergsim.proto
                continue
            ours = FOXGLOVE_CLASSES[schema.name].FromString(message.data)
            read = contents.messages[channel.topic][counts.get(channel.topic, 0)]
            expected = {k: v for k, v in read.items() if k not in ("t", "kind", "data")}
            if schema.name == "foxglove.Log":
                expected["message"] = ours.message  # read_log splits the JSON line off
            assert as_dict(ours) == expected, channel.topic
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts == {"/events": 6, "/scene": 6, "/tf": 6}


def json_form(value):
    """A decoded message as Foxglove's JSON encoding writes it (bytes as base64)."""
    if isinstance(value, bytes):
        return base64.b64encode(value).decode()
    if isinstance(value, dict):
        return {k: json_form(v) for k, v in value.items()}
    if isinstance(value, list):
        return [json_form(v) for v in value]
    return value


def test_foxglove_topics_valid_against_foxglove_s_json_schemas(new_log, foxglove_schema) -> None:
    log = new_log()
    write_sample(log, ticks=300, nonfinite=True)
    contents = read_log(log.close("completed"))
    for topic in ("/events", "/scene", "/tf"):
        name = SCHEMA_NAMES[topic].removeprefix("foxglove.")
        validator = jsonschema.Draft202012Validator(foxglove_schema(name))
        assert len(contents.messages[topic]) == 6, topic
        for message in contents.messages[topic]:
            validator.validate(json_form({k: v for k, v in message.items() if k not in ("t", "kind", "data")}))


def test_mcap_records_times_encodings_metadata_and_zstd_chunks(new_log, source_file) -> None:
    """Checked with mcap's own reader: log/publish time = round(t·1e9) ns, protobuf channels with
    their schema names, the declared names in the channels' metadata, zstd chunks, the
    attachments' times, summary present."""
    log = RunLog(
        new_log().path.with_name("records.mcap"),
        "sample",
        RESOLVED_YAML,
        source_file,
        VERSIONS,
        robot_description="<robot name='panda'/>",
        **NAMES,
    )
    ticks = 3000  # more than one chunk of joint states
    write_sample(log, ticks=ticks)
    final = log.close("halted_by_reflex")
    with final.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == 3 * ticks + 3 * (ticks // 50)
        assert {s.encoding for s in summary.schemas.values()} == {"protobuf"}
        channels = {c.topic: c for c in summary.channels.values()}
        assert {topic: (c.message_encoding, summary.schemas[c.schema_id].name) for topic, c in channels.items()} == {
            topic: ("protobuf", SCHEMA_NAMES[topic]) for topic in WRITTEN
        }
        erg, clearance = channels["/erg/state"].metadata, channels["/constraints/clearance"].metadata
        assert json.loads(erg["delta_terms"]) == list(TERMS) and json.loads(erg["compute_ms"]) == list(COMPUTE_PARTS)
        assert json.loads(clearance["obstacles"]) == list(OBSTACLES)
        assert json.loads(clearance["obstacles.perceived_clearance"]) == list(PERCEIVED)
        assert json.loads(clearance["limits"]) == list(LIMIT_NAMES)
        assert len(summary.chunk_indexes) > 1
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        assert max(c.uncompressed_size for c in summary.chunk_indexes) < 2 * CHUNK_SIZE
        times: dict[str, list[int]] = {}
        for _, channel, message in reader.iter_messages(log_time_order=False):
            assert message.log_time == message.publish_time, channel.topic
            times.setdefault(channel.topic, []).append(message.log_time)
        expected_ns = [round(k * 1e-3 * 1e9) for k in range(ticks)]
        for topic in ("/robot/joint_state", "/erg/state", "/constraints/clearance"):
            assert times[topic] == expected_ns, topic
        assert times["/scene"] == times["/tf"] == times["/events"] == expected_ns[::50]
        attachments = {a.name: a for a in reader.iter_attachments()}
        source, urdf = attachments["sample.yaml"], attachments[ROBOT_DESCRIPTION[0]]
        assert (source.media_type, source.data, source.log_time, source.create_time) == (
            "application/yaml",
            SOURCE_YAML,
            0,
            0,
        )
        assert (urdf.media_type, urdf.data) == (ROBOT_DESCRIPTION[1], b"<robot name='panda'/>")
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        assert metadata["run"] == {"status": "halted_by_reflex"}
        assert {t: json.loads(v)["schema"] for t, v in metadata["channels"].items()} == SCHEMA_NAMES


def test_numpy_types_are_written_as_numbers(new_log) -> None:
    log = new_log()
    t = np.float64(12.345678912)
    log.joint_state(t, np.arange(7, dtype=np.float32), list(range(7)), np.zeros(7), [np.float64(1.5)] * 7)
    log.joint_state(t + 1, np.arange(7.0), np.zeros(7), np.zeros(7), np.zeros(7))  # the fast path
    log.erg_state(
        2.5, [0] * 7, np.ones(7), np.float32(0.25), {"torque": np.float32(0.5)}, np.zeros(7), np.zeros(7),
        {"total": np.float64(1.25)}, np.float64(1.0), np.int32(7),
    )  # fmt: skip
    contents = read_log(log.close("completed"))
    first, second = contents.messages["/robot/joint_state"]
    assert first["t"] == 12.345678912 and second["t"] == 13.345678912
    assert first["q"] == second["q"] == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert all(type(v) is float for v in first["q"] + first["dq"])
    (erg,) = contents.messages["/erg/state"]
    assert erg["delta"] == 0.25 and erg["delta_terms"] == {"torque": 0.5} and erg["predictions"] == 7
    assert type(erg["predictions"]) is int and all(type(v) is float for v in erg["q_r"])


def test_measured_joint_state_is_written_when_it_differs(new_log) -> None:
    log = new_log()
    q, dq = np.arange(7.0), np.ones(7)
    log.joint_state(0.0, q, dq, q, q, q, dq)  # the same arrays: measured exactly, not written
    log.joint_state(0.001, q, dq, q, q, q + 0.01, dq)
    log.joint_state(0.002, q, dq, q, q, None, dq - 0.5)
    (exact, noisy, differentiated) = read_log(log.close("completed")).messages["/robot/joint_state"]
    assert exact["q_measured"] == exact["dq_measured"] == []
    assert noisy["q_measured"] == (q + 0.01).tolist() and noisy["dq_measured"] == dq.tolist()
    assert differentiated["q_measured"] == q.tolist() and differentiated["dq_measured"] == (dq - 0.5).tolist()


def test_non_finite_numbers_are_left_out_and_nan_in_series(new_log) -> None:
    log = new_log()
    log.joint_state(0.0, [0.5, 1.0], [0.0] * 2, [0.0] * 2, [0.0] * 2)
    terms = {"torque": -np.inf, "joint_position": 2.0, "terminal_energy": np.nan}
    log.erg_state(0.0, [0.0], [0.0], np.inf, terms, [0.0], [0.0], {"total": 1.0, "nf": math.nan}, math.nan, 1)
    log.erg_state(0.01, [0.0], [0.0], 0.5, {"joint_position": 1.5}, [0.0], [0.0], {"total": 1.0}, 1.0, 1)
    log.clearance(
        0.0,
        {
            "wall": {"clearance": None, "mesh_clearance": math.inf},
            "box.1": {"clearance": 0.2, "perceived_clearance": math.nan},
        },
        {"torque": -math.inf, "joint_velocity": np.float32(1.5)},
    )
    log.clearance(0.01, {"wall": {"clearance": 0.1, "mesh_clearance": 0.09}}, {"torque": 2.0})
    log.event(0.0, "dsm_zero", "Δ hit 0", data={"terms": terms})
    final = log.close("completed")
    contents = read_log(final)

    with final.open("rb") as f:  # no NaN or infinity anywhere in the file's messages
        for _, _, _, proto in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            for field, value in proto.ListFields():
                values = value.values() if hasattr(value, "values") else value if field.is_repeated else [value]
                assert all(math.isfinite(v) for v in values if isinstance(v, float)), field.name
    erg = contents.messages["/erg/state"][0]
    assert erg["delta_terms"] == {"joint_position": 2.0}  # −inf and NaN left out
    assert "delta" not in erg and "step_fraction" not in erg and erg["compute_ms"] == {"total": 1.0}
    clearance = contents.messages["/constraints/clearance"][0]
    assert clearance["obstacles"] == {"wall": {}, "box.1": {"clearance": 0.2}}
    assert clearance["limits"] == {"joint_velocity": 1.5}
    # The free-form event data keeps null for a non-finite float.
    assert contents.messages["/events"][0]["data"] == {
        "terms": {"torque": None, "joint_position": 2.0, "terminal_energy": None}
    }

    # What is left out reads as NaN.
    np.testing.assert_array_equal(contents.series("/erg/state", "delta_terms.torque")[1], [np.nan, np.nan])
    np.testing.assert_array_equal(contents.series("/erg/state", "delta_terms.joint_position")[1], [2.0, 1.5])
    np.testing.assert_array_equal(contents.series("/erg/state", "delta")[1], [np.nan, 0.5])
    np.testing.assert_array_equal(contents.series("/erg/state", "step_fraction")[1], [np.nan, 1.0])
    _, mesh = contents.series("/constraints/clearance", "obstacles.wall.mesh_clearance")
    np.testing.assert_array_equal(mesh, [np.nan, 0.09])
    _, perceived = contents.series("/constraints/clearance", "obstacles.box.1.perceived_clearance")
    np.testing.assert_array_equal(perceived, [np.nan, np.nan])  # in no message, but declared
    _, joint_velocity = contents.series("/constraints/clearance", "limits.joint_velocity")
    np.testing.assert_array_equal(joint_velocity, [1.5, np.nan])
    with pytest.raises(LogError, match=r"no message on /erg/state has a field 'delta_terms\.pole'"):
        contents.series("/erg/state", "delta_terms.pole")  # neither written nor declared


JOINT_VECTORS = ("q", "dq", "tau_cmd", "tau_applied")
ERG_VECTORS = ("q_r", "q_v", "rho_att", "rho_rep")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, None])
@pytest.mark.parametrize("kind", ["lists", "arrays"])
def test_non_finite_joint_vectors_are_refused_and_not_written(new_log, bad, kind: str) -> None:
    log = new_log()
    log.joint_state(0.0, *(np.zeros(3) for _ in JOINT_VECTORS))  # the fast path's layout is set
    for field in JOINT_VECTORS:
        vectors = {name: np.array([0.0, 1.0, 2.0]) for name in JOINT_VECTORS}
        vectors[field] = np.array([0.0, bad, 2.0], dtype=float) if bad is not None else [0.0, None, 2.0]
        if kind == "lists":
            vectors = {name: list(v) for name, v in vectors.items()}
        with pytest.raises(ParameterError, match=rf"^{field}: entry 1 is (nan|inf|-inf); the joint vectors must be"):
            log.joint_state(0.001, *vectors.values())
    for field in ERG_VECTORS:
        vectors = {name: [0.0, 1.0, 2.0] for name in ERG_VECTORS}
        vectors[field] = [0.0, bad if bad is not None else math.nan, 2.0]
        with pytest.raises(ParameterError, match=rf"^{field}: entry 1 is"):
            log.erg_state(
                0.0, vectors["q_r"], vectors["q_v"], 1.0, {}, vectors["rho_att"], vectors["rho_rep"], {}, 1.0, 1
            )
    log.joint_state(0.002, [0.0], [0.0], [0.0], [0.0])  # the log goes on, with another joint count
    contents = read_log(log.close("completed"))
    assert [m["t"] for m in contents.messages["/robot/joint_state"]] == [0.0, 0.002]
    assert contents.messages["/erg/state"] == []


def test_joint_vectors_of_other_lengths_or_shapes_are_refused(new_log) -> None:
    log = new_log()
    zeros = np.zeros(7)
    log.joint_state(0.0, zeros, zeros, zeros, zeros)
    with pytest.raises(
        ParameterError, match=r"^joint_state: the joint vectors must have one length >= 1, got .*'dq': 6"
    ):
        log.joint_state(0.001, zeros, zeros[:6], zeros, zeros)
    with pytest.raises(ParameterError, match=r"^q: expected a 1-D list of numbers, got shape \(7, 1\)"):
        log.joint_state(0.001, zeros.reshape(7, 1), zeros, zeros, zeros)
    with pytest.raises(ParameterError, match=r"^joint_state: .*'q': 0"):
        log.joint_state(0.001, [], [], [], [])
    with pytest.raises(ParameterError, match=r"^tau_cmd: expected a 1-D list of numbers"):
        log.joint_state(0.001, zeros, zeros, "abc", zeros)
    assert len(read_log(log.close("completed")).messages["/robot/joint_state"]) == 1


def test_names_not_declared_are_refused(new_log) -> None:
    log = new_log()
    erg = {
        "q_r": [0.0],
        "q_v": [0.0],
        "delta": 1.0,
        "rho_att": [0.0],
        "rho_rep": [0.0],
        "step_fraction": 1.0,
        "predictions": 1,
    }
    with pytest.raises(ParameterError, match=r"^delta_terms: names not declared to RunLog: pole, roof \(declared: "):
        log.erg_state(0.0, delta_terms={"torque": 1.0, "roof": 2.0, "pole": -np.inf}, compute_ms={}, **erg)
    with pytest.raises(ParameterError, match=r"^compute_ms: names not declared to RunLog: lunch"):
        log.erg_state(0.0, delta_terms={}, compute_ms={"total": 1.0, "lunch": 60.0}, **erg)
    with pytest.raises(ParameterError, match=r"^predictions: must be >= 0, got -1"):
        log.erg_state(0.0, delta_terms={}, compute_ms={}, **(erg | {"predictions": -1}))
    with pytest.raises(
        ParameterError, match=r"^obstacles: names not declared to RunLog: pole \(declared: box.1, wall\)"
    ):
        log.clearance(0.0, {"wall": {"clearance": 0.1}, "pole": {"clearance": 0.2}}, {})
    with pytest.raises(ParameterError, match=r"^obstacles\.wall: perceived_clearance is for the perceived obstacles"):
        log.clearance(0.0, {"wall": {"clearance": 0.1, "perceived_clearance": 0.1}}, {})
    with pytest.raises(ParameterError, match=r"^limits: names not declared to RunLog: ee_speed"):
        log.clearance(0.0, {}, {"torque": 1.0, "ee_speed": 0.2})
    contents = read_log(log.close("completed"))
    assert contents.messages["/erg/state"] == contents.messages["/constraints/clearance"] == []


def test_without_names_the_maps_are_open(tmp_path) -> None:
    log = RunLog(tmp_path / "open.mcap", "open", "", None, {}, limit_names=(), compute_parts=())
    log.erg_state(0.0, [0.0], [0.0], 1.0, {"anything": 1.0}, [0.0], [0.0], {"lunch": 2.0}, 1.0, 1)
    log.clearance(0.0, {"pole": {"clearance": 0.1, "perceived_clearance": 0.2}}, {"ee_speed": 0.3})
    contents = read_log(log.close("completed"))
    for topic, key in (
        ("/erg/state", "delta_terms"),
        ("/erg/state", "compute_ms"),
        ("/constraints/clearance", "obstacles"),
        ("/constraints/clearance", "limits"),
    ):
        assert contents.declared_names(topic, key) == [], key
    assert contents.messages["/constraints/clearance"][0]["limits"] == {"ee_speed": 0.3}
    assert contents.messages["/constraints/clearance"][0]["obstacles"]["pole"]["perceived_clearance"] == 0.2


def test_the_names_given_to_run_log_are_checked_and_declared(tmp_path) -> None:
    cases = {
        r"^perceived_names: not among the obstacle names: head": {
            "obstacle_names": ["wall"],
            "perceived_names": ["head"],
        },
        r"^constraint_names: names must be unique, repeated: wall": {"constraint_names": ["wall", "wall"]},
        r"^obstacle_names: expected a list of names, got the string 'wall'": {"obstacle_names": "wall"},
        r"^limit_names: names must be non-empty strings": {"limit_names": ["torque", None]},
    }
    for pattern, names in cases.items():
        with pytest.raises(ParameterError, match=pattern):
            RunLog(tmp_path / "n.mcap", "n", "", None, {}, **names)
        assert not (tmp_path / "n.mcap.partial").exists()
    generated = RunLog(tmp_path / "g.mcap", "g", "", None, {}, constraint_names=(n for n in TERMS))  # any iterable
    contents = read_log(generated.close("completed"))  # no message at all: the names are still there
    assert contents.declared_names("/erg/state", "delta_terms") == list(TERMS)
    assert contents.declared_names("/erg/state", "compute_ms") == list(COMPUTE_PARTS)
    assert contents.declared_names("/constraints/clearance", "limits") == list(LIMIT_NAMES)
    _, nan = contents.series("/erg/state", "delta_terms.torque")
    assert nan.shape == (0,)


def test_scene_and_tf_need_foxglove_messages(new_log) -> None:
    log = new_log()
    with pytest.raises(ParameterError, match=r"^transforms: expected a foxglove FrameTransforms, got dict"):
        log.transforms(0.5, {"transforms": []})
    with pytest.raises(ParameterError, match=r"^scene: expected a foxglove SceneUpdate, got str"):
        log.scene(0.5, "nope")
    with pytest.raises(ParameterError, match=r"^topic: must be one of /scene, /scene/robot, /scene/body"):
        log.scene(0.5, frame_transforms(0.5, []), "/elsewhere")
    with pytest.raises(ParameterError, match=r"^t:"):
        log.transforms(-1.0, frame_transforms(0.0, []))
    assert read_log(log.close("completed")).messages["/tf"] == []


def test_event_text_is_one_line_and_data_the_second(new_log) -> None:
    log = new_log()
    log.event(0.0, "reflex", "two\nlines", "error", {"joint": np.int64(3)})
    log.event(0.05, "reference_change", "no data")
    path = log.close("completed")
    with path.open("rb") as f:
        raw = [FoxgloveLog.FromString(m.data) for _, _, m in make_reader(f).iter_messages(topics=["/events"])]
    assert [(m.name, m.message, m.level) for m in raw] == [
        ("reflex", 'two lines\n{"joint":3}', 4),
        ("reference_change", "no data", 2),
    ]
    first, second = read_log(path).messages["/events"]
    assert (first["kind"], first["message"], first["data"], first["t"]) == ("reflex", "two lines", {"joint": 3}, 0.0)
    assert (second["kind"], second["message"], second["data"], second["t"]) == ("reference_change", "no data", {}, 0.05)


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


def test_a_partial_left_by_a_killed_run_is_replaced(new_log, tmp_path) -> None:
    leftover = partial_path(tmp_path / "out" / "sample.mcap")
    leftover.parent.mkdir(parents=True)
    leftover.write_bytes(b"what a killed run left")
    log = new_log()
    write_sample(log, ticks=5)
    assert len(read_log(log.close("completed")).messages["/robot/joint_state"]) == 5
    assert not leftover.exists()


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
        log.joint_state(math.nan, np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1))
    with pytest.raises(ParameterError, match=r"^level:"):
        log.event(0.0, "x", "y", level="loud")
    with pytest.raises(ParameterError, match=r"^obstacles\.wall: unknown keys distance"):
        log.clearance(0.0, {"wall": {"distance": 0.1}}, {})
    with pytest.raises(ParameterError, match=r"^data:"):
        log.event(0.0, "x", "y", data={"obj": object()})
    with pytest.raises(ParameterError, match=r"^status:"):
        log.close("done")
    log.close("completed")
    for write in (
        lambda: log.joint_state(0.0, [0.0], [0.0], [0.0], [0.0]),
        lambda: log.erg_state(0.0, [0.0], [0.0], 1.0, {}, [0.0], [0.0], {}, 1.0, 1),
        lambda: log.event(0.0, "x", "y"),
        lambda: log.transforms(0.0, frame_transforms(0.0, [])),
    ):
        with pytest.raises(LogError, match="closed"):
            write()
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
    assert contents.schema_names == SCHEMA_NAMES


# -- one time stamp for every channel ---------------------------------------------------------


@pytest.mark.parametrize("t", [0.0, 0.001, 0.1234567891, 1.5, 12345.0000000004])
def test_writer_and_scene_builders_stamp_time_alike(new_log, t) -> None:
    """The writer's log time and the /tf and /scene builders' stamps are one function's
    (rounded to the ns), and all refuse the same times."""
    t_out, ns = time_stamp(t)
    assert t_out == t and ns == round(t * 1e9)
    log = new_log()
    zeros = np.zeros(7)
    log.joint_state(t, zeros, zeros, zeros, zeros)
    log.event(t, "x", "y")
    message = frame_transforms(t, [("a", np.eye(4))])
    log.transforms(t, message)
    path = log.close("completed")
    contents = read_log(path)
    sec, nsec = sec_nsec(ns)
    assert contents.messages["/tf"][0]["transforms"][0]["timestamp"] == {"sec": sec, "nsec": nsec}
    assert contents.messages["/events"][0]["timestamp"] == {"sec": sec, "nsec": nsec}
    assert contents.messages["/robot/joint_state"][0]["t"] == t
    with path.open("rb") as f:
        assert {m.log_time for _, _, m in make_reader(f).iter_messages()} == {ns}


@pytest.mark.parametrize("t", [-1e-9, math.nan, math.inf, MAX_TIME])
def test_times_outside_the_log_are_refused_alike(new_log, t) -> None:
    message = "^t: simulation time must be finite and >= 0 s"
    with pytest.raises(ParameterError, match=message):
        time_stamp(t)
    with pytest.raises(ParameterError, match=message):
        frame_transforms(t, [])
    log = new_log()
    with pytest.raises(ParameterError, match=message):
        log.joint_state(t, np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7))
    log.joint_state(0.0, np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7))
    with pytest.raises(ParameterError, match=message):  # the fast path too
        log.joint_state(t, np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7))
    with pytest.raises(ParameterError, match=message):
        log.event(t, "x", "y")


def test_statuses_are_the_writers_and_the_scenarios(tmp_path) -> None:
    """One list of run statuses: what the writer accepts is what ``expect: status`` accepts."""
    for status in STATUSES:
        path = tmp_path / f"{status}.yaml"
        path.write_text(f"name: s\nduration: 1\ninclude: {CONFIGS / 'erg_paper.yaml'}\nexpect: {{status: {status}}}\n")
        assert load_scenario(path).expect[0].equals == status
    path.write_text(f"name: s\nduration: 1\ninclude: {CONFIGS / 'erg_paper.yaml'}\nexpect: {{status: done}}\n")
    with pytest.raises(ScenarioError, match=f"must be one of {', '.join(STATUSES)}, got 'done'"):
        load_scenario(path)
