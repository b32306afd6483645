"""The run log's channels: topics, schema names and encodings, and the names that size them.

Every channel is protobuf-encoded (docs/log.md, "Channels"):

- ergsim's own, with the schemas of ``ergsim/log/proto/ergsim.proto`` (:mod:`ergsim.log.messages`):
  ``/robot/joint_state`` (ergsim.JointState, 1 kHz), ``/erg/state`` (ergsim.ErgState, every ERG
  tick) and ``/constraints/clearance`` (ergsim.Clearance, every ERG tick);
- Foxglove's, written with foxglove-sdk's typed messages (``foxglove.messages``; the SDK embeds
  Foxglove's own descriptors): ``/events`` (foxglove.Log), ``/tf`` (foxglove.FrameTransforms,
  every ERG tick), ``/scene`` (foxglove.SceneUpdate: obstacles, people and distance lines, 20 Hz),
  ``/scene/robot`` (the Panda's link meshes and its payload) and ``/scene/body`` (the ERG's body
  model: capsules or segments), both once, locked to the link frames of ``/tf``.

The maps keyed by name (``/erg/state`` ``delta_terms`` and ``compute_ms``,
``/constraints/clearance`` ``obstacles`` and ``limits``) list the names a run may write in their
channel's metadata, a JSON list under the field's name (:func:`channel_metadata`); a reader
thus knows a name no message holds (a DSM term that was −∞ throughout). ``perceived`` lists the
obstacles whose entry may have a ``perceived_clearance``.

Logs written before (ergsim 0.1 up to this format) had JSON channels with JSON Schemas under the
same topics and schema names; :func:`ergsim.log.read_log` reads both.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

from ergsim.errors import ParameterError

#: The limit margins of /constraints/clearance that a run logs (RunRecorder).
LIMIT_NAMES: tuple[str, ...] = ("joint_position", "joint_velocity", "torque")
#: The timed parts of an ERG tick in /erg/state ``compute_ms`` (GovernorStep.compute_ms).
COMPUTE_PARTS: tuple[str, ...] = ("nf", "prediction", "margins", "dsm", "safeguard", "total")
#: The parts that split a tick without overlap, and the total (``dsm`` is ``prediction`` +
#: ``margins``): the bars of Fig. 14 (:func:`ergsim.plot.compute_time`) and ``ergsim bench``.
COMPUTE_BREAKDOWN: tuple[str, ...] = tuple(part for part in COMPUTE_PARTS if part != "dsm")
#: Latest simulation time a log holds, s: keeps log_time (ns) well inside uint64.
MAX_TIME = 1.8e10
_NS_PER_S = 1_000_000_000

JOINT_STATE_TOPIC = "/robot/joint_state"
ERG_STATE_TOPIC = "/erg/state"
CLEARANCE_TOPIC = "/constraints/clearance"
EVENTS_TOPIC = "/events"
SCENE_TOPIC = "/scene"
ROBOT_SCENE_TOPIC = "/scene/robot"
BODY_SCENE_TOPIC = "/scene/body"
TF_TOPIC = "/tf"

#: The 3-D scene's topics: each a layer that Foxglove's 3D panel shows or hides.
SCENE_TOPICS: tuple[str, ...] = (SCENE_TOPIC, ROBOT_SCENE_TOPIC, BODY_SCENE_TOPIC)
#: The scene topics written once (locked to the /tf frames).
LATCHED_TOPICS: tuple[str, ...] = (ROBOT_SCENE_TOPIC, BODY_SCENE_TOPIC)

#: The schema name of every channel (Foxglove recognises ``foxglove.*`` by these names).
SCHEMA_NAMES: dict[str, str] = {
    JOINT_STATE_TOPIC: "ergsim.JointState",
    ERG_STATE_TOPIC: "ergsim.ErgState",
    CLEARANCE_TOPIC: "ergsim.Clearance",
    EVENTS_TOPIC: "foxglove.Log",
    SCENE_TOPIC: "foxglove.SceneUpdate",
    ROBOT_SCENE_TOPIC: "foxglove.SceneUpdate",
    BODY_SCENE_TOPIC: "foxglove.SceneUpdate",
    TF_TOPIC: "foxglove.FrameTransforms",
}
#: The topics whose schemas are ergsim's own (ergsim/log/proto/ergsim.proto).
OWN_TOPICS: tuple[str, ...] = (JOINT_STATE_TOPIC, ERG_STATE_TOPIC, CLEARANCE_TOPIC)

#: Name of the metadata record that lists every channel of the log: topic → schema name (the
#: MCAP holds a channel only once a message was written on it).
CHANNELS_RECORD = "channels"

#: foxglove.LogLevel values for the levels RunLog.event accepts.
LOG_LEVELS: dict[str, int] = {"debug": 1, "info": 2, "warning": 3, "error": 4}


def time_stamp(t: float) -> tuple[float, int]:
    """Simulation time ``t`` (s) as the log writes it: a float and the MCAP log time (ns,
    rounded). ParameterError unless 0 <= t < :data:`MAX_TIME`."""
    t = float(t)
    if not 0.0 <= t < MAX_TIME:  # also rejects NaN
        raise ParameterError("t", f"simulation time must be finite and >= 0 s, got {t!r}")
    return t, round(t * 1e9)


def sec_nsec(ns: int) -> tuple[int, int]:
    """A time in ns as Foxglove's (sec, nsec)."""
    return divmod(ns, _NS_PER_S)


