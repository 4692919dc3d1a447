"""Task-space interaction controllers: impedance, admittance and their unified switching."""

from unified_ic.controllers.admittance import AdmittanceController
from unified_ic.controllers.admittance_filter import AdmittanceFilter
from unified_ic.controllers.arm import ArmController, ArmSample, NullspacePosture, TorqueLimits
from unified_ic.controllers.base import (
    ADMITTANCE,
    IMPEDANCE,
    ControlMode,
    InteractionController,
)
from unified_ic.controllers.hybrid import RESET_MAPS, HybridController
from unified_ic.controllers.impedance import ImpedanceController
from unified_ic.controllers.schedules import (
    ConstantDutyCycle,
    DutyCycleSchedule,
    StiffnessAdaptiveDutyCycle,
    TimeVaryingDutyCycle,
)
from unified_ic.controllers.stiffness import (
    ContactStiffnessEstimator,
    KnownStiffness,
    RecursiveStiffnessEstimator,
    StiffnessSource,
)

__all__ = [
    "ADMITTANCE",
    "IMPEDANCE",
    "RESET_MAPS",
    "AdmittanceController",
    "AdmittanceFilter",
    "ArmController",
    "ArmSample",
    "ConstantDutyCycle",
    "ContactStiffnessEstimator",
    "ControlMode",
    "DutyCycleSchedule",
    "HybridController",
    "ImpedanceController",
    "InteractionController",
    "KnownStiffness",
    "NullspacePosture",
    "RecursiveStiffnessEstimator",
    "StiffnessAdaptiveDutyCycle",
    "StiffnessSource",
    "TimeVaryingDutyCycle",
    "TorqueLimits",
]
