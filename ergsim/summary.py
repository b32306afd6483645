"""summary.json: one definition of every metric a run reports.

Each metric is a field of a dataclass below, declared once with its unit, what it means and
how ``expect:`` bounds it (a bare number is an upper bound, or a lower bound for ``bound="min"``).
From these declarations come summary.json (:meth:`Summary.to_json`), the paths ``expect:``
accepts and their help (:func:`metric_paths`, :func:`metric_help`, ``ergsim metrics``), the
campaign's rows and the README's metric list.

A field whose metric is keyed by name says by which names (``keys``):

- ``"obstacles"``: every obstacle of the run (static ones and people's body parts);
- ``"perceived"``: the people's body parts (what the ERG perceives of them);
- ``"violations"``: Franka's reflex kinds, the obstacle kinds (the worst over the scenario's
  static obstacles of that kind: people's parts count under their own names only) and every
  obstacle.

Lengths in m, angles in rad, speeds in m/s or rad/s, torques in Nm, times in s.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ergsim.sim.status import REFLEX_KINDS, REFLEX_UNITS
from ergsim.tables import markdown_table

#: "Near a person": the robot's body within this of some body part, m (the ``near_*`` metrics).
NEAR_PERSON = 0.5

#: Key sets of keyed metrics (see the module docstring).
KEY_SETS = ("obstacles", "perceived", "violations")


def metric(
    description: str, unit: str = "", *, bound: str = "max", keys: str | None = None, check: bool = True, **kwargs
):
    """A summary field: ``description`` and ``unit`` for the help, ``bound`` the side a bare
    number in ``expect:`` bounds ("max": upper, "min": lower), ``keys`` for a metric per name,
    ``check`` False for fields ``expect:`` cannot name; ``kwargs`` go to ``dataclasses.field``."""
    if bound not in ("max", "min") or (keys is not None and keys not in KEY_SETS):
        raise ValueError(f"bad metric declaration: bound={bound!r}, keys={keys!r}")
    metadata = {"description": description, "unit": unit, "bound": bound, "keys": keys, "check": check}
    return field(metadata=metadata, **kwargs)


def info(description: str, unit: str = "", **kwargs):
    """A summary field that ``expect:`` does not check (identity, timing, details)."""
    return metric(description, unit, check=False, **kwargs)


def _finite(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _json(value: Any) -> Any:
    """A dataclass or value as summary.json writes it: non-finite numbers as null."""
    if dataclasses.is_dataclass(value):
        return value.to_json()
    if isinstance(value, float):
        return _finite(value)
    if isinstance(value, dict):
        return {str(k): _json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json(v) for v in value]
    return value


class _Part:
    """A dataclass whose JSON is its fields in order (optional sections left out when None)."""

    #: Fields left out of the JSON when None (sections a run may not have).
    _optional: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        out = {}
        for item in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, item.name)
            if value is None and item.name in self._optional:
                continue
            out[item.metadata.get("json", item.name)] = _json(value)
        return out


@dataclass
class TickStats(_Part):
    """Statistics of per-tick compute times, ms."""

    mean: float = info("mean", "ms")
    std: float = info("standard deviation", "ms")
    p50: float = info("median", "ms")
    p99: float = info("99th percentile", "ms")
    max: float = info("largest", "ms")

    @classmethod
    def of(cls, values: Sequence[float]) -> TickStats | None:
        """The statistics of ``values`` (ms); None for none."""

        array = np.asarray(values, dtype=float)
        if array.size == 0:
            return None
        return cls(
            float(array.mean()),
            float(array.std()),
            float(np.percentile(array, 50)),
            float(np.percentile(array, 99)),
            float(array.max()),
        )


@dataclass
class FinalError(_Part):
    """How far the references and the robot are apart at the end of the run, rad."""

    qr_qv: float = metric("‖q_r − q_v‖ at the end: how far the applied reference stopped short", "rad")
    qr_q: float = metric("‖q_r − q‖ at the end", "rad")
    qv_q: float = metric("‖q_v − q‖ at the end: how far the robot is from the applied reference", "rad")
    pose_position_m: float | None = metric(
        "a pose reference's end-effector position error at the end: ‖p_target − p(q)‖ (null without one)",
        "m",
        default=None,
    )
    pose_rotation_rad: float | None = metric(
        "a pose reference's end-effector orientation error at the end: the angle of R_targetᵀ R(q) (null without one)",
        "rad",
        default=None,
    )


@dataclass
class EndShort(_Part):
    """Why a completed run ended short of its reference q_r: what the safety layer was holding
    to at its last tick."""

    reason: str = info("one sentence: the binding DSM term(s) and the repelling constraints")
    holding: list[str] = info("the DSM terms that hold Δ at 0 at the last ERG tick (κ·margin ≤ 0)")
    least_term: str | None = info("the DSM term with the least κ·margin at the last ERG tick (Δ's bound)")
    repelled_by: list[str] = info("the constraints whose navigation-field repulsion acts at the final q_v")


@dataclass
class MaxError(_Part):
    """The largest distances between the references and the robot over a stretch of time, rad."""

    qr_q: float = metric("largest ‖q_r − q‖", "rad")
    qr_qv: float = metric("largest ‖q_r − q_v‖", "rad")


@dataclass
class HumanEpisode(_Part):
    """One contiguous stretch of time with a human body part's constraint violated (true trace)."""

    start: float = info("first tick in violation", "s")
    end: float = info("last tick in violation", "s")
    obstacles: list[str] = info("the body parts violated")
    max_depth: float = info("deepest violation", "m")
    ee_speed_at_start: float = info("end-effector speed at the first tick", "m/s")
    max_ee_speed: float = info("largest end-effector speed during the episode", "m/s")
    delta_zero_fraction: float = info("share of the episode's ticks with Δ = 0")


