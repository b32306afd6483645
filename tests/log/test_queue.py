"""The queued 1 kHz joint states (RunLog.queue_joint_state): the same messages as one call each,
in the calls' order, written as blocks whose bytes are protobuf's; bad vectors named as before.
Each test of the log runs with the compiled block (ergsim._native.PackedBlock) and without it
(where the module is not built: the Python PackedBlock alone)."""

from __future__ import annotations

import numpy as np
import pytest
from mcap.reader import make_reader

from ergsim.build import build_world, plant_for
from ergsim.errors import ParameterError
from ergsim.log import LogError, read_log
from ergsim.log.messages import JointState, PackedBlock, PackedDoubles
from ergsim.log.writer import JOINT_QUEUE
from ergsim.scenario import load_scenario
from ergsim.simulation import run_episode
from tests.paths import SCENARIOS

VECTORS = ("q", "dq", "tau_cmd", "tau_applied", "q_measured", "dq_measured")


@pytest.fixture
def block(compiled: str) -> str:
    """Which block the log queues in: the compiled one, or the Python one alone."""
    return "native" if compiled == "compiled" else "python"


def _states(rng: np.random.Generator, ticks: int, measured: bool) -> list[tuple]:
    states = []
    for k in range(ticks):
        q, dq, tau_cmd, tau_applied = (rng.normal(size=7) for _ in range(4))
        more = (q + rng.normal(scale=1e-3, size=7), dq + rng.normal(size=7)) if measured and k % 3 else (q, dq)
        states.append((k * 1e-3, q, dq, tau_cmd, tau_applied, *more))
    return states


@pytest.mark.parametrize("measured", [False, True])
def test_queued_joint_states_are_the_messages_of_one_call_each(new_log, measured: bool, block: str) -> None:
    """Blocks of 4 and 6 vectors (the measured ones on two ticks in three), written when another
    channel writes a later time, at flush and at close: every message as joint_state writes it."""
    rng = np.random.default_rng(3)
    states = _states(rng, 95, measured)
    one, queued = new_log("one.mcap"), new_log("queued.mcap")
    for k, state in enumerate(states):
        one.joint_state(*state)
        queued.queue_joint_state(*state)
        if k % 10 == 9:
            t = state[0]
            for log in (one, queued):
                log.event(t, "tick", "the same time: the queue may stay")
                log.erg_state(t + 1e-4, state[1], state[1], 0.5, {}, state[2], state[2], {}, 1.0, 1)
        if k == 47:
            queued.flush()
            assert not queued.queued
    assert queued.queued  # the last ticks wait for close
    assert (queued._native is not None) == (block == "native")
    expected = read_log(one.close("completed")).messages
    got = read_log(queued.close("completed")).messages
    assert got["/robot/joint_state"] == expected["/robot/joint_state"]
    assert len(got["/robot/joint_state"]) == len(states)
    assert got["/erg/state"] == expected["/erg/state"] and got["/events"] == expected["/events"]


def test_the_file_keeps_time_order(new_log, block: str) -> None:
    """A later message on another channel writes the queue first: log times never go back."""
    log = new_log()
    q = np.zeros(7)
    for k in range(30):
        log.queue_joint_state(k * 1e-3, q, q, q, q)
        if k % 10 == 0:
            log.erg_state(k * 1e-3, q, q, 0.5, {}, q, q, {}, 1.0, 1)
    with log.close("completed").open("rb") as f:
        times = [message.log_time for _, _, message in make_reader(f).iter_messages(log_time_order=False)]
    assert times == sorted(times) and len(times) == 33


def test_a_full_queue_is_written(new_log, block: str) -> None:
    log = new_log()
    q = np.zeros(7)
    for k in range(JOINT_QUEUE + 5):
        log.queue_joint_state(k * 1e-3, q, q, q, q)
    assert log.queued == 5
    assert len(read_log(log.close("completed")).messages["/robot/joint_state"]) == JOINT_QUEUE + 5


@pytest.mark.parametrize("bad", [np.nan, np.inf, "length"])
def test_a_bad_vector_is_named_when_its_block_is_written(new_log, bad, block: str) -> None:
    """The messages before it are written, it and those after it are not; the error names the
    vector and the entry as joint_state does."""
    log = new_log()
    q = np.arange(7.0)
    for k in range(10):
        tau = q.copy()
        if k == 6:
            tau = q[:6] if bad == "length" else np.where(np.arange(7) == 2, bad, q)
        log.queue_joint_state(k * 1e-3, q, q, tau, q)
    match = r"^joint_state: the joint vectors must have one length" if bad == "length" else r"^tau_cmd: entry 2 is"
    with pytest.raises(ParameterError, match=match):
        log.flush()
    contents = read_log(log.close("completed"))
    assert [m["t"] for m in contents.messages["/robot/joint_state"]] == [k * 1e-3 for k in range(6)]


