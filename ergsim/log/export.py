"""A run log as a ROS 2 bag (``ergsim export LOG.mcap --ros2 DIR``), written with rosbags.

The bag (a rosbag2 folder: ``metadata.yaml`` and one MCAP file, CDR-serialised ROS 2 messages, the
message definitions inside) holds, stamped with the simulation time:

=========================  ==================================  ================================================
topic                      type                                from the log
=========================  ==================================  ================================================
``/joint_states``          sensor_msgs/msg/JointState          the true q, dq and the applied torque, 1 kHz
``/joint_states/measured`` sensor_msgs/msg/JointState          what PD+g and the ERG read: the measured q, dq (the
                                                               true ones when the plant measures exactly) and
                                                               the commanded torque
``/tf``                    tf2_msgs/msg/TFMessage              every link frame in ``world`` (the ERG rate)
``/robot_description``     std_msgs/msg/String                 the URDF the run used, once, latched (transient
                                                               local), as RViz's RobotModel reads it
``/ergsim/markers``        visualization_msgs/msg/MarkerArray  the obstacles and people (20 Hz) and the ERG's
                                                               capsules (locked to the link frames)
``/ergsim/erg_state``      ergsim_msgs/msg/ErgState            q_r, q_v, Δ, each DSM term, ρ (the ERG rate)
``/ergsim/clearance``      ergsim_msgs/msg/Clearance           clearances, δ and limit margins (the ERG rate)
``/rosout``                rcl_interfaces/msg/Log              the events
=========================  ==================================  ================================================

``ergsim_msgs`` is the ROS 2 package of ``ergsim/log/ros2/ergsim_msgs`` (its ``.msg`` files are
the definitions the bag embeds); tools that read the definitions from the bag (Foxglove,
PlotJuggler, rosbags) need nothing else, ``ros2 bag play`` needs the package built. A value the
log left out (not finite or not computed) is NaN. Logs of the older format export too; those have
no URDF, so their bag has no ``/robot_description``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ergsim.errors import ErgsimError
from ergsim.log.reader import RunLogContents, read_log
from ergsim.log.schemas import (
    BODY_SCENE_TOPIC,
    CLEARANCE_TOPIC,
    ERG_STATE_TOPIC,
    EVENTS_TOPIC,
    JOINT_STATE_TOPIC,
    SCENE_TOPIC,
    TF_TOPIC,
)
from ergsim.log.writer import ROBOT_DESCRIPTION

#: The ROS 2 message definitions the bag's standard types follow.
DISTRO = "ros2_jazzy"
#: The Panda's joints, joint 1 first (the URDF's names).
JOINT_NAMES = tuple(f"panda_joint{i}" for i in range(1, 8))
#: The package of ergsim's own messages, shipped in ergsim/log/ros2/.
MSG_PACKAGE = "ergsim_msgs"
OWN_TYPES = ("ErgState", "Clearance")

#: Topics of the bag.
JOINT_STATES = "/joint_states"
MEASURED_JOINT_STATES = "/joint_states/measured"
TF = "/tf"
ROBOT_DESCRIPTION_TOPIC = "/robot_description"
MARKERS = "/ergsim/markers"
ERG_STATE = "/ergsim/erg_state"
CLEARANCE = "/ergsim/clearance"
ROSOUT = "/rosout"

#: Line width of the distance lines and height of their labels in RViz, m (Foxglove's are pixels).
LINE_WIDTH = 0.005
TEXT_HEIGHT = 0.03
#: rcl_interfaces/msg/Log levels of foxglove.Log's (debug, info, warning, error, fatal).
ROS_LEVELS = {1: 10, 2: 20, 3: 30, 4: 40, 5: 50}


class ExportError(ErgsimError):
    """The bag cannot be written (its folder exists, the log cannot be read)."""


def msg_folder() -> Path:
    """The ``ergsim_msgs`` package's ``msg`` folder."""
    return Path(str(resources.files("ergsim.log") / "ros2" / MSG_PACKAGE / "msg"))


