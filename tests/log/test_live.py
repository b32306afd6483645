"""``ergsim run --live``: a real loopback client (the ``websockets`` package, speaking Foxglove's
``foxglove.sdk.v1`` subprotocol) receives the advertised channels and their messages while the
run runs, paced to the wall clock; Ctrl-C ends the run and the server, the log finalised."""

from __future__ import annotations

import asyncio
import itertools
import json
import re
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
import websockets

from ergsim.log import SCHEMA_NAMES, read_log
from ergsim.log.reader import message_class
from tests.runs import short_scenario, start_as_from_a_terminal

ERGSIM = Path(sys.executable).with_name("ergsim")
SUBPROTOCOL = "foxglove.sdk.v1"
#: Binary opcodes of Foxglove's WebSocket protocol (server to client).
MESSAGE_DATA, TIME = 0x01, 0x02

pytestmark = pytest.mark.skipif(not ERGSIM.exists(), reason="the ergsim console script is not installed here")


def start(tmp_path: Path, *options: str) -> tuple[subprocess.Popen, int]:
    """``ergsim run`` of the short scenario (5 s) with ``--live --port 0``; the port it prints."""
    command = [str(ERGSIM), "run", str(short_scenario(tmp_path)), "-o", str(tmp_path / "out"), "--quiet"]
    command += ["--set", "duration=5", "--live", "--port", "0", *options]
    process = start_as_from_a_terminal(command)
    line = process.stdout.readline()
    found = re.search(r"ws://127\.0\.0\.1:(\d+) ", line)
    if found is None:
        process.kill()
        raise AssertionError(f"no address printed: {line!r} {process.communicate()}")
    return process, int(found.group(1))


async def watch(port: int, seconds: float) -> dict:
    """Connect, subscribe to every channel after ``seconds / 3`` (so the scene written once went out
    before), and collect what arrives for ``seconds``: messages by topic with their log times and
    the wall time they came, and the broadcast times. Goes on past ``seconds`` (up to a minute) until
    a joint state came, so that the caller's Ctrl-C reaches a running loop on a loaded machine."""
    got: dict = {"info": None, "channels": {}, "messages": {}, "times": []}
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL]) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        subscribed = False
        start = time.monotonic()

        def watching() -> bool:
            elapsed = time.monotonic() - start
            return elapsed < seconds or (not got["messages"].get("/robot/joint_state") and elapsed < 60.0)

        while watching():
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=0.2)
            except TimeoutError:
                frame = None
            if isinstance(frame, str):
                message = json.loads(frame)
                if message["op"] == "serverInfo":
                    got["info"] = message
                elif message["op"] == "advertise":
                    for channel in message["channels"]:
                        got["channels"][channel["id"]] = channel
            elif isinstance(frame, bytes):
                if frame[0] == MESSAGE_DATA:
                    subscription, log_time = struct.unpack_from("<IQ", frame, 1)
                    topic = got["channels"][subscription]["topic"]  # subscription id = channel id
                    got["messages"].setdefault(topic, []).append((log_time, time.monotonic(), frame[13:]))
                elif frame[0] == TIME:
                    got["times"].append(struct.unpack_from("<Q", frame, 1)[0])
            if not subscribed and got["channels"] and time.monotonic() - start > seconds / 3:
                subscriptions = [{"id": cid, "channelId": cid} for cid in got["channels"]]
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
                subscribed = True
    return got


def test_a_loopback_client_gets_every_channel_paced_and_ctrl_c_ends_both(tmp_path) -> None:
    process, port = start(tmp_path)
    try:
        got = asyncio.run(watch(port, 3.0))
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 130, stdout + stderr
    assert "interrupted: log and summary finalised" in stderr

    assert "time" in got["info"]["capabilities"]
    advertised = {c["topic"]: (c["schemaName"], c["encoding"]) for c in got["channels"].values()}
    assert advertised == {topic: (name, "protobuf") for topic, name in SCHEMA_NAMES.items()}
    messages = got["messages"]
    for topic in ("/robot/joint_state", "/erg/state", "/constraints/clearance", "/tf", "/scene"):
        assert len(messages.get(topic, [])) > 5, topic
    # The scene written once at t = 0, before the client subscribed, was sent again to it.
    assert [t for t, _, _ in messages["/scene/robot"]] == [0] and [t for t, _, _ in messages["/scene/body"]] == [0]
    robot = message_class("foxglove.SceneUpdate", _schema(got, "/scene/robot")).FromString(
        messages["/scene/robot"][0][2]
    )
    assert {e.id for e in robot.entities} >= {f"robot/panda_link{i}" for i in range(8)}
    # The joint states decode with the advertised schema, in order, on the 1 ms grid (a client
    # that falls more than the server's backlog behind loses the oldest messages).
    joint = message_class("ergsim.JointState", _schema(got, "/robot/joint_state"))
    states = [joint.FromString(data) for _, _, data in messages["/robot/joint_state"]]
    assert all(len(s.q) == 7 for s in states)
    steps = [(b.t - a.t) / 0.001 for a, b in itertools.pairwise(states)]
    assert all(step > 0.5 and abs(step - round(step)) < 1e-6 for step in steps)
    assert sum(round(step) == 1 for step in steps) > 0.9 * len(steps)
    assert [round(s.t * 1e9) for s in states] == [t for t, _, _ in messages["/robot/joint_state"]]
    # Paced at real time: the simulated time never runs ahead of the wall clock.
    (t0, w0, _), *rest = messages["/robot/joint_state"]
    assert all((t - t0) / 1e9 <= (w - w0) + 0.1 for t, w, _ in rest)
    assert got["times"] and got["times"] == sorted(got["times"])

    contents = read_log(tmp_path / "out" / "short" / "short.mcap")
    assert contents.complete and contents.status == "interrupted"
    assert len(contents.messages["/scene/robot"]) == len(contents.messages["/scene/body"]) == 1  # once in the file
    summary = json.loads((tmp_path / "out" / "short" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 0.0 < summary["sim_time_s"] < 5.0


def _schema(got: dict, topic: str) -> bytes:
    """The schema bytes a channel advertises (protobuf: base64 of the FileDescriptorSet)."""
    import base64

    (channel,) = [c for c in got["channels"].values() if c["topic"] == topic]
    assert channel["schemaEncoding"] == "protobuf"
    return base64.b64decode(channel["schema"])


def test_unpaced_runs_to_the_end_and_the_server_closes(tmp_path) -> None:
    process, port = start(tmp_path, "--pace", "0")
    stdout, stderr = process.communicate(timeout=300)
    assert process.returncode == 0, stdout + stderr
    contents = read_log(tmp_path / "out" / "short" / "short.mcap")
    assert contents.complete and contents.status == "completed" and len(contents.messages["/robot/joint_state"]) == 5000

    async def refused() -> None:
        with pytest.raises(OSError):
            async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=5):
                pass

    asyncio.run(refused())


def test_live_options_are_checked(tmp_path) -> None:
    from click.testing import CliRunner

    from ergsim.cli import main

    scenario = str(short_scenario(tmp_path))
    runner = CliRunner()
    result = runner.invoke(main, ["run", scenario, "--port", "9000", "-o", str(tmp_path / "o")])
    assert result.exit_code == 2 and "--port and --pace go with --live" in result.output
    result = runner.invoke(main, ["run", scenario, "--live", "--pace", "-1", "-o", str(tmp_path / "o")])
    assert result.exit_code == 2 and "--pace" in result.output
    result = runner.invoke(main, ["run", scenario, "--live", "--port", "70000", "-o", str(tmp_path / "o")])
    assert result.exit_code == 2 and "--port" in result.output
