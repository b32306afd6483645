"""A sweep's output folder: its rows as JSON lines and Parquet, its kept logs, its manifest.

``OUTPUT/<sweep name>/``:

- ``rows.jsonl``: one JSON line per finished case, appended (and flushed) as cases finish, so
  an interrupted sweep keeps every finished row; rewritten in case order at the end;
- ``rows.parquet``: the same rows in case order (pyarrow), written when the sweep ends;
- ``logs/<case name>/``: the MCAP log and summary.json of each case the ``logs`` policy keeps;
- ``sweep.json``: what ran (sweep file, size, executor, ergsim version) and how it ended;
- ``table.md``: the printed table.

A row is ``case`` (its index), the parameter columns, then the case's row
(:func:`ergsim.sweep.runner.run_case`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from ergsim import files, tables
from ergsim.summary import column_unit
from ergsim.sweep.cases import Case
from ergsim.sweep.runner import CaseResult

ROWS = "rows.jsonl"
PARQUET = "rows.parquet"
MANIFEST = "sweep.json"
#: Statuses of rows a resumed sweep keeps; other rows (failed, interrupted) run again.
KEPT_ON_RESUME = ("completed", "halted_by_reflex", "timed_out")


def make_row(case: Case, result: CaseResult) -> dict[str, Any]:
    """The row of a finished case: its index, its parameters, what it measured."""
    return {"case": case.index, **case.params, **result.row}


def _key(row: dict[str, Any], parameters: Sequence[str]) -> tuple[int, str]:
    return int(row["case"]), json.dumps({k: row.get(k) for k in parameters}, sort_keys=True, default=str)


def resumable_rows(directory: Path, cases: Sequence[Case]) -> dict[int, dict[str, Any]]:
    """The finished rows in ``directory``'s rows.jsonl that belong to ``cases`` (same index and
    parameters), by case index. Lines that do not parse (a write cut short) and rows that failed
    or were interrupted are dropped: those cases run again."""
    path = directory / ROWS
    if not path.exists():
        return {}
    wanted = {case.key(): case for case in cases}
    kept: dict[int, dict[str, Any]] = {}
    for line in files.read_text(path, "rows").splitlines():
        try:
            row = json.loads(line)
        except ValueError:
            continue
        if not isinstance(row, dict) or "case" not in row:
            continue
        case = wanted.get(_key(row, list(cases[0].params) if cases else []))
        if case is not None and row.get("status") in KEPT_ON_RESUME:
            kept[case.index] = row
    return kept


class RowSink:
    """Appends rows to rows.jsonl as they come (flushed each time) and keeps them."""

    def __init__(self, directory: Path, kept: dict[int, dict[str, Any]]) -> None:
        self.directory = directory
        self.rows: dict[int, dict[str, Any]] = dict(kept)
        self._file = (directory / ROWS).open("w", encoding="utf-8")
        for row in kept.values():
            self._write(row)

    def _write(self, row: dict[str, Any]) -> None:
        self._file.write(json.dumps(_json_safe(row)) + "\n")
        self._file.flush()

    def add(self, case: Case, result: CaseResult) -> dict[str, Any]:
        row = make_row(case, result)
        if case.index in self.rows:  # a retried case that had finished after all: keep one row
            return self.rows[case.index]
        self.rows[case.index] = row
        self._write(row)
        if result.log is not None:
            folder = self.directory / "logs" / case.name
            folder.mkdir(parents=True, exist_ok=True)
            (folder / f"{case.name}.mcap").write_bytes(result.log)
            (folder / "summary.json").write_text(json.dumps(_json_safe(result.summary), indent=2) + "\n")
        return row

    def close(self) -> None:
        self._file.close()

    def finish(self) -> list[dict[str, Any]]:
        """Rewrite rows.jsonl in case order and write rows.parquet; the rows in case order."""
        self.close()
        rows = [self.rows[index] for index in sorted(self.rows)]
        with (self.directory / ROWS).open("w", encoding="utf-8") as out:
            for row in rows:
                out.write(json.dumps(_json_safe(row)) + "\n")
        write_parquet(self.directory / PARQUET, rows)
        return rows


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    return value


def _columns(rows: Iterable[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(key for row in rows for key in row))


def parquet_columns(rows: Sequence[dict[str, Any]]) -> dict[str, list[Any]]:
    """Rows as typed columns: a column of numbers stays numbers (ints with floats become
    floats), of booleans booleans, of strings strings; a column holding lists or mappings, or
    values of several kinds, becomes the JSON text of each value (a parameter such as
    ``erg.terminal: [energy, clearance]``)."""
    out: dict[str, list[Any]] = {}
    for name in _columns(rows):
        values = [_json_safe(row.get(name)) for row in rows]
        kinds = {_kind(v) for v in values if v is not None}
        if kinds <= {"int"}:
            out[name] = values
        elif kinds <= {"int", "float"}:
            out[name] = [None if v is None else float(v) for v in values]
        elif len(kinds) == 1 and kinds < {"bool", "str"}:
            out[name] = values
        else:
            out[name] = [None if v is None else (v if isinstance(v, str) else json.dumps(v)) for v in values]
    return out


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "str"
    return "other"


def write_parquet(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    # deferred: pyarrow (heavy) loads only to write or read Parquet
    import pyarrow as pa

    # deferred: pyarrow (heavy) loads only to read Parquet
    import pyarrow.parquet as pq

    columns = parquet_columns(rows)
    table = pa.table({name: pa.array(values) for name, values in columns.items()}) if rows else pa.table({})
    partial = path.with_name(path.name + ".partial")
    pq.write_table(table, partial)
    partial.replace(path)


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of a sweep: its folder, its rows.parquet or its rows.jsonl (FileRefused if not
    a regular file of at most ``files.LIMITS["rows"]`` bytes)."""
    path = Path(path)
    if path.is_dir():
        path = path / PARQUET if (path / PARQUET).exists() else path / ROWS
    if path.suffix == ".parquet":
        # deferred: pyarrow (heavy) loads only to read Parquet
        import pyarrow.parquet as pq

        files.check_file(path, "rows")
        return pq.read_table(path).to_pylist()
    return [json.loads(line) for line in files.read_text(path, "rows").splitlines() if line.strip()]


def write_manifest(directory: Path, data: dict[str, Any]) -> None:
    path = directory / MANIFEST
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(_json_safe(data), indent=2) + "\n", encoding="utf-8")
    partial.replace(path)


def read_manifest(directory: Path) -> dict[str, Any] | None:
    path = Path(directory) / MANIFEST
    if not path.exists():
        return None
    try:
        return json.loads(files.read_text(path, "rows"))
    except ValueError:
        return None


def default_columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The metrics a table shows when the sweep names none: the least clearance to each
    obstacle, the time to reach, the share of Δ = 0 and the largest limit excesses."""
    present = _columns(rows)
    wanted = [c for c in present if c.startswith("min_clearance.")]
    wanted += [c for c in ("time_to_reach_s", "dsm_zero_fraction") if c in present]
    return wanted


def markdown_table(rows: Sequence[dict[str, Any]], parameters: Sequence[str], metrics: Sequence[str]) -> str:
    """One line per row: the case, its parameters, its status and ``metrics`` (with units in
    the header)."""

    def header(name: str) -> str:
        unit = column_unit(name)
        return f"{name} ({unit})" if unit else name

    columns = ["case", *parameters, "status", *metrics]
    return tables.markdown_table([header(c) for c in columns], ([_cell(row.get(c)) for c in columns] for row in rows))


def _cell(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list | dict):
        return json.dumps(value)
    return str(value)