def names_of(label: str, names: Sequence[str]) -> tuple[str, ...]:
    """``names`` as a tuple of unique, non-empty strings; ParameterError (quantity ``label``) else."""
    if isinstance(names, str):
        raise ParameterError(label, f"expected a list of names, got the string {names!r}")
    found = tuple(names)
    bad = [n for n in found if not isinstance(n, str) or not n]
    if bad:
        raise ParameterError(label, f"names must be non-empty strings, got {', '.join(map(repr, bad))}")
    repeated = sorted({n for n in found if found.count(n) > 1})
    if repeated:
        raise ParameterError(label, f"names must be unique, repeated: {', '.join(repeated)}")
    return found


def channel_metadata(
    constraint_names: Sequence[str] = (),
    obstacle_names: Sequence[str] = (),
    perceived_names: Sequence[str] = (),
    limit_names: Sequence[str] = LIMIT_NAMES,
    compute_parts: Sequence[str] = COMPUTE_PARTS,
) -> dict[str, dict[str, str]]:
    """The metadata of each channel of a run with these names: per map field, the JSON list of
    its names (an empty list: no names declared, any name may appear)."""
    constraint_names = names_of("constraint_names", constraint_names)
    obstacle_names = names_of("obstacle_names", obstacle_names)
    perceived_names = names_of("perceived_names", perceived_names)
    limit_names = names_of("limit_names", limit_names)
    compute_parts = names_of("compute_parts", compute_parts)
    stray = sorted(set(perceived_names) - set(obstacle_names)) if obstacle_names else []
    if stray:
        raise ParameterError("perceived_names", f"not among the obstacle names: {', '.join(stray)}")
    return {
        JOINT_STATE_TOPIC: {},
        ERG_STATE_TOPIC: {"delta_terms": json.dumps(constraint_names), "compute_ms": json.dumps(compute_parts)},
        CLEARANCE_TOPIC: {
            "obstacles": json.dumps(obstacle_names),
            "obstacles.perceived_clearance": json.dumps(perceived_names),
            "limits": json.dumps(limit_names),
        },
        EVENTS_TOPIC: {
            "name": "the event's kind (reflex, reference_change, delta_zero, ...)",
            "message": "the text; its details as a JSON object on a second line, when it has any",
        },
        SCENE_TOPIC: {},
        ROBOT_SCENE_TOPIC: {},
        BODY_SCENE_TOPIC: {},
        TF_TOPIC: {},
    }
