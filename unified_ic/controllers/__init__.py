"""Task-space interaction controllers: impedance, admittance and their unified switching."""

from unified_ic.controllers.admittance import AdmittanceController
from unified_ic.controllers.arm import AUTO, ArmController, ArmSample, fallback_law
from unified_ic.controllers.base import (
    ADMITTANCE,
    IMPEDANCE,
    ControlMode,
    InteractionController,
)
from unified_ic.controllers.clock import Phase, SampleStep, SwitchingClock
from unified_ic.controllers.faults import FaultState, SensorChecks, SensorMonitor
from unified_ic.controllers.hybrid import DEFAULT_HANDOVER_TIME, RESET_MAPS, HybridController
from unified_ic.controllers.impedance import ImpedanceController
from unified_ic.controllers.safety import SafetyLimits, SafetyMonitor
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
from unified_ic.controllers.torque import NullspacePosture, TorqueLimits

__all__ = [
    "ADMITTANCE",
    "AUTO",
    "DEFAULT_HANDOVER_TIME",
    "IMPEDANCE",
    "RESET_MAPS",
    "AdmittanceController",
    "ArmController",
    "ArmSample",
    "ConstantDutyCycle",
    "ContactStiffnessEstimator",
    "ControlMode",
    "DutyCycleSchedule",
    "FaultState",
    "HybridController",
    "ImpedanceController",
    "InteractionController",
    "KnownStiffness",
    "NullspacePosture",
    "Phase",
    "RecursiveStiffnessEstimator",
    "SafetyLimits",
    "SafetyMonitor",
    "SampleStep",
    "SensorChecks",
    "SensorMonitor",
    "StiffnessAdaptiveDutyCycle",
    "StiffnessSource",
    "SwitchingClock",
    "TimeVaryingDutyCycle",
    "TorqueLimits",
    "fallback_law",
]
