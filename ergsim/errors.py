"""The exception types of ergsim."""

from __future__ import annotations

import math
from collections.abc import Sequence


class ErgsimError(Exception):
    """Base class of every error ergsim raises on purpose."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled as Ctrl-C (:func:`terminate_as_interrupt`, which the command line installs;
    here so that a run need not import the job pool); unlike Ctrl-C it reaches this
    process alone, so the running jobs' workers are told to stop too."""


def terminate_as_interrupt(signum: int, frame: object) -> None:
    """A SIGTERM handler: stop as on Ctrl-C."""
    raise Terminated


def interrupt_inside(error: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C (or SIGTERM, :class:`Terminated`) that ``error`` wraps, if any: a library that
    calls back into Python (pydantic's serializers) turns a KeyboardInterrupt raised there into an
    error of its own, whose cause or context it is. A caller that makes a failure of an error
    raises this instead, so that the interruption is not taken for a failure."""
    seen: set[int] = set()
    cause: BaseException | None = error
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return cause
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return None


class ParameterError(ErgsimError, ValueError):
    """A quantity given to ergsim is malformed: wrong length, non-finite, out of range.

    The message always starts with the name of the quantity, e.g.
    ``"kp: expected 7 values, got 6"``.
    """

    def __init__(self, quantity: str, reason: str) -> None:
        super().__init__(f"{quantity}: {reason}")
        self.quantity = quantity
        self.reason = reason


#: The longest excerpt of a value a message quotes, in characters.
EXCERPT_CHARS = 60


def excerpt(value: object, limit: int = EXCERPT_CHARS) -> str:
    """A value as a message quotes it, at most about ``limit`` characters: its ``repr`` when that
    is short, else its type and size and the start of it.

    ``"time"`` -> ``"'time'"``; a string of 9494561 characters -> ``"a string of 9494561
    characters: 'time,a,b\\n0.0,0.63…'"``; an integer of 5000 digits -> ``"an integer of 5000
    digits"``; a list or mapping whose ``repr`` is long -> ``"a list of 3000 items:
    [1, 2, …"``. Every message that quotes a value a user gave goes through this (or
    :func:`ergsim.keys.show`, which uses it), so no message echoes a whole file.
    """
    if isinstance(value, str | bytes):
        shown = repr(value)
        if len(shown) <= limit + 2:
            return shown
        noun = "string" if isinstance(value, str) else "byte string"
        unit = "character" if isinstance(value, str) else "byte"
        start = repr(value[:limit])
        start = start[: limit + 1] + "…" + start[-1]  # the cut escapes of a long repr, then the quote
        return f"a {noun} of {len(value)} {unit}s: {start}"
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 3 * limit:
        sign = "a negative" if value < 0 else "an"
        return f"{sign} integer of {_digits(value)} digits"
    try:
        shown = repr(value)
    except (ValueError, RecursionError):  # an object too large or too deep to write out
        return f"a value of type {type(value).__name__}"
    if len(shown) <= limit:
        return shown
    size = f" of {len(value)} items" if isinstance(value, list | tuple | set | frozenset) else ""
    if isinstance(value, dict):
        size = f" of {len(value)} keys"
    return f"a {type(value).__name__}{size}: {shown[:limit]}…"


def shorten(text: str, limit: int = EXCERPT_CHARS) -> str:
    """``text`` as it is (not quoted) if at most ``limit`` characters, else its start and "…"
    (a path or a key a message writes out)."""
    return text if len(text) <= limit else text[:limit] + "…"


def _digits(value: int) -> int:
    """The number of decimal digits of ``value`` (without writing it out: Python refuses to
    write integers of more than 4300 digits)."""

    size = abs(value)
    digits = max(1, math.floor((size.bit_length() - 1) * math.log10(2)) + 1)
    if size < 10 ** (digits - 1):
        digits -= 1
    elif size >= 10**digits:
        digits += 1
    return digits


#: The most items a message lists (names present, choices), the rest counted.
LISTED_ITEMS = 12


def listing(items: Sequence[object], limit: int = LISTED_ITEMS, quote: bool = True) -> str:
    """Items as a message lists them: ``"'a', 'b', 'c'"``, at most ``limit`` of them, each an
    :func:`excerpt` (``quote=False``: written as they are), then ``"… and 288 more"``;
    ``"(none)"`` for none."""
    if not items:
        return "(none)"
    shown = [excerpt(item) if quote else str(item) for item in items[:limit]]
    more = len(items) - limit
    return ", ".join(shown) + (f", … and {more} more" if more > 0 else "")
