"""The registry of controller kinds: every command's controllers, on the arm and on the
paper's 1-DoF mass.

A kind is a name, a builder and what the rest of the stack needs to know of it: whether it
switches (takes ``controller.delta``), whether it takes a fixed duty cycle (``controller.n``),
the schema of its own settings table ``[controller.<name>]``, and whether and how the sampled
analysis linearizes it (:data:`LINEARIZATIONS`). The scenario schema, the command line's
choices (``run``, ``compare``, ``sweep``, ``border`` and ``stability-map --scenario``,
``sim1d``, ``paper``), and the summary's metrics all derive from this registry, so adding a
law is its controller module plus one :func:`register_controller_kind`
(docs/extending.md).

A package of one's own adds kinds to the command line through the entry-point group
``unified_ic.controller_kinds``: each entry point names a :class:`ControllerKind`, which is
registered the first time the registry is read::

    [project.entry-points."unified_ic.controller_kinds"]
    mine = "my_package.laws:MINE"

This module imports no controller: builders import what they need when they run, so that the
command line's ``--help`` stays light. The records are those of
:mod:`~unified_ic.scenarios.kind_types`, the built-in kinds those of
:mod:`~unified_ic.scenarios.builtin_kinds`.
"""

from __future__ import annotations

import importlib.metadata

from unified_ic.exceptions import InvalidParameterError, UnifiedICError, UnknownNameError
from unified_ic.scenarios.controller_section import CONTROLLER_KEYS
from unified_ic.scenarios.kind_types import LINEARIZATIONS, ControllerKind, LawParts

__all__ = [
    "ENTRY_POINT_GROUP",
    "LINEARIZATIONS",
    "ControllerKind",
    "LawParts",
    "controller_kind",
    "controller_kinds",
    "linearized_kinds",
    "register_controller_kind",
]

_KINDS: dict[str, ControllerKind] = {}
_plugins_loaded = False

#: The entry-point group through which installed packages add controller kinds.
ENTRY_POINT_GROUP = "unified_ic.controller_kinds"


def _load_plugins() -> None:
    """Register the built-in kinds (:mod:`unified_ic.scenarios.builtin_kinds`), then the
    kinds that installed packages name in :data:`ENTRY_POINT_GROUP` (once)."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    from unified_ic.scenarios.builtin_kinds import BUILTIN_KINDS

    for builtin in BUILTIN_KINDS:
        if builtin.name not in _KINDS:  # registered before the registry was reset
            register_controller_kind(builtin)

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
    _load_plugins()  # the built-in kinds first: a name of theirs is taken
    from unified_ic.scenarios.values import VALUE_TYPES

    if not kind.name.isidentifier() or kind.name in _KINDS:
        raise InvalidParameterError(
            "controller kind", kind.name, f"a new identifier, not one of {sorted(_KINDS)}"
        )
    if kind.settings and kind.name in CONTROLLER_KEYS:  # its table would shadow a key
        raise InvalidParameterError(
            "controller kind", kind.name, f"a name that is none of {sorted(CONTROLLER_KEYS)}"
        )
    if kind.linearization is not None and kind.linearization not in LINEARIZATIONS:
        raise InvalidParameterError(
            f"linearization of the controller kind {kind.name!r}", kind.linearization,
            f"one of {', '.join(LINEARIZATIONS)}, or None",
        )  # fmt: skip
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


def linearized_kinds() -> tuple[str, ...]:
    """The registered kinds the sampled analysis can decide (a linearization declared)."""
    return tuple(name for name in controller_kinds() if _KINDS[name].linearization is not None)
