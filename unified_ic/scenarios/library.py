"""The scenario files in scenarios/, looked up by name or path."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from unified_ic.data import data_folder
from unified_ic.exceptions import UnknownNameError
from unified_ic.robots import robot_reference
from unified_ic.robots.settings import SettingsFileError
from unified_ic.scenarios.spec import (
    ScenarioSpec,
    apply_overrides,
    parse_scenario,
    read_scenario_table,
)

__all__ = ["available_scenarios", "load_scenario", "load_scenario_table", "scenario_path"]


def available_scenarios() -> dict[str, str]:
    """Scenario names with their one-line descriptions."""
    listing = {}
    for path in sorted(data_folder("scenarios").glob("*.toml")):
        table = read_scenario_table(path)
        listing[path.stem] = str(table.get("description", "")).strip().splitlines()[0:1]
    return {name: (lines[0] if lines else "") for name, lines in listing.items()}


def scenario_path(name_or_path: str) -> Path:
    """The file of a scenario given by name (in scenarios/) or by path."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" or candidate.parent != Path("."):
        if candidate.is_dir():
            raise SettingsFileError(
                candidate, "a folder, not a scenario file (expected a .toml file)"
            )
        if not candidate.is_file():
            raise SettingsFileError(candidate, "no such scenario file")
        return candidate
    path = data_folder("scenarios") / f"{name_or_path}.toml"
    if not path.is_file():
        raise UnknownNameError("scenario", name_or_path, available_scenarios())
    return path


def load_scenario_table(
    name_or_path: str, overrides: Sequence[str] = ()
) -> tuple[dict[str, Any], str]:
    """The raw table of a scenario with the overrides applied, and its source path.

    A robot file the scenario file names by a relative path (``robot.name``) is the one
    beside the scenario file, whatever the working directory: the path is made absolute
    against the scenario file's folder before the overrides (a path in an override, as on
    the command line, is relative to the working directory)."""
    path = scenario_path(name_or_path)
    table = read_scenario_table(path)
    robot = table.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("name"), str):
        name = robot["name"]
        if robot_reference(name) != name and not Path(name).is_absolute():  # a relative path
            robot["name"] = str((path.resolve().parent / name).resolve())
    return apply_overrides(table, overrides), str(path)


def load_scenario(name_or_path: str, overrides: Sequence[str] = ()) -> ScenarioSpec:
    """Parse a scenario, with ``KEY=VALUE`` overrides applied before validation."""
    table, source = load_scenario_table(name_or_path, overrides)
    return parse_scenario(table, source)
