"""Scenario schemas and their strict validation: a table checked key by key.

A schema is a nested dictionary: a key maps either to a sub-table (a dictionary) or to
``(type, default)`` or ``(type, default, (low, high))`` with a type of
:mod:`unified_ic.scenarios.values`. A default of ``None`` for ``positive``, ``waypoints`` and
``window`` makes the key required. Every error names the dotted key, the value and what is
allowed, in one line.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.scenarios.fault_keys import parse_faults
from unified_ic.scenarios.values import (
    DAMPING_N_S_PER_M,
    FRICTION_COEFFICIENT,
    MAX_MAGNITUDE,
    PLACE_M,
    SIZE_M,
    TIME_S,
    VALUE_TYPES,
    check_value,
    in_range,
    parse_value,
    tables,
    vector,
)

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
            values[key] = parse_faults(data[key], name)
        else:
            values[key] = check_value(kind, name, data[key], bounds)
    return values


def _patches(value: Any, where: str) -> tuple[PatchSpec, ...]:
    patches: list[PatchSpec] = []
    required = ("name", "center", "size", "stiffness")
    for name, item in tables(value, where, _PATCH_KEYS, required):
        label = check_value("str", f"{name}.name", item["name"])
        if label in [patch.name for patch in patches]:  # errors and views name patches so
            raise InvalidParameterError(f"{name}.name", label, "a name no other patch has")
        patches.append(
            PatchSpec(
                name=label,
                center=check_value("vec2", f"{name}.center", item["center"], PLACE_M),
                size=check_value("vec2", f"{name}.size", item["size"], SIZE_M),
                stiffness=check_value("positive", f"{name}.stiffness", item["stiffness"]),
                damping=check_value(
                    "nonneg_or_none", f"{name}.damping", item.get("damping"), DAMPING_N_S_PER_M
                ),
                lateral_friction=check_value(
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
        time = check_value("nonneg", f"{name}.time", item["time"], TIME_S)
        position = in_range(
            f"{name}.position", item["position"], vector(f"{name}.position", item["position"], 3),
            PLACE_M,
        )  # fmt: skip
        points.append((time, (position[0], position[1], position[2])))
    times = [t for t, _ in points]
    if any(b <= a for a, b in itertools.pairwise(times)):
        raise InvalidParameterError(f"{where}.time", times, "strictly increasing times")
    return tuple(points)