def typestore():
    """rosbags' ROS 2 type store with ``ergsim_msgs`` added from its ``.msg`` files."""
    # deferred: rosbags loads only for ergsim export --ros2
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores(DISTRO))
    types = {}
    for name in OWN_TYPES:
        text = (msg_folder() / f"{name}.msg").read_text(encoding="utf-8")
        types.update(get_types_from_msg(text, f"{MSG_PACKAGE}/msg/{name}"))
    store.register(types)
    return store


@dataclass
class ExportResult:
    """What was written: the bag's folder and the messages per topic."""

    path: Path
    counts: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _nan(value) -> float:
    return float("nan") if value is None else float(value)


class _Messages:
    """Builds the ROS 2 messages of a log's (decoded) messages with one type store."""

    def __init__(self, store) -> None:
        self.store = store
        self.types = store.types

    def time(self, ns: int):
        sec, nsec = divmod(int(ns), 1_000_000_000)
        return self.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)

    def header(self, ns: int, frame: str = ""):
        return self.types["std_msgs/msg/Header"](stamp=self.time(ns), frame_id=frame)

    def joint_state(self, ns: int, q, dq, effort):
        return self.types["sensor_msgs/msg/JointState"](
            header=self.header(ns),
            name=list(JOINT_NAMES[: len(q)]),
            position=np.asarray(q, dtype=np.float64),
            velocity=np.asarray(dq, dtype=np.float64),
            effort=np.asarray(effort, dtype=np.float64),
        )

    def vector(self, v: dict):
        return self.types["geometry_msgs/msg/Vector3"](x=v["x"], y=v["y"], z=v["z"])

    def point(self, v: dict):
        return self.types["geometry_msgs/msg/Point"](x=v["x"], y=v["y"], z=v["z"])

    def quaternion(self, v: dict):
        return self.types["geometry_msgs/msg/Quaternion"](x=v["x"], y=v["y"], z=v["z"], w=v["w"])

    def pose(self, pose: dict):
        return self.types["geometry_msgs/msg/Pose"](
            position=self.point(pose["position"]), orientation=self.quaternion(pose["orientation"])
        )

    def color(self, c: dict):
        return self.types["std_msgs/msg/ColorRGBA"](r=c["r"], g=c["g"], b=c["b"], a=c["a"])

    def tf(self, ns: int, message: dict):
        stamped = self.types["geometry_msgs/msg/TransformStamped"]
        transform = self.types["geometry_msgs/msg/Transform"]
        return self.types["tf2_msgs/msg/TFMessage"](
            transforms=[
                stamped(
                    header=self.header(ns, t["parent_frame_id"]),
                    child_frame_id=t["child_frame_id"],
                    transform=transform(
                        translation=self.vector(t["translation"]), rotation=self.quaternion(t["rotation"])
                    ),
                )
                for t in message["transforms"]
            ]
        )

    def marker(self, ns: int, entity: dict, index: int, kind: int, pose: dict, scale: dict, color: dict, **extra):
        """One Marker of an entity's primitive: ns the entity's id, in its frame, locked to it
        when the entity is frame-locked, until replaced (lifetime 0)."""
        marker = self.types["visualization_msgs/msg/Marker"]
        empty = np.zeros(0, dtype=np.uint8)
        fields = {
            "header": self.header(ns, entity["frame_id"]),
            "ns": entity["id"],
            "id": index,
            "type": kind,
            "action": marker.ADD,
            "pose": self.pose(pose),
            "scale": self.vector(scale),
            "color": self.color(color),
            "lifetime": self.types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            "frame_locked": bool(entity.get("frame_locked", False)),
            "points": [],
            "colors": [],
            "texture_resource": "",
            "texture": self.types["sensor_msgs/msg/CompressedImage"](header=self.header(0), format="", data=empty),
            "uv_coordinates": [],
            "text": "",
            "mesh_resource": "",
            "mesh_file": self.types["visualization_msgs/msg/MeshFile"](filename="", data=empty),
            "mesh_use_embedded_materials": False,
        }
        fields.update(extra)
        return marker(**fields)

    def markers(self, ns: int, entities: Iterable[dict]):
        """A MarkerArray of SceneEntities' cubes, spheres, cylinders, lines and texts."""
        marker = self.types["visualization_msgs/msg/Marker"]
        out = []
        for entity in entities:
            shapes = [(marker.CUBE, c["pose"], c["size"], c["color"], {}) for c in entity.get("cubes", [])]
            shapes += [(marker.SPHERE, c["pose"], c["size"], c["color"], {}) for c in entity.get("spheres", [])]
            shapes += [(marker.CYLINDER, c["pose"], c["size"], c["color"], {}) for c in entity.get("cylinders", [])]
            for line in entity.get("lines", []):
                kind = marker.LINE_LIST if int(line["type"]) == 2 else marker.LINE_STRIP
                points = [self.point(p) for p in line["points"]]
                if int(line["type"]) == 1 and points:  # a loop: closed
                    points.append(points[0])
                width = {"x": LINE_WIDTH, "y": 0.0, "z": 0.0}
                shapes.append((kind, line["pose"], width, line["color"], {"points": points}))
            for text in entity.get("texts", []):
                height = {"x": 0.0, "y": 0.0, "z": TEXT_HEIGHT}
                shapes.append((marker.TEXT_VIEW_FACING, text["pose"], height, text["color"], {"text": text["text"]}))
            out += [
                self.marker(ns, entity, index, kind, pose, scale, color, **extra)
                for index, (kind, pose, scale, color, extra) in enumerate(shapes)
            ]
        return self.types["visualization_msgs/msg/MarkerArray"](markers=out)

    def erg_state(self, ns: int, message: dict, names: list[str]):
        terms = message.get("delta_terms", {})
        return self.types[f"{MSG_PACKAGE}/msg/ErgState"](
            header=self.header(ns),
            joint_names=list(JOINT_NAMES[: len(message["q_v"])]),
            q_r=np.asarray(message["q_r"], dtype=np.float64),
            q_v=np.asarray(message["q_v"], dtype=np.float64),
            delta=_nan(message.get("delta")),
            term_names=list(names),
            terms=np.array([_nan(terms.get(name)) for name in names], dtype=np.float64),
            rho_att=np.asarray(message["rho_att"], dtype=np.float64),
            rho_rep=np.asarray(message["rho_rep"], dtype=np.float64),
            step_fraction=_nan(message.get("step_fraction")),
            predictions=int(message.get("predictions", 0)),
        )

    def clearance(self, ns: int, message: dict, obstacles: list[str], limits: list[str]):
        entries = message.get("obstacles", {})

        def column(key: str) -> np.ndarray:
            return np.array([_nan(entries.get(name, {}).get(key)) for name in obstacles], dtype=np.float64)

        margins = message.get("limits", {})
        return self.types[f"{MSG_PACKAGE}/msg/Clearance"](
            header=self.header(ns),
            obstacle_names=list(obstacles),
            clearance=column("clearance"),
            mesh_clearance=column("mesh_clearance"),
            perceived_clearance=column("perceived_clearance"),
            delta=column("delta"),
            limit_names=list(limits),
            limit_margins=np.array([_nan(margins.get(name)) for name in limits], dtype=np.float64),
        )

    def log(self, ns: int, event: dict):
        return self.types["rcl_interfaces/msg/Log"](
            stamp=self.time(ns),
            level=ROS_LEVELS.get(int(event.get("level", 2)), 20),
            name=str(event.get("kind", "")),
            msg=str(event.get("message", "")),
            file=str(event.get("file", "")),
            function="",
            line=int(event.get("line", 0)),
        )


