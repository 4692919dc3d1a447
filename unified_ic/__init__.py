"""unified_ic: unified impedance and admittance control, from one degree of freedom to an arm.

The controllers work in task-space error coordinates of any dimension; the paper's 1-DoF
mass is the smallest task space. Main entry points:

- :mod:`unified_ic.controllers`: impedance (3), admittance (4)+(6), and the unified
  switching controller (7) with its reset maps and duty-cycle schedules;
- :mod:`unified_ic.analysis`: the switched linear system, its monodromy matrix and
  batched stability maps (Section III-C);
- :mod:`unified_ic.plants`: the 1-DoF case-study plant and the force sensor model;
- :mod:`unified_ic.casestudy`: the case study of Section IV and its figures;
- the arm: :func:`load_robot` (Pinocchio), :class:`ArmController`, :class:`ArmTableWorld`
  (PyBullet), :func:`load_scenario` / :func:`run_scenario` (:mod:`unified_ic.scenarios`) and
  :class:`ScenarioViewer` (Meshcat). These load on first use, so that ``import unified_ic``
  does not start PyBullet or Meshcat.
"""

from typing import TYPE_CHECKING

from unified_ic._lazy import lazy_attributes

# Every public name loads its module on first use, so that ``import unified_ic`` (and the
# command line's ``--help`` and ``list``) does not import SciPy, Numba, Pinocchio, PyBullet or
# Meshcat until they are needed.
if TYPE_CHECKING:
    from unified_ic.analysis import LinearHybridSystem, StabilityMap
    from unified_ic.analysis.stability_map import stability_map
    from unified_ic.controllers import (
        ADMITTANCE,
        IMPEDANCE,
        AdmittanceController,
        ArmController,
        ConstantDutyCycle,
        ContactStiffnessEstimator,
        HybridController,
        ImpedanceController,
        KnownStiffness,
        NullspacePosture,
        RecursiveStiffnessEstimator,
        SafetyLimits,
        SensorChecks,
        StiffnessAdaptiveDutyCycle,
        TorqueLimits,
    )
    from unified_ic.exceptions import (
        DimensionError,
        InvalidParameterError,
        UnifiedICError,
        UnknownNameError,
    )
    from unified_ic.gains import PositionLoopGains, TargetImpedance
    from unified_ic.models import load_robot
    from unified_ic.models.robot import RobotModel
    from unified_ic.plants import MassSpringPlant, WrenchSensor
    from unified_ic.plants.arm_world import ArmTableWorld
    from unified_ic.plants.table import SurfacePatch, Table
    from unified_ic.references import ConstantReference, StepReference
    from unified_ic.scenarios import ScenarioResult, ScenarioSpec, load_scenario, run_scenario
    from unified_ic.simulation import SimulationLog, simulate
    from unified_ic.spaces import EuclideanSpace, PoseSpace
    from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
    from unified_ic.viewer import ScenarioViewer

__version__ = "0.1.0"

_LAZY = {
    "ADMITTANCE": "unified_ic.controllers",
    "AdmittanceController": "unified_ic.controllers",
    "ArmController": "unified_ic.controllers",
    "ArmTableWorld": "unified_ic.plants.arm_world",
    "ConstantDutyCycle": "unified_ic.controllers",
    "ConstantReference": "unified_ic.references",
    "ContactStiffnessEstimator": "unified_ic.controllers",
    "DimensionError": "unified_ic.exceptions",
    "EuclideanSpace": "unified_ic.spaces",
    "HybridController": "unified_ic.controllers",
    "IMPEDANCE": "unified_ic.controllers",
    "ImpedanceController": "unified_ic.controllers",
    "InvalidParameterError": "unified_ic.exceptions",
    "KnownStiffness": "unified_ic.controllers",
    "LinearHybridSystem": "unified_ic.analysis",
    "MassSpringPlant": "unified_ic.plants",
    "NullspacePosture": "unified_ic.controllers",
    "PoseSpace": "unified_ic.spaces",
    "PositionLoopGains": "unified_ic.gains",
    "RecursiveStiffnessEstimator": "unified_ic.controllers",
    "RobotModel": "unified_ic.models.robot",
    "SafetyLimits": "unified_ic.controllers",
    "SensorChecks": "unified_ic.controllers",
    "ScenarioResult": "unified_ic.scenarios",
    "ScenarioSpec": "unified_ic.scenarios",
    "ScenarioViewer": "unified_ic.viewer",
    "SimulationLog": "unified_ic.simulation",
    "StabilityMap": "unified_ic.analysis",
    "StepReference": "unified_ic.references",
    "StiffnessAdaptiveDutyCycle": "unified_ic.controllers",
    "SurfacePatch": "unified_ic.plants.table",
    "Table": "unified_ic.plants.table",
    "TargetImpedance": "unified_ic.gains",
    "TaskReference": "unified_ic.task",
    "TaskState": "unified_ic.task",
    "TorqueLimits": "unified_ic.controllers",
    "UnifiedICError": "unified_ic.exceptions",
    "UnknownNameError": "unified_ic.exceptions",
    "WrenchMeasurement": "unified_ic.task",
    "WrenchSensor": "unified_ic.plants",
    "load_robot": "unified_ic.models",
    "load_scenario": "unified_ic.scenarios",
    "run_scenario": "unified_ic.scenarios",
    "simulate": "unified_ic.simulation",
    "stability_map": "unified_ic.analysis",
}


__all__ = [
    "ADMITTANCE",
    "IMPEDANCE",
    "AdmittanceController",
    "ArmController",
    "ArmTableWorld",
    "ConstantDutyCycle",
    "ConstantReference",
    "ContactStiffnessEstimator",
    "DimensionError",
    "EuclideanSpace",
    "HybridController",
    "ImpedanceController",
    "InvalidParameterError",
    "KnownStiffness",
    "LinearHybridSystem",
    "MassSpringPlant",
    "NullspacePosture",
    "PoseSpace",
    "PositionLoopGains",
    "RecursiveStiffnessEstimator",
    "RobotModel",
    "SafetyLimits",
    "ScenarioResult",
    "ScenarioSpec",
    "ScenarioViewer",
    "SensorChecks",
    "SimulationLog",
    "StabilityMap",
    "StepReference",
    "StiffnessAdaptiveDutyCycle",
    "SurfacePatch",
    "Table",
    "TargetImpedance",
    "TaskReference",
    "TaskState",
    "TorqueLimits",
    "UnifiedICError",
    "UnknownNameError",
    "WrenchMeasurement",
    "WrenchSensor",
    "__version__",
    "load_robot",
    "load_scenario",
    "run_scenario",
    "simulate",
    "stability_map",
]

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
