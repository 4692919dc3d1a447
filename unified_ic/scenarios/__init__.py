"""Table-contact scenarios of the arm: files, building, running, metrics and plots.

A scenario file (``scenarios/*.toml``) names a robot, a table with patches, a probe motion,
a sensor model and a controller; :func:`load_scenario` parses it (with ``--set``-style
overrides), :func:`run_scenario` simulates it in PyBullet and returns the log, the summary
metrics and the verdict.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from unified_ic._lazy import lazy_attributes

if TYPE_CHECKING:
    from unified_ic.scenarios.build import ScenarioSetup, build_scenario
    from unified_ic.scenarios.kinds import (
        ControllerKind,
        LawParts,
        controller_kind,
        controller_kinds,
        register_controller_kind,
    )
    from unified_ic.scenarios.library import (
        available_scenarios,
        load_scenario,
        load_scenario_table,
        scenario_path,
    )
    from unified_ic.scenarios.metrics import summarize, verdict
    from unified_ic.scenarios.plots import plot_comparison, plot_run
    from unified_ic.scenarios.runner import ScenarioResult, run_scenario
    from unified_ic.scenarios.spec import ScenarioSpec, parse_scenario

# Imported on first use: the light modules (spec, metrics) must not pull in PyBullet,
# Pinocchio and matplotlib, which the command line loads only for the commands that run.
_LAZY = {
    "ScenarioSetup": "unified_ic.scenarios.build",
    "build_scenario": "unified_ic.scenarios.build",
    "available_scenarios": "unified_ic.scenarios.library",
    "load_scenario": "unified_ic.scenarios.library",
    "load_scenario_table": "unified_ic.scenarios.library",
    "scenario_path": "unified_ic.scenarios.library",
    "summarize": "unified_ic.scenarios.metrics",
    "verdict": "unified_ic.scenarios.metrics",
    "plot_comparison": "unified_ic.scenarios.plots",
    "plot_run": "unified_ic.scenarios.plots",
    "ScenarioResult": "unified_ic.scenarios.runner",
    "run_scenario": "unified_ic.scenarios.runner",
    "ControllerKind": "unified_ic.scenarios.kinds",
    "LawParts": "unified_ic.scenarios.kinds",
    "controller_kind": "unified_ic.scenarios.kinds",
    "controller_kinds": "unified_ic.scenarios.kinds",
    "register_controller_kind": "unified_ic.scenarios.kinds",
    "ScenarioSpec": "unified_ic.scenarios.spec",
    "parse_scenario": "unified_ic.scenarios.spec",
}


__all__ = [
    "ControllerKind",
    "LawParts",
    "ScenarioResult",
    "ScenarioSetup",
    "ScenarioSpec",
    "available_scenarios",
    "build_scenario",
    "controller_kind",
    "controller_kinds",
    "load_scenario",
    "load_scenario_table",
    "parse_scenario",
    "plot_comparison",
    "plot_run",
    "register_controller_kind",
    "run_scenario",
    "scenario_path",
    "summarize",
    "verdict",
]

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
