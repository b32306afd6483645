"""read_log reads finalised logs, logs cut short, and refuses files that are not logs (the logs
of the older JSON format: tests/log/test_old_format.py)."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import CompressionType, Writer

from ergsim.log import CHUNK_SIZE, LogError, RunLogContents, read_log
from tests.log.helpers import RESOLVED_YAML, SOURCE_YAML, VERSIONS, write_sample

TOPICS = ("/robot/joint_state", "/erg/state", "/constraints/clearance", "/events", "/scene", "/tf")


def assert_prefixes(contents: RunLogContents, expected: dict[str, list[dict]]) -> int:
    """Each topic's messages are exactly the first ones written; return how many in all."""
    total = 0
    for topic in TOPICS:
        got = contents.messages.get(topic, [])
        assert got == expected[topic][: len(got)], topic
        total += len(got)
    return total


@pytest.fixture
def finished(new_log) -> tuple[Path, dict[str, list[dict]]]:
    """A finalised log of 2000 ticks (several chunks) and the messages written to it."""
    log = new_log()
    sample = write_sample(log, ticks=2000)
    return log.close("completed"), sample.expected


def test_truncated_to_60_percent_yields_its_complete_chunks(finished, tmp_path) -> None:
    path, expected = finished
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(0.6 * len(data))])
    contents = read_log(cut)
    assert not contents.complete and contents.status is None
    assert "reading stopped" in contents.damage
    total = assert_prefixes(contents, expected)
    written = sum(map(len, expected.values()))
    # Everything but the damaged chunk and the ones after it: a good share, not all of it.
    assert 0.3 * written < total < written
    assert contents.metadata["scenario"]["name"] == "sample" and "run" not in contents.metadata
    assert contents.attachments == {"sample.yaml": SOURCE_YAML}
    assert set(TOPICS) <= set(contents.messages) and contents.declared_names("/erg/state", "delta_terms")
    t, q = contents.series("/robot/joint_state", "q")
    assert q.shape == (len(contents.messages["/robot/joint_state"]), 7) and np.all(np.diff(t) > 0)


@pytest.mark.parametrize("fraction", [0.02, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99, 0.999])
def test_any_cut_reads_quietly_up_to_the_damage(finished, tmp_path, fraction: float) -> None:
    path, expected = finished
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(fraction * len(data))])
    contents = read_log(cut)
    assert not contents.complete
    assert_prefixes(contents, expected)


def test_cut_in_the_summary_keeps_every_message(finished, tmp_path) -> None:
    """A file that lost only its footer (or closing magic) still has all its chunks."""
    path, expected = finished
    data = path.read_bytes()
    for drop in (1, 8, 30):
        cut = tmp_path / f"cut{drop}.mcap"
        cut.write_bytes(data[:-drop])
        contents = read_log(cut)
        assert not contents.complete
        assert contents.messages == expected | {"/scene/robot": [], "/scene/body": []}
        assert contents.metadata["run"] == {"status": "completed"}  # written before the summary


def test_killed_before_close_leaves_a_readable_partial(new_log, tmp_path) -> None:
    """Simulate a hard kill: complete chunks reached the OS, the open chunk and the summary did
    not; after flush() nothing written before it is lost."""
    log = new_log()
    sample = write_sample(log, ticks=2000)
    assert not log.path.exists()
    left = tmp_path / "killed" / log.partial_path.name
    left.parent.mkdir()
    shutil.copyfile(log.partial_path, left)  # what a killed process leaves: sample.mcap.partial
    log.flush()
    flushed = tmp_path / "flushed.mcap.partial"
    shutil.copyfile(log.partial_path, flushed)
    log.close("completed")  # (only to tidy up; the copies are what is read)

    contents = read_log(left)
    assert not contents.complete and contents.status is None
    total = assert_prefixes(contents, sample.expected)
    written = sum(map(len, sample.expected.values()))
    assert 0 < total < written
    # At most about a chunk's worth is lost (each message is a few hundred bytes).
    assert written - total < 2 * CHUNK_SIZE / 200
    assert contents.metadata["scenario"] == {"name": "sample", "yaml": RESOLVED_YAML, **VERSIONS}
    assert contents.attachments == {"sample.yaml": SOURCE_YAML}
    after_flush = read_log(flushed)
    assert not after_flush.complete and assert_prefixes(after_flush, sample.expected) == written


