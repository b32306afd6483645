"""Checking a run's summary against a scenario's ``expect:`` block."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from ergsim.scenario.expect import Expectation


def lookup(summary: dict, path: str) -> Any:
    """The value at a dotted ``path`` of ``summary`` (``None`` if absent)."""
    value: Any = summary
    for part in path.split("."):
        if isinstance(value, list) and part.isdigit() and int(part) < len(value):
            value = value[int(part)]
        elif isinstance(value, dict) and part in value:
            value = value[part]
        else:
            return None
    return value


def check(expectation: Expectation, summary: dict) -> dict:
    """One row of summary.json's ``expectations``: check, op, bound, value, passed."""
    if expectation.check == "reflexes":
        kinds = sorted({reflex["kind"] for reflex in summary.get("reflexes", [])})
        if expectation.any_of is not None:
            wanted = list(expectation.any_of)
            return _row("reflexes", "any of", wanted, kinds, any(kind in kinds for kind in wanted))
        return _row("reflexes", "==", "none", kinds, not kinds)
    value = lookup(summary, expectation.check)
    if expectation.equals is not None:
        return _row(expectation.check, "==", expectation.equals, value, value == expectation.equals)
    lower, upper = expectation.min, expectation.max
    if lower is not None and upper is not None:
        op, bound = "in", [lower, upper]
    elif lower is not None:
        op, bound = ">=", lower
    else:
        op, bound = "<=", upper
    passed = isinstance(value, int | float) and not isinstance(value, bool)
    if passed:
        passed = (lower is None or value >= lower) and (upper is None or value <= upper)
    return _row(expectation.check, op, bound, value, passed)


def _row(name: str, op: str, bound: Any, value: Any, passed: bool) -> dict:
    return {"check": name, "op": op, "bound": bound, "value": value, "passed": bool(passed)}


def evaluate(expectations: Iterable[Expectation], summary: dict) -> list[dict]:
    """Every expectation checked against ``summary``."""
    return [check(expectation, summary) for expectation in expectations]


def shown_value(row: dict) -> str:
    """The measured value of a row, for tables."""
    value = row["value"]
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def shown_bound(row: dict) -> str:
    """The bound of a row with its operator: ``<= 0.0005``, ``in [0.05, 0.075]``."""
    bound = row["bound"]
    if row["op"] == "in":
        return f"in [{bound[0]:.6g}, {bound[1]:.6g}]"
    return f"{row['op']} {bound:.6g}" if isinstance(bound, float) else f"{row['op']} {bound}"


def describe(row: dict) -> str:
    """``max_violation.wall = 0 (<= 0.0005) ok`` — one line for reports."""
    return f"{row['check']} = {shown_value(row)} ({shown_bound(row)}) {'ok' if row['passed'] else 'FAILED'}"
