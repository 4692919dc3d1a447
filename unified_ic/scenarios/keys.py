"""The keys of a scenario file: the schema (with each registered controller kind's own table)
and the ``--set KEY=VALUE`` overrides applied to a raw table before validation."""

from __future__ import annotations

import copy
import re
from collections.abc import Iterable, Mapping
from typing import Any

from unified_ic.controllers.defaults import (
    DEFAULT_FORCE_RANGE,
    DEFAULT_STOP_DURATION,
    DEFAULT_TORQUE_RANGE,
)
from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.plants.engines import DEFAULT_ENGINE, engine, engine_names
from unified_ic.scenarios.controller_section import controller_schema
from unified_ic.scenarios.kinds import controller_kind, controller_kinds
from unified_ic.scenarios.schema import (
    DAMPING_N_S_PER_M,
    FRICTION_COEFFICIENT,
    PLACE_M,
    SIZE_M,
    TIME_S,
    parse_value,
)

__all__ = ["apply_overrides", "scenario_schema"]

# key -> (type, default[, range]), the types of unified_ic.scenarios.schema; [controller] is
# unified_ic.scenarios.controller_section's (scenario_schema adds it)
_BASE_SCHEMA: dict[str, Any] = {
    "name": ("str", ""),
    "description": ("str", ""),
    "duration": ("positive", None, TIME_S),
    "robot": {
        "name": ("str", "panda"),
        "model_inertia_scale": ("positive", 1.0, (1e-3, 1e3)),
        "payload_mass": ("nonneg", 0.0, (0.0, 1e3)),  # [kg]
        "friction_scale": ("nonneg", 1.0, (0.0, 1e3)),
    },
    "world": {
        "dt": ("positive", 1e-3),  # DT_RANGE of unified_ic.scenarios.spec
        # the physics engine: one of unified_ic.plants.engines (pybullet, mujoco); each
        # engine's own settings are its table [world.<engine>], refused on another engine
        "engine": ("str", DEFAULT_ENGINE),
        "table": {
            # frame "start": height, center and the patches' centres are offsets from the
            # probe centre at the start posture (the robot's home, so the table fits every
            # robot); "world": world coordinates. The defaults of height and center depend
            # on the frame (TABLE_DEFAULTS of unified_ic.scenarios.spec)
            "frame": ("str", "world"),
            "height": ("float_or_none", None, PLACE_M),
            "center": ("vec2", None, PLACE_M),
            "size": ("vec2", (0.6, 0.8), SIZE_M),
            "thickness": ("positive", 0.05, SIZE_M),
            "stiffness": ("positive", 5e4),  # [N/m], up to MAX_MAGNITUDE
            "damping": ("nonneg_or_none", None, DAMPING_N_S_PER_M),
            "lateral_friction": ("nonneg", 0.5, FRICTION_COEFFICIENT),
            "patches": ("patches", ()),
        },
    },
    "sensor": {
        "delay": ("nonneg", 0.0, (0.0, 1.0)),  # [s]
        "noise_power": ("nonneg", 0.0, (0.0, 1e6)),  # [N^2 s], as --noise-power
        "bias": ("float", 0.0, (-1e6, 1e6)),  # [N]
        "torque_noise_power": ("nonneg_or_none", None, (0.0, 1e6)),  # [N^2 m^2 s]
        "torque_bias": ("float_or_none", None, (-1e6, 1e6)),  # [N m]
        "seed": ("seed", 0),
        # the largest |force| and |moment| on an axis the sensor reports [N, N m]: a sample
        # beyond them is bad (see controller.fallback)
        "force_range": ("positive", DEFAULT_FORCE_RANGE, (0.0, 1e7)),
        "torque_range": ("positive", DEFAULT_TORQUE_RANGE, (0.0, 1e6)),
        # a sample whose force changed from the last good one's faster than the contact can
        # make it change (see unified_ic.controllers.faults.SensorChecks) is bad too
        "rate_check": ("bool", True),
        # the stiffest contact that check allows [N/m] (default: the world's stiffest surface,
        # with its damping)
        "rate_check_stiffness": ("positive_or_none", None, (0.0, 1e9)),
        # injected faults: [[sensor.faults]] kind = "nan" | "dropout" | "spike" |
        # "bias_step" | "delay_spike", start [s], duration [s], magnitude [N, or s]
        "faults": ("faults", ()),
    },
    # safety stops (each off when not given): a trip brings the arm to a safe stop (an
    # impedance hold where it is, the torque rate limited) held for stop_duration [s], and
    # the run ends there
    "safety": {
        # (a limit of 0 would trip at the first sample: the sensor's noise, the first move)
        "max_contact_force": ("positive_or_none", None, (0.0, 1e6)),  # measured |f| [N]
        "joint_velocity_scale": ("positive_or_none", None, (0.0, 10.0)),  # x velocity limits
        "torque_rate_scale": ("positive_or_none", None, (0.0, 1e3)),  # x torque-rate limits
        # [[x, y, z]_min, [x, y, z]_max] of the probe centre, offsets from its start [m]
        "workspace": ("box_or_none", None, PLACE_M),
        "stop_duration": ("nonneg", DEFAULT_STOP_DURATION, (0.0, 10.0)),
    },
    "motion": {
        "frame": ("str", "start"),
        "waypoints": ("waypoints", None),
    },
    "metrics": {
        "free_window": ("window", None, TIME_S),
        "contact_window": ("window", None, TIME_S),
        # "plain" (the scenario as given) or "held" (its press approached slowly and held:
        # the protocol the analysis' predictions are checked on; its own motion, duration
        # and windows, unified_ic.scenarios.protocol)
        "protocol": ("str", "plain"),
    },
}


