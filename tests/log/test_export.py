"""``ergsim export LOG.mcap --ros2 DIR``: the rosbag2 folder read back with rosbags (and decoded
by mcap-ros2-support, an independent CDR reader) holds every message of the source log, with its
values, on the ROS 2 topics and types; a log of the older format exports too."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from ergsim.cli import main
from ergsim.log import read_log
from ergsim.log.export import DISTRO, JOINT_NAMES, msg_folder, typestore
from ergsim.logged_run import run_scenario
from ergsim.scenario import load_scenario
from tests.log.helpers import OLD_FORMAT
from tests.paths import ROOT, SCENARIOS

#: Exp. 5 for 0.25 s on the identified plant: the person (perceived obstacles), the DSM terms,
#: sensing noise (the measured joint state differs from the true one), friction.
OVERRIDES = ["duration=0.25", "name=export_run", "plant.preset=panda_identified"]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("export")
    result = run_scenario(load_scenario(SCENARIOS / "exp5_human_static_reference.yaml", OVERRIDES), folder / "runs")
    bag = folder / "bag"
    done = CliRunner().invoke(main, ["export", str(result.log), "--ros2", str(bag)], catch_exceptions=False)
    assert done.exit_code == 0, done.output
    return read_log(result.log), bag, done.output


def read_bag(bag) -> dict[str, list]:
    """Every message of the bag by topic, deserialised by rosbags: (timestamp ns, msgtype, message)."""
    from rosbags.rosbag2 import Reader

    store = typestore()
    messages: dict[str, list] = {}
    with Reader(bag) as reader:
        for connection, timestamp, data in reader.messages():
            message = store.deserialize_cdr(data, connection.msgtype)
            messages.setdefault(connection.topic, []).append((timestamp, connection.msgtype, message))
    return messages


def nan_equal(a, b) -> bool:
    return np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float), equal_nan=True)


def test_the_bag_holds_every_message_of_the_log_with_its_values(exported) -> None:
    contents, bag, output = exported
    assert (bag / "metadata.yaml").is_file() and len(list(bag.glob("*.mcap"))) == 1
    messages = read_bag(bag)
    joint = contents.messages["/robot/joint_state"]
    erg = contents.messages["/erg/state"]
    clearance = contents.messages["/constraints/clearance"]
    tf = contents.messages["/tf"]
    scene = contents.messages["/scene"]
    events = contents.messages["/events"]
    counts = {topic: len(found) for topic, found in messages.items()}
    assert counts == {
        "/robot_description": 1,
        "/joint_states": len(joint),
        "/joint_states/measured": len(joint),
        "/tf": len(tf),
        "/ergsim/markers": len(scene),
        "/ergsim/erg_state": len(erg),
        "/ergsim/clearance": len(clearance),
        **({"/rosout": len(events)} if events else {}),
    }
    assert f"a ROS 2 bag of {sum(counts.values())} messages" in output
    assert {topic: found[0][1] for topic, found in messages.items()} == {
        "/robot_description": "std_msgs/msg/String",
        "/joint_states": "sensor_msgs/msg/JointState",
        "/joint_states/measured": "sensor_msgs/msg/JointState",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/ergsim/markers": "visualization_msgs/msg/MarkerArray",
        "/ergsim/erg_state": "ergsim_msgs/msg/ErgState",
        "/ergsim/clearance": "ergsim_msgs/msg/Clearance",
        **({"/rosout": "rcl_interfaces/msg/Log"} if events else {}),
    }

    # The URDF the run used, at t = 0.
    ((stamp, _, description),) = messages["/robot_description"]
    assert stamp == 0 and description.data == contents.attachments["robot_description.urdf"].decode()

    # Joint states: true and measured, stamped with the simulation time, values exactly.
    measured_differs = 0
    for source, (stamp, _, true), (_, _, measured) in zip(
        joint, messages["/joint_states"], messages["/joint_states/measured"], strict=True
    ):
        ns = round(source["t"] * 1e9)
        assert stamp == ns and true.header.stamp.sec * 1_000_000_000 + true.header.stamp.nanosec == ns
        assert list(true.name) == list(measured.name) == list(JOINT_NAMES)
        assert true.position.tolist() == source["q"] and true.velocity.tolist() == source["dq"]
        assert true.effort.tolist() == source["tau_applied"] and measured.effort.tolist() == source["tau_cmd"]
        assert measured.position.tolist() == (source["q_measured"] or source["q"])
        assert measured.velocity.tolist() == (source["dq_measured"] or source["dq"])
        measured_differs += bool(source["q_measured"])
    assert measured_differs == len(joint)  # the identified plant's sensing: never the true state

    # /tf: every frame, its pose.
    for source, (stamp, _, message) in zip(tf, messages["/tf"], strict=True):
        assert stamp == round(source["t"] * 1e9)
        assert [t.child_frame_id for t in message.transforms] == [t["child_frame_id"] for t in source["transforms"]]
        for ros, ours in zip(message.transforms, source["transforms"], strict=True):
            assert ros.header.frame_id == ours["parent_frame_id"] == "world"
            translation, rotation = ros.transform.translation, ros.transform.rotation
            assert (translation.x, translation.y, translation.z) == tuple(ours["translation"].values())
            assert (rotation.x, rotation.y, rotation.z, rotation.w) == tuple(ours["rotation"].values())

    # The ERG's state: q_r, q_v, Δ and every declared term (NaN where the log has none).
    terms = contents.declared_names("/erg/state", "delta_terms")
    for source, (stamp, _, message) in zip(erg, messages["/ergsim/erg_state"], strict=True):
        assert stamp == round(source["t"] * 1e9)
        assert message.q_r.tolist() == source["q_r"] and message.q_v.tolist() == source["q_v"]
        assert nan_equal(message.delta, source.get("delta", math.nan))
        assert list(message.term_names) == terms
        assert nan_equal(message.terms, [source["delta_terms"].get(name, math.nan) for name in terms])
        assert message.rho_att.tolist() == source["rho_att"] and message.predictions == source["predictions"]
    _, delta = contents.series("/erg/state", "delta")
    assert nan_equal([m.delta for _, _, m in messages["/ergsim/erg_state"]], delta)

    # Clearances, δ and limit margins.
    obstacles = contents.declared_names("/constraints/clearance", "obstacles")
    for source, (_, _, message) in zip(clearance, messages["/ergsim/clearance"], strict=True):
        assert list(message.obstacle_names) == obstacles
        for key in ("clearance", "mesh_clearance", "perceived_clearance", "delta"):
            expected = [source["obstacles"].get(name, {}).get(key, math.nan) for name in obstacles]
            assert nan_equal(getattr(message, key), expected), key
        assert nan_equal(message.limit_margins, [source["limits"].get(n, math.nan) for n in message.limit_names])

    # Markers: the obstacles (people's parts) of /scene and the ERG's capsules, locked to the links.
    body = contents.messages["/scene/body"][0]["entities"]
    for source, (_, _, message) in zip(scene, messages["/ergsim/markers"], strict=True):
        by_ns: dict[str, list] = {}
        for marker in message.markers:
            by_ns.setdefault(marker.ns, []).append(marker)
        for entity in [*body, *source["entities"]]:
            drawn = by_ns[entity["id"]]
            primitives = [entity[k] for k in ("cubes", "spheres", "cylinders", "lines", "texts")]
            assert len(drawn) == sum(map(len, primitives)), entity["id"]
            assert all(m.header.frame_id == entity["frame_id"] for m in drawn)
            assert all(m.frame_locked == entity["frame_locked"] for m in drawn)
        for entity in source["entities"]:
            for marker, sphere in zip(by_ns[entity["id"]][len(entity["cubes"]) :], entity["spheres"], strict=False):
                assert marker.type == marker.SPHERE
                assert marker.pose.position.x == sphere["pose"]["position"]["x"]
                assert marker.scale.x == sphere["size"]["x"]
    assert any(ns.startswith("body/") for ns in by_ns) and "operator_head" in by_ns


def test_an_independent_reader_decodes_the_bag(exported) -> None:
    """mcap-ros2-support decodes every message of the bag's MCAP from the definitions it embeds."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    _, bag, _ = exported
    (file,) = bag.glob("*.mcap")
    topics: dict[str, int] = {}
    with file.open("rb") as f:
        for schema, channel, _, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            if channel.topic == "/ergsim/erg_state":
                assert len(decoded.q_v) == 7 and decoded.term_names
    assert topics["/joint_states"] == topics["/joint_states/measured"] > 0