def _names(contents: RunLogContents, topic: str, field: str) -> list[str]:
    """The declared names of a map, then any others in log order."""
    names = dict.fromkeys(contents.declared_names(topic, field))
    for message in contents.messages.get(topic, []):
        names.update(dict.fromkeys(message.get(field, {})))
    return list(names)


def _ns(message: dict) -> int:
    return round(float(message["t"]) * 1e9)


def export_ros2(log: Path | str, out: Path | str) -> ExportResult:
    """Write the ROS 2 bag of run log ``log`` into the new folder ``out`` (see the module).

    Raises:
        ExportError: ``out`` exists (nothing is overwritten).
        LogError: the log cannot be read.
    """
    # deferred: rosbags loads only for ergsim export --ros2
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import Writer
    from rosbags.rosbag2.enums import StoragePlugin

    out = Path(out)
    if out.exists():
        raise ExportError(f"{out}: already exists; export writes a new folder (remove it or choose another)")
    contents = read_log(log)
    store = typestore()
    build = _Messages(store)
    result = ExportResult(out)
    if not contents.complete:
        result.notes.append(f"the log is incomplete ({contents.damage}): its bag holds what was read")
    never = QosTime(sec=0, nsec=0)
    latched = Qos(
        QosHistory.KEEP_LAST,
        1,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL,
        never,
        never,
        QosLiveliness.AUTOMATIC,
        never,
        False,
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections: dict[str, object] = {}

        def write(topic: str, msgtype: str, ns: int, message, qos=()) -> None:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=store, offered_qos_profiles=qos)
            writer.write(connections[topic], ns, store.serialize_cdr(message, msgtype))
            result.counts[topic] = result.counts.get(topic, 0) + 1

        urdf = contents.attachments.get(ROBOT_DESCRIPTION[0])
        if urdf is not None:
            description = store.types["std_msgs/msg/String"](data=urdf.decode("utf-8"))
            write(ROBOT_DESCRIPTION_TOPIC, "std_msgs/msg/String", 0, description, (latched,))
        else:
            result.notes.append("the log holds no URDF (a log of the older format): no /robot_description")
        joint_state = "sensor_msgs/msg/JointState"
        for m in contents.messages.get(JOINT_STATE_TOPIC, []):
            ns = _ns(m)
            write(JOINT_STATES, joint_state, ns, build.joint_state(ns, m["q"], m["dq"], m["tau_applied"]))
            q, dq = m.get("q_measured") or m["q"], m.get("dq_measured") or m["dq"]
            write(MEASURED_JOINT_STATES, joint_state, ns, build.joint_state(ns, q, dq, m["tau_cmd"]))
        for m in contents.messages.get(TF_TOPIC, []):
            write(TF, "tf2_msgs/msg/TFMessage", _ns(m), build.tf(_ns(m), m))
        body = [e for m in contents.messages.get(BODY_SCENE_TOPIC, [])[-1:] for e in m["entities"]]
        for m in contents.messages.get(SCENE_TOPIC, []):
            ns = _ns(m)
            write(MARKERS, "visualization_msgs/msg/MarkerArray", ns, build.markers(ns, [*body, *m["entities"]]))
        terms = _names(contents, ERG_STATE_TOPIC, "delta_terms")
        for m in contents.messages.get(ERG_STATE_TOPIC, []):
            write(ERG_STATE, f"{MSG_PACKAGE}/msg/ErgState", _ns(m), build.erg_state(_ns(m), m, terms))
        obstacles = _names(contents, CLEARANCE_TOPIC, "obstacles")
        limits = _names(contents, CLEARANCE_TOPIC, "limits")
        for m in contents.messages.get(CLEARANCE_TOPIC, []):
            write(CLEARANCE, f"{MSG_PACKAGE}/msg/Clearance", _ns(m), build.clearance(_ns(m), m, obstacles, limits))
        for m in contents.messages.get(EVENTS_TOPIC, []):
            write(ROSOUT, "rcl_interfaces/msg/Log", _ns(m), build.log(_ns(m), m))
    return result
