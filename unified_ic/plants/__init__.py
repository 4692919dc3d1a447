"""Simulated plants and their sensor models."""

from unified_ic.plants.base import Plant
from unified_ic.plants.mass_spring import MassSpringPlant, propagate_linear
from unified_ic.plants.sensors import WrenchSensor

__all__ = ["MassSpringPlant", "Plant", "WrenchSensor", "propagate_linear"]
