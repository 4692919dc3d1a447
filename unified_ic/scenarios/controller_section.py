"""A scenario's ``[controller]`` table, in one place: its keys, the record it parses into and
the parsing.

Each key is declared once with its type, default and range (the types of
:mod:`unified_ic.scenarios.schema`); the defaults the controller component shares with the
scenarios come from :mod:`unified_ic.controllers.defaults`, so that a controller built by hand
with its defaults and one built from a table that leaves the keys out are the same. Each
registered kind with settings adds its own table ``[controller.<kind>]``
(:mod:`unified_ic.scenarios.kinds`, which the schema reads them from).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from unified_ic.controllers.defaults import (
    DEFAULT_HANDOVER_TIME,
    DEFAULT_HOLD_TIME,
    DEFAULT_NULLSPACE_DAMPING,
    DEFAULT_NULLSPACE_STIFFNESS,
    DEFAULT_RECOVERY_TIME,
)
from unified_ic.scenarios.values import AUTO

__all__ = [
    "AUTO",
    "CONTROLLER_KEYS",
    "NOMINAL_NULLSPACE",
    "NOMINAL_STIFFNESS",
    "ControllerSpec",
    "KindTable",
    "controller_schema",
    "parse_controller",
]


class KindTable(Protocol):
    """What the section reads of a controller kind (:class:`~unified_ic.scenarios.kinds.
    ControllerKind`): its name and its own table's schema and check."""

    @property
    def name(self) -> str: ...

    @property
    def settings(self) -> Mapping[str, tuple[Any, ...]]: ...

    @property
    def check(self) -> Callable[[Mapping[str, Any]], None] | None: ...


#: The target stiffness K_d [N/m, N m/rad] an "auto" entry of ``controller.impedance.stiffness``
#: starts from (lowered where the arm cannot hold it: :func:`~unified_ic.controllers.
#: model_gains.limited_stiffness`): the same on every arm that can.
NOMINAL_STIFFNESS = (800.0, 800.0, 800.0, 30.0, 30.0, 30.0)
#: The null-space gains (K_n [N m/rad], D_n [N m s/rad]) "auto" starts from (lowered where
#: the arm cannot hold them: :func:`~unified_ic.controllers.model_gains.
#: limited_nullspace_gains`).
NOMINAL_NULLSPACE = (DEFAULT_NULLSPACE_STIFFNESS, DEFAULT_NULLSPACE_DAMPING)

#: The keys of ``[controller]`` that every kind shares: key -> (type, default[, range]).
CONTROLLER_KEYS: dict[str, Any] = {
    "kind": ("str", "hybrid"),
    "n": ("fraction", 0.5),
    "delta": ("positive", 0.02, (0.0, 100.0)),  # [s], as --delta
    "reset_map": ("str", "continuous"),
    # the switch back to impedance: the force moves from the admittance law to the
    # impedance law over this time [s], centred on the switch (0: the paper's S_ia, a jump)
    "handover_time": ("nonneg", DEFAULT_HANDOVER_TIME, (0.0, 10.0)),
    "impedance": {
        # [N/m, N m/rad]; a rotational entry "auto": NOMINAL_STIFFNESS's, lowered where the
        # arm's task inertia cannot hold it at the sampling rate (controllers.model_gains)
        "stiffness": ("stiffness6", (800.0, 800.0, 800.0, AUTO, AUTO, AUTO), (0.0, 1e7)),
        "damping_ratio": ("positive", 0.7, (0.0, 100.0)),
        "inertia": ("inertia", "model", (0.0, 1e6)),  # [kg, kg m^2]
    },
    "position_loop": {
        "bandwidth": ("positive", 100.0, (0.0, 1e5)),  # [rad/s]
        "damping_ratio": ("positive", 0.7, (0.0, 100.0)),
    },
    # "auto": DEFAULT_NULLSPACE_STIFFNESS and _DAMPING, lowered where the arm's null-space
    # inertia cannot hold them at the sampling rate (controllers.model_gains)
    "nullspace": {
        "stiffness": ("nonneg_or_auto", AUTO, (0.0, 1e6)),  # [N m/rad]
        "damping": ("nonneg_or_auto", AUTO, (0.0, 1e5)),  # [N m s/rad]
    },
    "limits": {
        "torque": ("bool", True),
        "torque_rate": ("bool", True),
    },
    # a bad wrench sample (not finite, not fresh, out of range, implausible) is replaced by
    # the last good one for hold_time [s]; then impedance control (no force sensor) takes
    # over until the sensor has been good for recovery_time [s]
    "fallback": {
        "hold_time": ("nonneg", DEFAULT_HOLD_TIME, (0.0, 10.0)),
        "recovery_time": ("nonneg", DEFAULT_RECOVERY_TIME, (0.0, 100.0)),
    },
}


@dataclass(frozen=True)
class ControllerSpec:
    """The controller of a scenario (gains in SI units; the keys of :data:`CONTROLLER_KEYS`)."""

    kind: str
    n: float
    delta: float
    reset_map: str
    handover_time: float
    #: six numbers, the rotational ones possibly "auto" (:data:`AUTO`)
    impedance_stiffness: tuple[float | str, ...]
    impedance_damping_ratio: float
    impedance_inertia: str | tuple[float, ...]
    position_bandwidth: float
    position_damping_ratio: float
    nullspace_stiffness: float | str
    nullspace_damping: float | str
    torque_limits: bool
    torque_rate_limits: bool
    fallback_hold_time: float
    fallback_recovery_time: float
    #: each registered kind's own table ``[controller.<kind>]`` (for the kinds that have one)
    settings: Mapping[str, Mapping[str, Any]]


def controller_schema(kinds: Iterable[KindTable]) -> dict[str, Any]:
    """The ``[controller]`` schema: :data:`CONTROLLER_KEYS` and the table of each of ``kinds``
    that has settings (the registry keeps their names off the shared keys)."""
    schema = dict(CONTROLLER_KEYS)
    for kind in kinds:
        if kind.settings:
            schema[kind.name] = dict(kind.settings)
    return schema


def parse_controller(values: Mapping[str, Any], kinds: Iterable[KindTable]) -> ControllerSpec:
    """The :class:`ControllerSpec` of a ``[controller]`` table validated against
    :func:`controller_schema` of ``kinds``; each kind's ``check`` runs on its own table."""
    settings = {}
    for kind in kinds:
        if kind.settings:
            settings[kind.name] = values[kind.name]
            if kind.check is not None:
                kind.check(settings[kind.name])
    impedance, loop = values["impedance"], values["position_loop"]
    nullspace, limits, fallback = values["nullspace"], values["limits"], values["fallback"]
    return ControllerSpec(
        kind=values["kind"],
        n=values["n"],
        delta=values["delta"],
        reset_map=values["reset_map"],
        handover_time=values["handover_time"],
        impedance_stiffness=impedance["stiffness"],
        impedance_damping_ratio=impedance["damping_ratio"],
        impedance_inertia=impedance["inertia"],
        position_bandwidth=loop["bandwidth"],
        position_damping_ratio=loop["damping_ratio"],
        nullspace_stiffness=nullspace["stiffness"],
        nullspace_damping=nullspace["damping"],
        torque_limits=limits["torque"],
        torque_rate_limits=limits["torque_rate"],
        fallback_hold_time=fallback["hold_time"],
        fallback_recovery_time=fallback["recovery_time"],
        settings=settings,
    )
