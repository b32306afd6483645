"""Typed fields of a scenario mapping: what a key holds, its default and its range checks.

A section of the scenario is described by a table ``{key: Field}``; :func:`read_mapping` reads
a YAML mapping against such a table, reports every problem to a :class:`Report` (unknown keys
with a did-you-mean, wrong types, lengths, non-finite numbers, ranges, missing keys) and
returns two dictionaries:

- ``values``: the typed values (floats, ints, read-only float arrays, nested ``values``) or
  :data:`BAD` where the value was invalid, None where an optional key was absent;
- ``plain``: the same mapping as plain Python data with the defaults filled in, for
  ``Scenario.resolved``.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ergsim import checks
from ergsim.scenario.errors import KeyPath, Report


class _Sentinel:
    def __init__(self, name: str) -> None:
        self._name = name

    def __repr__(self) -> str:
        return self._name


REQUIRED = _Sentinel("REQUIRED")
"""Default of a key that must be given (unless its section is switched off)."""
OMIT = _Sentinel("OMIT")
"""Default of an optional key that stays absent (value None, not written into ``resolved``)."""
EMPTY = _Sentinel("EMPTY")
"""Default of a :class:`Block` that is read as an empty mapping: its own defaults apply."""
BAD = _Sentinel("BAD")
"""Value of a key whose value was invalid (the problem is already reported)."""


def show(value: object) -> str:
    """A value as a message quotes it: strings quoted, YAML spelling for null and booleans."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return f"a list of {plural(len(value), 'item')}"
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value)


def plural(count: int, noun: str) -> str:
    """``"1 item"``, ``"3 items"``."""
    return f"{count} {noun}" if count == 1 else f"{count} {noun}s"


def fmt(number: float) -> str:
    """A number as a message writes it: ``1000``, ``0.01``, ``-0.1``."""
    return f"{number:g}"


def suggest(word: str, candidates: Sequence[str]) -> str:
    """``"; did you mean 'kappa'?"`` from close matches (difflib), else the list of candidates."""
    close = difflib.get_close_matches(word, list(candidates), n=3, cutoff=0.6)
    if close:
        quoted = [repr(c) for c in close]
        options = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]
        return f"; did you mean {options}?"
    if not candidates:
        return ""
    return "; expected one of: " + ", ".join(candidates)


def number(report: Report, path: KeyPath, raw: object, what: str = "") -> float | _Sentinel:
    """``raw`` as a finite float (booleans are not numbers), else report and return BAD."""
    if isinstance(raw, bool) or not isinstance(raw, int | float):
        report.error(path, f"expected a number, got {show(raw)}{what}")
        return BAD
    try:
        value = float(raw)
    except OverflowError:
        report.error(path, f"number too large, got {raw}{what}")
        return BAD
    if not math.isfinite(value):
        report.error(path, f"must be finite, got {show(value)}{what}")
        return BAD
    return value


class Field:
    """One key of a mapping.

    Args:
        default: the value when the key is absent: :data:`REQUIRED`, :data:`OMIT`, :data:`EMPTY`
            (blocks) or a plain value (converted like a given one).
        nullable: whether ``null`` is accepted (typed value None).
        hint: appended to the "missing" message.
    """

    def __init__(self, default: object = REQUIRED, *, nullable: bool = False, hint: str = "") -> None:
        self.default = default
        self.nullable = nullable
        self.hint = hint

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        """(typed, plain) of a given value; ``demand``: whether nested required keys are required."""
        raise NotImplementedError


class Number(Field):
    """A finite number, optionally bounded: ``gt`` (strictly above), ``ge`` (at least)."""

    def __init__(self, default: object = REQUIRED, *, gt: float | None = None, ge: float | None = None, **kw) -> None:
        super().__init__(default, **kw)
        self.gt, self.ge = gt, ge

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        value = number(report, path, raw)
        if value is BAD:
            return BAD, raw
        if not _in_range(report, path, value, self.gt, self.ge):
            return BAD, raw
        return value, raw


