"""unified_ic: unified impedance and admittance control, from one degree of freedom to an arm.

The controllers work in task-space error coordinates of any dimension; the paper's 1-DoF
mass is the smallest task space. Main entry points:

- :mod:`unified_ic.controllers`: impedance (3), admittance (4)+(6), and the unified
  switching controller (7) with its reset maps and duty-cycle schedules;
- :mod:`unified_ic.analysis`: the switched linear system, its monodromy matrix and
  batched stability maps (Section III-C);
- :mod:`unified_ic.plants`: the 1-DoF case-study plant and the force sensor model;
- :mod:`unified_ic.casestudy`: the case study of Section IV and its figures.
"""

from unified_ic.analysis import LinearHybridSystem, StabilityMap, stability_map
from unified_ic.controllers import (
    ADMITTANCE,
    IMPEDANCE,
    AdmittanceController,
    ConstantDutyCycle,
    HybridController,
    ImpedanceController,
    KnownStiffness,
    RecursiveStiffnessEstimator,
    StiffnessAdaptiveDutyCycle,
)
from unified_ic.exceptions import (
    DimensionError,
    InvalidParameterError,
    UnifiedICError,
    UnknownNameError,
)
from unified_ic.gains import PositionLoopGains, TargetImpedance
from unified_ic.plants import MassSpringPlant, WrenchSensor
from unified_ic.references import ConstantReference, StepReference
from unified_ic.simulation import SimulationLog, simulate
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement

__version__ = "0.1.0"

__all__ = [
    "ADMITTANCE",
    "IMPEDANCE",
    "AdmittanceController",
    "ConstantDutyCycle",
    "ConstantReference",
    "DimensionError",
    "HybridController",
    "ImpedanceController",
    "InvalidParameterError",
    "KnownStiffness",
    "LinearHybridSystem",
    "MassSpringPlant",
    "PositionLoopGains",
    "RecursiveStiffnessEstimator",
    "SimulationLog",
    "StabilityMap",
    "StepReference",
    "StiffnessAdaptiveDutyCycle",
    "TargetImpedance",
    "TaskReference",
    "TaskState",
    "UnifiedICError",
    "UnknownNameError",
    "WrenchMeasurement",
    "WrenchSensor",
    "__version__",
    "simulate",
    "stability_map",
]
