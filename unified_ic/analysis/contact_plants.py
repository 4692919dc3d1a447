"""Each physics engine's contact of the probe with the table, as the sampled analysis
models it.

The registry of engines (:mod:`unified_ic.plants.engines`) names for each engine a function
here, called with the robot and the world's settings of a scenario, that returns the
engine's :class:`ContactPlants`: the sampled plant of the linearized arm on a table of a
given stiffness, damping and friction. An arm analysed on one engine is so never analysed
with another engine's contact:

- PyBullet (:func:`implicit_contact`): its soft contact acts as an implicit spring-damper
  on the state at the step's end and its friction as a sticking constraint
  (:class:`~unified_ic.analysis.sampled_plants.ImplicitContactPlant`);
- MuJoCo (:func:`soft_contact`): the soft constraint of the state at the step's start with
  its added mass and its soft sticking friction, realised on the probe as the world
  realises it (:class:`~unified_ic.plants.mujoco_contact.ContactRealisation`;
  :class:`~unified_ic.analysis.sampled_plants.SoftContactPlant`).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol

from unified_ic.analysis.sampled_plants import (
    ImplicitContactPlant,
    SampledPlant,
    SoftContactPlant,
)
from unified_ic.validation import FloatArray

if TYPE_CHECKING:
    from unified_ic.models.robot import RobotModel
    from unified_ic.plants.engines import Engine

__all__ = ["ContactPlants", "implicit_contact", "sampled_contact", "soft_contact"]


class ContactPlants(Protocol):
    """The sampled plants of one engine's probe-on-table contact."""

    def __call__(
        self,
        inertia: FloatArray,
        stiffness: float,
        damping: float,
        friction: float,
        normal: FloatArray,
        constraint: FloatArray | None,
    ) -> SampledPlant:
        """The plant of the task inertia ``inertia`` (d x d) on a table of ``stiffness``
        [N/m], ``damping`` [N s/m] and Coulomb ``friction`` along the task direction
        ``normal`` (d,); ``constraint`` (m x d): the contact point's tangential velocities
        of a sticking contact, ``None`` if it slides freely (a frictionless table)."""
        ...


def _implicit(
    inertia: FloatArray,
    stiffness: float,
    damping: float,
    friction: float,
    normal: FloatArray,
    constraint: FloatArray | None,
) -> SampledPlant:
    return ImplicitContactPlant(inertia, stiffness, damping, normal, constraint)


def implicit_contact(
    robot: RobotModel, *, dt: float, payload_mass: float, settings: Mapping[str, Any]
) -> ContactPlants:
    """PyBullet's contact: :class:`~unified_ic.analysis.sampled_plants.ImplicitContactPlant`
    (nothing of the robot or the settings enters it)."""
    return _implicit


class _SoftContact:
    """MuJoCo's contact on a probe of inverse weight ``inverse_weight`` [1/kg]."""

    def __init__(self, inverse_weight: float, impedance: float, impratio: float, dt: float):
        self.inverse_weight, self.impedance = inverse_weight, impedance
        self.impratio, self.dt = impratio, dt

    def __call__(
        self,
        inertia: FloatArray,
        stiffness: float,
        damping: float,
        friction: float,
        normal: FloatArray,
        constraint: FloatArray | None,
    ) -> SampledPlant:
        from unified_ic.plants.mujoco_contact import ContactRealisation

        realised = ContactRealisation(
            stiffness, damping, friction, self.inverse_weight, self.impedance, self.impratio,
            self.dt,
        )  # fmt: skip
        return SoftContactPlant(
            inertia, stiffness, damping, normal, realised.added_mass, constraint,
            realised.friction_mass, realised.friction_damping,
        )  # fmt: skip


def soft_contact(
    robot: RobotModel, *, dt: float, payload_mass: float, settings: Mapping[str, Any]
) -> ContactPlants:
    """MuJoCo's contact, as :class:`~unified_ic.plants.mujoco_world.MujocoArmWorld` realises
    it on the probe of ``robot`` (with ``payload_mass`` [kg]) with the engine's
    ``settings`` (``contact_impedance``, ``impratio``) at the time step ``dt`` [s]: the
    probe's inverse weight comes from MuJoCo's model of the arm."""
    from unified_ic.plants.mujoco_world import MujocoArmWorld

    world = MujocoArmWorld(robot, None, dt=dt, friction=False, payload_mass=payload_mass,
                           **settings)  # fmt: skip
    surface = world.realisation(1.0, 0.0, 0.0)  # the probe's numbers; k, c, mu come later
    world.close()
    return _SoftContact(surface.inverse_weight, surface.impedance, surface.impratio, dt)


def sampled_contact(
    engine: Engine,
    robot: RobotModel,
    *,
    dt: float,
    payload_mass: float = 0.0,
    settings: Mapping[str, Any] | None = None,
) -> ContactPlants:
    """The sampled plants of ``engine``'s contact of ``robot``'s probe (carrying
    ``payload_mass`` [kg]) with the table, at the time step ``dt`` [s] with the engine's
    own ``settings`` (its scenario table ``[world.<name>]``): the function its record names
    (:attr:`~unified_ic.plants.engines.Engine.contact_plants`)."""
    module, _, name = engine.contact_plants.partition(":")
    plants: ContactPlants = getattr(importlib.import_module(module), name)(
        robot, dt=dt, payload_mass=payload_mass, settings=dict(settings or {})
    )
    return plants
