"""Markdown tables, built in one place: every table ergsim writes (bench, campaigns, compare,
sweeps, the metric list) is a header row, a ``| --- |`` rule and one row per record."""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def markdown_row(cells: Iterable[object]) -> str:
    """``| a | b |``: each cell as ``str`` gives it."""
    return "| " + " | ".join(str(cell) for cell in cells) + " |"


def markdown_lines(columns: Sequence[object], rows: Iterable[Iterable[object]] = ()) -> list[str]:
    """A Markdown table's lines: the header, the rule, one line per row."""
    return [markdown_row(columns), "|" + " --- |" * len(columns), *(markdown_row(row) for row in rows)]


def markdown_table(columns: Sequence[object], rows: Iterable[Iterable[object]] = ()) -> str:
    """A Markdown table as one string (lines joined by newlines, no trailing newline)."""
    return "\n".join(markdown_lines(columns, rows))