def _in_range(report: Report, path: KeyPath, value: float, gt: float | None, ge: float | None, what: str = "") -> bool:
    if gt is not None and not value > gt:
        report.error(path, f"must be > {fmt(gt)}, got {fmt(value)}{what}")
        return False
    if ge is not None and not value >= ge:
        report.error(path, f"must be >= {fmt(ge)}, got {fmt(value)}{what}")
        return False
    return True


class Integer(Field):
    """A whole number (a YAML int, not a float or a boolean), optionally at least ``ge``."""

    def __init__(self, default: object = REQUIRED, *, ge: int | None = None, **kw) -> None:
        super().__init__(default, **kw)
        self.ge = ge

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        if isinstance(raw, bool) or not isinstance(raw, int):
            report.error(path, f"expected an integer, got {show(raw)}")
            return BAD, raw
        if self.ge is not None and raw < self.ge:
            report.error(path, f"must be >= {self.ge}, got {raw}")
            return BAD, raw
        return raw, raw


class Boolean(Field):
    """``true`` or ``false``."""

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        if not isinstance(raw, bool):
            report.error(path, f"expected true or false, got {show(raw)}")
            return BAD, raw
        return raw, raw


class String(Field):
    """A string, optionally one of ``choices`` or matching ``pattern`` (whole string)."""

    def __init__(
        self,
        default: object = REQUIRED,
        *,
        choices: Sequence[str] = (),
        pattern: str | None = None,
        why: str = "",
        **kw,
    ) -> None:
        super().__init__(default, **kw)
        self.choices = tuple(choices)
        self.pattern = pattern
        self.why = why

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        if not isinstance(raw, str):
            report.error(path, f"expected a string, got {show(raw)}")
            return BAD, raw
        if self.choices and raw not in self.choices:
            options = " or ".join(repr(c) for c in self.choices)
            report.error(path, f"must be {options}, got {raw!r}")
            return BAD, raw
        if self.pattern is not None and not re.fullmatch(self.pattern, raw):
            report.error(path, f"must match {self.pattern}{self.why}, got {raw!r}")
            return BAD, raw
        return raw, raw


class Vector(Field):
    """A list of finite numbers of a given length (or one of several), as a read-only float array.

    ``gt``, ``ge`` bound every entry. A 7-vector is joint by joint: its messages name the joint
    (1-based).
    """

    def __init__(
        self,
        length: int | tuple[int, ...],
        default: object = REQUIRED,
        *,
        gt: float | None = None,
        ge: float | None = None,
        **kw,
    ) -> None:
        super().__init__(default, **kw)
        self.lengths = (length,) if isinstance(length, int) else tuple(length)
        self.gt, self.ge = gt, ge

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        expected = " or ".join(str(n) for n in self.lengths)
        if not isinstance(raw, list):
            report.error(path, f"expected a list of {expected} numbers, got {show(raw)}")
            return BAD, raw
        if len(raw) not in self.lengths:
            report.error(path, f"expected {expected} values, got {len(raw)}")
            return BAD, raw
        ok = True
        for i, item in enumerate(raw):
            what = f" (joint {i + 1})" if len(raw) == 7 else ""
            value = number(report, (*path, i), item, what)
            ok = ok and value is not BAD and _in_range(report, (*path, i), value, self.gt, self.ge, what)
        if not ok:
            return BAD, raw
        return frozen_array(raw), raw


def frozen_array(values: Sequence[float] | np.ndarray) -> np.ndarray:
    """A read-only float array, e.g. a vector or a rotation matrix (the scenario objects are immutable)."""
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


class ByValue:
    """Equality of a dataclass field by field, numpy arrays by value (such dataclasses are unhashable)."""

    __hash__ = None  # type: ignore[assignment]

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        return all(
            equal(getattr(self, f.name), getattr(other, f.name))
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
        )


