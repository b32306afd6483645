"""Problems found in a scenario, where they were found, and the error that carries them."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ergsim.errors import ErgsimError, shorten
from ergsim.keys import KeyPath, plural

Location = tuple[str | None, int | None]
"""(file, 1-based line) where a key was set; the file is ``"--set"`` for command-line overrides."""

Locations = dict[KeyPath, Location]

OVERRIDE_FILE = "--set"

#: The most problems a report prints for one file (a screenful), the rest counted.
MAX_PROBLEMS = 20
#: The longest line a report prints, in characters (the values in it are excerpts already).
MAX_LINE = 400


def format_key(path: Sequence[str | int]) -> str:
    """``("obstacles", "walls", 0, "d")`` -> ``"obstacles.walls[0].d"``, each key cut at 60 characters."""
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else f".{shorten(str(part))}" if text else shorten(str(part))
    return text


@dataclass(frozen=True)
class Problem:
    """One thing wrong (or suspicious: a warning) in a scenario: the file that set the key (the
    one that gave the final value; ``"--set"``; None if unknown), its 1-based line, the key
    (:func:`format_key`; empty for a whole file) and what is wrong, e.g. ``"must be > 0, got -0.1"``."""

    file: str | None
    line: int | None
    key: str
    message: str
    severity: str = "error"

    def __str__(self) -> str:
        """``"scenarios/x.yaml:12: obstacles.walls[0].zeta: must exceed ..."`` (callers prefix the severity)."""
        if self.file is None:
            place = None if self.line is None else f"line {self.line}"
        else:
            place = self.file if self.line is None else f"{self.file}:{self.line}"
        return ": ".join(part for part in (place, self.key or None, self.message) if part is not None)


class ScenarioError(ErgsimError):
    """A scenario could not be read or is invalid: every error found (``problems``, one per line
    of ``str()``) and the warnings found on the way (they alone never raise)."""

    def __init__(self, problems: Iterable[Problem], warnings: Iterable[Problem] = ()) -> None:
        self.problems: list[Problem] = list(problems)
        self.warnings: list[Problem] = list(warnings)
        super().__init__("\n".join(str(problem) for problem in self.problems))


class Report:
    """Collects problems, each citing where its key was set (``locations``) or else its nearest
    located ancestor (a missing key, a default)."""

    def __init__(self, locations: Locations | None = None) -> None:
        self.locations: Locations = {} if locations is None else locations
        self.problems: list[Problem] = []

    def where(self, path: KeyPath) -> Location:
        """(file, line) of ``path`` or of its nearest located ancestor."""
        located = (self.locations[path[:end]] for end in range(len(path), -1, -1) if path[:end] in self.locations)
        return next(located, (None, None))

    def error(self, path: KeyPath, message: str, severity: str = "error") -> None:
        self.problems.append(Problem(*self.where(path), format_key(path), message, severity))

    def warning(self, path: KeyPath, message: str) -> None:
        self.error(path, message, "warning")

    @property
    def errors(self) -> list[Problem]:
        return [problem for problem in self.problems if problem.severity == "error"]

    @property
    def warnings(self) -> list[Problem]:
        return [problem for problem in self.problems if problem.severity != "error"]

    def raise_if_errors(self) -> None:
        """Raise :class:`ScenarioError` with every error collected so far, if there is any."""
        if self.errors:
            raise ScenarioError(in_file_order(self.errors), in_file_order(self.warnings))


def in_file_order(problems: list[Problem]) -> list[Problem]:
    """Problems grouped by file (in order of first appearance, ``--set`` last), by line within a file."""
    files = list(dict.fromkeys([*(p.file for p in problems if p.file != OVERRIDE_FILE), OVERRIDE_FILE]))
    return sorted(problems, key=lambda p: (files.index(p.file), -1 if p.line is None else p.line))


def bounded(problems: Sequence[Problem], limit: int = MAX_PROBLEMS) -> list[Problem]:
    """At most ``limit`` problems, the last one saying how many more were left out."""
    if len(problems) <= limit:
        return list(problems)
    more = len(problems) - limit
    return [*problems[:limit], Problem(None, None, "", f"... and {plural(more, 'more problem')}")]


def report_lines(problems: Sequence[Problem], warnings: Sequence[Problem] = (), limit: int = MAX_PROBLEMS) -> list[str]:
    """What a command prints for one file: ``error:`` then ``warning:`` lines, at most ``limit`` of
    at most :data:`MAX_LINE` characters, then ``... and 9653 more errors and 2 warnings not shown``."""
    lines = [f"error: {problem}" for problem in problems] + [f"warning: {warning}" for warning in warnings]
    shown = [line if len(line) <= MAX_LINE else line[:MAX_LINE] + "…" for line in lines[:limit]]
    errors_left = max(0, len(problems) - limit)
    warnings_left = len(lines) - limit - errors_left if len(lines) > limit else 0
    parts = [plural(n, noun) for n, noun in ((errors_left, "more error"), (warnings_left, "warning")) if n]
    if parts:
        shown.append(f"{'error' if errors_left else 'warning'}: ... and {' and '.join(parts)} not shown")
    return shown
