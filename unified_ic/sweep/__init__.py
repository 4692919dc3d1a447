"""Sweeps: a scenario run at every point of a grid of its keys, on local worker processes
or the workers of a Dask cluster, into a folder a stopped sweep resumes from
(``unified-ic sweep``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from unified_ic._lazy import lazy_attributes

if TYPE_CHECKING:
    from unified_ic.sweep.engines import cluster_outcomes, connect, local_outcomes
    from unified_ic.sweep.grid import GridAxis, grid_points, parse_axis
    from unified_ic.sweep.plan import SweepPlan, plan_sweep
    from unified_ic.sweep.point import PointOutcome, PointTask, run_point
    from unified_ic.sweep.results import SweepFolder, read_results

_LAZY = {
    "cluster_outcomes": "unified_ic.sweep.engines",
    "connect": "unified_ic.sweep.engines",
    "local_outcomes": "unified_ic.sweep.engines",
    "GridAxis": "unified_ic.sweep.grid",
    "grid_points": "unified_ic.sweep.grid",
    "parse_axis": "unified_ic.sweep.grid",
    "plan_sweep": "unified_ic.sweep.plan",
    "PointOutcome": "unified_ic.sweep.point",
    "PointTask": "unified_ic.sweep.point",
    "run_point": "unified_ic.sweep.point",
    "SweepFolder": "unified_ic.sweep.results",
    "SweepPlan": "unified_ic.sweep.plan",
    "read_results": "unified_ic.sweep.results",
}

__all__ = [
    "GridAxis",
    "PointOutcome",
    "PointTask",
    "SweepFolder",
    "SweepPlan",
    "cluster_outcomes",
    "connect",
    "grid_points",
    "local_outcomes",
    "parse_axis",
    "plan_sweep",
    "read_results",
    "run_point",
]
__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