def scenario_schema() -> dict[str, Any]:
    """The scenario schema: the sections of this module, and ``[controller]``
    (:func:`~unified_ic.scenarios.controller_section.controller_schema`) with the table of
    every registered kind that has settings."""
    schema = dict(_BASE_SCHEMA)
    schema["controller"] = controller_schema(controller_kind(n) for n in controller_kinds())
    world = dict(schema["world"])
    for name in engine_names():  # each engine's own table [world.<engine>]
        if engine(name).settings:
            world[name] = dict(engine(name).settings)
    schema["world"] = world
    return schema


#: The value types that are lists of tables: an element's key is ``KEY[i].NAME`` (checked by
#: the list's own validation when the scenario is parsed).
_LISTS = ("patches", "faults", "waypoints")
_INDEXED = re.compile(r"^(?P<name>[^\[\]]+)\[(?P<index>\d+)\]$")


def _part(key: str) -> tuple[str, int | None]:
    """``"patches[0]"`` -> ``("patches", 0)``, ``"table"`` -> ``("table", None)``."""
    match = _INDEXED.match(key)
    return (match["name"], int(match["index"])) if match else (key, None)


def _schema_at(keys: list[str]) -> Any:
    """The schema's entry of a dotted key (a table, a value's ``(type, ...)``, or ``None``
    for the key of a list's element, ``world.table.patches[0].stiffness``)."""
    node: Any = scenario_schema()
    for depth, key in enumerate(keys):
        name, index = _part(key)
        if not isinstance(node, dict) or name not in node:
            where = ".".join(keys[:depth]) or "the top level"
            allowed = list(node) if isinstance(node, dict) else []
            raise UnknownNameError(f"scenario key in {where}", ".".join(keys), allowed)
        node = node[name]
        if index is None:
            continue
        if isinstance(node, dict) or node[0] not in _LISTS:
            raise InvalidParameterError(
                "--set", ".".join(keys),
                f"an index [i] only on a list of tables ({', '.join(_LISTS)}), not on {name}",
            )  # fmt: skip
        if len(keys) > depth + 2:
            raise InvalidParameterError(
                "--set", ".".join(keys), f"one key below {'.'.join(keys[: depth + 1])}"
            )
        return None if len(keys) > depth + 1 else node
    return node


def _element(node: dict[str, Any], key: str, item: str) -> Any:
    """The child ``key`` of ``node`` (made if missing): a table, or with an index the element
    of a list of tables (``index`` = its length appends one)."""
    name, index = _part(key)
    if index is None:
        child = node.setdefault(name, {})
        if not isinstance(child, dict):
            raise InvalidParameterError("--set", item, f"{name} to be a table in the file")
        return child
    items = node.setdefault(name, [])
    if not isinstance(items, list) or index > len(items):
        count = len(items) if isinstance(items, list) else 0
        raise InvalidParameterError(
            "--set", item,
            f"an index of {name} up to {count} (the scenario's list has {count} "
            f"{'entry' if count == 1 else 'entries'}; [{count}] adds one)",
        )  # fmt: skip
    if index == len(items):
        items.append({})
    if not isinstance(items[index], dict):
        raise InvalidParameterError("--set", item, f"{key} to be a table in the file")
    return items[index]


def apply_overrides(table: Mapping[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """A copy of ``table`` with ``KEY=VALUE`` overrides applied (KEY dotted, VALUE TOML; an
    element of a list of tables by its index: ``world.table.patches[0].stiffness=3e3``).

    Raises:
        InvalidParameterError: An override without ``=``, an index out of the list or on a
            key that is no list of tables.
        UnknownNameError: A key the scenario schema does not have (the message lists the
            keys allowed at that level).
    """
    result = copy.deepcopy(dict(table))
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise InvalidParameterError("--set", item, "KEY=VALUE, e.g. controller.n=0.65")
        if any(ord(char) < 32 and char != "\t" for char in item):  # TOML would cut it there
            raise InvalidParameterError(
                "--set", item, "KEY=VALUE on one line, without control characters"
            )
        keys = key.strip().split(".")
        if isinstance(_schema_at(keys), dict):
            raise InvalidParameterError(
                "--set", item, f"a value key below {key.strip()} (it is a table)"
            )
        node = result
        for part in keys[:-1]:
            node = _element(node, part, item)
        name, index = _part(keys[-1])
        if index is None:
            node[name] = parse_value(text.strip())
        else:  # a whole element of a list
            items = node.setdefault(name, [])
            _element(node, keys[-1], item)
            items[index] = parse_value(text.strip())
    return result
