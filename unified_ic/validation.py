"""Checks shared by the settings objects: finite numbers, ranges, gain matrices."""

from __future__ import annotations

import math
import operator
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from unified_ic.exceptions import DimensionError, InvalidParameterError

FloatArray = npt.NDArray[np.floating[Any]]

__all__ = [
    "FloatArray",
    "as_gain_matrix",
    "as_vector",
    "check_fraction",
    "check_integer",
    "check_nonnegative",
    "check_positive",
    "check_range",
    "format_number",
    "samples_in",
]


def _as_float(name: str, value: object) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidParameterError(name, value, "a real number") from None
    if not math.isfinite(number):
        raise InvalidParameterError(name, value, "a finite number")
    return number


def check_positive(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise if it is not finite and > 0."""
    number = _as_float(name, value)
    if number <= 0.0:
        raise InvalidParameterError(name, value, "a finite number > 0")
    return number


def check_nonnegative(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise if it is not finite and >= 0."""
    number = _as_float(name, value)
    if number < 0.0:
        raise InvalidParameterError(name, value, "a finite number >= 0")
    return number


def check_fraction(name: str, value: object) -> float:
    """Return ``value`` as a float in [0, 1], or raise."""
    number = _as_float(name, value)
    if not 0.0 <= number <= 1.0:
        raise InvalidParameterError(name, value, f"0 <= {name} <= 1")
    return number


def format_number(value: float) -> str:
    """``value`` in short form for messages: 0.02, 3200, 1e6, 1e-6, 20000.001."""
    text = f"{value:g}"
    for digits in range(7, 18):  # more digits only when 6 do not give the value back
        if not math.isfinite(value) or float(text) == value:
            break
        text = f"{value:.{digits}g}"
    mantissa, _, exponent = text.partition("e")
    return f"{mantissa}e{int(exponent)}" if exponent else mantissa


def check_range(
    name: str, value: object, low: float, high: float, *, low_open: bool = False
) -> float:
    """Return ``value`` as a float in [low, high] (or (low, high] if ``low_open``), or raise.

    The message gives the whole interval, also for a value that is not a finite number.
    """
    opening = "(" if low_open else "["
    allowed = f"a number in {opening}{format_number(low)}, {format_number(high)}]"
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidParameterError(name, value, allowed) from None
    inside = (low < number if low_open else low <= number) and number <= high
    if not inside:  # also rejects nan and inf
        raise InvalidParameterError(name, value, allowed)
    return number


def check_integer(name: str, value: object, low: int, high: int | None = None) -> int:
    """Return ``value`` (an int, or a string of one) as an int in [low, high], or raise."""
    allowed = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"
    try:
        number = int(value) if isinstance(value, str) else operator.index(cast(Any, value))
    except (TypeError, ValueError):
        raise InvalidParameterError(name, value, allowed) from None
    if number < low or (high is not None and number > high):
        raise InvalidParameterError(name, value, allowed)
    return number


def samples_in(name: str, duration: float, dt: float) -> int:
    """Number of samples of period ``dt`` [s] in ``duration`` [s]; raise unless whole.

    A relative tolerance of 1e-9 absorbs the round-off of decimal inputs such as 0.02 / 0.001.
    """
    duration = check_positive(name, duration)
    dt = check_positive("dt", dt)
    ratio = duration / dt
    if not math.isfinite(ratio):  # e.g. 1e306 / 1e-3: no sample count exists
        raise InvalidParameterError(
            name, duration, f"a positive whole number of samples of {dt:g} s"
        )
    count = round(ratio)
    if count < 1 or abs(count * dt - duration) > 1e-9 * max(duration, dt):
        raise InvalidParameterError(
            name, duration, f"a positive whole number of samples of {dt:g} s"
        )
    return count


def as_vector(name: str, value: npt.ArrayLike, dimension: int) -> FloatArray:
    """``value`` as a float vector of length ``dimension`` (a scalar is broadcast)."""
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        array = np.full(dimension, float(array))
    if array.shape != (dimension,):
        raise DimensionError(name, array.shape, f"({dimension},)")
    if not np.all(np.isfinite(array)):
        raise InvalidParameterError(name, value, "finite entries")
    return array


def as_gain_matrix(
    name: str, value: npt.ArrayLike, dimension: int, *, strict: bool = True
) -> FloatArray:
    """A symmetric gain matrix from a scalar, a diagonal or a full matrix.

    Args:
        name: Name used in error messages.
        value: Scalar (times identity), vector (diagonal) or ``dimension`` x ``dimension``.
        dimension: Size of the task space.
        strict: Require positive definite (``True``) or positive semi-definite.

    Raises:
        InvalidParameterError: Non-finite, non-symmetric or not (semi-)definite.
        DimensionError: Wrong shape.
    """
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        array = float(array) * np.eye(dimension)
    elif array.ndim == 1:
        if array.shape != (dimension,):
            raise DimensionError(
                name, array.shape, f"a scalar, ({dimension},) or {(dimension,) * 2}"
            )
        array = np.diag(array)
    if array.shape != (dimension, dimension):
        raise DimensionError(name, array.shape, f"a scalar, ({dimension},) or {(dimension,) * 2}")
    if not np.all(np.isfinite(array)):
        raise InvalidParameterError(name, _display(value), "finite entries")
    if not np.allclose(array, array.T, rtol=1e-10, atol=1e-12):
        raise InvalidParameterError(name, _display(value), "a symmetric matrix")
    eigenvalues = np.linalg.eigvalsh(array)
    if strict and eigenvalues.min() <= 0.0:
        raise InvalidParameterError(name, _display(value), "a positive definite gain (> 0)")
    if not strict and eigenvalues.min() < -1e-12 * max(1.0, abs(eigenvalues).max()):
        raise InvalidParameterError(name, _display(value), "a positive semi-definite gain (>= 0)")
    return array


def _display(value: npt.ArrayLike) -> object:
    array = np.asarray(value)
    return array.item() if array.ndim == 0 else array.tolist()
