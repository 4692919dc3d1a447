"""What one sample of the arm controller gives (:class:`ArmSample`), and how its parts are
made when they are not given (:data:`AUTO`, :func:`fallback_law`)."""

from __future__ import annotations

import enum
from typing import NamedTuple

from unified_ic.controllers.admittance import AdmittanceController
from unified_ic.controllers.base import ControlMode, InteractionController
from unified_ic.controllers.hybrid import HybridController
from unified_ic.controllers.impedance import ImpedanceController
from unified_ic.models.base import TaskSpaceDynamics
from unified_ic.task import TaskReference
from unified_ic.validation import FloatArray

__all__ = ["AUTO", "ArmSample", "Auto", "fallback_law"]


class Auto(enum.Enum):
    """The value of :data:`AUTO`."""

    AUTO = "auto"


#: A part of :class:`ArmController` made as the scenarios make it (the default).
AUTO = Auto.AUTO


class ArmSample(NamedTuple):
    """What one sample of :class:`ArmController` produced (:meth:`ArmController.sample`).

    Attributes:
        torque: The commanded joint torques [N m], after the limits.
        raw_torque: The torques before the limits.
        task_force: The interaction law's task force [N, N m].
        dynamics: The model's terms at this sample (pose, J, Lambda, ...).
        saturated: Whether a limit changed the torques.
        mode: The causality of the law that ran (impedance 0, admittance 1).
        duty_cycle: Its admittance fraction n of the current period.
        switched: Whether the scheduled law reset its admittance filter at this sample.
        fault: What the sensor monitor made of the sample
            (:class:`~unified_ic.controllers.faults.FaultState`; 0 without a monitor).
        wrench: The wrench the law was given, as the monitor passed it (the sample, or the
            last good one) [N, N m].
        stiffness: The adaptive law's contact-stiffness estimate [N/m] (nan without one).
        reference: The reference the law tracked (the held pose during a safe stop).
        trip: Why a safe stop holds the arm (one line, from the sample that tripped on),
            else ``None``.
        stopped_at: The time of the trip [s], else ``None``.
        stop_over: The stop has held for the safety limits' ``stop_duration``: the loop ends
            the motion after this sample.
    """

    torque: FloatArray
    raw_torque: FloatArray
    task_force: FloatArray
    dynamics: TaskSpaceDynamics
    saturated: bool
    mode: ControlMode
    duty_cycle: float
    switched: bool
    fault: int
    wrench: FloatArray
    stiffness: float
    reference: TaskReference
    trip: str | None
    stopped_at: float | None
    stop_over: bool


def fallback_law(law: InteractionController) -> ImpedanceController | None:
    """The impedance law that stands in for ``law`` when its force sensor fails or a safe stop
    holds the arm: its own impedance law (the hybrid's, or the impedance controller itself),
    the impedance law of an admittance controller's target, else ``None``."""
    if isinstance(law, ImpedanceController):
        return law
    if isinstance(law, HybridController):
        return law.impedance
    if isinstance(law, AdmittanceController):
        return ImpedanceController(law.target, law.dt, law.space)
    return None
