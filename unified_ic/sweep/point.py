"""One point of a sweep, run where a worker runs it (a joblib process, a Dask worker, or the
command's own process).

A point travels as a :class:`PointTask`: the scenario's table with the sweep's overrides
applied (so a worker on another machine needs no scenario file), and the point's own
overrides. Each worker thread keeps a :class:`~unified_ic.scenarios.build.WorldCache`, so a
point after the first reuses the robot models and the simulated world where that is exact.
"""

from __future__ import annotations

import contextlib
import io
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from unified_ic.exceptions import UnifiedICError

__all__ = ["PointOutcome", "PointTask", "run_point", "warm_worker", "worker_version"]

_local = threading.local()


@dataclass(frozen=True)
class PointTask:
    """What a worker needs to run one point.

    Attributes:
        index: The point's place in the grid (0 first).
        table: The scenario's table, the sweep's overrides applied.
        source: Where the table came from (for messages and the summary).
        overrides: The point's ``KEY=VALUE`` overrides (its grid values).
        keep_log: Return the run's log (compressed ``.npz`` bytes).
    """

    index: int
    table: dict[str, Any]
    source: str
    overrides: tuple[str, ...]
    keep_log: bool = False


@dataclass
class PointOutcome:
    """What a worker returns for one point.

    Attributes:
        index: The point's index.
        summary: The run's summary with its ``verdict`` (empty if the point failed).
        error: The one-line error of a point that failed, else ``""``.
        wall_time: The point's wall time in the worker, start-up included [s].
        startup: Its part before and after the simulation loop: parsing, building (or
            reusing) the world and the controller, warming up, the summary [s].
        log: The run's log as ``.npz`` bytes (with ``keep_log``), else ``None``.
    """

    index: int
    summary: dict[str, Any] = field(default_factory=dict)
    error: str = ""
    wall_time: float = 0.0
    startup: float = 0.0
    log: bytes | None = None


def _cache() -> Any:
    from unified_ic.scenarios.build import WorldCache

    if not hasattr(_local, "cache"):
        _local.cache = WorldCache()
    return _local.cache


def run_point(task: PointTask) -> PointOutcome:
    """Run one point; a failure is returned as the point's one-line error, not raised (a
    sweep goes on past a point that fails)."""
    from unified_ic.scenarios.build import build_scenario
    from unified_ic.scenarios.metrics import verdict
    from unified_ic.scenarios.runner import run_scenario
    from unified_ic.scenarios.spec import apply_overrides, parse_scenario

    start = time.perf_counter()
    outcome = PointOutcome(task.index)
    try:
        spec = parse_scenario(apply_overrides(task.table, task.overrides), task.source)
        result = run_scenario(spec, setup=build_scenario(spec, cache=_cache()))
        outcome.summary = {"verdict": verdict(result.summary), **result.summary}
        if task.keep_log:
            buffer = io.BytesIO()
            arrays: dict[str, Any] = dict(result.log)
            np.savez_compressed(buffer, **arrays)
            outcome.log = buffer.getvalue()
        loop = result.wall_time
    except UnifiedICError as error:  # the point's values do not make a valid run
        outcome.error = " ".join(str(error).split())
        loop = 0.0
    except Exception as error:  # a failure inside the run: said as such, with its type
        outcome.error = " ".join(f"internal error: {type(error).__name__}: {error}".split())
        loop = 0.0
    outcome.wall_time = time.perf_counter() - start
    outcome.startup = outcome.wall_time - loop
    return outcome


def warm_worker(scenario: str | None = None, overrides: tuple[str, ...] = ()) -> None:
    """A worker's first job, while the command checks its input: import what a point runs
    and, given a ``scenario`` (with ``overrides``), build its world (kept for the points)
    and load its controller's compiled kernels. Bad input is left for the command to
    report."""
    from unified_ic.scenarios.build import build_scenario
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import warm_up

    if scenario is None:
        return
    with contextlib.suppress(Exception):  # the command reports it, once, as bad input
        warm_up(build_scenario(load_scenario(scenario, overrides), cache=_cache()))


def worker_version() -> str:
    """The version of unified_ic a worker runs (the cluster engine checks it)."""
    from unified_ic import __version__

    return __version__
