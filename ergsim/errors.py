"""The exception types of ergsim."""

from __future__ import annotations


class ErgsimError(Exception):
    """Base class of every error ergsim raises on purpose."""


class ParameterError(ErgsimError, ValueError):
    """A quantity given to ergsim is malformed: wrong length, non-finite, out of range.

    The message always starts with the name of the quantity, e.g.
    ``"kp: expected 7 values, got 6"``.
    """

    def __init__(self, quantity: str, reason: str) -> None:
        super().__init__(f"{quantity}: {reason}")
        self.quantity = quantity
        self.reason = reason
