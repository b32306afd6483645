"""What a motion-capture consumer sees of markers that are sometimes occluded.

In the paper's Vicon setup (Sec. V-A, V-E) the ERG receives the marker positions at 100 Hz
and turns them into moving obstacles. When a marker is occluded the consumer has no new
position; :class:`MarkerTracker` models the usual response: hold the last seen position for
a short gap, and beyond that declare the marker lost (still held at its last position, but
flagged, so that a supervisor can react) until it is seen again.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ergsim import checks
from ergsim.errors import ParameterError

#: Slack (s) on the gap comparison, so that sample times such as 0.1 + 0.2 do not lose a
#: marker one sample early.
_TIME_SLACK = 1e-9


@dataclass(frozen=True)
class TrackingEvent:
    """A change in a marker's tracking state at time ``t`` (s).

    ``kind``: ``"lost"`` (unseen for longer than ``max_gap``) or ``"found"`` (seen again
    after being lost).
    """

    t: float
    kind: str
    marker: str


class MarkerTracker:
    """What a motion-capture consumer sees: occluded markers hold their last seen value up to
    ``max_gap`` seconds; beyond that a marker is lost (one ``"lost"`` event) and kept at its
    last position until seen again (a ``"found"`` event).

    A marker not seen yet has no position: :meth:`update` returns NaN for it (the consumer
    decides what to do), and it is lost once it has been unseen for more than ``max_gap``
    since the first update. Deterministic.

    Args:
        markers: the marker names, in the row order of :meth:`update`'s arrays.
        max_gap: s, ≥ 0: how long an occluded marker is held before it is lost.
    """

    def __init__(self, markers: Sequence[str], max_gap: float) -> None:
        names = tuple(markers)
        if not names or not all(isinstance(name, str) and name for name in names):
            raise ParameterError("markers", f"expected a non-empty list of marker names, got {list(names)!r}")
        if len(set(names)) != len(names):
            raise ParameterError("markers", f"names must be unique, got {list(names)!r}")
        self.markers = names
        self.max_gap = checks.nonnegative("max_gap", max_gap)
        count = len(names)
        self._held = np.full((count, 3), np.nan)
        self._since = np.zeros(count)  # last seen time, or the first update's time if never seen
        self._lost = np.zeros(count, dtype=bool)
        self._t: float | None = None
        self._events: list[TrackingEvent] = []

    def update(self, t: float, observed: np.ndarray) -> np.ndarray:
        """Take the observation at time ``t`` (s, not before the previous update).

        Args:
            observed: (M, 3) positions, m; a row with a NaN is a marker not seen (occluded).

        Returns:
            (M, 3) positions the consumer uses, m: the observation where seen, else the last
            seen position (NaN for a marker never seen).
        """
        t = checks.scalar("t", t)
        if self._t is not None and t < self._t:
            raise ParameterError("t", f"updates must not go back in time: {t} s after {self._t} s")
        sample = np.asarray(observed, dtype=float)
        if sample.shape != self._held.shape:
            raise ParameterError("observed", f"expected shape {self._held.shape}, got {sample.shape}")
        if self._t is None:
            self._since[:] = t
        self._t = t
        seen = np.isfinite(sample).all(axis=1)
        self._held[seen] = sample[seen]
        self._since[seen] = t
        found = seen & self._lost
        lost = ~seen & ~self._lost & (t - self._since > self.max_gap + _TIME_SLACK)
        for k in np.flatnonzero(found | lost):
            self._events.append(TrackingEvent(t, "found" if found[k] else "lost", self.markers[k]))
        self._lost = (self._lost & ~found) | lost
        return self._held.copy()

    @property
    def lost(self) -> tuple[str, ...]:
        """The markers currently lost, in marker order."""
        return tuple(name for name, flag in zip(self.markers, self._lost, strict=True) if flag)

    def drain_events(self) -> list[TrackingEvent]:
        """The events since the last call, in time order (markers in order within one update)."""
        events, self._events = self._events, []
        return events
