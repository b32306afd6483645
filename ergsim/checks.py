"""Argument checks shared by the library: each raises :class:`ParameterError` naming the quantity."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ergsim.errors import ParameterError


def vector(name: str, value: Sequence[float] | np.ndarray, length: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite 1-D float array, optionally of a given length."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, f"expected numbers, got {value!r}") from exc
    if array.ndim != 1:
        raise ParameterError(name, f"expected a list of numbers, got shape {array.shape}")
    if length is not None and array.shape[0] != length:
        raise ParameterError(name, f"expected {length} values, got {array.shape[0]}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(name, f"values must be finite, got {array.tolist()}")
    return array


def positive_vector(name: str, value: Sequence[float] | np.ndarray, length: int | None = None) -> np.ndarray:
    """Like :func:`vector`, with every entry strictly positive."""
    array = vector(name, value, length)
    if np.any(array <= 0.0):
        raise ParameterError(name, f"values must be > 0, got {array.tolist()}")
    return array


def nonnegative_vector(name: str, value: Sequence[float] | np.ndarray, length: int | None = None) -> np.ndarray:
    """Like :func:`vector`, with every entry ≥ 0."""
    array = vector(name, value, length)
    if np.any(array < 0.0):
        raise ParameterError(name, f"values must be >= 0, got {array.tolist()}")
    return array


def scalar(name: str, value: float) -> float:
    """Return ``value`` as a finite float."""
    if isinstance(value, bool):
        raise ParameterError(name, f"expected a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, f"expected a number, got {value!r}") from exc
    if not math.isfinite(number):
        raise ParameterError(name, f"must be finite, got {number}")
    return number


def positive(name: str, value: float) -> float:
    """A finite number > 0."""
    number = scalar(name, value)
    if number <= 0.0:
        raise ParameterError(name, f"must be > 0, got {number}")
    return number


def nonnegative(name: str, value: float) -> float:
    """A finite number ≥ 0."""
    number = scalar(name, value)
    if number < 0.0:
        raise ParameterError(name, f"must be >= 0, got {number}")
    return number


def unit_vector(name: str, value: Sequence[float] | np.ndarray) -> np.ndarray:
    """A 3-vector normalised to unit length (rejects the zero vector)."""
    array = vector(name, value, 3)
    norm = float(np.linalg.norm(array))
    if norm < 1e-9:
        raise ParameterError(name, "must be a non-zero 3-vector")
    return array / norm


def inertia_tensor(name: str, value: Sequence[float] | np.ndarray) -> np.ndarray:
    """A rigid body's 3×3 rotational inertia (kg m²) from 3 principal moments (ixx, iyy, izz)
    or 6 values (ixx, iyy, izz, ixy, ixz, iyz); physically valid: positive semi-definite and
    with principal moments a ≤ b ≤ c meeting the triangle inequality a + b ≥ c."""
    entries = vector(name, value)
    if entries.shape[0] == 3:
        ixx, iyy, izz = entries
        ixy = ixz = iyz = 0.0
    elif entries.shape[0] == 6:
        ixx, iyy, izz, ixy, ixz, iyz = entries
    else:
        raise ParameterError(name, f"expected 3 or 6 values, got {entries.shape[0]}")
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    principal = np.linalg.eigvalsh(tensor)
    tol = 1e-12
    if principal[0] < -tol:
        raise ParameterError(name, f"must be positive semi-definite, principal moments {principal}")
    a, b, c = principal
    if a + b < c - tol:
        raise ParameterError(name, f"violates the triangle inequality, principal moments {principal}")
    return tensor


def ticks_per(fast_rate: float, slow_rate: float) -> int | None:
    """n if ``fast_rate`` is a whole multiple n ≥ 1 of ``slow_rate`` (Hz; to a relative 1e-9,
    so 1000/300 is not but 1000/100.0000000001 is), else None: the slow part runs every n-th
    tick of the fast one. The one test shared by the scenario check and the control loop."""
    ratio = fast_rate / slow_rate
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        return None
    return n
