"""The registry of controller kinds a scenario can run on the arm.

A kind is a name, a builder and what the rest of the stack needs to know of it: whether it
switches (takes ``controller.delta``), whether it takes a fixed duty cycle (``controller.n``),
and the schema of its own settings table ``[controller.<name>]``. The scenario schema, the
command line's choices, ``compare``'s list and the summary's metrics all derive from this
registry, so adding a law is its controller module plus one :func:`register_controller_kind`
(see "Extending" in the README).

A package of one's own adds kinds to the command line through the entry-point group
``unified_ic.controller_kinds``: each entry point names a :class:`ControllerKind`, which is
registered the first time the registry is read::

    [project.entry-points."unified_ic.controller_kinds"]
    mine = "my_package.laws:MINE"

This module imports no controller: builders import what they need when they run, so that the
command line's ``--help`` stays light.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from unified_ic.exceptions import InvalidParameterError, UnifiedICError, UnknownNameError

if TYPE_CHECKING:
    from unified_ic.controllers import (
        AdmittanceController,
        ContactStiffnessEstimator,
        ImpedanceController,
        InteractionController,
    )
    from unified_ic.scenarios.spec import ControllerSpec

__all__ = [
    "ENTRY_POINT_GROUP",
    "ControllerKind",
    "LawParts",
    "controller_kind",
    "controller_kinds",
    "register_controller_kind",
]


@dataclass(frozen=True)
class LawParts:
    """What every kind is built from: the scenario's impedance and admittance controllers
    on the pose space (the target impedance, the inner position loop and ``dt`` as the
    scenario gives them), and the contact normal into the table."""

    impedance: ImpedanceController
    admittance: AdmittanceController
    dt: float
    contact_normal: tuple[float, float, float]


#: ``build(controller_spec, parts) -> (controller, stiffness estimator or None)``
Builder = Callable[
    ["ControllerSpec", LawParts], "tuple[InteractionController, ContactStiffnessEstimator | None]"
]


@dataclass(frozen=True)
class ControllerKind:
    """A controller kind of the scenarios.

    Attributes:
        name: The value of ``controller.kind`` (and of ``--controller``).
        description: One line, for ``--help`` and the docs.
        build: Makes the interaction controller (and a stiffness estimate, if the kind has
            one, which the runner logs).
        switches: Takes a switching period ``controller.delta``.
        fixed_duty_cycle: Takes a fixed duty cycle ``controller.n`` (``compare`` runs it for
            each ``--n``).
        settings: Schema of its own table ``[controller.<name>]``: key -> (type, default),
            the types of :mod:`unified_ic.scenarios.schema`.
        check: Validates that table once parsed (for relations between its keys).
    """

    name: str
    description: str
    build: Builder
    switches: bool = False
    fixed_duty_cycle: bool = False
    settings: Mapping[str, tuple[Any, ...]] = field(default_factory=dict)
    check: Callable[[Mapping[str, Any]], None] | None = None


_KINDS: dict[str, ControllerKind] = {}
_plugins_loaded = False

#: The entry-point group through which installed packages add controller kinds.
ENTRY_POINT_GROUP = "unified_ic.controller_kinds"


def _load_plugins() -> None:
    """Register the kinds that installed packages name in :data:`ENTRY_POINT_GROUP` (once)."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for entry in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        try:
            kind = entry.load()
        except Exception as error:
            raise UnifiedICError(
                f"the controller kind {entry.name!r} ({entry.value}) of an installed package "
                f"cannot be loaded: {type(error).__name__}: {error}"
            ) from error
        if not isinstance(kind, ControllerKind):
            raise UnifiedICError(
                f"the entry point {entry.name!r} ({entry.value}) names an object of type "
                f"{type(kind).__name__}, not a unified_ic ControllerKind"
            )
        if kind.name not in _KINDS:
            register_controller_kind(kind)


