"""The physics engines an arm world can run on (``world.engine`` of a scenario, ``--engine``).

Each engine is an :class:`~unified_ic.plants.base.ArmWorld` class, imported only when a
world of it is built (a run on one engine never loads the other), with its own scenario
settings (the table ``[world.<engine>]``, refused on the other engine) and the checks
``unified-ic robots --check`` makes of it.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from unified_ic.exceptions import UnknownNameError
from unified_ic.plants.mujoco_contact import (
    DEFAULT_CONTACT_IMPEDANCE,
    DEFAULT_IMPRATIO,
    IMPEDANCE_RANGE,
)

if TYPE_CHECKING:
    from unified_ic.models.robot import RobotModel
    from unified_ic.plants.base import ArmWorld
    from unified_ic.plants.table import Table

__all__ = [
    "DEFAULT_ENGINE",
    "DEFAULT_SOLVER_RESIDUAL",
    "Engine",
    "arm_world",
    "engine",
    "engine_names",
]

#: The engine of a scenario that names none.
DEFAULT_ENGINE = "pybullet"
#: PyBullet's ``solverResidualThreshold`` (1e-9 removes the contact solver's limit cycle).
DEFAULT_SOLVER_RESIDUAL = 1e-9


@dataclass(frozen=True)
class Engine:
    """A physics engine for the arm worlds.

    Attributes:
        name: Its name (``world.engine``).
        title: Its name in reports (``MuJoCo``).
        world: ``module:Class`` of its :class:`~unified_ic.plants.base.ArmWorld`.
        contact_plants: ``module:function`` of its contact's sampled plants
            (:mod:`unified_ic.analysis.contact_plants`, whose
            :func:`~unified_ic.analysis.contact_plants.sampled_contact` loads it): what the
            analysis of an arm on this engine linearizes (each engine names its own: no
            engine borrows another's).
        settings: Its own scenario keys, ``[world.<name>]``: key -> schema entry
            ``(type, default, (low, high))`` of :mod:`unified_ic.scenarios.schema`; each is
            a keyword argument of its world.
        felt_stiffness: The table stiffnesses [N/m] ``robots --check`` presses on ...
        felt_stiffness_tolerance: ... and the largest relative error of the stiffness the
            probe feels there.
    """

    name: str
    title: str
    world: str
    contact_plants: str
    settings: Mapping[str, tuple[Any, ...]] = field(default_factory=dict)
    felt_stiffness: tuple[float, ...] = (5e4,)
    felt_stiffness_tolerance: float = 0.02

    def world_class(self) -> type[ArmWorld]:
        """The world's class (its module imported now)."""
        module, _, name = self.world.partition(":")
        world: type[ArmWorld] = getattr(importlib.import_module(module), name)
        return world


_ENGINES = {
    "pybullet": Engine(
        "pybullet", "PyBullet", "unified_ic.plants.arm_world:ArmTableWorld",
        contact_plants="unified_ic.analysis.contact_plants:implicit_contact",
        settings={"solver_residual": ("positive", DEFAULT_SOLVER_RESIDUAL, (1e-15, 1.0))},
    ),
    "mujoco": Engine(
        "mujoco", "MuJoCo", "unified_ic.plants.mujoco_world:MujocoArmWorld",
        contact_plants="unified_ic.analysis.contact_plants:soft_contact",
        settings={
            # the table contacts' impedance d: their added mass is d / ((1 - d) A)
            "contact_impedance": ("positive", DEFAULT_CONTACT_IMPEDANCE, IMPEDANCE_RANGE),
            # the friction rows' regulariser is the normal's / impratio: sticking creeps less
            "impratio": ("positive", DEFAULT_IMPRATIO, (1.0, 1e8)),
        },
        felt_stiffness=(3e3, 5e4), felt_stiffness_tolerance=1e-4,
    ),
}  # fmt: skip


def engine_names() -> tuple[str, ...]:
    """The engines' names, the default first."""
    return tuple(_ENGINES)


def engine(name: str) -> Engine:
    """The engine ``name``.

    Raises:
        UnknownNameError: No engine of that name (the message lists them).
    """
    try:
        return _ENGINES[name]
    except (KeyError, TypeError):
        raise UnknownNameError("engine", str(name), _ENGINES) from None


def arm_world(name: str, robot: RobotModel, table: Table | None = None, **options: Any) -> ArmWorld:
    """A world of the engine ``name`` with ``robot`` and ``table``; ``options`` are the
    keyword arguments of :class:`~unified_ic.plants.base.ArmWorld` and the engine's own
    settings."""
    return engine(name).world_class()(robot, table, **options)