@dataclass
class HumanSummary(_Part):
    """The people: violations of their body parts' constraints, measured on the true trace."""

    violation_time_s: float = metric("time with some body part's constraint violated", "s")
    delta_zero_fraction: float | None = metric(
        "share of that time with Δ = 0 (q_v held); null without violations", bound="min"
    )
    max_ee_speed: float | None = metric("largest end-effector speed while a body part is violated", "m/s")
    mean_ee_speed: float | None = metric("mean end-effector speed while a body part is violated", "m/s")
    max_joint_speed: float | None = metric("largest joint speed while a body part is violated", "rad/s")
    perceived_violation_ticks: int = info("ERG ticks at which the perceived body parts were violated")
    delta_zero_fraction_perceived: float | None = metric(
        "share of the ERG ticks that perceived a violation with Δ = 0", bound="min"
    )
    max_marker_speed: float = metric("fastest marker of the traces (100 Hz differences)", "m/s", bound="min")
    near_time_s: float = metric(
        f"time with the robot's body (segment model) within {NEAR_PERSON} m of some body part (true trace)", "s"
    )
    near_mean_ee_speed: float | None = metric(
        f"mean end-effector speed while within {NEAR_PERSON} m of a person (productivity near people); "
        "null if never that close",
        "m/s",
        bound="min",
    )
    near_max_ee_speed: float | None = metric(
        f"largest end-effector speed while within {NEAR_PERSON} m of a person", "m/s", bound="min"
    )
    episodes: list[HumanEpisode] = info("every violation episode")


@dataclass
class IKSummary(_Part):
    """The inverse kinematics of a pose reference."""

    max_position_error: float | None = metric("largest IK position error", "m")
    max_rotation_error: float | None = metric("largest IK rotation error", "rad")
    unreachable_events: int = metric("times the pose became unreachable (the closest solution was used)")


