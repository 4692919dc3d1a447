"""The value types of scenario files and their strict validation, one value at a time.

A schema (:mod:`unified_ic.scenarios.schema`) maps a key to ``(type, default)`` or
``(type, default, (low, high))``, with the types ``float``, ``nonneg``, ``positive``,
``fraction``, ``bool``, ``str``, ``seed``, ``vec2``, ``vec6_nonneg``, ``window``, ``inertia``,
``nonneg_or_none``, ``positive_or_none``, ``float_or_none``, ``box_or_none``, ``nonneg_or_auto``
and ``stiffness6`` (a value derived from the robot's model where it says ``"auto"``: see
:mod:`unified_ic.controllers.model_gains`), and the lists of tables ``patches``, ``faults`` and
``waypoints``. Every number has a physical range:
``(low, high)`` of its entry (for each element of a vector), else ``|value| <= MAX_MAGNITUDE``.
Every error names the dotted key, the value and what is allowed, in one line.
"""

from __future__ import annotations

import math
import tomllib
from typing import Any

from unified_ic.exceptions import InvalidParameterError, UnknownNameError

__all__ = [
    "AUTO",
    "DAMPING_N_S_PER_M",
    "FRICTION_COEFFICIENT",
    "MAX_MAGNITUDE",
    "PLACE_M",
    "SIZE_M",
    "TIME_S",
    "VALUE_TYPES",
    "check_value",
    "in_range",
    "parse_value",
    "tables",
    "vector",
]

#: The largest magnitude of a number whose entry gives no range of its own: beyond every
#: physical quantity of a scenario (N/m, N, m, s) and far from overflow in their products.
MAX_MAGNITUDE = 1e9
#: Ranges shared by several keys: a place or offset [m] (a table, a waypoint), a size [m],
#: a time [s], a damping [N s/m], a Coulomb friction coefficient.
PLACE_M = (-10.0, 10.0)
SIZE_M = (1e-3, 10.0)
TIME_S = (0.0, 1e6)
DAMPING_N_S_PER_M = (0.0, 1e7)
FRICTION_COEFFICIENT = (0.0, 10.0)

#: The value types a schema entry may name.
VALUE_TYPES = (
    "str", "bool", "seed", "float", "positive", "nonneg", "fraction", "nonneg_or_none",
    "positive_or_none", "float_or_none", "vec2", "vec6_nonneg", "inertia", "window",
    "patches", "waypoints", "faults", "box_or_none", "nonneg_or_auto", "stiffness6",
)  # fmt: skip

#: The value of a key derived from the robot's model (``nonneg_or_auto``, ``stiffness6``).
AUTO = "auto"


