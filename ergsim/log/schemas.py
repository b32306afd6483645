"""JSON Schemas of the channels of an ergsim run log (MCAP, JSON encoding).

Each schema is a Python dict, embedded in the MCAP as its Schema record (encoding
``jsonschema``). Our own schemas are JSON Schema draft 2020-12; every float field that the
writer may find non-finite (NaN, ±inf) accepts ``null``, which is how the writer stores such a
value (JSON has no NaN). Simulation time ``t`` is always finite.

``/events`` uses Foxglove's well-known ``foxglove.Log`` schema, embedded verbatim (from
foxglove/foxglove-sdk, schemas/jsonschema/Log.json, MIT licence, Copyright (c) Foxglove
Technologies Inc), so that the schema in the file accepts exactly the messages Foxglove's
accepts. That schema does not forbid additional properties, and each ``/events`` message adds
three: ``t`` (simulation time, s), ``kind`` (the event's kind, e.g. ``reflex``) and ``data``
(an object with the event's details, units as in its producer).
"""

from __future__ import annotations

import json
from typing import Any

JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"

NULL_NOTE = " null when not finite (NaN or ±inf)."


def _number(description: str) -> dict[str, Any]:
    return {"type": ["number", "null"], "description": description + NULL_NOTE}


def _vector(description: str) -> dict[str, Any]:
    return {
        "type": "array",
        "items": {"type": ["number", "null"]},
        "description": description + " One entry per joint, joint 1 first; an entry is" + NULL_NOTE,
    }


def _number_map(description: str) -> dict[str, Any]:
    return {
        "type": "object",
        "additionalProperties": {"type": ["number", "null"]},
        "description": description + " A value is" + NULL_NOTE,
    }


TIMESTAMP: dict[str, Any] = {
    "type": "object",
    "title": "time",
    "description": "Simulation time as Foxglove's time: t = sec + nsec · 1e-9 s.",
    "properties": {
        "sec": {"type": "integer", "minimum": 0, "description": "Whole seconds, s."},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999, "description": "Nanoseconds, ns."},
    },
    "required": ["sec", "nsec"],
    "additionalProperties": False,
}

T: dict[str, Any] = {"type": "number", "description": "Simulation time, s (equal to timestamp)."}

JOINT_STATE: dict[str, Any] = {
    "$schema": JSON_SCHEMA_DIALECT,
    "title": "ergsim.JointState",
    "description": "The robot's joint state and torques at one control tick (1 kHz).",
    "type": "object",
    "properties": {
        "timestamp": TIMESTAMP,
        "t": T,
        "q": _vector("Joint positions, rad."),
        "dq": _vector("Joint velocities, rad/s."),
        "tau_cmd": _vector("Commanded joint torques (before saturation), Nm."),
        "tau_applied": _vector("Joint torques applied to the plant (saturated at τ_max), Nm."),
    },
    "required": ["timestamp", "t", "q", "dq", "tau_cmd", "tau_applied"],
    "additionalProperties": False,
}

ERG_STATE: dict[str, Any] = {
    "$schema": JSON_SCHEMA_DIALECT,
    "title": "ergsim.ErgState",
    "description": "What one tick of the explicit reference governor computed (eq. 12).",
    "type": "object",
    "properties": {
        "timestamp": TIMESTAMP,
        "t": T,
        "q_r": _vector("Desired reference q_r, rad."),
        "q_v": _vector("Applied reference q_v after the update, rad."),
        "delta": _number("Dynamic safety margin Δ (eq. 43) for the q_v held before the update, dimensionless."),
        "delta_terms": _number_map(
            "κ_k · margin_k of each DSM constraint before the max with 0, by constraint name, dimensionless"
            " (−inf, hence null, when the prediction diverged)."
        ),
        "rho_att": _vector("Attraction term ρ_att of the navigation field at the previous q_v, dimensionless."),
        "rho_rep": _vector("Repulsion term ρ_rep of the navigation field at the previous q_v, dimensionless."),
        "compute_ms": _number_map(
            "Wall time of the tick's parts by name (nf, dsm, prediction, margins, safeguard, total), ms."
        ),
        "step_fraction": _number("Fraction of the full step T_s Δ ρ that was applied, 0…1."),
        "predictions": {"type": "integer", "minimum": 0, "description": "Trajectory predictions run in this tick."},
    },
    "required": [
        "timestamp",
        "t",
        "q_r",
        "q_v",
        "delta",
        "delta_terms",
        "rho_att",
        "rho_rep",
        "compute_ms",
        "step_fraction",
        "predictions",
    ],
    "additionalProperties": False,
}

