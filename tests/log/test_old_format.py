"""Logs of the older format (JSON channels, frozen in tests/log/data) still read: read_log gives
what it gave when they were written, and the plot and the ROS 2 export take them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ergsim.log import read_log
from ergsim.plot.files import plot_logs
from tests.log.helpers import NAMES, OBSTACLES, OLD_FORMAT, PERCEIVED, RESOLVED_YAML, SOURCE_YAML, TERMS, VERSIONS

SAMPLE = OLD_FORMAT / "old_format_sample.mcap"
EXP5 = OLD_FORMAT / "old_format_exp5_0.1s.mcap"
OLD_TOPICS = ("/robot/joint_state", "/erg/state", "/constraints/clearance", "/events", "/scene", "/tf")


def test_the_old_sample_reads_back_as_it_did() -> None:
    contents = read_log(SAMPLE)
    expected = json.loads((OLD_FORMAT / "old_format_sample.json").read_text())
    assert contents.complete and contents.status == "completed"
    assert contents.messages == expected  # every message, every float exactly
    assert contents.encodings == dict.fromkeys(OLD_TOPICS, "json")
    assert set(contents.schemas) == set(OLD_TOPICS) and contents.descriptors == {}
    assert (
        contents.schema_names["/events"] == "foxglove.Log" and contents.schema_names["/erg/state"] == "ergsim.ErgState"
    )
    assert contents.metadata["scenario"] == {"name": "sample", "yaml": RESOLVED_YAML, **VERSIONS}
    assert contents.summary == {"scenario": "sample", "min_dsm": 0.0}
    assert contents.attachments == {"sample.yaml": SOURCE_YAML}
    # The declared names come from the JSON Schemas' properties.
    assert contents.declared_names("/erg/state", "delta_terms") == list(TERMS)
    assert contents.declared_names("/constraints/clearance", "obstacles") == list(OBSTACLES)
    assert NAMES["perceived_names"] == PERCEIVED
    # series: what was left out is NaN; a declared field no message has is NaN throughout.
    t, q = contents.series("/robot/joint_state", "q")
    assert q.shape == (20, 7) and np.all(np.diff(t) > 0)
    _, energy = contents.series("/erg/state", "delta_terms.terminal_energy")
    assert np.isnan(energy[1]) and np.isnan(energy[2]) and np.isfinite(energy[0])
    _, perceived = contents.series("/constraints/clearance", "obstacles.box.1.perceived_clearance")
    assert np.isnan(perceived[0]) and np.isfinite(perceived[1])
    events = contents.messages["/events"]
    assert [(e["kind"], e["t"], e["data"]["worst"]) for e in events] == [("reflex", 0.0, None)]


def test_the_old_run_reads_and_plots(tmp_path) -> None:
    contents = read_log(EXP5)
    assert contents.complete and contents.status == "completed"
    counts = {topic: len(messages) for topic, messages in contents.messages.items()}
    assert counts == {
        "/robot/joint_state": 100,
        "/erg/state": 10,
        "/constraints/clearance": 10,
        "/events": 0,
        "/scene": 2,
        "/tf": 2,
    }
    terms = contents.declared_names("/erg/state", "delta_terms")
    assert "torque" in terms and "operator_head" in terms
    _, q = contents.series("/robot/joint_state", "q")
    np.testing.assert_allclose(q[0], [0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854], atol=1e-3)
    _, seen = contents.series("/constraints/clearance", "obstacles.operator_head.perceived_clearance")
    assert np.isfinite(seen).all()
    result = plot_logs([EXP5], tmp_path / "figures", dpi=30)
    assert result and all(path.stat().st_size > 1000 for path in result)
    assert "dsm" not in result.skipped and "clearances" not in result.skipped


@pytest.mark.parametrize("path", [SAMPLE, EXP5], ids=["sample", "exp5"])
def test_the_frozen_logs_are_of_the_old_format(path) -> None:
    """Guards the fixture itself: JSON channels with JSON Schemas, as ergsim wrote them then."""
    from mcap.reader import make_reader

    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert {c.message_encoding for c in summary.channels.values()} == {"json"}
    assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
