"""The channel schemas: valid JSON Schema, documented, nullable where the writer writes null,
and /events exactly Foxglove's Log schema."""

from __future__ import annotations

from typing import Any

import jsonschema
import pytest

from ergsim.log import schemas
from ergsim.log.schemas import CHANNELS, CLEARANCE, ERG_STATE, FOXGLOVE_LOG, JOINT_STATE, LOG_LEVELS

OURS = {"ergsim.JointState": JOINT_STATE, "ergsim.ErgState": ERG_STATE, "ergsim.Clearance": CLEARANCE}
TIMESTAMP = {"sec": 1, "nsec": 500_000_000}


def walk_properties(schema: dict[str, Any], path: str = "") -> list[tuple[str, dict[str, Any]]]:
    """Every (dotted path, sub-schema) under `properties` and `additionalProperties`."""
    found = []
    for name, sub in schema.get("properties", {}).items():
        found.append((f"{path}{name}", sub))
        found.extend(walk_properties(sub, f"{path}{name}."))
    extra = schema.get("additionalProperties")
    if isinstance(extra, dict):
        found.extend(walk_properties(extra, f"{path}*."))
    return found


def types_of(schema: dict[str, Any]) -> set[str]:
    kind = schema.get("type", [])
    return {kind} if isinstance(kind, str) else set(kind)


def test_channels_and_names() -> None:
    assert {topic: name for topic, (name, _) in CHANNELS.items()} == {
        "/robot/joint_state": "ergsim.JointState",
        "/erg/state": "ergsim.ErgState",
        "/constraints/clearance": "ergsim.Clearance",
        "/events": "foxglove.Log",
    }
    assert LOG_LEVELS == {"debug": 1, "info": 2, "warning": 3, "error": 4}


@pytest.mark.parametrize("name", [*OURS, "foxglove.Log"])
def test_schemas_are_valid_json_schema(name: str) -> None:
    schema = OURS.get(name, FOXGLOVE_LOG)
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["title"] == name and schema["description"]


@pytest.mark.parametrize("name", list(OURS))
def test_our_schemas_document_every_field_and_allow_null_for_floats(name: str) -> None:
    schema = OURS[name]
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["additionalProperties"] is False
    assert set(schema["required"]) == set(schema["properties"])
    for path, sub in walk_properties(schema):
        assert sub.get("description"), f"{name}.{path} has no description"
        if "number" in types_of(sub) and path != "t":
            assert "null" in types_of(sub), f"{name}.{path} must accept null (non-finite values)"
        items = sub.get("items") or (
            sub.get("additionalProperties") if isinstance(sub.get("additionalProperties"), dict) else None
        )
        if items is not None and "number" in types_of(items):
            assert "null" in types_of(items), f"{name}.{path} entries must accept null"
    descriptions = " ".join(sub.get("description", "") for _, sub in walk_properties(schema))
    for unit in {
        "ergsim.JointState": ("rad", "rad/s", "Nm", ", s"),
        "ergsim.ErgState": ("rad", "ms"),
        "ergsim.Clearance": (" m",),
    }[name]:
        assert unit in descriptions, f"{name} states no unit {unit!r}"


def test_our_schemas_accept_good_and_reject_bad_messages() -> None:
    joint_state = jsonschema.Draft202012Validator(JOINT_STATE)
    good = {"timestamp": TIMESTAMP, "t": 1.5, "q": [0.1, None], "dq": [], "tau_cmd": [1.0], "tau_applied": [1]}
    joint_state.validate(good)
    assert not joint_state.is_valid({**good, "extra": 1})
    assert not joint_state.is_valid({**good, "t": None})
    assert not joint_state.is_valid({**good, "q": 0.1})
    assert not joint_state.is_valid({**good, "timestamp": {"sec": 1, "nsec": 1_000_000_000}})
    assert not joint_state.is_valid({k: v for k, v in good.items() if k != "dq"})

    erg = jsonschema.Draft202012Validator(ERG_STATE)
    good = {
        "timestamp": TIMESTAMP, "t": 1.5, "q_r": [0.0], "q_v": [0.0], "delta": None,
        "delta_terms": {"torque": None, "wall": 3.0}, "rho_att": [0.0], "rho_rep": [0.0],
        "compute_ms": {"total": 1.0}, "step_fraction": 1.0, "predictions": 2,
    }  # fmt: skip
    erg.validate(good)
    assert not erg.is_valid({**good, "predictions": 1.5})
    assert not erg.is_valid({**good, "delta_terms": {"torque": "big"}})

    clearance = jsonschema.Draft202012Validator(CLEARANCE)
    good = {
        "timestamp": TIMESTAMP,
        "t": 0.0,
        "obstacles": {"wall": {"clearance": 0.1, "mesh_clearance": None}},
        "limits": {},
    }
    clearance.validate(good)
    assert not clearance.is_valid({**good, "obstacles": {"wall": {"clearance": 0.1}}})
    assert not clearance.is_valid({**good, "obstacles": {"wall": {"clearance": 0.1, "mesh_clearance": 0, "x": 1}}})


def test_foxglove_log_is_foxglove_s_schema_verbatim(foxglove_log_schema: dict) -> None:
    assert foxglove_log_schema == FOXGLOVE_LOG
    # Foxglove's schema allows additional properties, which is what lets /events carry t, kind, data.
    assert "additionalProperties" not in foxglove_log_schema


def test_foxglove_log_accepts_our_event_shape(foxglove_log_schema: dict) -> None:
    event = {
        "timestamp": TIMESTAMP, "level": 3, "message": "torque joint 3 beyond 87 Nm", "name": "ergsim",
        "file": "", "line": 0, "t": 1.5, "kind": "reflex", "data": {"joint": 3, "value": None},
    }  # fmt: skip
    for schema in (FOXGLOVE_LOG, foxglove_log_schema):
        validator = jsonschema.Draft202012Validator(schema)
        validator.validate(event)
        assert not validator.is_valid({**event, "level": 6})
        assert not validator.is_valid({**event, "line": -1})


def test_schema_bytes_is_utf8_json_of_the_dict() -> None:
    import json

    for _, schema in CHANNELS.values():
        assert json.loads(schemas.schema_bytes(schema).decode("utf-8")) == schema