def test_the_ergsim_msgs_package_ships_its_definitions() -> None:
    package = msg_folder().parent
    assert package == ROOT / "ergsim" / "log" / "ros2" / "ergsim_msgs"
    assert {p.name for p in msg_folder().glob("*.msg")} == {"ErgState.msg", "Clearance.msg"}
    assert "rosidl_generate_interfaces" in (package / "CMakeLists.txt").read_text()
    assert "<name>ergsim_msgs</name>" in (package / "package.xml").read_text()
    for path in msg_folder().glob("*.msg"):
        assert path.read_text().isascii(), path  # rosidl reads them as ASCII
    store = typestore()
    assert "ergsim_msgs/msg/ErgState" in store.types and DISTRO.startswith("ros2")


def test_an_old_log_exports_without_a_urdf_and_nothing_is_overwritten(tmp_path) -> None:
    bag = tmp_path / "old"
    done = CliRunner().invoke(main, ["export", str(OLD_FORMAT / "old_format_exp5_0.1s.mcap"), "--ros2", str(bag)])
    assert done.exit_code == 0, done.output
    assert "no /robot_description" in done.output
    messages = read_bag(bag)
    contents = read_log(OLD_FORMAT / "old_format_exp5_0.1s.mcap")
    assert len(messages["/joint_states"]) == len(contents.messages["/robot/joint_state"]) == 100
    assert "/robot_description" not in messages
    first = messages["/joint_states"][0][2]
    assert first.position.tolist() == contents.messages["/robot/joint_state"][0]["q"]
    again = CliRunner().invoke(main, ["export", str(OLD_FORMAT / "old_format_exp5_0.1s.mcap"), "--ros2", str(bag)])
    assert again.exit_code == 2 and "already exists" in again.output
    shutil.rmtree(bag)
    missing = CliRunner().invoke(main, ["export", str(tmp_path / "none.mcap"), "--ros2", str(bag)])
    assert missing.exit_code == 2 and "none.mcap" in missing.output
