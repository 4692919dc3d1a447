"""A sweep's plan (:class:`SweepPlan`: what it runs, its points, its columns, its record)
from a scenario, its overrides and its grid, checked as ``unified-ic sweep`` checks them
(:func:`plan_sweep`)."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from unified_ic.output_locks import resolved
from unified_ic.scenarios.schema import parse_value
from unified_ic.sweep.grid import GridAxis, grid_points, toml_text
from unified_ic.sweep.point import PointOutcome, PointTask

__all__ = ["SweepPlan", "plan_sweep"]

#: Columns of results.csv after the grid values and before the summary's metrics ...
_LEAD = ("point",)
#: ... and after them.
_TAIL = ("point_wall_time_s", "startup_s", "error")
#: The key of the robot (a name, or a robot file's path).
ROBOT_KEY = "robot.name"


@dataclass(frozen=True)
class SweepPlan:
    """What a sweep runs.

    Attributes:
        scenario: The scenario as given (a name or a file).
        source: The scenario file.
        table: The scenario's table with the sweep's ``--set`` overrides applied.
        overrides: Those overrides.
        axes: The grid.
        summary_keys: The keys of a run's summary (the metric columns).
        version: The version of unified_ic.
    """

    scenario: str
    source: str
    table: dict[str, Any]
    overrides: tuple[str, ...]
    axes: tuple[GridAxis, ...]
    summary_keys: tuple[str, ...]
    version: str

    def points(self) -> list[list[str]]:
        """Each point's overrides, in grid order."""
        return grid_points(self.axes)

    def values(self, index: int) -> list[object]:
        """The grid values of point ``index`` (the first axis slowest)."""
        values = []
        for axis in reversed(self.axes):
            index, place = divmod(index, len(axis.values))
            values.append(axis.values[place])
        return values[::-1]

    def tasks(self, indices: Sequence[int], *, keep_log: bool) -> list[PointTask]:
        """The tasks of the points ``indices``."""
        points = self.points()
        return [PointTask(i, self.table, self.source, tuple(points[i]), keep_log) for i in indices]

    @property
    def columns(self) -> list[str]:
        """The columns of results.csv: the point, its grid values, its verdict and summary,
        its wall times and its error."""
        keys = [key for key in self.summary_keys if key != "verdict"]
        return [*_LEAD, *(axis.key for axis in self.axes), "verdict", *keys, *_TAIL]

    def record(self, folder: Path | None = None) -> dict[str, Any]:
        """The content of sweep.json; with ``folder`` (the sweep's), a robot file is named
        by its path relative to it, not by the absolute path the points run with: the
        record says what the user chose, wherever the command ran."""
        overrides, table = list(self.overrides), self.table
        if folder is not None:
            overrides = [_robot_relative(item, folder) for item in overrides]
            robot = table.get("robot")
            if isinstance(robot, dict) and isinstance(robot.get("name"), str):
                relative = _relative_path(robot["name"], folder)
                table = {**table, "robot": {**robot, "name": relative}}
        return {
            "scenario": self.scenario,
            "source": self.source,
            "overrides": overrides,
            "grid": [{"key": axis.key, "values": list(axis.values)} for axis in self.axes],
            "points": len(self.points()),
            "version": self.version,
            "table": table,
        }

    def row(self, outcome: PointOutcome) -> dict[str, object]:
        """The results.csv row of ``outcome`` (a grid value that is an array or a table as
        its TOML text)."""
        row: dict[str, object] = {"point": outcome.index}
        values = self.values(outcome.index)
        shown = (toml_text(v, bare=False) if isinstance(v, list | dict) else v for v in values)
        row.update(zip((axis.key for axis in self.axes), shown, strict=True))
        row.update({key: value for key, value in outcome.summary.items() if key in self.columns})
        row.update(point_wall_time_s=outcome.wall_time, startup_s=outcome.startup)
        row["error"] = outcome.error
        return row


def _relative_path(name: str, folder: Path) -> str:
    """``name`` (a robot's name or file) as a path relative to ``folder`` if absolute."""
    if not os.path.isabs(name):
        return name
    return os.path.relpath(name, resolved(folder))


def _robot_relative(item: str, folder: Path) -> str:
    """An override ``robot.name=PATH`` with an absolute PATH made relative to ``folder``."""
    key, sep, text = item.partition("=")
    if key.strip() != ROBOT_KEY or not sep:
        return item
    value = parse_value(text.strip())
    if not isinstance(value, str) or not os.path.isabs(value):
        return item
    return f"{key}={json.dumps(_relative_path(value, folder))}"


def plan_sweep(scenario: str, grid: Sequence[str], overrides: Sequence[str] = ()) -> SweepPlan:
    """The plan of a sweep of ``scenario`` (a name or a path) with ``overrides`` (``--set``
    items, ``KEY=VALUE``) over ``grid`` (``--grid`` items, ``KEY=V1,V2,...``): every axis
    value and the grid's first and last points are checked as scenarios (a point that fails
    later for its combination of values is recorded with its error); bad input raises the
    package's one-line errors. Run it with an engine (:mod:`unified_ic.sweep.engines`) into
    a :class:`~unified_ic.sweep.results.SweepFolder`."""
    from unified_ic import __version__
    from unified_ic.robots import robot_settings, warn_links_without_inertia
    from unified_ic.scenarios.library import load_scenario_table
    from unified_ic.scenarios.runner import summary_keys
    from unified_ic.scenarios.spec import ScenarioSpec, apply_overrides, parse_scenario
    from unified_ic.sweep.grid import parse_axis

    def check_spec(spec: ScenarioSpec) -> ScenarioSpec:
        robot_settings(spec.robot)  # an unknown robot is bad input too, not a failed point
        return spec

    table, source = load_scenario_table(scenario, list(overrides))
    base = check_spec(parse_scenario(table, source))
    warn_links_without_inertia(base.robot)  # here, once: the workers keep theirs to themselves
    axes = tuple(parse_axis(item) for item in grid)
    points = grid_points(axes)
    for point in [*([o] for axis in axes for o in axis.overrides()), points[0], points[-1]]:
        check_spec(parse_scenario(apply_overrides(table, point), source))
    return SweepPlan(
        scenario, source, table, tuple(overrides), axes, tuple(summary_keys(base)), __version__
    )
