"""``expect:``, the checks of a run's summary: nested or dotted paths into summary.json.

``max_violation: {wall: 0.0005}`` and ``max_violation.wall: 0.0005`` are the same check; a
number bounds a metric on its side (:func:`ergsim.summary.is_lower_bound`), ``{min, max}`` on
both. The paths depend on the obstacles and people, so the semantic pass reads the checks.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Annotated, Any

import pydantic
from pydantic import PlainSerializer, PlainValidator

from ergsim.errors import excerpt
from ergsim.keys import KeyPath, Real, Spec, fail, fmt, key, show, spec, suggest, validate
from ergsim.obstacles import KINDS
from ergsim.scenario.errors import OVERRIDE_FILE, Report
from ergsim.sim.status import EVERY_REFLEX_KIND, STATUSES
from ergsim.summary import is_lower_bound, metric_paths, window_metric_paths


@dataclass(frozen=True)
class Expectation:
    """A check of one summary metric (``check``, a dotted path): bounds on a number, the value of
    ``status`` (``equals``; ``"none"`` for no reflex at all) or the kinds ``reflexes`` may be."""

    check: str
    min: float | None = None
    max: float | None = None
    equals: str | None = None
    any_of: tuple[str, ...] | None = None


class Expectations(tuple):
    """The checks of ``expect`` in file order (a tuple of :class:`Expectation`) and the mapping
    they were read from (``given``, written back into ``Scenario.resolved``)."""

    given: dict[str, Any]

    def __new__(cls, checks: tuple[Expectation, ...] = (), given: dict[str, Any] | None = None) -> Expectations:
        self = super().__new__(cls, checks)
        self.given = {} if given is None else given
        return self

    @property
    def windows(self) -> tuple[tuple[float, float], ...]:
        """The (from, to) times (s) of ``expect: windows:`` (valid by now)."""
        return tuple((float(w["from"]), float(w["to"])) for w in self.given.get("windows", []))


def _expectations(value: object) -> Expectations:
    if isinstance(value, Expectations):
        return value
    return Expectations() if value == {} else fail("expected the checks as the loader reads them")


Expect = Annotated[tuple[Expectation, ...], PlainValidator(_expectations), PlainSerializer(lambda e: e.given)]


def window_events(expect: Mapping[str, Any]) -> tuple[tuple[float, str], ...]:
    """The (time s, label) of every window of an ``expect`` mapping (as a scenario or its
    resolved document holds it) that names the event it checks with ``at`` (and ``label``)."""
    windows = expect.get("windows") if isinstance(expect, Mapping) else None
    return tuple(
        (float(w["at"]), str(w.get("label", ""))) for w in windows or () if isinstance(w, Mapping) and "at" in w
    )


@spec
class Bounds(Spec):
    """Both sides of a metric."""

    min: Real = key("the least value", None)
    max: Real = key("the greatest value", None)


def _reflex_kinds(kinds: object) -> tuple[str, ...]:
    if not isinstance(kinds, list) or not kinds:
        fail(f"expected a non-empty list of reflex kinds, got {show(kinds)}")
    return tuple(kinds)  # type: ignore[arg-type]


def _reflex_kind(kind: object) -> str:
    if kind not in EVERY_REFLEX_KIND:
        fail(f"unknown reflex kind {show(kind)}{suggest(str(kind), EVERY_REFLEX_KIND)}")
    return kind  # type: ignore[return-value]


@spec
class Reflexes(Spec):
    """The reflexes a run may have."""

    any_of: Annotated[
        tuple[Annotated[str, PlainValidator(_reflex_kind)], ...], pydantic.BeforeValidator(_reflex_kinds)
    ] = key("Franka's reflex kinds, at least one of which is to happen")


def _text(value: object) -> str:
    return value if isinstance(value, str) else fail(f"expected a text, got {show(value)}")


@spec
class Window(Spec):
    """Checks of metrics measured between ``from`` and ``to`` (s); ``at`` and ``label`` name the
    event it checks (``ergsim plot --events`` draws them)."""

    start: Real = key("s, where the window starts", alias="from")
    end: Real = key("s, where it ends", alias="to")
    at: Real = key("s, the time of the event it checks", None)
    label: Annotated[str, PlainValidator(_text)] = key("the event's name", None)


WINDOW_KEYS = ("from", "to", "at", "label")


class Reader:
    """Reads one ``expect`` mapping against the metrics a scenario has (its obstacles and people),
    reporting each problem at its key path. ``names_failed``: an obstacle or a person was rejected,
    so a check of an unknown one may be unknown only because of that (and is not reported)."""

    def __init__(
        self, report: Report, obstacle_names: tuple[str, ...], perceived: tuple[str, ...], names_failed: bool
    ) -> None:
        self.report = report
        self.error = report.error
        self.metrics = metric_paths(obstacle_names, perceived, tuple(KINDS))
        self.window_metrics = window_metric_paths(obstacle_names)
        self.names_failed = names_failed

    def read(self, path: KeyPath, expect: object) -> Expectations | None:
        if not isinstance(expect, dict):
            self.error(path, f"expected a mapping, got {show(expect)}")
            return None
        return Expectations(tuple(self.checks(path, expect, self.metrics, ("windows",))), expect)

    def value(self, annotation: Any, path: KeyPath, value: object, what: str = "") -> Any:
        valid, found = validate(annotation, value)
        for where, message, _ in found:
            self.error((*path, *where), message + what)
        return valid

    def windows(self, here: KeyPath, windows: object) -> list[Expectation]:
        if not isinstance(windows, list):
            self.error(here, f"expected a list of windows {{from: t0, to: t1, <checks>}}, got {show(windows)}")
            return []
        out: list[Expectation] = []
        for i, window in enumerate(windows):
            where = (*here, i)
            if not isinstance(window, dict):
                self.error(where, f"expected a mapping, got {show(window)}")
                continue
            times = self.value(Window, where, {k: v for k, v in window.items() if k in WINDOW_KEYS})
            if times is not None and not times.end > times.start:
                self.error((*where, "to"), f"must be after from ({fmt(times.start)} s), got {fmt(times.end)}")
            inner = self.checks(where, window, self.window_metrics, WINDOW_KEYS, noun="window check")
            out.extend(replace(e, check=f"windows.{i}.{e.check}") for e in inner)
        return out

    def checks(
        self,
        here: KeyPath,
        checks: Mapping[str, Any],
        metrics: tuple[str, ...],
        special: tuple[str, ...],
        noun: str = "check",
    ) -> list[Expectation]:
        """The checks of ``checks`` (at ``here``), nested or dotted paths into ``metrics``, in file
        order; a check given twice (in two spellings) is an error. ``special``: keys that are not
        checks (``windows``, read here; a window's times, read by the caller)."""
        prefixes = sorted({m.rsplit(".", 1)[0] for m in metrics if "." in m})
        found: dict[str, KeyPath] = {}
        out: list[Expectation] = []

        def walk(prefix: str, mapping: Mapping[str, Any], where: KeyPath) -> None:
            for name, value in mapping.items():
                at = (*where, name)
                check = f"{prefix}.{name}" if prefix else str(name)
                if not prefix and check in special:
                    out.extend(self.windows(at, value) if check == "windows" else ())
                elif check in found:
                    self.error(at, self.given_twice(check, here, found[check], at))
                elif check in metrics:
                    found[check] = at
                    expectation = self.expectation(at, check, value)
                    if expectation is not None:
                        out.append(expectation)
                elif check in prefixes and isinstance(value, dict):
                    walk(check, value, at)
                elif check in prefixes:
                    example = next(m for m in metrics if m.startswith(f"{check}.")).removeprefix(f"{check}.")
                    expected = f"expected a mapping of checks under {excerpt(check)} (e.g. {{{example}: ...}})"
                    self.error(at, f"{expected}, got {show(value)}")
                else:
                    head = prefix or check.rpartition(".")[0]
                    under = [m for m in metrics if m.startswith(f"{head}.")]
                    tops = [*dict.fromkeys(m.split(".", 1)[0] for m in (*metrics, *prefixes)), *special]
                    if prefix:
                        hint = suggest(str(name), [m.removeprefix(f"{head}.") for m in under])
                    else:
                        hint = suggest(check, under if head in prefixes else tops)
                    if not (self.names_failed and _names_an_obstacle(check)):
                        self.error(at, f"unknown {noun} {excerpt(check)}{hint}")

        walk("", checks, here)
        return out

    def expectation(self, here: KeyPath, check: str, value: object) -> Expectation | None:
        """One leaf of ``expect``; None (and a reported error) if malformed."""
        if check == "status":
            if isinstance(value, str) and value in STATUSES:
                return Expectation(check, equals=value)
            self.error(here, f"must be one of {', '.join(STATUSES)}, got {show(value)}")
            return None
        if check == "reflexes":
            if value == "none":
                return Expectation("reflexes", equals="none")
            if not isinstance(value, dict):
                self.error(here, f"expected none or {{any_of: [kinds]}}, got {show(value)}")
                return None
            reflexes = self.value(Reflexes, here, value)
            return None if reflexes is None else Expectation("reflexes", any_of=reflexes.any_of)
        if isinstance(value, dict):
            self.value(Bounds, here, {k: v for k, v in value.items() if k not in ("min", "max")})
            bounds = self.value(Bounds, here, {k: v for k, v in value.items() if k in ("min", "max")})
            if bounds is None:
                return None
            if bounds.min is None and bounds.max is None:
                self.error(here, "expected a bound: a number or a mapping {min: ..., max: ...}")
            elif bounds.min is not None and bounds.max is not None and bounds.min > bounds.max:
                self.error(here, f"min ({fmt(bounds.min)}) must not exceed max ({fmt(bounds.max)})")
            else:
                return Expectation(check, min=bounds.min, max=bounds.max)
            return None
        bound = self.value(Real, here, value, " (or a mapping {min: ..., max: ...})")
        if bound is None:
            return None
        return Expectation(check, min=bound) if is_lower_bound(check) else Expectation(check, max=bound)

    def given_twice(self, check: str, root: KeyPath, first: KeyPath, second: KeyPath) -> str:
        """The message for ``check`` given at ``first`` and again at ``second``, both spellings shown."""
        file, line = self.report.where(first)
        if file == OVERRIDE_FILE:
            place = " in --set"
        elif file is not None and file != self.report.where(second)[0]:
            place = f" in {file}" if line is None else f" at {file}:{line}"
        else:
            place = "" if line is None else f" on line {line}"
        again, before = _spelling(second[len(root) :]), _spelling(first[len(root) :])
        return f"check {excerpt(check)} is given twice: as {again} and{place} as {before}"


def _spelling(keys: KeyPath) -> str:
    """``("max_error", "qr_q")`` -> ``max_error: {qr_q: ...}``; ``("max_error.qr_q",)`` -> ``max_error.qr_q: ...``."""
    written = "..."
    for part in reversed(keys[1:]):
        written = f"{{{part}: {written}}}"
    return f"{keys[0]}: {written}"


_PLACEHOLDER = "\0"


@functools.cache
def _named_metrics() -> tuple[tuple[str, ...], ...]:
    """The metric paths (split at the dots) that exist only for a scenario with obstacles or
    people, a name's place in them marked with a placeholder."""
    named, person = f"{_PLACEHOLDER}obstacle", f"{_PLACEHOLDER}person"
    without = set(metric_paths((), (), tuple(KINDS))) | set(window_metric_paths(()))
    with_names = (*metric_paths((named, person), (person,), tuple(KINDS)), *window_metric_paths((named,)))
    return tuple(tuple(path.split(".")) for path in with_names if path not in without)


def _names_an_obstacle(check: str) -> bool:
    """Whether ``check`` has the shape of a check of an obstacle or a person (``min_clearance.wall``)."""
    parts = check.split(".")
    return any(
        len(parts) <= len(path) and all(a == b or b.startswith(_PLACEHOLDER) for a, b in zip(parts, path, strict=False))
        for path in _named_metrics()
    )
