"""ergsim._native.PackedBlock, the compiled block a run's log queues its joint states in, against
its Python reference ergsim.log.messages.PackedBlock on random inputs: the same bytes, the log
times Python's round(t * 1e9) gives, and every bad input refused before anything is written."""

from __future__ import annotations

import numpy as np
import pytest

from ergsim.erg.native import native_module
from ergsim.log.messages import JointState, PackedBlock, PackedDoubles
from ergsim.log.schemas import MAX_TIME
from ergsim.log.writer import JOINT_QUEUE, compiled_module, native_block

VECTORS = ("q", "dq", "tau_cmd", "tau_applied", "q_measured", "dq_measured")

native = native_module()
pytestmark = pytest.mark.skipif(native is None, reason="the compiled kernel is not built")


def _layout(n: int, measured: bool) -> PackedDoubles:
    return PackedDoubles(JointState.DESCRIPTOR, dict.fromkeys(VECTORS if measured else VECTORS[:4], n))


def _push(block, t: float, vectors: list[np.ndarray]) -> bool:
    return block.push(t, *vectors) if len(vectors) == 4 else block.push_measured(t, *vectors)


@pytest.mark.parametrize("measured", [False, True])
@pytest.mark.parametrize("n", [1, 3, 7, 9])
def test_the_same_bytes_and_log_times_as_the_python_block(n: int, measured: bool) -> None:
    rng = np.random.default_rng(n + 10 * measured)
    layout = _layout(n, measured)
    count = len(layout.counts) - 1
    reference = PackedBlock(layout, 64)
    block = native_block(compiled_module(), layout)
    assert (block.size, block.joints, block.vectors, block.capacity) == (reference.size, n, count, JOINT_QUEUE)
    for round_ in range(5):
        m = int(rng.integers(1, 64))
        # times on the 1 ms grid (ties in t * 1e9 included), far ones and random ones
        times = np.concatenate([np.arange(m // 2) * 1e-3 + round_ * 0.5, rng.uniform(0, 1e6, m - m // 2)])
        times[0] = 2.5e-9 if round_ == 0 else times[0]
        values = rng.normal(scale=10.0 ** rng.integers(-6, 6), size=(m, count, n))
        assert block.earliest == np.inf
        for i in range(m):
            # strided views and read-only arrays are taken as they are
            vectors = [values[i, j] if j % 2 else np.repeat(values[i, j], 2)[::2] for j in range(count)]
            vectors[-1].flags.writeable = False
            assert not _push(block, float(times[i]), vectors)
        assert block.count == m and block.earliest == times[0]
        taken = block.take()
        assert block.count == 0
        expected = reference.encode(times.tolist(), values)
        assert b"".join(data for data, _ in taken) == expected
        assert [ns for _, ns in taken] == [round(float(t) * 1e9) for t in times]
        for data, _ in taken[:3]:
            assert len(data) == reference.size
            JointState.FromString(data)


@pytest.mark.parametrize("measured", [False, True])
def test_bad_inputs_are_refused_and_leave_the_block_as_it_was(measured: bool) -> None:
    layout = _layout(7, measured)
    count = len(layout.counts) - 1
    block = native_block(compiled_module(), layout)
    good = [np.arange(7.0) + j for j in range(count)]
    assert not _push(block, 0.001, good)
    before = block.count
    for bad_time in (-1e-9, float("nan"), float("inf"), MAX_TIME):
        with pytest.raises(ValueError, match="a time outside"):
            _push(block, bad_time, good)
    for bad, kind, match in [  # TypeError: not taken without a copy
        (np.zeros(6), ValueError, "another length"),
        (np.zeros((7, 1)), TypeError, None),
        (np.where(np.arange(7) == 3, np.nan, 0.0), ValueError, "not finite"),
        (np.full(7, -np.inf), ValueError, "not finite"),
        (np.arange(7), TypeError, None),  # integers: never converted
        (np.zeros(7, dtype=np.float32), TypeError, None),
        ([0.0] * 7, TypeError, None),
    ]:
        for j in range(count):
            vectors = list(good)
            vectors[j] = bad
            with pytest.raises(kind, match=match):
                _push(block, 0.002, vectors)
    with pytest.raises(ValueError, match="the wrong number of vectors"):
        if measured:  # the other layout's call
            block.push(0.002, *good[:4])
        else:
            block.push_measured(0.002, *good, *good[:2])
    assert block.count == before
    assert block.take()[0][0] == PackedBlock(layout, 1).encode([0.001], np.array([good]))


def test_a_full_block_says_so_and_refuses_more() -> None:
    layout = _layout(2, False)
    python = PackedBlock(layout, 1)
    block = native.PackedBlock(python.message, python.time_offset, python.vector_offsets, 2, 3, MAX_TIME)
    q = np.ones(2)
    assert [block.push(k * 1e-3, q, q, q, q) for k in range(3)] == [False, False, True]
    with pytest.raises(ValueError, match="the block is full"):
        block.push(0.004, q, q, q, q)
    assert len(block.take()) == 3 and block.count == 0


def test_a_layout_outside_its_message_is_refused() -> None:
    python = PackedBlock(_layout(7, False), 1)
    with pytest.raises(ValueError, match="a vector lies outside the message"):
        native.PackedBlock(python.message, python.time_offset, [*python.vector_offsets[:3], python.size - 8], 7, 4, 1.0)
    with pytest.raises(ValueError, match="the time lies outside the message"):
        native.PackedBlock(python.message, python.size - 4, python.vector_offsets, 7, 4, 1.0)
    with pytest.raises(ValueError, match="must not be empty"):
        native.PackedBlock(python.message, python.time_offset, python.vector_offsets, 7, 0, 1.0)