@dataclass
class ModelErrorSummary(_Part):
    """How the simulated robot differed from the model the ERG and PD+g use (runs with a
    ``plant:`` section; without one the plant is the model). Torques per joint, RMS over the
    control ticks: what the plant's motors applied less what the model (M(q) q̈ + C(q, q̇) q̇ +
    g(q), Pinocchio's RNEA) needs for the same true motion (q̈ by difference of the true q̇);
    states per joint: what PD+g and the ERG measured less the true state."""

    effects: list[str] = info("the plant's effects that were on (none: the plant is the model)")
    torque_rms: list[float] = info("per joint: RMS of the applied torque less the model's for the motion", "Nm")
    max_torque_rms: float = metric(
        "largest per-joint RMS of the applied torque less the model's torque for the same motion", "Nm"
    )
    q_rms: list[float] = info("per joint: RMS of the measured q less the true q", "rad")
    max_q_rms: float = metric("largest per-joint RMS of the measured q less the true q", "rad")
    dq_rms: list[float] = info("per joint: RMS of the measured q̇ less the true q̇", "rad/s")
    max_dq_rms: float = metric("largest per-joint RMS of the measured q̇ less the true q̇", "rad/s")
    lost_packets: int = metric("torque commands that did not reach the robot (it kept its torque)")


@dataclass
class MinError(_Part):
    """The least distances between the references and the robot over a stretch of time, rad."""

    qr_q: float = metric("least ‖q_r − q‖: how close the robot came to the reference", "rad")
    qr_qv: float = metric("least ‖q_r − q_v‖: how close the applied reference came to the reference", "rad")


@dataclass
class WindowSummary(_Part):
    """Metrics between two times (``expect: windows``). "Violated" means some obstacle's
    constraint is violated on the true positions (a person's body part, a wall, ...); "held"
    means Δ = 0, so that q_v does not move."""

    start: float = field(metadata={"json": "from", "description": "window start", "unit": "s", "check": False})
    stop: float = field(metadata={"json": "to", "description": "window end", "unit": "s", "check": False})
    max_error: MaxError = metric("the largest reference errors in the window")
    min_clearance: dict[str, float | None] = metric(
        "least segment-model clearance in the window", "m", bound="min", keys="obstacles"
    )
    max_ee_speed: float = metric("largest end-effector speed in the window", "m/s")
    min_error: MinError = metric("the least reference errors in the window")
    max_ee_displacement: float = metric(
        "largest distance of the end effector from where it was at the window's start (it moved away)", "m"
    )
    min_dsm: float | None = metric("least Δ at the window's ERG ticks; null without one", bound="min")
    max_qv_drift: float = metric(
        "largest ‖q_v − q_v at the window's start‖: how far the applied reference moved (0: it stood still)", "rad"
    )
    min_reference_clearance: float | None = metric(
        "least segment-model clearance of the robot at the desired reference q_r to any obstacle, at the window's "
        "ERG ticks (below the obstacle's δ: q_r is not steady-state admissible); null without obstacles",
        "m",
        bound="min",
    )
    delta_zero_time_s: float = metric("time with Δ = 0 (q_v held) in the window", "s")
    longest_hold_s: float = metric("longest stretch of the window with Δ = 0 (q_v held)", "s")
    standstill_s: float = metric(
        "longest stretch of the window with q_v held and the end effector slower than 0.01 m/s (the robot "
        "at standstill)",
        "s",
    )
    violation_time_s: float = metric("time in the window with some obstacle's constraint violated", "s")
    hold_delay_s: float | None = metric(
        "time from the window's first violated tick until q_v is held (Δ = 0; 0 if it already was); null "
        "without a violation or if q_v is not held by the window's end",
        "s",
    )
    max_ee_speed_violated: float | None = metric(
        "largest end-effector speed while a constraint is violated in the window; null without a violation",
        "m/s",
    )