def test_killed_before_the_first_chunk_still_has_the_scenario(new_log, tmp_path) -> None:
    log = new_log()
    write_sample(log, ticks=3)  # all in the open chunk
    left = tmp_path / "early.mcap.partial"
    shutil.copyfile(log.partial_path, left)
    log.close("completed")
    contents = read_log(left)
    assert not contents.complete
    assert contents.metadata["scenario"]["name"] == "sample"
    assert not any(contents.messages.values())  # every channel, none with a message


def test_finalised_file_without_run_metadata_is_not_complete(tmp_path) -> None:
    path = tmp_path / "foreign.mcap"
    with path.open("wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start()
        schema = writer.register_schema("x", "jsonschema", b'{"type": "object"}')
        channel = writer.register_channel("/x", "json", schema)
        writer.add_message(channel, 5, b'{"t": 5e-9, "v": [1, null]}', 5)
        writer.finish()
    contents = read_log(path)
    assert not contents.complete and contents.status is None and contents.damage == "no `run` metadata record"
    assert contents.messages == {"/x": [{"t": 5e-9, "v": [1, None]}]}
    _, v = contents.series("/x", "v")
    np.testing.assert_array_equal(v, [[1.0, np.nan]])


def test_messages_come_in_log_time_order(tmp_path) -> None:
    path = tmp_path / "order.mcap"
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start()
        channel = writer.register_channel("/x", "json", 0)
        for t, i in ((3, 0), (1, 1), (2, 2), (1, 3)):
            writer.add_message(channel, t, f'{{"t": {t}, "i": {i}}}'.encode(), t)
        writer.finish()
    assert [m["i"] for m in read_log(path).messages["/x"]] == [1, 3, 2, 0]


def test_series_fields_shapes_and_errors(finished) -> None:
    path, expected = finished
    contents = read_log(path)
    t, q = contents.series("/robot/joint_state", "q")
    assert t.shape == (2000,) and q.shape == (2000, 7) and q.dtype == float
    np.testing.assert_array_equal(q, [m["q"] for m in expected["/robot/joint_state"]])
    np.testing.assert_array_equal(t, np.arange(2000) * 1e-3)
    _, torque = contents.series("/erg/state", "delta_terms.torque")
    np.testing.assert_array_equal(torque, [m["delta_terms"]["torque"] for m in expected["/erg/state"]])
    _, box = contents.series("/constraints/clearance", "obstacles.box.1.clearance")  # key with a dot
    np.testing.assert_array_equal(
        box, [m["obstacles"]["box.1"]["clearance"] for m in expected["/constraints/clearance"]]
    )
    t_tf, t_field = contents.series("/tf", "t")  # the reader's t of a Foxglove message: its log time
    np.testing.assert_array_equal(t_tf, t_field)
    np.testing.assert_allclose(t_tf, np.arange(0, 2000, 50) * 1e-3, rtol=0, atol=1e-12)
    with pytest.raises(LogError, match="not a numeric series"):
        contents.series("/tf", "transforms")  # a list of objects
    with pytest.raises(LogError, match=r"no topic '/nope'.*topics: /constraints/clearance"):
        contents.series("/nope", "x")
    with pytest.raises(LogError, match=r"no message on /erg/state has a field 'delta_terms\.nope'"):
        contents.series("/erg/state", "delta_terms.nope")
    with pytest.raises(LogError, match="not a numeric series"):
        contents.series("/events", "message")


def test_series_field_missing_in_some_messages_is_nan(tmp_path) -> None:
    path = tmp_path / "sparse.mcap"
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start()
        channel = writer.register_channel("/c", "json", 0)
        for i, body in enumerate(('{"t":0,"o":{}}', '{"t":1,"o":{"a":[1,2]}}', '{"t":2,"o":{"a":[3,null]}}')):
            writer.add_message(channel, i, body.encode(), i)
        writer.finish()
    t, a = read_log(path).series("/c", "o.a")
    np.testing.assert_array_equal(t, [0, 1, 2])
    np.testing.assert_array_equal(a, [[np.nan, np.nan], [1, 2], [3, np.nan]])


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (b"", "empty file"),
        (b"name: not a log\n", r"not an MCAP file \(bad magic\)"),
        (b"\x89MCA", "truncated inside the MCAP magic"),
        (b"\x89MCAP0\r\n", "no readable records"),
        (b"\x89MCAP0\r\n" + bytes(range(256)) * 4, "no readable records"),
    ],
)
def test_not_a_log_raises_log_error_naming_the_file(tmp_path, content: bytes, reason: str) -> None:
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    with pytest.raises(LogError, match=f"^{re.escape(str(path))}: {reason}"):
        read_log(path)


