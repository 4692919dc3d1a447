"""The grid of a sweep: scenario keys and their values, and the points they span.

A grid axis is written ``KEY=V1,V2,...``: a scenario key (any key ``--set`` takes, e.g.
``world.table.stiffness`` or ``controller.n``) and a list of values, each a TOML value (a
number, ``true``, a quoted string, a bare word such as ``hybrid``, an array: for a key whose
value is a list of tables, ``sensor.faults`` or ``world.table.patches``, an array of inline
tables such as ``[{kind = "dropout", start = 1.0, duration = 0.1}]``, or ``[]``), or a range
``log:START:STOP:COUNT`` (geometric) or ``lin:START:STOP:COUNT`` (evenly spaced, COUNT at
most :data:`MAX_POINTS`), both ends included. The points of a sweep are the product of its
axes, the first axis varying slowest; each point is a list of ``KEY=VALUE`` overrides for
:func:`unified_ic.scenarios.load_scenario`.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass

from unified_ic.exceptions import InvalidParameterError
from unified_ic.scenarios.keys import apply_overrides
from unified_ic.scenarios.schema import parse_value

__all__ = ["MAX_POINTS", "GridAxis", "grid_points", "parse_axis", "toml_text"]

#: The most points one sweep may have (the product of its axes).
MAX_POINTS = 100_000
#: Bare words that TOML reads as another type: a string of that text is quoted.
_TOML_WORDS = ("true", "false", "inf", "nan")


@dataclass(frozen=True)
class GridAxis:
    """One axis of a sweep's grid.

    Attributes:
        key: The scenario key (dotted).
        values: Its values, in order (parsed TOML values: numbers, booleans, strings).
    """

    key: str
    values: tuple[object, ...]

    def overrides(self) -> list[str]:
        """``KEY=VALUE`` for each value, as ``--set`` takes them."""
        return [f"{self.key}={toml_text(value)}" for value in self.values]


def toml_text(value: object, *, bare: bool = True) -> str:
    """``value`` (a parsed TOML value: a number, boolean, string, array or inline table) as
    TOML text that parses back to it; a string that is a name stays a bare word if ``bare``
    (as ``--set`` takes ``kind=hybrid``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        word = bare and value.isidentifier() and value not in _TOML_WORDS
        return value if word else json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_text(item, bare=False) for item in value) + "]"
    if isinstance(value, dict):
        items = (f"{_toml_key(key)} = {toml_text(item, bare=False)}" for key, item in value.items())
        return "{ " + ", ".join(items) + " }" if value else "{}"
    return str(value)


def _toml_key(key: object) -> str:
    text = str(key)
    bare = text and all(char.isascii() and (char.isalnum() or char in "_-") for char in text)
    return text if bare else json.dumps(text, ensure_ascii=False)


def _split(text: str) -> list[str]:
    """``text`` split at the commas outside brackets and quotes."""
    parts: list[str] = []
    current: list[str] = []
    depth, quote = 0, ""
    for char in text:
        if quote:
            quote = "" if char == quote else quote
        elif char in "\"'":
            quote = char
        elif char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append("".join(current).strip())
            current = []
            continue
        current.append(char)
    parts.append("".join(current).strip())
    return parts


def _range(item: str, text: str) -> tuple[float, ...]:
    """``log:START:STOP:COUNT`` or ``lin:START:STOP:COUNT``."""
    allowed = "log:START:STOP:COUNT or lin:START:STOP:COUNT with numbers and an integer COUNT >= 1"
    kind, *fields = text.split(":")
    if len(fields) != 3:
        raise InvalidParameterError("--grid", item, allowed)
    try:
        start, stop = float(fields[0]), float(fields[1])
        count = int(fields[2])
    except ValueError:
        raise InvalidParameterError("--grid", item, allowed) from None
    if not (math.isfinite(start) and math.isfinite(stop)) or count < 1:
        raise InvalidParameterError("--grid", item, allowed)
    if count > MAX_POINTS:  # before its values are made
        raise InvalidParameterError("--grid", item, f"a COUNT of at most {MAX_POINTS} (points)")
    if count == 1:
        if start != stop:
            raise InvalidParameterError("--grid", item, "COUNT >= 2 when START != STOP")
        return (start,)
    if kind == "log":
        if start <= 0.0 or stop <= 0.0:
            raise InvalidParameterError("--grid", item, "log: ranges of positive numbers")
        ratio = math.log(stop / start) / (count - 1)
        values = [start * math.exp(ratio * i) for i in range(count)]
    else:
        values = [start + (stop - start) * i / (count - 1) for i in range(count)]
    values[-1] = stop  # both ends exactly
    return tuple(values)


def parse_axis(item: str) -> GridAxis:
    """A grid axis from ``KEY=V1,V2,...`` (see the module's docstring).

    Raises:
        InvalidParameterError: No ``=``, an empty value list or value, a malformed range,
            or a key that is a table.
        UnknownNameError: A key the scenario schema does not have.
    """
    key, sep, text = item.partition("=")
    key, text = key.strip(), text.strip()
    if not sep or not key:
        raise InvalidParameterError("--grid", item, "KEY=V1,V2,... e.g. controller.n=0.2,0.5")
    values: list[object] = []
    for part in _split(text):
        if not part:
            raise InvalidParameterError("--grid", item, "a non-empty value between the commas")
        if part.split(":", 1)[0] in ("log", "lin") and ":" in part:
            values.extend(_range(item, part))
        else:
            values.append(parse_value(part))
    apply_overrides({}, [f"{key}={toml_text(values[0])}"])  # the key must be a value key
    if len(set(map(toml_text, values))) != len(values):
        raise InvalidParameterError("--grid", item, "each value once")
    return GridAxis(key, tuple(values))


def grid_points(axes: Sequence[GridAxis]) -> list[list[str]]:
    """The points of ``axes`` (their product, the first axis slowest), each a list of
    ``KEY=VALUE`` overrides.

    Raises:
        InvalidParameterError: No axis, a key on two axes, or more than :data:`MAX_POINTS`.
    """
    if not axes:
        raise InvalidParameterError("--grid", "none", "at least one --grid KEY=V1,V2,...")
    keys = [axis.key for axis in axes]
    repeated = sorted({key for key in keys if keys.count(key) > 1})
    if repeated:
        raise InvalidParameterError("--grid", repeated[0], "each key on one axis only")
    count = math.prod(len(axis.values) for axis in axes)
    if count > MAX_POINTS:
        raise InvalidParameterError("--grid", f"{count} points", f"at most {MAX_POINTS}")
    return [list(point) for point in itertools.product(*(axis.overrides() for axis in axes))]
