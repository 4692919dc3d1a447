"""The value types of scenario files and their strict validation.

A schema is a nested dictionary: a key maps either to a sub-table (a dictionary) or to
``(type, default)`` or ``(type, default, (low, high))``, with the types ``float``,
``nonneg``, ``positive``, ``fraction``, ``bool``, ``str``, ``seed``, ``vec2``,
``vec6_nonneg``, ``window``, ``inertia``, ``nonneg_or_none``, ``positive_or_none``,
``float_or_none``, ``box_or_none``, ``patches``, ``faults`` and ``waypoints``. A default of ``None``
for ``positive``, ``waypoints`` and ``window`` makes the key required. Every number has a
physical range: ``(low, high)`` of its entry (for each element of a vector), else
``|value| <= MAX_MAGNITUDE``. Every error names the dotted key, the value and what is
allowed, in one line.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass
from typing import Any

from unified_ic.exceptions import InvalidParameterError, UnknownNameError

__all__ = [
    "DAMPING_N_S_PER_M",
    "FRICTION_COEFFICIENT",
    "MAX_MAGNITUDE",
    "PLACE_M",
    "SIZE_M",
    "TIME_S",
    "VALUE_TYPES",
    "PatchSpec",
    "parse_value",
    "section",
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
    "patches", "waypoints", "faults", "box_or_none",
)  # fmt: skip


@dataclass(frozen=True)
class PatchSpec:
    """A flush surface patch (see :class:`~unified_ic.plants.SurfacePatch`)."""

    name: str
    center: tuple[float, float]
    size: tuple[float, float]
    stiffness: float
    damping: float | None
    lateral_friction: float | None


_PATCH_KEYS = ("name", "center", "size", "stiffness", "damping", "lateral_friction")


def parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word, e.g. kind=impedance


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InvalidParameterError(where, value, "a finite number")
    return float(value)


def _vector(
    where: str, value: Any, size: int, *, minimum: float | None = None
) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != size:
        raise InvalidParameterError(where, value, f"a list of {size} numbers")
    numbers = tuple(_number(where, v) for v in value)
    if minimum is not None and any(v < minimum for v in numbers):
        raise InvalidParameterError(where, value, f"numbers >= {minimum:g}")
    return numbers


def _in_range(where: str, value: Any, checked: Any, bounds: tuple[float, float] | None) -> Any:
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


def _check(kind: str, where: str, value: Any, bounds: tuple[float, float] | None = None) -> Any:
    """``value`` of type ``kind``, its numbers within ``bounds`` (see :func:`_in_range`)."""
    return _in_range(where, value, _typed(kind, where, value), bounds)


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
    if kind == "vec2":
        return _vector(where, value, 2)
    if kind == "vec6_nonneg":
        return _vector(where, value, 6, minimum=0.0)
    if kind == "inertia":
        if value == "model":
            return "model"
        vector = _vector(where, value, 6)
        if any(v <= 0.0 for v in vector):
            raise InvalidParameterError(where, value, '"model" or 6 numbers > 0')
        return vector
    if kind == "box_or_none":
        if value is None:
            return None
        if not isinstance(value, list | tuple) or len(value) != 2:
            raise InvalidParameterError(
                where, value, "[[x_min, y_min, z_min], [x_max, y_max, z_max]]"
            )
        low, high = _vector(where, value[0], 3), _vector(where, value[1], 3)
        if any(a >= b for a, b in zip(low, high, strict=True)):
            raise InvalidParameterError(where, value, "minimum corner below the maximum one")
        return low + high  # six numbers: the corners one after the other
    if kind == "window":
        pair = _vector(where, value, 2)
        if not 0.0 <= pair[0] < pair[1]:
            raise InvalidParameterError(where, value, "[start, end] with 0 <= start < end")
        return pair
    raise AssertionError(kind)  # pragma: no cover - schema typo


def section(data: Any, schema: dict[str, Any], where: str) -> dict[str, Any]:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InvalidParameterError(where or "scenario", data, "a table")
    for key in data:
        if key not in schema:
            raise UnknownNameError(f"scenario key in {where or 'the top level'}", key, schema)
    values: dict[str, Any] = {}
    for key, entry in schema.items():
        name = f"{where}.{key}" if where else key
        if isinstance(entry, dict):
            values[key] = section(data.get(key), entry, name)
            continue
        kind, default = entry[:2]
        bounds = entry[2] if len(entry) > 2 else None
        if key not in data:
            if default is None and kind in ("positive", "waypoints", "window"):
                raise InvalidParameterError(name, "(missing)", "a value: this key is required")
            values[key] = default
        elif kind == "patches":
            values[key] = _patches(data[key], name)
        elif kind == "waypoints":
            values[key] = _waypoints(data[key], name)
        elif kind == "faults":
            from unified_ic.scenarios.fault_keys import parse_faults  # it uses ours

            values[key] = parse_faults(data[key], name)
        else:
            values[key] = _check(kind, name, data[key], bounds)
    return values


def _tables(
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


def _patches(value: Any, where: str) -> tuple[PatchSpec, ...]:
    patches: list[PatchSpec] = []
    required = ("name", "center", "size", "stiffness")
    for name, item in _tables(value, where, _PATCH_KEYS, required):
        label = _check("str", f"{name}.name", item["name"])
        if label in [patch.name for patch in patches]:  # errors and views name patches so
            raise InvalidParameterError(f"{name}.name", label, "a name no other patch has")
        patches.append(
            PatchSpec(
                name=label,
                center=_check("vec2", f"{name}.center", item["center"], PLACE_M),
                size=_check("vec2", f"{name}.size", item["size"], SIZE_M),
                stiffness=_check("positive", f"{name}.stiffness", item["stiffness"]),
                damping=_check(
                    "nonneg_or_none", f"{name}.damping", item.get("damping"), DAMPING_N_S_PER_M
                ),
                lateral_friction=_check(
                    "nonneg_or_none",
                    f"{name}.lateral_friction",
                    item.get("lateral_friction"),
                    FRICTION_COEFFICIENT,
                ),
            )
        )
    return tuple(patches)


def _waypoints(value: Any, where: str) -> tuple[tuple[float, tuple[float, float, float]], ...]:
    if not isinstance(value, list) or not value:
        raise InvalidParameterError(where, value, "a non-empty list of {time, position}")
    points = []
    for index, item in enumerate(value):
        name = f"{where}[{index}]"
        if not isinstance(item, dict) or set(item) != {"time", "position"}:
            raise InvalidParameterError(name, item, "a table {time = t, position = [x, y, z]}")
        time = _check("nonneg", f"{name}.time", item["time"], TIME_S)
        position = _in_range(
            f"{name}.position", item["position"], _vector(f"{name}.position", item["position"], 3),
            PLACE_M,
        )  # fmt: skip
        points.append((time, (position[0], position[1], position[2])))
    times = [t for t, _ in points]
    if any(b <= a for a, b in itertools.pairwise(times)):
        raise InvalidParameterError(f"{where}.time", times, "strictly increasing times")
    return tuple(points)