def parse_value(text: str) -> Any:
    """A ``--set`` or axis value as TOML reads it (a bare word stays a string)."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word, e.g. kind=impedance


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InvalidParameterError(where, value, "a finite number")
    return float(value)


def vector(where: str, value: Any, size: int, *, minimum: float | None = None) -> tuple[float, ...]:
    """``value`` as ``size`` finite numbers (each at least ``minimum``)."""
    if not isinstance(value, list | tuple) or len(value) != size:
        raise InvalidParameterError(where, value, f"a list of {size} numbers")
    numbers = tuple(_number(where, v) for v in value)
    if minimum is not None and any(v < minimum for v in numbers):
        raise InvalidParameterError(where, value, f"numbers >= {minimum:g}")
    return numbers


def in_range(where: str, value: Any, checked: Any, bounds: tuple[float, float] | None) -> Any:
    """``checked`` (a number, a tuple of numbers or other) within ``bounds`` (default
    ``|x| <= MAX_MAGNITUDE``)."""
    items = checked if isinstance(checked, tuple) else (checked,)
    numbers = [x for x in items if isinstance(x, float)]
    if bounds is None:
        if any(abs(x) > MAX_MAGNITUDE for x in numbers):
            raise InvalidParameterError(where, value, f"|value| <= {MAX_MAGNITUDE:g}")
    else:
        low, high = bounds
        if any(not low <= x <= high for x in numbers):
            raise InvalidParameterError(where, value, f"{low:g} <= value <= {high:g}")
    return checked


def check_value(
    kind: str, where: str, value: Any, bounds: tuple[float, float] | None = None
) -> Any:
    """``value`` of type ``kind``, its numbers within ``bounds`` (see :func:`in_range`)."""
    return in_range(where, value, _typed(kind, where, value), bounds)


def _typed(kind: str, where: str, value: Any) -> Any:
    if kind == "str":
        if not isinstance(value, str):
            raise InvalidParameterError(where, value, "a string")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise InvalidParameterError(where, value, "true or false")
        return value
    if kind == "seed":
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise InvalidParameterError(where, value, "an integer >= 0")
        return value
    if kind == "float":
        return _number(where, value)
    if kind in ("positive", "nonneg", "fraction"):
        number = _number(where, value)
        if kind == "positive" and number <= 0.0:
            raise InvalidParameterError(where, value, "a number > 0")
        if kind == "nonneg" and number < 0.0:
            raise InvalidParameterError(where, value, "a number >= 0")
        if kind == "fraction" and not 0.0 <= number <= 1.0:
            raise InvalidParameterError(where, value, "0 <= value <= 1")
        return number
    if kind in ("nonneg_or_none", "positive_or_none"):
        return None if value is None else _typed(kind.removesuffix("_or_none"), where, value)
    if kind == "float_or_none":
        return None if value is None else _typed("float", where, value)
    if kind == "nonneg_or_auto":
        if value == AUTO:
            return AUTO
        if isinstance(value, str):
            raise InvalidParameterError(where, value, f'"{AUTO}" or a number >= 0')
        return _typed("nonneg", where, value)
    if kind == "stiffness6":  # translation [N/m], rotation [N m/rad]: the rotation may be auto
        allowed = f'6 numbers >= 0 (the last three, the rotational ones, may be "{AUTO}")'
        if not isinstance(value, list | tuple) or len(value) != 6:
            raise InvalidParameterError(where, value, allowed)
        items: list[float | str] = []
        for index, item in enumerate(value):
            if item == AUTO and index >= 3:
                items.append(AUTO)
                continue
            if isinstance(item, str | bool) or not isinstance(item, int | float):
                raise InvalidParameterError(where, value, allowed)
            if not math.isfinite(item) or item < 0.0:
                raise InvalidParameterError(where, value, allowed)
            items.append(float(item))
        return tuple(items)
    if kind == "vec2":
        return vector(where, value, 2)
    if kind == "vec6_nonneg":
        return vector(where, value, 6, minimum=0.0)
    if kind == "inertia":
        if value == "model":
            return "model"
        moments = vector(where, value, 6)
        if any(v <= 0.0 for v in moments):
            raise InvalidParameterError(where, value, '"model" or 6 numbers > 0')
        return moments
    if kind == "box_or_none":
        if value is None:
            return None
        if not isinstance(value, list | tuple) or len(value) != 2:
            raise InvalidParameterError(
                where, value, "[[x_min, y_min, z_min], [x_max, y_max, z_max]]"
            )
        low, high = vector(where, value[0], 3), vector(where, value[1], 3)
        if any(a >= b for a, b in zip(low, high, strict=True)):
            raise InvalidParameterError(where, value, "minimum corner below the maximum one")
        return low + high  # six numbers: the corners one after the other
    if kind == "window":
        pair = vector(where, value, 2)
        if not 0.0 <= pair[0] < pair[1]:
            raise InvalidParameterError(where, value, "[start, end] with 0 <= start < end")
        return pair
    raise AssertionError(kind)  # pragma: no cover - schema typo


def tables(
    value: Any, where: str, keys: tuple[str, ...], required: tuple[str, ...]
) -> list[tuple[str, dict[str, Any]]]:
    """The items of a list of tables, each named ``where[i]``, with only ``keys`` and all of
    ``required``."""
    if not isinstance(value, list):
        raise InvalidParameterError(where, value, "a list of tables")
    items = []
    for index, item in enumerate(value):
        name = f"{where}[{index}]"
        if not isinstance(item, dict):
            raise InvalidParameterError(name, item, "a table")
        for key in item:
            if key not in keys:
                raise UnknownNameError(f"key of {name}", key, keys)
        for key in required:
            if key not in item:
                raise InvalidParameterError(f"{name}.{key}", "(missing)", "a value")
        items.append((name, item))
    return items