def register_controller_kind(kind: ControllerKind) -> ControllerKind:
    """Add ``kind`` to the registry (a name may be registered once)."""
    from unified_ic.scenarios.keys import controller_keys
    from unified_ic.scenarios.schema import VALUE_TYPES

    if not kind.name.isidentifier() or kind.name in _KINDS:
        raise InvalidParameterError(
            "controller kind", kind.name, f"a new identifier, not one of {sorted(_KINDS)}"
        )
    if kind.settings and kind.name in controller_keys():  # its table would shadow a key
        raise InvalidParameterError(
            "controller kind", kind.name, f"a name that is none of {sorted(controller_keys())}"
        )
    for key, entry in kind.settings.items():
        if not (
            isinstance(entry, tuple) and len(entry) in (2, 3) and entry[0] in VALUE_TYPES
            and (len(entry) == 2 or (isinstance(entry[2], tuple) and len(entry[2]) == 2))
        ):  # fmt: skip
            raise InvalidParameterError(
                f"settings {key!r} of the controller kind {kind.name!r}", entry,
                f"(type, default) or (type, default, (low, high)) with a type of "
                f"{', '.join(VALUE_TYPES)}",
            )  # fmt: skip
    _KINDS[kind.name] = kind
    return kind


def controller_kind(name: str) -> ControllerKind:
    """The registered kind ``name``; an unknown name lists the registered ones."""
    _load_plugins()
    if name not in _KINDS:
        raise UnknownNameError("controller", name, controller_kinds())
    return _KINDS[name]


def controller_kinds() -> tuple[str, ...]:
    """The registered kinds' names, in registration order."""
    _load_plugins()
    return tuple(_KINDS)


# -- the built-in kinds ----------------------------------------------------------------------
def _impedance(spec: ControllerSpec, parts: LawParts) -> tuple[Any, None]:
    return parts.impedance, None


def _admittance(spec: ControllerSpec, parts: LawParts) -> tuple[Any, None]:
    return parts.admittance, None


def _hybrid(spec: ControllerSpec, parts: LawParts) -> tuple[Any, None]:
    from unified_ic.controllers import HybridController

    hybrid = HybridController(
        parts.impedance, parts.admittance, spec.delta, spec.n, reset_map=spec.reset_map,
        handover_time=spec.handover_time,
    )  # fmt: skip
    return hybrid, None


def _adaptive(spec: ControllerSpec, parts: LawParts) -> tuple[Any, Any]:
    from unified_ic.controllers import (
        ContactStiffnessEstimator,
        HybridController,
        StiffnessAdaptiveDutyCycle,
    )

    s = spec.settings["adaptive"]
    estimator = ContactStiffnessEstimator(
        parts.dt, parts.contact_normal, time_constant=s["time_constant"], prior=s["prior"],
        contact_force=s["contact_force"], space=parts.impedance.space,
    )  # fmt: skip
    schedule = StiffnessAdaptiveDutyCycle(
        estimator, s["reference_stiffness"], n_min=s["n_min"], n_max=s["n_max"]
    )
    hybrid = HybridController(
        parts.impedance, parts.admittance, spec.delta, schedule, reset_map=spec.reset_map,
        handover_time=spec.handover_time,
    )  # fmt: skip
    return hybrid, estimator


def _check_adaptive(settings: Mapping[str, Any]) -> None:
    if settings["n_min"] > settings["n_max"]:
        raise InvalidParameterError(
            "controller.adaptive.n_min", settings["n_min"], f"<= n_max = {settings['n_max']:g}"
        )


register_controller_kind(
    ControllerKind("impedance", "impedance control, eq. (3): no force feedback", _impedance)
)
register_controller_kind(
    ControllerKind("admittance", "admittance control, eqs. (4) and (6)", _admittance)
)
register_controller_kind(
    ControllerKind(
        "hybrid",
        "the unified controller, eq. (7): period delta, fixed duty cycle n",
        _hybrid,
        switches=True,
        fixed_duty_cycle=True,
    )
)
register_controller_kind(
    ControllerKind(
        "adaptive",
        "the unified controller with n adapted to the contact stiffness estimated online",
        _adaptive,
        switches=True,
        settings={
            "reference_stiffness": ("positive", 1.5e5),  # [N/m]
            "n_min": ("fraction", 0.0),
            "n_max": ("fraction", 1.0),
            "time_constant": ("positive", 0.05, (0.0, 1e3)),  # [s]
            "prior": ("nonneg", 5e4),  # [N/m]
            "contact_force": ("positive", 2.0, (0.0, 1e6)),  # [N]
        },
        check=_check_adaptive,
    )
)
