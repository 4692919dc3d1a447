"""Simulated plants and their sensor models: the 1-DoF mass, and the arm in PyBullet."""

from unified_ic.plants.base import Plant
from unified_ic.plants.mass_spring import MassSpringPlant, propagate_linear
from unified_ic.plants.sensors import WrenchSensor
from unified_ic.plants.table import SurfacePatch, Table, default_damping

__all__ = [
    "MassSpringPlant",
    "Plant",
    "SurfacePatch",
    "Table",
    "WrenchSensor",
    "default_damping",
    "propagate_linear",
]
