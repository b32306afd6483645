"""Figures of a sweep's rows: a metric against one axis (a line per value of a second axis), or
a heatmap over two axes. Units come from the declarations: the scenario key's (its description)
for an axis, the summary metric's for a metric.

Axes that vary but are neither plotted nor fixed (``where``) are summarised: the line is the
median over them and a band spans their least and largest value; the title says so.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ergsim.errors import ParameterError
from ergsim.keys import key_unit
from ergsim.plot.files import save_figure
from ergsim.plot.style import LABEL_SIZE, TITLE_SIZE, colour, new_figure, style_axes
from ergsim.scenario import ScenarioError
from ergsim.scenario.loader import parse_key_path
from ergsim.scenario.schema import Document
from ergsim.summary import column_unit

FAILED = ("failed", "timed_out", "interrupted")


def axis_unit(column: str) -> str:
    """The unit of a sweep axis (a scenario key path) or of a metric column; "" if none."""

    unit = column_unit(column)
    if unit:
        return unit
    try:
        return key_unit(Document, parse_key_path(column))
    except ScenarioError:
        return ""


def label(column: str) -> str:
    unit = axis_unit(column)
    return f"{column} ({unit})" if unit else column


def _value(value: Any) -> Any:
    """A cell as an axis value: lists and mappings as their JSON text."""
    return json.dumps(value) if isinstance(value, list | dict) else value


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _matches(row: Mapping[str, Any], where: Mapping[str, Any]) -> bool:
    return all(_value(row.get(key)) == _value(value) for key, value in where.items())


def _positions(values: Sequence[Any]) -> tuple[list[float], list[str] | None]:
    """Axis positions of ``values`` (in first-seen order): numbers as they are, other values as
    0, 1, 2, ... with their text as tick labels."""
    distinct = list(dict.fromkeys(values))
    if all(_is_number(v) for v in distinct):
        return [float(v) for v in distinct], None
    return [float(i) for i in range(len(distinct))], [str(v) for v in distinct]


def _filename(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")


def plot_sweep(
    rows: Sequence[dict[str, Any]],
    axes: Sequence[str],
    metrics: Sequence[str],
    output: Path,
    *,
    x: str | None = None,
    by: str | None = None,
    where: Mapping[str, Any] | None = None,
    heatmap: bool = False,
    title: str = "",  # the sweep's name: headings read "<title>: <metric>"
    fmt: str = "png",
    dpi: int | None = None,
) -> list[Path]:
    """Draw each of ``metrics`` against the axis ``x`` (default: the first of ``axes``), one line
    per value of ``by`` (default: the second axis, if any), or as a heatmap over ``x`` and ``by``;
    only the rows matching ``where`` (axis: value). Returns the files written to ``output``.

    Raises:
        ParameterError: an axis or metric the rows do not have, no metric, or no row to plot.
    """

    where = dict(where or {})
    columns = set().union(*(row.keys() for row in rows)) if rows else set()
    x = x or (axes[0] if axes else None)
    if by is None and len(axes) > 1:
        by = next((a for a in axes if a != x and a not in where), None)
    for name, what in ((x, "--x"), (by, "--by"), *((k, "--where") for k in where)):
        if name is not None and name not in columns:
            raise ParameterError(what, f"the rows have no column {name!r}; axes: {', '.join(axes)}")
    if x is None:
        raise ParameterError("--x", "the sweep has no axis to plot against")
    if not metrics:
        raise ParameterError("--y", "no metric to plot: name one with --y (a column of the rows)")
    for metric in metrics:
        if metric not in columns:
            raise ParameterError("--y", f"the rows have no column {metric!r}")
    if heatmap and by is None:
        raise ParameterError("--heatmap", "a heatmap needs two axes: --x and --by")
    chosen = [row for row in rows if _matches(row, where)]
    if not chosen:
        raise ParameterError("--where", "no row matches")
    others = [a for a in axes if a not in (x, by) and a not in where and len({_value(r.get(a)) for r in chosen}) > 1]
    note = f"median over {', '.join(others)} (band: least to largest)" if others else ""
    fixed = ", ".join(f"{k} = {v}" for k, v in where.items())
    written = []
    for metric in metrics:
        figure = (_heatmap if heatmap else _lines)(chosen, x, by, metric, bool(others))
        subtitle = "; ".join(part for part in (fixed, note, left_out(chosen, metric)) if part)
        heading = f"{title}: {metric}" if title else metric
        figure.suptitle("\n".join(p for p in (heading, subtitle) if p), fontsize=TITLE_SIZE)
        kind = "heatmap" if heatmap else "vs"
        name = _filename(f"{metric}_{kind}_{x}" + (f"_by_{by}" if by else ""))
        written.append(save_figure(figure, output, name, fmt, dpi))
    return written


def left_out(rows: Sequence[dict[str, Any]], metric: str) -> str:
    """What a figure of ``metric`` leaves out of ``rows``: the cases that did not finish (failed,
    timed out, interrupted) and those whose value is null (a time to reach that was never
    reached, a metric the case does not have); "" if none."""
    failed = sum(row.get("status") in FAILED for row in rows)
    empty = sum(row.get("status") not in FAILED and not _is_number(row.get(metric)) for row in rows)
    if not failed and not empty:
        return ""
    parts = [f"{failed} did not finish" if failed else "", f"{empty} without a value" if empty else ""]
    return f"left out: {failed + empty} of {len(rows)} cases ({', '.join(p for p in parts if p)})"


def _series(rows: Sequence[dict[str, Any]], x: str, metric: str) -> tuple[list[Any], dict[Any, list[float]]]:
    xs = list(dict.fromkeys(_value(r.get(x)) for r in rows))
    values: dict[Any, list[float]] = {v: [] for v in xs}
    for row in rows:
        y = row.get(metric)
        if row.get("status") not in FAILED and _is_number(y):
            values[_value(row.get(x))].append(float(y))
    return xs, values


def _lines(rows: Sequence[dict[str, Any]], x: str, by: str | None, metric: str, banded: bool):
    figure = new_figure(6.4, 4.0)
    ax = figure.add_subplot()
    style_axes(ax)
    groups = list(dict.fromkeys(_value(r.get(by)) for r in rows)) if by else [None]
    ticks = None
    drawn = 0
    for i, group in enumerate(groups):
        members = [r for r in rows if by is None or _value(r.get(by)) == group]
        xs, values = _series(members, x, metric)
        positions, ticks = _positions(xs)
        kept = [(p, v) for p, v in zip(positions, (values[k] for k in xs), strict=True) if v]
        if not kept:
            continue
        px = [p for p, _ in kept]
        median = [float(np.median(v)) for _, v in kept]
        name = f"{by} = {group}" if by else metric
        ax.plot(px, median, marker="o", markersize=3.5, linewidth=1.4, color=colour(i), label=name)
        drawn += 1
        if banded:
            low, high = [min(v) for _, v in kept], [max(v) for _, v in kept]
            ax.fill_between(px, low, high, color=colour(i), alpha=0.18, linewidth=0)
    if ticks is not None:
        ax.set_xticks(range(len(ticks)), ticks, rotation=20)
    ax.set_xlabel(label(x), fontsize=LABEL_SIZE)
    ax.set_ylabel(label(metric), fontsize=LABEL_SIZE)
    if not drawn:
        ax.text(0.5, 0.5, "no finite value in any row", ha="center", va="center", transform=ax.transAxes)
    if by and drawn:
        figure.legend(loc="outside lower center", ncols=min(len(groups), 4), fontsize=LABEL_SIZE, frameon=False)
    return figure


def _heatmap(rows: Sequence[dict[str, Any]], x: str, by: str | None, metric: str, banded: bool):
    assert by is not None
    xs = list(dict.fromkeys(_value(r.get(x)) for r in rows))
    ys = list(dict.fromkeys(_value(r.get(by)) for r in rows))
    grid = np.full((len(ys), len(xs)), np.nan)
    for i, yv in enumerate(ys):
        _, values = _series([r for r in rows if _value(r.get(by)) == yv], x, metric)
        for j, xv in enumerate(xs):
            if values.get(xv):
                grid[i, j] = float(np.median(values[xv]))
    figure = new_figure(6.4, 1.6 + 0.45 * len(ys))
    ax = figure.add_subplot()
    image = ax.imshow(grid, aspect="auto", origin="lower", cmap="viridis")
    ax.set_xticks(range(len(xs)), [f"{v:.3g}" if _is_number(v) else str(v) for v in xs], rotation=30)
    ax.set_yticks(range(len(ys)), [f"{v:.3g}" if _is_number(v) else str(v) for v in ys])
    ax.tick_params(labelsize=LABEL_SIZE - 1)
    for (i, j), value in np.ndenumerate(grid):
        if np.isfinite(value):
            ax.text(j, i, f"{value:.3g}", ha="center", va="center", fontsize=6.5, color="white")
    ax.set_xlabel(label(x), fontsize=LABEL_SIZE)
    ax.set_ylabel(label(by), fontsize=LABEL_SIZE)
    bar = figure.colorbar(image, ax=ax)
    bar.set_label(label(metric) + (" (median)" if banded else ""), fontsize=LABEL_SIZE)
    return figure
