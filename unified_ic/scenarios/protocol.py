"""The protocol a scenario is measured with (the key ``metrics.protocol``, ``--protocol``).

- ``"plain"``: the scenario as its file gives it (its motion, duration and windows);
- ``"held"``: the contact hold that the analysis' predictions are checked on
  (:func:`~unified_ic.scenarios.spec.held_contact`, its timing :func:`held_timing`): the
  motion up to its deepest waypoint, approached slowly, then held for :data:`HOLD_S`; the
  contact window is the hold but its first second. The impact of a scenario's own approach
  excites a ringing (and on a stiff table a bounce no linear model sees) that may not have
  died out in a plain contact window: near a border, where the ringing's rate tends to 0,
  the held window shows the trend that the plain one cuts short.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from unified_ic.exceptions import InvalidParameterError

__all__ = ["APPROACH_S", "HOLD_S", "PROTOCOLS", "HeldTiming", "held_timing"]

#: The protocols of ``metrics.protocol``.
PROTOCOLS = ("plain", "held")
#: The held protocol's approach of the deepest waypoint from the one before it [s] ...
APPROACH_S = 10.0
#: ... and its hold there [s] (the contact window: all of it but its first second).
HOLD_S = 7.0

Waypoint = tuple[float, tuple[float, float, float]]


class HeldTiming(NamedTuple):
    """The motion, duration [s] and windows [s] of a scenario's held contact."""

    waypoints: tuple[Waypoint, ...]
    duration: float
    free_window: tuple[float, float]
    contact_window: tuple[float, float]


def held_timing(
    waypoints: Sequence[Waypoint],
    dt: float,
    free_window: tuple[float, float],
    *,
    name: str,
    approach: float = APPROACH_S,
    hold: float = HOLD_S,
) -> HeldTiming:
    """The held contact of scenario ``name``'s motion: up to the deepest waypoint, reached
    ``approach`` [s] after the one before it (slowly: an impact can excite a nonlinear bounce
    that no linear model sees), then held for ``hold`` [s]; the contact window is the hold
    but its first second, the free window the scenario's if it ends before the approach
    starts (else the first sample). The duration is a whole number of samples ``dt``.

    Raises:
        InvalidParameterError: The motion's deepest waypoint is its first (``metrics.
            protocol``: nothing moves down onto the table).
    """
    points = list(waypoints)
    deepest = min(range(len(points)), key=lambda i: (points[i][1][2], i))
    if deepest == 0:
        raise InvalidParameterError(
            "metrics.protocol", "held",
            f"a scenario whose motion moves down onto the table ({name}'s deepest "
            "waypoint is its first)",
        )  # fmt: skip
    before, press = points[deepest - 1], points[deepest]
    arrival = before[0] + approach
    duration = round((arrival + hold) / dt) * dt
    return HeldTiming(
        waypoints=(*points[:deepest], (arrival, press[1])),
        duration=duration,
        free_window=free_window if free_window[1] <= before[0] else (0.0, 0.0),
        contact_window=(arrival + 1.0, duration),
    )
