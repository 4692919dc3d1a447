"""Task-space interaction controllers: impedance, admittance and their unified switching,
and the arm controller that is the whole controller of an arm.

Every public name loads its module on first use (the compiled kernels load with the laws), so
that reading :mod:`unified_ic.controllers.defaults` (the scenario schema does) imports nothing
heavy."""

from typing import TYPE_CHECKING

from unified_ic._lazy import lazy_attributes

if TYPE_CHECKING:
    from unified_ic.controllers.admittance import AdmittanceController
    from unified_ic.controllers.arm import AUTO, ArmController, ArmSample, fallback_law
    from unified_ic.controllers.base import (
        ADMITTANCE,
        IMPEDANCE,
        ControlMode,
        InteractionController,
    )
    from unified_ic.controllers.clock import Phase, SampleStep, SwitchingClock
    from unified_ic.controllers.defaults import DEFAULT_HANDOVER_TIME
    from unified_ic.controllers.faults import FaultState, SensorChecks, SensorMonitor
    from unified_ic.controllers.hybrid import RESET_MAPS, HybridController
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

_LAZY = {
    "ADMITTANCE": "unified_ic.controllers.base",
    "AUTO": "unified_ic.controllers.arm",
    "AdmittanceController": "unified_ic.controllers.admittance",
    "ArmController": "unified_ic.controllers.arm",
    "ArmSample": "unified_ic.controllers.arm",
    "ConstantDutyCycle": "unified_ic.controllers.schedules",
    "ContactStiffnessEstimator": "unified_ic.controllers.stiffness",
    "ControlMode": "unified_ic.controllers.base",
    "DEFAULT_HANDOVER_TIME": "unified_ic.controllers.defaults",
    "DutyCycleSchedule": "unified_ic.controllers.schedules",
    "FaultState": "unified_ic.controllers.faults",
    "HybridController": "unified_ic.controllers.hybrid",
    "IMPEDANCE": "unified_ic.controllers.base",
    "ImpedanceController": "unified_ic.controllers.impedance",
    "InteractionController": "unified_ic.controllers.base",
    "KnownStiffness": "unified_ic.controllers.stiffness",
    "NullspacePosture": "unified_ic.controllers.torque",
    "Phase": "unified_ic.controllers.clock",
    "RESET_MAPS": "unified_ic.controllers.hybrid",
    "RecursiveStiffnessEstimator": "unified_ic.controllers.stiffness",
    "SafetyLimits": "unified_ic.controllers.safety",
    "SafetyMonitor": "unified_ic.controllers.safety",
    "SampleStep": "unified_ic.controllers.clock",
    "SensorChecks": "unified_ic.controllers.faults",
    "SensorMonitor": "unified_ic.controllers.faults",
    "StiffnessAdaptiveDutyCycle": "unified_ic.controllers.schedules",
    "StiffnessSource": "unified_ic.controllers.stiffness",
    "SwitchingClock": "unified_ic.controllers.clock",
    "TimeVaryingDutyCycle": "unified_ic.controllers.schedules",
    "TorqueLimits": "unified_ic.controllers.torque",
    "fallback_law": "unified_ic.controllers.arm",
}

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

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
