"""The injected sensor faults of a scenario, ``[[sensor.faults]]``: each a table of ``kind``,
``start`` [s], ``duration`` [s] and, for the kinds that add a force or a delay, ``magnitude``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.scenarios.schema import TIME_S, _check, _tables
from unified_ic.task import FAULT_KINDS, FAULT_MAGNITUDES

__all__ = ["FaultSpec", "parse_faults"]


@dataclass(frozen=True)
class FaultSpec:
    """An injected sensor fault (see :class:`~unified_ic.plants.sensors.SensorFault`)."""

    kind: str
    start: float
    duration: float
    magnitude: float


_FAULT_KEYS = ("kind", "start", "duration", "magnitude")


def parse_faults(value: Any, where: str) -> tuple[FaultSpec, ...]:
    faults = []
    for name, item in _tables(value, where, _FAULT_KEYS, ("kind", "start", "duration")):
        kind = _check("str", f"{name}.kind", item["kind"])
        if kind not in FAULT_KINDS:
            raise UnknownNameError(f"{name}.kind", kind, FAULT_KINDS)
        faults.append(
            FaultSpec(
                kind=kind,
                start=_check("nonneg", f"{name}.start", item["start"], TIME_S),
                duration=_check("positive", f"{name}.duration", item["duration"], TIME_S),
                magnitude=_fault_magnitude(name, kind, item),
            )
        )
    return tuple(faults)


#: The range of ``magnitude`` for the kinds that have one: [N], or [s] of extra delay.
_MAGNITUDE_RANGES = {"spike": (-1e6, 1e6), "bias_step": (-1e6, 1e6), "delay_spike": (0.0, 1.0)}


def _fault_magnitude(name: str, kind: str, item: dict[str, Any]) -> float:
    """The ``magnitude`` of fault ``name``: required (and not 0) for the kinds that add a
    force or a delay (:data:`~unified_ic.task.FAULT_MAGNITUDES`), refused for those that
    have none (it would be ignored)."""
    where = f"{name}.magnitude"
    if kind not in FAULT_MAGNITUDES:
        if "magnitude" in item:
            raise InvalidParameterError(
                where, item["magnitude"], f"no magnitude: a {kind} fault has none"
            )
        return 0.0
    allowed = f"{FAULT_MAGNITUDES[kind]} other than 0 for a {kind} fault"
    if "magnitude" not in item:
        raise InvalidParameterError(where, "(missing)", allowed)
    magnitude = _check("float", where, item["magnitude"], _MAGNITUDE_RANGES[kind])
    if magnitude == 0.0:
        raise InvalidParameterError(where, item["magnitude"], allowed)
    return float(magnitude)
