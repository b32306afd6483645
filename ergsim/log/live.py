"""The live view: a run's channels on Foxglove's WebSocket server while it runs (``ergsim run --live``).

foxglove-sdk's WebSocket server (it speaks the ``foxglove.sdk.v1`` subprotocol; Foxglove: *Open
connection* → *Foxglove WebSocket*, the address printed) serves a context of its own, into which
the :class:`~ergsim.log.RunLog` writes every message as well as into its file (``RunLog(live=...)``).
A client that subscribes to a scene topic written once (the robot's meshes, the ERG's body) after
it was written gets it again, from the live copy only, so the file holds it once.

:class:`Pacer` (an observer) paces the loop to the wall clock, ``pace`` simulated seconds per
second (1: real time; 0: as fast as it runs), and broadcasts the simulation time (the server's
*time* capability, so Foxglove's clock follows the run).

Ctrl-C ends the run as without the live view (its log and summary finalised, status
``interrupted``); the server stops after the log is closed.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import foxglove
from foxglove.websocket import Capability, ChannelView, Client, ServerListener

from ergsim.errors import ParameterError
from ergsim.log.schemas import LATCHED_TOPICS

#: Where the server listens by default: this machine only.
DEFAULT_HOST = "127.0.0.1"
#: Foxglove's default WebSocket port.
DEFAULT_PORT = 8765
#: How often the pacer checks the clock and broadcasts the time, s of simulated time.
PACE_PERIOD = 0.01


@dataclass(frozen=True)
class LiveView:
    """How to serve a run live.

    Attributes:
        host: the address the server listens on (127.0.0.1: this machine only).
        port: its port (0: any free port; the one taken is printed).
        pace: simulated seconds per wall-clock second (1: real time, 2: twice as fast, 0: as fast
            as it runs).
        announce: called with the line that says where the server listens (the CLI prints it).
    """

    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT
    pace: float = 1.0
    announce: Callable[[str], None] | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.port, int) and 0 <= self.port <= 65535):
            raise ParameterError("port", f"must be a port number 0…65535 (0: any free port), got {self.port!r}")
        if not (self.pace >= 0.0 and self.pace < float("inf")):
            raise ParameterError("pace", f"must be >= 0 (0: unpaced, 1: real time), got {self.pace!r}")

    @contextmanager
    def serving(self, name: str) -> Iterator[LiveServer]:
        """Start the server (its context empty until a RunLog writes into it), stop it on leaving."""
        context = foxglove.Context()
        pending = _Subscriptions()
        try:
            server = foxglove.start_server(
                name=f"ergsim {name}",
                host=self.host,
                port=self.port,
                capabilities=[Capability.Time],
                server_listener=pending,
                context=context,
            )
        except Exception as exc:  # the SDK's own error type: the port is taken, the host not ours
            raise ParameterError("port", f"cannot serve the live view on {self.host}:{self.port}: {exc}") from exc
        live = LiveServer(context, server, pending, self.pace)
        try:
            if self.announce is not None:
                self.announce(
                    f"live view: ws://{self.host}:{server.port} (Foxglove: Open connection, Foxglove WebSocket); "
                    + (f"paced at {self.pace:g}x real time" if self.pace > 0 else "unpaced")
                    + "; Ctrl-C ends the run"
                )
            yield live
        finally:
            server.stop()


class _Subscriptions(ServerListener):
    """Remembers the subscriptions to the scene topics written once (the server calls this from
    its own thread; the loop's thread sends them)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.topics: set[str] = set()

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        if channel.topic in LATCHED_TOPICS:
            with self.lock:
                self.topics.add(channel.topic)

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        return None

    def take(self) -> set[str]:
        with self.lock:
            topics, self.topics = self.topics, set()
        return topics


class LiveServer:
    """A running live view: its context (give it to ``RunLog(live=...)``), its server, its pace."""

    def __init__(self, context: foxglove.Context, server, subscriptions: _Subscriptions, pace: float) -> None:
        self.context = context
        self.server = server
        self.subscriptions = subscriptions
        self.pace = pace

    @property
    def port(self) -> int:
        return self.server.port

    def pacer(self, log, dt: float) -> Pacer:
        """The observer that paces a run of control period ``dt`` (s) writing ``log``."""
        return Pacer(self, log, max(1, round(PACE_PERIOD / dt)))


class Pacer:
    """Every ``every`` control ticks: sends again the scene written once to clients that
    subscribed since, broadcasts the simulation time and, when paced, sleeps until the wall clock
    reaches t / pace since the first tick."""

    def __init__(self, live: LiveServer, log, every: int) -> None:
        self.live = live
        self.log = log
        self.every = every
        self._start: float | None = None

    def on_erg(self, t: float, step) -> None:
        pass

    def on_control(self, tick) -> None:
        if tick.k % self.every:
            return
        for topic in self.live.subscriptions.take():
            self.log.send_again(topic)
        self.live.server.broadcast_time(round(tick.t * 1e9))
        if self.live.pace <= 0.0:
            return
        now = time.perf_counter()
        if self._start is None:
            self._start = now - tick.t / self.live.pace
        ahead = self._start + tick.t / self.live.pace - now
        if ahead > 0.0:
            time.sleep(ahead)