@dataclass
class Summary(_Part):
    """The numbers of one run (summary.json)."""

    scenario: str = info("the scenario's name")
    status: str = metric("how the run ended: completed, interrupted, failed, halted_by_reflex or timed_out")
    sim_time_s: float = info("simulated time", "s")
    wall_time_s: float = info("wall-clock time of the loop", "s")
    realtime_factor: float | None = info("simulated time per wall-clock time")
    max_violation: dict[str, float] = metric(
        "largest excess over a limit (τ on the commanded torque, Nm; joint range, rad; speeds, rad/s and m/s) "
        "or depth into an obstacle (segment model, m), on the true state at every control tick",
        keys="violations",
    )
    static_violation_time_s: float = metric(
        "time with some static obstacle violated (segment model, every control tick)", "s"
    )
    min_clearance: dict[str, float | None] = metric(
        "least segment-model clearance to the obstacle (true positions), every control tick",
        "m",
        bound="min",
        keys="obstacles",
    )
    min_mesh_clearance: dict[str, float | None] = metric(
        "least clearance of PyBullet's collision meshes to the obstacle, at the ERG rate",
        "m",
        bound="min",
        keys="obstacles",
    )
    min_perceived_clearance: dict[str, float | None] = metric(
        "least segment-model clearance to the body part as the ERG perceived it, at the ERG rate",
        "m",
        bound="min",
        keys="perceived",
    )
    min_dsm: float | None = metric("least Δ over the ERG ticks", bound="min")
    dsm_zero_fraction: float | None = metric("share of the ERG ticks with Δ = 0")
    delta_zero_time_s: float = metric("time with Δ = 0 (q_v held)", "s")
    max_speed_when_delta_zero: float = metric("largest end-effector speed while Δ = 0", "m/s")
    final_error: FinalError = metric("the reference errors at the end")
    max_error: MaxError = metric("the largest reference errors over the run")
    time_to_reach_s: float | None = metric(
        "time from the reference's last change until q comes, and stays, within 0.02 rad of the reference q_r "
        "(q at 100 Hz); null if q never gets there for good (stopped short, or still moving at the end)",
        "s",
    )
    reached: bool = info("whether q ends within 0.02 rad of the reference q_r and stays (time_to_reach_s not null)")
    time_to_settle_s: float | None = metric(
        "time from the reference's last change until q comes, and stays, within 0.02 rad of where q_v ends "
        "(the reference or the admissible configuration the ERG stopped at; the torque CBF: where q comes to "
        "rest); null if not settled by the end",
        "s",
    )
    end_short: EndShort | None = info("why a completed run ended short of its reference (null if it reached it)")
    max_ee_speed: float = metric("largest end-effector speed", "m/s")
    final_clearance: dict[str, float] = metric(
        "segment-model clearance to the obstacle in the final state", "m", bound="min", keys="obstacles"
    )
    erg_compute_ms: TickStats | None = info("wall time per ERG tick", "ms")
    kernel: str | None = info("the ERG kernel that computed the ticks: native or python (null without an ERG)")
    reflexes: list[dict[str, Any]] = metric("Franka's reflexes: kind, t (s), value, limit, joint")
    human: HumanSummary | None = metric("the people (runs with humans)")
    ik: IKSummary | None = metric("the pose reference's IK (runs with a pose reference)")
    model_error: ModelErrorSummary | None = metric(
        "how the simulated robot differed from the model (runs with a plant: section)"
    )
    windows: list[WindowSummary] | None = info("metrics per expect window")
    error: str | None = info("what ended a failed run")
    expectations: list[dict[str, Any]] = info("the checks of expect:")
    log: str | None = info("the run log's file name", default=None)

    _optional = ("human", "ik", "model_error", "windows", "error", "log")


# -- what expect: can name ---------------------------------------------------------------------

#: Metrics that ``expect:`` compares for equality rather than bounds.
EQUALITY_METRICS = ("status", "reflexes")


