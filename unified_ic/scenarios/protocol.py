"""The protocol a scenario is measured with (the key ``metrics.protocol``, ``--protocol``).

- ``"plain"``: the scenario as its file gives it (its motion, duration and windows);
- ``"held"``: the contact hold that the analysis' predictions are checked on
  (:func:`held_contact`): the motion up to its deepest waypoint, approached slowly, then held
  for :data:`HOLD_S`; the contact window is the hold but its first second. The impact of a
  scenario's own approach excites a ringing (and on a stiff table a bounce no linear model
  sees) that may not have died out in a plain contact window: near a border, where the
  ringing's rate tends to 0, the held window shows the trend that the plain one cuts short.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from unified_ic.exceptions import InvalidParameterError, UnknownNameError

if TYPE_CHECKING:
    from unified_ic.scenarios.spec import ScenarioSpec

__all__ = ["APPROACH_S", "HOLD_S", "PROTOCOLS", "apply_protocol", "held_contact"]

#: The protocols of ``metrics.protocol``.
PROTOCOLS = ("plain", "held")
#: The held protocol's approach of the deepest waypoint from the one before it [s] ...
APPROACH_S = 10.0
#: ... and its hold there [s] (the contact window: all of it but its first second).
HOLD_S = 7.0


def held_contact(
    spec: ScenarioSpec, *, approach: float = APPROACH_S, hold: float = HOLD_S
) -> ScenarioSpec:
    """``spec`` made into a measurement of the contact's growth rate: its motion up to the
    deepest waypoint, reached ``approach`` [s] after the one before it (slowly: an impact
    can excite a nonlinear bounce that no linear model sees), then held for ``hold`` [s];
    the contact window is the hold but its first second, the free window the scenario's if
    it ends before the approach starts (else the first sample).

    Raises:
        InvalidParameterError: The motion's deepest waypoint is its first (``metrics.
            protocol``: nothing moves down onto the table).
    """
    points = list(spec.waypoints)
    deepest = min(range(len(points)), key=lambda i: (points[i][1][2], i))
    if deepest == 0:
        raise InvalidParameterError(
            "metrics.protocol", "held",
            f"a scenario whose motion moves down onto the table ({spec.name}'s deepest "
            "waypoint is its first)",
        )  # fmt: skip
    before, press = points[deepest - 1], points[deepest]
    arrival = before[0] + approach
    waypoints = (*points[:deepest], (arrival, press[1]))
    duration = round((arrival + hold) / spec.dt) * spec.dt
    window = (arrival + 1.0, duration)
    free = spec.metrics.free_window
    metrics = dataclasses.replace(
        spec.metrics, free_window=free if free[1] <= before[0] else (0.0, 0.0),
        contact_window=window, protocol="held",
    )  # fmt: skip
    return dataclasses.replace(spec, waypoints=waypoints, duration=duration, metrics=metrics)


def apply_protocol(spec: ScenarioSpec) -> ScenarioSpec:
    """``spec`` measured with its ``metrics.protocol`` (see the module's docstring).

    Raises:
        UnknownNameError: An unknown protocol (the message lists :data:`PROTOCOLS`).
        InvalidParameterError: The held protocol of a motion that does not move down, or
            one longer than a run may be.
    """
    from unified_ic.scenarios.checks import MAX_SAMPLES

    protocol = spec.metrics.protocol
    if protocol not in PROTOCOLS:
        raise UnknownNameError("metrics.protocol", protocol, PROTOCOLS)
    if protocol == "plain":
        return spec
    held = held_contact(spec)
    if held.duration / held.dt > MAX_SAMPLES:
        raise InvalidParameterError(
            "metrics.protocol", protocol,
            f"a run of at most {MAX_SAMPLES:g} samples: the held contact takes "
            f"{held.duration:g} s of world.dt = {held.dt:g} s",
        )  # fmt: skip
    return held
