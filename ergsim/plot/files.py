"""Drawing the figures of run logs into files: :func:`plot_logs` (behind ``ergsim plot``)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from ergsim.errors import ParameterError
from ergsim.keys import suggest
from ergsim.log import read_log
from ergsim.plot.data import NothingToPlot
from ergsim.plot.figures import FIGURES, prepare
from ergsim.plot.style import DPI

FORMATS = ("png", "svg", "pdf")

# Reproducible files: no creation dates in SVG and PDF.
_METADATA = {"png": {"Software": "ergsim"}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}


class PlotResult(list):
    """The paths written by :func:`plot_logs` (a ``list[Path]``, in :data:`FIGURES` order).

    Attributes:
        skipped: figure name → why it was not drawn (nothing to show for the given logs,
            e.g. ``dsm`` for an ERG-off run or ``clearances`` without obstacles).
        out_dir: the folder the figures were written to.
    """

    def __init__(self, paths: Sequence[Path] = (), skipped: dict[str, str] | None = None, out_dir: Path | None = None):
        super().__init__(paths)
        self.skipped: dict[str, str] = dict(skipped or {})
        self.out_dir = out_dir


def _check_figures(figures: Sequence[str] | None) -> list[str]:
    if figures is None:
        return list(FIGURES)
    if isinstance(figures, str):
        figures = [figures]
    unknown = [name for name in figures if name not in FIGURES]
    if unknown:
        raise ParameterError("figures", f"unknown figure {unknown[0]!r}{suggest(unknown[0], list(FIGURES))}")
    return list(dict.fromkeys(figures))


def plot_logs(
    paths: Sequence[Path | str],
    out_dir: Path | str | None = None,
    fmt: str = "png",
    figures: Sequence[str] | None = None,
    dpi: int | None = None,
    events: bool = False,
) -> PlotResult:
    """Read every log, draw each figure (overlaying the logs) and save it as ``<figure>.<fmt>``.

    Args:
        paths: the run logs (``.mcap``; a truncated one is plotted as far as it goes).
        out_dir: where to write; default a ``figures/`` folder next to the first log.
        fmt: ``png`` (120 dpi), ``svg`` or ``pdf``.
        figures: names from :data:`ergsim.plot.FIGURES` (default: all, in that order).
        dpi: resolution of png files (default 120); smaller files for documents.
        events: draw the events the scenarios' ``expect: windows`` name (``at``, ``label``) as
            labelled vertical lines on every time axis.

    Returns:
        The written paths, as a :class:`PlotResult` whose ``skipped`` names the figures that had
        nothing to show and why. Each file is written to a temporary name and renamed, so a
        figure that fails halfway leaves no file that looks complete.

    Raises:
        ParameterError: no log given, an unknown format or figure name.
        LogError: a log is missing, empty or not a readable MCAP file (the message names it).
    """
    if fmt not in FORMATS:
        raise ParameterError("fmt", f"unknown figure format {fmt!r}; expected one of {', '.join(FORMATS)}")
    names = _check_figures(figures)
    if dpi is not None and (isinstance(dpi, bool) or not isinstance(dpi, int) or not 20 <= dpi <= 600):
        raise ParameterError("dpi", f"must be a whole number from 20 to 600, got {dpi!r}")
    paths = [Path(p) for p in ([paths] if isinstance(paths, str | Path) else paths)]
    if not paths:
        raise ParameterError("paths", "no run log given")
    logs = prepare([read_log(path) for path in paths], events=events)
    directory = Path(out_dir) if out_dir is not None else paths[0].parent / "figures"
    result = PlotResult(out_dir=directory)
    for name in names:
        try:
            figure = FIGURES[name](logs)
        except NothingToPlot as exc:
            result.skipped[name] = str(exc)
            continue
        result.append(save_figure(figure, directory, name, fmt, dpi))
    return result


def save_figure(figure, directory: Path, name: str, fmt: str, dpi: int | None) -> Path:
    """Write ``figure`` as ``directory/<name>.<fmt>`` (through a temporary name, so a figure
    that fails halfway leaves no file that looks complete) and clear it."""
    directory.mkdir(parents=True, exist_ok=True)
    target = directory / f"{name}.{fmt}"
    partial = directory / f".{name}.partial.{fmt}"
    try:
        figure.savefig(partial, format=fmt, dpi=dpi or DPI, metadata=_METADATA[fmt])
        os.replace(partial, target)
    finally:
        partial.unlink(missing_ok=True)
        figure.clear()
    return target