def _walk(cls: type, prefix: str = "") -> Iterator[tuple[str, dataclasses.Field]]:
    """(path, field) of every checkable leaf metric of dataclass ``cls``; keyed metrics end
    their path with ``.<keys>``."""
    for item in dataclasses.fields(cls):
        if not item.metadata.get("check", False):
            continue
        path = f"{prefix}{item.metadata.get('json', item.name)}"
        kind = _dataclass_of(item)
        if kind is not None and item.name not in ("windows",):
            yield from _walk(kind, f"{path}.")
        else:
            yield path, item


def _dataclass_of(item: dataclasses.Field) -> type | None:
    """The summary dataclass a field holds (also when optional), else None."""
    for candidate in (
        TickStats,
        FinalError,
        MaxError,
        MinError,
        HumanSummary,
        IKSummary,
        ModelErrorSummary,
        WindowSummary,
    ):
        if candidate.__name__ in str(item.type):
            return candidate
    return None


def _expand(path: str, item: dataclasses.Field, names: dict[str, Sequence[str]]) -> list[str]:
    keys = item.metadata["keys"]
    if keys is None:
        return [path]
    return [f"{path}.{name}" for name in dict.fromkeys(names[keys])]


def _names(
    obstacle_names: Sequence[str], perceived_names: Sequence[str], obstacle_kinds: Sequence[str]
) -> dict[str, Sequence[str]]:

    return {
        "obstacles": tuple(obstacle_names),
        "perceived": tuple(perceived_names),
        "violations": (*REFLEX_KINDS, *obstacle_kinds, *obstacle_names),
    }


def metric_paths(
    obstacle_names: Sequence[str] = (), perceived_names: Sequence[str] = (), obstacle_kinds: Sequence[str] = ()
) -> tuple[str, ...]:
    """Every path ``expect:`` accepts for a run with these obstacles (and people's body parts
    ``perceived_names``, also among ``obstacle_names``) of these kinds."""
    names = _names(obstacle_names, perceived_names, obstacle_kinds)
    return tuple(path for base, item in _walk(Summary) for path in _expand(base, item, names))


def window_metric_paths(obstacle_names: Sequence[str] = ()) -> tuple[str, ...]:
    """The metrics a window of ``expect: windows`` can check (paths inside one window)."""
    names = _names(obstacle_names, (), ())
    return tuple(path for base, item in _walk(WindowSummary) for path in _expand(base, item, names))


def _leaf(path: str) -> dataclasses.Field | None:
    """The declaration of a checkable path (windows.<i>.<metric> included)."""
    if path.startswith("windows."):
        parts = path.split(".", 2)
        return _leaf_in(WindowSummary, parts[2]) if len(parts) == 3 else None
    return _leaf_in(Summary, path)


def _leaf_in(cls: type, path: str) -> dataclasses.Field | None:
    for base, item in _walk(cls):
        if path == base or (item.metadata["keys"] is not None and path.startswith(f"{base}.")):
            return item
    return None


def is_lower_bound(check: str) -> bool:
    """Whether a bare number bounds ``check`` from below (clearances, Δ) rather than above."""
    item = _leaf(check)
    return item is not None and item.metadata["bound"] == "min"


def metric_help(obstacle_kinds: Sequence[str] = ()) -> list[tuple[str, str, str, str]]:
    """(path, unit, bound side, description) of every metric ``expect:`` can name, with
    ``<obstacle>``, ``<body part>`` and ``<kind or obstacle>`` standing for names."""

    placeholders = {"obstacles": "<obstacle>", "perceived": "<body part>", "violations": "<limit, kind or obstacle>"}
    names = f" (limits: {', '.join(REFLEX_KINDS)}; kinds, the worst obstacle of the kind: {', '.join(obstacle_kinds)})"
    rows = []
    for cls, prefix in ((Summary, ""), (WindowSummary, "windows.<i>.")):
        for base, item in _walk(cls):
            keys = item.metadata["keys"]
            path = prefix + base + (f".{placeholders[keys]}" if keys else "")
            description = item.metadata["description"] + (names if keys == "violations" else "")
            side = (
                "equals"
                if base in EQUALITY_METRICS
                else ("lower bound" if item.metadata["bound"] == "min" else "upper bound")
            )
            rows.append((path, item.metadata["unit"], side, description))
    return rows