@pytest.mark.parametrize("odd", ["nan", "length", "list", "integers", "strided"])
def test_after_the_first_block_odd_vectors_are_taken_as_before(new_log, odd: str, block: str) -> None:
    """Once the layout is known (the compiled block takes the ticks), a list, integers or a strided
    view are written as the same messages, and a vector that is not finite or of another length
    is named when its block is written, the messages before it written."""
    log, one = new_log(), new_log("one.mcap")
    q = np.arange(7.0)
    wide = np.arange(14.0)
    odd_tau = {
        "nan": np.where(np.arange(7) == 2, np.nan, q),
        "length": q[:6],
        "list": q.tolist(),
        "integers": np.arange(7),
        "strided": wide[::2],
    }[odd]
    for k in range(12):
        tau = odd_tau if k == 7 else q + k
        if k < 7 or odd not in ("nan", "length"):
            one.joint_state(k * 1e-3, q, q, tau, q)
        log.queue_joint_state(k * 1e-3, q, q, tau, q)
        if k == 0:
            log.flush()
            assert (log._native is not None) == (block == "native")
    if odd in ("nan", "length"):
        match = r"^tau_cmd: entry 2 is" if odd == "nan" else r"^joint_state: the joint vectors must have one length"
        with pytest.raises(ParameterError, match=match):
            log.flush()
    expected = read_log(one.close("completed")).messages["/robot/joint_state"]
    assert read_log(log.close("completed")).messages["/robot/joint_state"] == expected


def test_close_finalises_a_log_whose_queue_holds_a_bad_vector(new_log, block: str) -> None:
    log = new_log()
    q = np.zeros(7)
    log.queue_joint_state(0.0, q, q, q, q)
    log.queue_joint_state(0.001, q, q, np.full(7, np.nan), q)
    contents = read_log(log.close("failed", error="the plant diverged"))
    assert contents.complete and contents.status == "failed"
    assert contents.metadata["run"]["error"].startswith("the plant diverged; tau_cmd: entry 0 is nan")
    assert len(contents.messages["/robot/joint_state"]) == 1


def test_times_are_checked_at_once_and_a_closed_log_refuses(new_log, block: str) -> None:
    log = new_log()
    q = np.zeros(7)
    with pytest.raises(ParameterError, match=r"^t: simulation time must be finite and >= 0 s"):
        log.queue_joint_state(-1.0, q, q, q, q)
    log.close("completed")
    with pytest.raises(LogError, match="the run log is closed"):
        log.queue_joint_state(0.0, q, q, q, q)


@pytest.mark.parametrize("measured", [False, True])
def test_packed_block_bytes_decode_to_protobuf_s_messages(measured: bool) -> None:
    rng = np.random.default_rng(5)
    n, names = 7, VECTORS if measured else VECTORS[:4]
    layout = PackedDoubles(JointState.DESCRIPTOR, dict.fromkeys(names, n))
    block = PackedBlock(layout, 16)
    times = rng.uniform(0, 100, 11).tolist()
    vectors = rng.normal(size=(11, len(names), n))
    data = block.encode(times, vectors)
    assert len(data) == 11 * block.size
    for i, t in enumerate(times):
        message = JointState.FromString(data[i * block.size : (i + 1) * block.size])
        reference = JointState(t=t, **{name: vectors[i, j].tolist() for j, name in enumerate(names)})
        assert message == reference
        assert data[i * block.size : (i + 1) * block.size] == reference.SerializeToString()
    with pytest.raises(TypeError, match="not a time and vectors of one length"):
        PackedBlock(PackedDoubles(JointState.DESCRIPTOR, {"q": 7, "dq": 6}), 4)


@pytest.mark.parametrize("plant", ["ideal", "identified"])
def test_a_loop_s_ticks_keep_their_own_arrays(plant: str) -> None:
    """The log queues the ticks' arrays without copying them: the loop must never change a
    tick's arrays after handing them to the observers (with and without measurement error)."""

    class Keep:
        def __init__(self) -> None:
            self.kept: list[tuple] = []

        def on_erg(self, t, step) -> None:
            pass

        def on_control(self, tick) -> None:
            arrays = (tick.q, tick.dq, tick.tau_cmd, tick.tau_applied, tick.q_measured, tick.dq_measured)
            self.kept.append((arrays, tuple(a.copy() for a in arrays)))

    overrides = [] if plant == "ideal" else ["plant={preset: panda_identified, seed: 1}"]
    episode = build_world(load_scenario(SCENARIOS / "exp1_obstacle_free.yaml", overrides)).start()
    keep = Keep()
    with plant_for(episode) as (bullet, _):
        run_episode(episode, bullet, observers=(keep,), duration=0.05)
    assert len(keep.kept) == 50
    if plant == "identified":
        assert any(arrays[4] is not arrays[0] for arrays, _ in keep.kept)
    for arrays, copies in keep.kept:
        for array, copy in zip(arrays, copies, strict=True):
            np.testing.assert_array_equal(array, copy)