CLEARANCE: dict[str, Any] = {
    "$schema": JSON_SCHEMA_DIALECT,
    "title": "ergsim.Clearance",
    "description": "Distances from the robot to each obstacle and margins to each limit.",
    "type": "object",
    "properties": {
        "timestamp": TIMESTAMP,
        "t": T,
        "obstacles": {
            "type": "object",
            "description": "Per obstacle name, its clearances, m.",
            "additionalProperties": {
                "type": "object",
                "properties": {
                    "clearance": {
                        "type": ["number", "null"],
                        "description": "Least signed distance between the robot's segment model and the obstacle,"
                        " m (negative inside); null when not computed or not finite.",
                    },
                    "mesh_clearance": {
                        "type": ["number", "null"],
                        "description": "Least signed distance between the robot's collision meshes and the"
                        " obstacle's shape (PyBullet closest points), m; null when not computed or not finite.",
                    },
                    "perceived_clearance": {
                        "type": ["number", "null"],
                        "description": "The segment-model clearance to the obstacle where perception places it"
                        " (what the ERG sees), m; present for perceived (moving) obstacles only.",
                    },
                },
                "required": ["clearance", "mesh_clearance"],
                "additionalProperties": False,
            },
        },
        "limits": _number_map(
            "Margin to each limit by name, in the limit's own units (e.g. rad for joint positions, rad/s for"
            " joint velocities, Nm for torques, m/s and rad/s for end-effector speeds); negative when exceeded."
        ),
    },
    "required": ["timestamp", "t", "obstacles", "limits"],
    "additionalProperties": False,
}

# Foxglove's Log.json, verbatim (see the module docstring).
FOXGLOVE_LOG: dict[str, Any] = {
    "title": "foxglove.Log",
    "description": "A log message",
    "$comment": "Generated by https://github.com/foxglove/foxglove-sdk",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "title": "time",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
            },
            "description": "Timestamp of log message",
        },
        "level": {
            "title": "foxglove.LogLevel",
            "description": "Log level",
            "oneOf": [
                {"title": "UNKNOWN", "const": 0, "description": "Unknown log level"},
                {"title": "DEBUG", "const": 1, "description": "Debug log level"},
                {"title": "INFO", "const": 2, "description": "Info log level"},
                {"title": "WARNING", "const": 3, "description": "Warning log level"},
                {"title": "ERROR", "const": 4, "description": "Error log level"},
                {"title": "FATAL", "const": 5, "description": "Fatal log level"},
            ],
        },
        "message": {"type": "string", "description": "Log message"},
        "name": {"type": "string", "description": "Process or node name"},
        "file": {"type": "string", "description": "Filename"},
        "line": {"type": "integer", "minimum": 0, "description": "Line number in the file"},
    },
    "required": ["timestamp", "level", "message", "name", "file", "line"],
}

# foxglove.LogLevel values for the levels RunLog.event accepts.
LOG_LEVELS: dict[str, int] = {"debug": 1, "info": 2, "warning": 3, "error": 4}

JOINT_STATE_TOPIC = "/robot/joint_state"
ERG_STATE_TOPIC = "/erg/state"
CLEARANCE_TOPIC = "/constraints/clearance"
EVENTS_TOPIC = "/events"

# topic -> (schema name, schema)
CHANNELS: dict[str, tuple[str, dict[str, Any]]] = {
    JOINT_STATE_TOPIC: ("ergsim.JointState", JOINT_STATE),
    ERG_STATE_TOPIC: ("ergsim.ErgState", ERG_STATE),
    CLEARANCE_TOPIC: ("ergsim.Clearance", CLEARANCE),
    EVENTS_TOPIC: ("foxglove.Log", FOXGLOVE_LOG),
}


def schema_bytes(schema: dict[str, Any]) -> bytes:
    """The schema as the UTF-8 JSON text embedded in the MCAP Schema record."""
    return json.dumps(schema, indent=2, ensure_ascii=False).encode("utf-8")