def metrics_markdown(obstacle_kinds: Sequence[str]) -> str:
    """The metric list of the README (and of ``ergsim metrics --markdown``): one table row per
    metric ``expect:`` can name."""
    rows = metric_help(obstacle_kinds)
    return markdown_table(
        ("check", "unit", "a bare number is", "what"),
        ((f"`{path}`", unit or "–", side, description) for path, unit, side, description in rows),
    )


# -- a summary as one row (sweeps) ---------------------------------------------------------------

#: Columns of a summary's row that depend on the machine and the moment, not on the run.
TIMING_COLUMNS = (
    "wall_time_s",
    "realtime_factor",
    *(f"erg_compute_ms.{f.name}" for f in dataclasses.fields(TickStats)),
)
#: Summary fields a row leaves out: who the run was, and lists that a row summarises instead.
_NOT_IN_ROWS = ("scenario", "log", "expectations", "reflexes", "episodes")


#: Summary entries that are lists of names (EndShort's fields of type list[str]): one
#: comma-separated column each in a row ("" for none), so every row of a sweep has the same
#: columns whatever the lists' lengths.
NAME_LISTS = tuple(f"end_short.{name}" for name, kind in typing.get_type_hints(EndShort).items() if kind == list[str])


def flatten(summary: dict[str, Any]) -> dict[str, Any]:
    """A summary.json as one flat row: nested mappings as dotted columns (``max_violation.wall``,
    ``final_error.qr_q``, ``windows.0.max_error.qr_q``, ``human.violation_time_s``), with
    the lists of names of :data:`NAME_LISTS` as one comma-separated column each,
    ``reflexes`` as the comma-separated kinds of Franka's reflexes ("" for none),
    ``human.episodes`` as their count and ``expectations_failed`` the number of failed checks
    (None without checks); the scenario's name and the log's are left out."""
    row: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                if key not in _NOT_IN_ROWS:
                    walk(f"{prefix}{key}.", item)
                elif key == "episodes":
                    row[f"{prefix}episodes"] = len(item)
        elif prefix[:-1] in NAME_LISTS:
            row[prefix[:-1]] = ",".join(value)
        elif isinstance(value, list):
            for i, item in enumerate(value):
                walk(f"{prefix}{i}.", item)
        else:
            row[prefix[:-1]] = value

    walk("", summary)
    row["reflexes"] = ",".join(str(r.get("kind")) for r in summary.get("reflexes") or [])
    checks = summary.get("expectations") or []
    row["expectations_failed"] = sum(not c.get("passed") for c in checks) if checks else None
    return row


def column_unit(column: str) -> str:
    """The unit of a row column (:func:`flatten`) from the declarations: ``"m"`` for
    ``min_clearance.wall``, ``"Nm"`` for ``max_violation.torque``, ``""`` if it has none or is
    not a summary column."""

    parts = column.split(".")
    cls: type | None = Summary
    for i, part in enumerate(parts):
        if cls is None:
            return ""
        if cls is Summary and part == "windows" and i + 2 < len(parts):
            cls = WindowSummary
            parts[i + 1] = ""
            continue
        if part == "":
            continue
        fields = {f.metadata.get("json", f.name): f for f in dataclasses.fields(cls)}
        item = fields.get(part)
        if item is None:
            return ""
        if item.metadata.get("keys") == "violations" and i + 1 < len(parts):
            return REFLEX_UNITS.get(parts[i + 1], "m")
        kind = _dataclass_of(item)
        if kind is None or item.metadata.get("keys"):
            return item.metadata.get("unit", "")
        cls = kind
    return ""
