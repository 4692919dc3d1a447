"""Simulated plants and their sensor models: the 1-DoF mass, and the arm in a physics engine
(PyBullet or MuJoCo: :mod:`unified_ic.plants.engines`). The 1-DoF mass (it needs SciPy) is
imported on first use."""

from typing import TYPE_CHECKING

from unified_ic._lazy import lazy_attributes
from unified_ic.plants.base import ArmWorld, Plant
from unified_ic.plants.sensors import WrenchSensor
from unified_ic.plants.table import SurfacePatch, Table, default_damping

if TYPE_CHECKING:
    from unified_ic.plants.mass_spring import MassSpringPlant, propagate_linear

__all__ = [
    "ArmWorld",
    "MassSpringPlant",
    "Plant",
    "SurfacePatch",
    "Table",
    "WrenchSensor",
    "default_damping",
    "propagate_linear",
]

__getattr__, __dir__ = lazy_attributes(
    __name__,
    {name: "unified_ic.plants.mass_spring" for name in ("MassSpringPlant", "propagate_linear")},
    __all__,
)
