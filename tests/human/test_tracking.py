"""MarkerTracker: holding occluded markers, lost and found events."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ergsim.errors import ParameterError
from ergsim.human import MarkerTracker, TrackingEvent

NAN = math.nan
UNSEEN = [NAN, NAN, NAN]


def obs(*rows) -> np.ndarray:
    return np.array(rows, dtype=float)


def test_seen_markers_pass_through() -> None:
    tracker = MarkerTracker(["cap", "elbow"], max_gap=0.1)
    out = tracker.update(0.0, obs([0, 0, 1.6], [0.3, 0, 1.1]))
    assert np.array_equal(out, [[0, 0, 1.6], [0.3, 0, 1.1]])
    out = tracker.update(0.01, obs([0, 0.01, 1.6], [0.3, 0, 1.0]))
    assert np.array_equal(out, [[0, 0.01, 1.6], [0.3, 0, 1.0]])
    assert tracker.lost == ()
    assert tracker.drain_events() == []


def test_hold_within_max_gap_then_lost_once_then_found() -> None:
    tracker = MarkerTracker(["cap", "elbow"], max_gap=0.1)
    tracker.update(0.0, obs([0, 0, 1.6], [0.3, 0, 1.1]))
    for t in (0.02, 0.05, 0.1):  # up to max_gap: held, not lost
        out = tracker.update(t, obs([0, 0, 1.5], UNSEEN))
        assert np.array_equal(out[1], [0.3, 0, 1.1])
        assert np.array_equal(out[0], [0, 0, 1.5])
        assert tracker.lost == ()
    assert tracker.drain_events() == []
    out = tracker.update(0.11, obs([0, 0, 1.5], UNSEEN))  # beyond max_gap: lost, still at its last position
    assert np.array_equal(out[1], [0.3, 0, 1.1])
    assert tracker.lost == ("elbow",)
    assert tracker.drain_events() == [TrackingEvent(0.11, "lost", "elbow")]
    for t in (0.2, 0.5, 1.0):  # lost only once
        out = tracker.update(t, obs([0, 0, 1.5], UNSEEN))
        assert np.array_equal(out[1], [0.3, 0, 1.1])
    assert tracker.drain_events() == []
    assert tracker.lost == ("elbow",)
    out = tracker.update(1.01, obs([0, 0, 1.5], [0.5, 0.1, 1.2]))  # seen again: found
    assert np.array_equal(out[1], [0.5, 0.1, 1.2])
    assert tracker.lost == ()
    assert tracker.drain_events() == [TrackingEvent(1.01, "found", "elbow")]
    # a new occlusion starts a new gap from the new sighting
    tracker.update(1.1, obs([0, 0, 1.5], UNSEEN))
    assert tracker.lost == ()
    tracker.update(1.2, obs([0, 0, 1.5], UNSEEN))
    assert tracker.drain_events() == [TrackingEvent(1.2, "lost", "elbow")]


def test_short_occlusion_is_not_an_event() -> None:
    tracker = MarkerTracker(["cap"], max_gap=0.05)
    tracker.update(0.0, obs([1, 2, 3]))
    tracker.update(0.03, obs(UNSEEN))
    out = tracker.update(0.04, obs([1, 2, 4]))
    assert np.array_equal(out, [[1, 2, 4]])
    assert tracker.drain_events() == []


def test_accumulated_sample_times_do_not_lose_early() -> None:
    """At 100 Hz, 0.01 added up five times is a little more than 0.05: still within max_gap."""
    tracker = MarkerTracker(["cap"], max_gap=0.05)
    t = 0.0
    tracker.update(t, obs([1, 2, 3]))
    for _ in range(5):
        t += 0.01
        tracker.update(t, obs(UNSEEN))
    assert tracker.lost == ()
    t += 0.01
    tracker.update(t, obs(UNSEEN))
    assert tracker.lost == ("cap",)


def test_never_seen_marker_is_nan_and_lost_after_max_gap_from_first_update() -> None:
    tracker = MarkerTracker(["cap", "elbow"], max_gap=0.1)
    out = tracker.update(2.0, obs([0, 0, 1.6], UNSEEN))
    assert np.all(np.isnan(out[1])) and np.array_equal(out[0], [0, 0, 1.6])
    out = tracker.update(2.1, obs([0, 0, 1.6], UNSEEN))
    assert np.all(np.isnan(out[1]))
    assert tracker.lost == ()
    out = tracker.update(2.15, obs([0, 0, 1.6], UNSEEN))
    assert np.all(np.isnan(out[1]))
    assert tracker.lost == ("elbow",)
    assert tracker.drain_events() == [TrackingEvent(2.15, "lost", "elbow")]
    out = tracker.update(2.2, obs([0, 0, 1.6], [1, 1, 1]))
    assert np.array_equal(out[1], [1, 1, 1])
    assert tracker.drain_events() == [TrackingEvent(2.2, "found", "elbow")]


def test_max_gap_zero() -> None:
    tracker = MarkerTracker(["a", "b"], max_gap=0.0)
    out = tracker.update(0.0, obs([1, 1, 1], UNSEEN))
    assert tracker.lost == ()  # not yet unseen for any time
    assert np.all(np.isnan(out[1]))
    out = tracker.update(0.01, obs(UNSEEN, UNSEEN))
    assert tracker.lost == ("a", "b")
    assert np.array_equal(out[0], [1, 1, 1])
    assert tracker.drain_events() == [TrackingEvent(0.01, "lost", "a"), TrackingEvent(0.01, "lost", "b")]
    tracker.update(0.02, obs([2, 2, 2], UNSEEN))
    assert tracker.drain_events() == [TrackingEvent(0.02, "found", "a")]
    tracker.update(0.02, obs(UNSEEN, UNSEEN))  # same instant: no time unseen yet
    assert tracker.lost == ("b",)
    tracker.update(0.03, obs(UNSEEN, UNSEEN))
    assert tracker.drain_events() == [TrackingEvent(0.03, "lost", "a")]


def test_partially_nan_row_counts_as_unseen() -> None:
    tracker = MarkerTracker(["a"], max_gap=1.0)
    tracker.update(0.0, obs([1, 2, 3]))
    out = tracker.update(0.1, obs([5, NAN, 5]))
    assert np.array_equal(out, [[1, 2, 3]])


def test_update_returns_a_copy() -> None:
    tracker = MarkerTracker(["a"], max_gap=1.0)
    out = tracker.update(0.0, obs([1, 2, 3]))
    out[:] = 0.0
    assert np.array_equal(tracker.update(0.1, obs(UNSEEN)), [[1, 2, 3]])


def test_deterministic() -> None:
    rng = np.random.default_rng(3)
    observations = rng.normal(size=(200, 3, 3))
    observations[rng.random((200, 3)) < 0.3] = NAN
    runs = []
    for _ in range(2):
        tracker = MarkerTracker(["a", "b", "c"], max_gap=0.02)
        outs = [tracker.update(k * 0.01, sample) for k, sample in enumerate(observations)]
        runs.append((np.array(outs), tracker.drain_events()))
    assert np.array_equal(runs[0][0], runs[1][0], equal_nan=True)
    assert runs[0][1] == runs[1][1] and runs[0][1]


@pytest.mark.parametrize("max_gap", [-0.1, math.nan, math.inf, "x"])
def test_bad_max_gap(max_gap) -> None:
    with pytest.raises(ParameterError, match="max_gap"):
        MarkerTracker(["a"], max_gap=max_gap)


def test_bad_markers() -> None:
    with pytest.raises(ParameterError, match="markers"):
        MarkerTracker([], max_gap=0.1)
    with pytest.raises(ParameterError, match="unique"):
        MarkerTracker(["a", "a"], max_gap=0.1)


def test_bad_updates() -> None:
    tracker = MarkerTracker(["a", "b"], max_gap=0.1)
    with pytest.raises(ParameterError, match="observed"):
        tracker.update(0.0, obs([1, 2, 3]))
    tracker.update(1.0, obs([1, 2, 3], [1, 2, 3]))
    with pytest.raises(ParameterError, match="back in time"):
        tracker.update(0.5, obs([1, 2, 3], [1, 2, 3]))
    with pytest.raises(ParameterError, match="t"):
        tracker.update(math.nan, obs([1, 2, 3], [1, 2, 3]))
