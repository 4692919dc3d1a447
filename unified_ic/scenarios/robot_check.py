"""What a robot file is checked for before it is trusted (``unified-ic robots --check``): the
model's and the engine's checks (:func:`~unified_ic.plants.agreement.check_model`) and what
the scenarios need of the arm (:func:`~unified_ic.scenarios.robot_needs.scenario_needs`)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence

from unified_ic.models.robot import RobotModel
from unified_ic.plants.agreement import RobotCheck, check_model
from unified_ic.plants.engines import DEFAULT_ENGINE
from unified_ic.scenarios.library import available_scenarios, load_scenario
from unified_ic.scenarios.needs_findings import ScenarioNeeds
from unified_ic.scenarios.robot_needs import grouped, scenario_needs

__all__ = ["check_robot"]


def check_robot(
    robot: RobotModel, engine: str = DEFAULT_ENGINE, scenarios: Sequence[str] | None = None
) -> RobotCheck:
    """The checks of :func:`~unified_ic.plants.agreement.check_model` (the home posture,
    ``engine`` against Pinocchio, the stiffness the probe feels), and what the ``scenarios``
    (names or files; default every shipped one) need of the arm: their motions' reach and
    conditioning, their laws' stability in free space, gravity, joint friction. Their
    problems and warnings join the report's, one line each."""
    report = check_model(robot, engine)
    needs = _scenario_needs(robot, scenarios)
    return dataclasses.replace(
        report,
        problems=[*report.problems, *grouped([line for need in needs for line in need.problems])],
        scenario_needs=[dataclasses.asdict(need) for need in needs],
        warnings=grouped([line for need in needs for line in need.warnings]),
    )


def _scenario_needs(robot: RobotModel, scenarios: Sequence[str] | None) -> list[ScenarioNeeds]:
    """:func:`~unified_ic.scenarios.robot_needs.scenario_needs` of each scenario on
    ``robot`` (named by its file, so that a robot file of one's own is the one checked)."""
    names = list(available_scenarios()) if scenarios is None else list(scenarios)
    reference = json.dumps(robot.settings.source or robot.settings.name)  # a TOML string
    return [
        scenario_needs(load_scenario(name, [f"robot.name={reference}"]), robot) for name in names
    ]