def test_header_only_and_missing_file(finished, tmp_path) -> None:
    path, _ = finished
    data = path.read_bytes()
    header_length = int.from_bytes(data[9:17], "little")  # the Header record's content length
    header_only = tmp_path / "header.mcap"
    header_only.write_bytes(data[: 8 + 1 + 8 + header_length])  # magic + Header record, nothing else
    with pytest.raises(LogError, match=f"^{re.escape(str(header_only))}: no readable records"):
        read_log(header_only)
    with pytest.raises(LogError, match=r"missing\.mcap: cannot read the log"):
        read_log(tmp_path / "missing.mcap")
    with pytest.raises(LogError, match=r"missing\.mcap"):
        read_log(str(tmp_path / "missing.mcap"))


#: /erg/state as logs written before the Foxglove-parseable schemas had it: nullable numbers,
#: maps with only additionalProperties, and null where a number was not finite.
OLD_ERG_STATE = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "ergsim.ErgState",
    "type": "object",
    "properties": {
        "t": {"type": "number"},
        "q_v": {"type": "array", "items": {"type": ["number", "null"]}},
        "delta": {"type": ["number", "null"]},
        "delta_terms": {"type": "object", "additionalProperties": {"type": ["number", "null"]}},
        "step_fraction": {"type": ["number", "null"]},
    },
}
OLD_MESSAGES = (
    '{"t":0.0,"q_v":[0.1,null],"delta":null,"delta_terms":{"torque":null,"wall":2.0},"step_fraction":null}',
    '{"t":0.01,"q_v":[0.2,0.3],"delta":0.5,"delta_terms":{"torque":1.5,"wall":0.5},"step_fraction":1.0}',
)


def test_old_logs_with_nulls_still_read(tmp_path) -> None:
    path = tmp_path / "old.mcap"
    with path.open("wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start(profile="", library="ergsim")
        schema = writer.register_schema("ergsim.ErgState", "jsonschema", json.dumps(OLD_ERG_STATE).encode())
        channel = writer.register_channel("/erg/state", "json", schema)
        for i, body in enumerate(OLD_MESSAGES):
            writer.add_message(channel, i * 10_000_000, body.encode(), i * 10_000_000)
        writer.add_metadata("run", {"status": "completed"})
        writer.finish()
    contents = read_log(path)
    assert contents.complete and contents.schemas["/erg/state"] == OLD_ERG_STATE
    assert contents.messages["/erg/state"][0]["delta_terms"] == {"torque": None, "wall": 2.0}
    t, q_v = contents.series("/erg/state", "q_v")
    np.testing.assert_array_equal(t, [0.0, 0.01])
    np.testing.assert_array_equal(q_v, [[0.1, np.nan], [0.2, 0.3]])
    np.testing.assert_array_equal(contents.series("/erg/state", "delta_terms.torque")[1], [np.nan, 1.5])
    np.testing.assert_array_equal(contents.series("/erg/state", "delta")[1], [np.nan, 0.5])
    np.testing.assert_array_equal(contents.series("/erg/state", "step_fraction")[1], [np.nan, 1.0])


def test_series_of_a_declared_field_no_message_has_is_nan(new_log) -> None:
    """A number the schema declares but every message left out (never finite, never computed)."""
    log = new_log()
    for k in range(3):
        log.clearance(k * 0.01, {"wall": {"clearance": 0.1 * k}, "box.1": {"clearance": 0.2}}, {"torque": 1.0})
    contents = read_log(log.close("completed"))
    t, mesh = contents.series("/constraints/clearance", "obstacles.wall.mesh_clearance")
    np.testing.assert_array_equal(t, [0.0, 0.01, 0.02])
    np.testing.assert_array_equal(mesh, [np.nan] * 3)
    _, perceived = contents.series("/constraints/clearance", "obstacles.box.1.perceived_clearance")
    assert perceived.shape == (3,) and np.isnan(perceived).all()
    with pytest.raises(LogError, match=r"has a field 'obstacles\.wall\.perceived_clearance'"):
        contents.series("/constraints/clearance", "obstacles.wall.perceived_clearance")  # not perceived
    with pytest.raises(LogError, match=r"has a field 'limits\.ee_speed'"):
        contents.series("/constraints/clearance", "limits.ee_speed")