def equal(a: object, b: object) -> bool:
    """``a == b``, with numpy arrays (also inside tuples) compared by shape and value."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape and np.array_equal(a, b)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b, strict=True))
    return a == b


class Block(Field):
    """A nested mapping read against its own table.

    ``switch`` names a boolean key of the table (read first) that, when false, switches the
    section off: its required keys are no longer demanded (given keys are still checked).
    """

    def __init__(self, table: Mapping[str, Field], default: object = EMPTY, *, switch: str | None = None, **kw):
        super().__init__(default, **kw)
        self.table = table
        self.switch = switch

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        if not isinstance(raw, dict):
            report.error(path, f"expected a mapping, got {show(raw)}")
            return BAD, raw
        return read_mapping(report, path, raw, self.table, demand=demand, switch=self.switch)


class Items(Field):
    """A list of mappings, each read against ``table``; the typed value is a tuple of ``values``."""

    def __init__(self, table: Mapping[str, Field], default: object = (), **kw) -> None:
        super().__init__(default, **kw)
        self.table = table

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        if not isinstance(raw, list):
            report.error(path, f"expected a list, got {show(raw)}")
            return BAD, raw
        typed, plain = [], []
        for i, item in enumerate(raw):
            if not isinstance(item, dict):
                report.error((*path, i), f"expected a mapping, got {show(item)}")
                typed.append(BAD)
                plain.append(item)
                continue
            values, resolved = read_mapping(report, (*path, i), item, self.table, demand=demand)
            typed.append(values)
            plain.append(resolved)
        return tuple(typed), plain


class Raw(Field):
    """A mapping taken as it is (checked by the section that uses it)."""

    def read(self, report: Report, path: KeyPath, raw: object, demand: bool) -> tuple[Any, Any]:
        if not isinstance(raw, dict):
            report.error(path, f"expected a mapping, got {show(raw)}")
            return BAD, raw
        return raw, raw


def read_mapping(
    report: Report,
    path: KeyPath,
    raw: Mapping[str, object],
    table: Mapping[str, Field],
    *,
    demand: bool = True,
    switch: str | None = None,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read ``raw`` against ``table``: returns (values, plain), see the module docstring.

    Keys come out in table order. ``demand``: whether required keys must be present.
    """
    for key in raw:
        if key not in table:
            report.error((*path, key), f"unknown key {key!r}{suggest(str(key), list(table))}")
    values: dict[str, Any] = {}
    plain: dict[str, Any] = {}
    for key, field in table.items():
        here = (*path, key)
        if key in raw:
            if raw[key] is None and field.nullable:
                values[key], plain[key] = None, None
            else:
                values[key], plain[key] = field.read(report, here, raw[key], demand)
        elif field.default is REQUIRED:
            if demand:
                report.error(here, f"required key is missing{field.hint}")
                values[key] = BAD
            else:
                values[key] = None
        elif field.default is OMIT:
            values[key] = None
        elif field.default is EMPTY:
            values[key], plain[key] = field.read(report, here, {}, demand)
        elif field.default is None:
            values[key], plain[key] = None, None
        else:
            default = list(field.default) if isinstance(field.default, tuple) else copy.deepcopy(field.default)
            values[key], plain[key] = field.read(report, here, default, demand)
        if key == switch and values[key] is False:
            demand = False
    return values, plain


def whole_multiple(report: Report, path: KeyPath, rates: Any, slow: str, what: str) -> None:
    """Report at ``path`` unless the control rate is a whole multiple (≥ 1) of ``rates[slow]``,
    the ``what`` rate (the loop runs that part every n-th control tick); silent if a rate is invalid."""
    if not ok(rates) or not ok(rates["control"], rates[slow]):
        return
    if checks.ticks_per(rates["control"], rates[slow]) is None:
        report.error(
            path,
            f"the control rate ({fmt(rates['control'])} Hz) must be a whole multiple of the {what} rate "
            f"({fmt(rates[slow])} Hz)",
        )


def ok(*values: object) -> bool:
    """Whether every value is present and valid (neither None nor :data:`BAD`)."""
    return all(value is not None and value is not BAD for value in values)
