"""What the figures need from one run log, extracted once per log (SI units, angles in rad).

:class:`RunData` wraps a :class:`~ergsim.log.RunLogContents` and exposes, as NumPy arrays, the
series the paper's figures plot: the references q_r and q_v and the DSM Δ and its terms from
``/erg/state`` (100 Hz), the joint positions q from ``/robot/joint_state`` (1 kHz, subsampled
to ~100 Hz for plotting), the clearances and limit margins from ``/constraints/clearance``, and
the reference-change and reflex times from ``/events``. Everything is computed lazily: a figure
that does not need the forward kinematics never builds a Pinocchio model.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property
from typing import Any

import numpy as np
import yaml

from ergsim.build import panda_description
from ergsim.errors import ErgsimError
from ergsim.log import CLEARANCE_TOPIC, ERG_STATE_TOPIC, EVENTS_TOPIC, JOINT_STATE_TOPIC, LogError, RunLogContents
from ergsim.robot import RobotModel
from ergsim.scenario import ScenarioError
from ergsim.scenario.schema import robot_body, window_events

#: Rate at which 1 kHz joint states are plotted, Hz (the ERG's rate in the paper).
PLOT_RATE = 100.0

#: Status words shown in titles for runs that did not complete.
STATUS_NOTES = {
    "interrupted": "interrupted",
    "failed": "failed",
    "halted_by_reflex": "halted by reflex",
}


class NothingToPlot(ErgsimError):
    """A figure has nothing to show for the given logs (e.g. the DSM of an ERG-off run).

    Raised by the figure functions of :data:`ergsim.plot.FIGURES`; :func:`ergsim.plot.plot_logs`
    skips the figure and reports the reason.
    """


def _stack(rows: list[Any], width: int | None = None) -> np.ndarray:
    """JSON rows (lists of numbers or nulls) as a float array; null becomes NaN."""
    if not rows:
        return np.empty((0, width or 0))
    return np.array([[np.nan if v is None else v for v in row] for row in rows], dtype=float)


def _number(value: Any) -> float:
    return np.nan if value is None else float(value)


def _keys(messages: list[dict], field: str, first: Sequence[str] = ()) -> list[str]:
    """``first``, then the keys of every message's ``field`` mapping, each once, in order of appearance."""
    names: dict[str, None] = dict.fromkeys(first)
    for m in messages:
        names.update(dict.fromkeys(m.get(field, {})))
    return list(names)


