"""A sweep's plan from a scenario, its overrides and its grid, checked as ``unified-ic
sweep`` checks them."""

from __future__ import annotations

from collections.abc import Sequence

from unified_ic.sweep.results import SweepPlan

__all__ = ["plan_sweep"]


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
    from unified_ic.sweep.grid import grid_points, parse_axis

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