class RunData:
    """The plotted series of one run log.

    Args:
        contents: the log as read by :func:`ergsim.log.read_log`.
        label: the name shown in legends and titles (the scenario name, made unique by the caller).
        colour: the log's colour in every figure.
    """

    def __init__(
        self, contents: RunLogContents, label: str, colour: str, events: Sequence[tuple[float, str]] = ()
    ) -> None:
        self.contents = contents
        self.label = label
        self.colour = colour
        #: The labelled times (s) drawn as vertical lines on every time axis (``--events``).
        self.events = tuple(events)

    # -- identity ----------------------------------------------------------------------
    @property
    def scenario_name(self) -> str:
        """The scenario's name from the log's ``scenario`` metadata (the file stem if absent)."""
        return self.contents.metadata.get("scenario", {}).get("name") or self.contents.path.stem

    @property
    def note(self) -> str | None:
        """``"cut short"`` for a truncated log, the status for a run that did not complete, else None."""
        status = self.contents.status
        if status in STATUS_NOTES:
            return STATUS_NOTES[status]
        if not self.contents.complete:
            return "cut short"
        return None

    @property
    def title_label(self) -> str:
        """The label with the note, e.g. ``"exp3_wall_with_dsm (cut short)"``."""
        return self.label if self.note is None else f"{self.label} ({self.note})"

    @cached_property
    def scenario(self) -> dict:
        """The resolved scenario (parsed from the ``scenario`` metadata's YAML); {} if absent."""
        text = self.contents.metadata.get("scenario", {}).get("yaml")
        if not text:
            return {}
        try:
            document = yaml.safe_load(text)
        except yaml.YAMLError:
            return {}
        return document if isinstance(document, dict) else {}

    @property
    def scenario_events(self) -> tuple[tuple[float, str], ...]:
        """The events the scenario's ``expect: windows`` name (``at``, ``label``): (t s, label)."""

        return window_events(self.scenario.get("expect") or {})

    def _messages(self, topic: str) -> list[dict]:
        return self.contents.messages.get(topic, [])

    # -- /erg/state ---------------------------------------------------------------------
    @property
    def has_erg(self) -> bool:
        """Whether the log holds ERG ticks (False when the ERG is off)."""
        return bool(self._messages(ERG_STATE_TOPIC))

    @cached_property
    def t_erg(self) -> np.ndarray:
        """Times of the ERG ticks, s."""
        return np.array([m["t"] for m in self._messages(ERG_STATE_TOPIC)], dtype=float)

    @cached_property
    def q_r_erg(self) -> np.ndarray:
        """Desired reference q_r at each ERG tick, (n, 7), rad."""
        return _stack([m["q_r"] for m in self._messages(ERG_STATE_TOPIC)], 7)

    @cached_property
    def q_v(self) -> np.ndarray:
        """Applied reference q_v after each ERG tick, (n, 7), rad (held until the next tick)."""
        return _stack([m["q_v"] for m in self._messages(ERG_STATE_TOPIC)], 7)

    @cached_property
    def delta(self) -> np.ndarray:
        """The DSM Δ (eq. 43) at each ERG tick, dimensionless."""
        return np.array([_number(m.get("delta")) for m in self._messages(ERG_STATE_TOPIC)], dtype=float)

    @cached_property
    def declared_terms(self) -> list[str]:
        """The DSM terms the log declares for /erg/state (its channel's metadata; the JSON Schema
        in logs of the older format); empty for logs that declare none."""
        return self.contents.declared_names(ERG_STATE_TOPIC, "delta_terms")

    @cached_property
    def term_names(self) -> list[str]:
        """Names of the DSM terms κ_k·margin_k: those declared, then any others in log order."""
        return _keys(self._messages(ERG_STATE_TOPIC), "delta_terms", self.declared_terms)

    def term(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """One DSM term κ·margin over the ERG ticks (dimensionless), and a mask of the ticks
        where it was −∞ (the prediction diverged): a declared term left out of a message, or a
        null in logs written before terms were declared. Other ticks without the term are NaN."""
        declared = name in self.declared_terms
        raw = [
            m.get("delta_terms", {}).get(name, None if declared else np.nan) for m in self._messages(ERG_STATE_TOPIC)
        ]
        minus_inf = np.array([v is None for v in raw], dtype=bool)
        values = np.array([np.nan if v is None else v for v in raw], dtype=float)
        return values, minus_inf

    def compute_ms(self, part: str) -> np.ndarray:
        """Wall time of one part of each ERG tick (nf, prediction, margins, dsm, safeguard, total), ms.

        Ticks that did not time this part are left out."""
        values = [m.get("compute_ms", {}).get(part) for m in self._messages(ERG_STATE_TOPIC)]
        return np.array([v for v in values if v is not None], dtype=float)

    @cached_property
    def compute_parts(self) -> list[str]:
        """The timed parts of an ERG tick that the log holds, in log order."""
        return _keys(self._messages(ERG_STATE_TOPIC), "compute_ms")

    # -- /robot/joint_state --------------------------------------------------------------
    @cached_property
    def _joint_rows(self) -> list[dict]:
        """The joint-state messages subsampled to ~:data:`PLOT_RATE` (every k-th message)."""
        messages = self._messages(JOINT_STATE_TOPIC)
        if len(messages) < 2:
            return list(messages)
        steps = min(len(messages) - 1, 10)
        dt = (float(messages[steps]["t"]) - float(messages[0]["t"])) / steps
        stride = max(1, round(1.0 / (PLOT_RATE * dt))) if dt > 0 else 1
        return messages[::stride]

    @cached_property
    def t_q(self) -> np.ndarray:
        """Times of the plotted joint states (the 1 kHz log subsampled to ~100 Hz), s."""
        return np.array([m["t"] for m in self._joint_rows], dtype=float)

    @cached_property
    def q(self) -> np.ndarray:
        """Joint positions q at :attr:`t_q`, (n, 7), rad."""
        return _stack([m["q"] for m in self._joint_rows], 7)

    def q_at(self, times: np.ndarray) -> np.ndarray:
        """q at the logged joint state nearest to each of ``times`` (from the full 1 kHz log), rad."""
        messages = self._messages(JOINT_STATE_TOPIC)
        t_all = np.array([m["t"] for m in messages], dtype=float)
        if t_all.size == 0:
            return np.full((len(times), 7), np.nan)
        index = np.clip(np.searchsorted(t_all, times), 0, t_all.size - 1)
        previous = np.clip(index - 1, 0, t_all.size - 1)
        nearer = np.abs(t_all[previous] - times) < np.abs(t_all[index] - times)
        index = np.where(nearer, previous, index)
        return _stack([messages[i]["q"] for i in index], 7)

    # -- the reference ------------------------------------------------------------------
    @cached_property
    def step_reference(self) -> tuple[np.ndarray, list[tuple[float, np.ndarray]]] | None:
        """(q0, [(t, q), ...]) of a joint-step reference from the scenario, or None (a pose/IK
        reference, or no scenario metadata)."""
        reference = self.scenario.get("reference") or {}
        robot = self.scenario.get("robot") or {}
        if reference.get("pose") is not None or robot.get("q0") is None:
            return None
        steps = [(float(s["t"]), np.asarray(s["q"], dtype=float)) for s in reference.get("joint_steps") or []]
        return np.asarray(robot["q0"], dtype=float), steps

    def q_r_from_scenario(self, times: np.ndarray) -> np.ndarray | None:
        """q_r(t) rebuilt from the scenario's joint steps (for ERG-off runs, whose log has no
        /erg/state), rad; None for a pose (IK) reference."""
        found = self.step_reference
        if found is None:
            return None
        q0, steps = found
        out = np.tile(q0, (len(times), 1))
        for t, q in steps:
            out[times >= t] = q
        return out

    @cached_property
    def reference(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(t, q_r): from /erg/state when the ERG ran, else rebuilt from the scenario at the
        plotted joint-state times; None if neither is possible."""
        if self.has_erg:
            return self.t_erg, self.q_r_erg
        q_r = self.q_r_from_scenario(self.t_q)
        return None if q_r is None else (self.t_q, q_r)

    # -- /constraints/clearance -----------------------------------------------------------
    @cached_property
    def t_clearance(self) -> np.ndarray:
        return np.array([m["t"] for m in self._messages(CLEARANCE_TOPIC)], dtype=float)

    @cached_property
    def obstacle_names(self) -> list[str]:
        """The obstacles of /constraints/clearance, in log order."""
        return _keys(self._messages(CLEARANCE_TOPIC), "obstacles")

    def clearance(self, obstacle: str, kind: str) -> np.ndarray | None:
        """One clearance of one obstacle over the clearance ticks, m (NaN where null or absent);
        None if no tick has it. ``kind``: clearance, mesh_clearance or perceived_clearance."""
        entries = [m.get("obstacles", {}).get(obstacle, {}) for m in self._messages(CLEARANCE_TOPIC)]
        if not any(kind in e for e in entries):
            return None
        return np.array([_number(e.get(kind)) for e in entries], dtype=float)

    def limit_margin(self, name: str) -> np.ndarray | None:
        """Margin to one limit over the clearance ticks, in the limit's unit; None if never logged."""
        entries = [m.get("limits", {}) for m in self._messages(CLEARANCE_TOPIC)]
        if not any(name in e for e in entries):
            return None
        return np.array([_number(e.get(name)) for e in entries], dtype=float)

    # -- /events ------------------------------------------------------------------------
    def event_times(self, kind: str) -> np.ndarray:
        """Times of the events of one kind, s."""
        return np.array([m["t"] for m in self._messages(EVENTS_TOPIC) if m.get("kind") == kind], dtype=float)

    @cached_property
    def reference_changes(self) -> np.ndarray:
        """Times q_r jumps, s: the ``reference_change`` events, or, when a run logged none (runs
        with people in the scene), the joint-step times of its scenario within the logged time."""
        logged = self.event_times("reference_change")
        if logged.size or self.step_reference is None:
            return logged
        end = self.t_end
        return np.array([t for t, _ in self.step_reference[1] if 0.0 < t <= end], dtype=float)

    @cached_property
    def reflexes(self) -> np.ndarray:
        """Times of the reflexes (a limit crossed on the true state), s."""
        return self.event_times("reflex")

    @cached_property
    def reflex_kinds(self) -> list[str]:
        """The kinds of limit the reflexes crossed (e.g. ``ee_angular_velocity``), in order of first onset."""
        kinds = [(m.get("data") or {}).get("kind") for m in self._messages(EVENTS_TOPIC) if m.get("kind") == "reflex"]
        return list(dict.fromkeys(k for k in kinds if k))

    @cached_property
    def t_end(self) -> float:
        """The last time the log holds, s."""
        topics = (JOINT_STATE_TOPIC, ERG_STATE_TOPIC, CLEARANCE_TOPIC)
        return max((float(self._messages(topic)[-1]["t"]) for topic in topics if self._messages(topic)), default=0.0)

    # -- the robot ------------------------------------------------------------------------
    @cached_property
    def description(self):
        """The :class:`~ergsim.robot.PandaDescription` of the logged run: the scenario's
        ``robot.hand`` and ``robot.payload``, read with the scenario schema's defaults (no hand,
        no payload) and built as :func:`ergsim.build.build_description` builds the run's.

        Raises:
            LogError: the logged scenario's hand or payload is invalid (the message names the log).
        """

        try:
            hand, payload = robot_body(self.scenario.get("robot", {}), f"{self.contents.path} (scenario metadata)")
        except ScenarioError as error:
            raise LogError(str(error)) from error
        return panda_description(hand, payload)

    @cached_property
    def robot(self):
        """The Pinocchio :class:`~ergsim.robot.RobotModel` of the logged robot (:attr:`description`)."""

        return RobotModel(self.description)

    def end_effector(self, q: np.ndarray) -> np.ndarray:
        """End-effector point p_{n+1} = RobotModel.joint_points(q)[-1] for each row of q, (n, 3), m.

        Repeated configurations (a held q_r) are computed once; rows with NaN give NaN."""
        out = np.full((len(q), 3), np.nan)
        if len(q) == 0:
            return out
        finite = np.all(np.isfinite(q), axis=1)
        if not finite.any():
            return out
        unique, inverse = np.unique(q[finite], axis=0, return_inverse=True)
        kinematics = self.robot.create_data()
        points = np.array([kinematics.joint_points(row)[-1] for row in unique])
        out[finite] = points[np.ravel(inverse)]
        return out


def unique_labels(contents: Sequence[RunLogContents]) -> list[str]:
    """One legend label per log: its scenario name, made unique by the log's folder or a number."""
    names = [c.metadata.get("scenario", {}).get("name") or c.path.stem for c in contents]
    labels = list(names)
    for i, name in enumerate(names):
        if names.count(name) > 1:
            folder = contents[i].path.parent.name
            labels[i] = f"{name} [{folder}]" if folder and folder != name else name
    first = list(labels)
    for i, label in enumerate(first):
        if first.count(label) > 1:
            labels[i] = f"{label} #{first[: i + 1].count(label)}"
    return labels
