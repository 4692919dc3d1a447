"""Where a sweep's points run: worker processes on this machine (joblib), or the workers of
an existing dask.distributed scheduler (:mod:`unified_ic.sweep.cluster`, whose names are
here too). Both run :func:`~unified_ic.sweep.point.run_point` on the same tasks, so they
give the same numbers; both yield the outcomes as they finish."""

from __future__ import annotations

import logging
import os
import signal
import threading
from collections.abc import Generator, Sequence
from typing import Any

from unified_ic.sweep.cluster import (
    CONNECT_TIMEOUT_S,
    ClusterError,
    ClusterLostError,
    cluster_outcomes,
    connect,
)
from unified_ic.sweep.point import PointOutcome, PointTask, run_point, warm_worker

__all__ = [
    "CONNECT_TIMEOUT_S",
    "ClusterError",
    "ClusterLostError",
    "LocalEngine",
    "cluster_outcomes",
    "connect",
    "local_outcomes",
]

_TRACKER_FILTER = "ignore:resource_tracker:UserWarning"


def _leave_stops_to_the_command() -> None:
    """A local worker ignores Ctrl-C, SIGTERM and SIGHUP sent to the whole process group (a
    terminal's Ctrl-C, a hang-up): the command stops and kills its workers itself, cleanly.
    Its warnings of the package's logger (a robot's links without inertia) are the
    command's own, which it gives once: the workers keep them to themselves."""
    for stop in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(stop, signal.SIG_IGN)
    logging.getLogger("unified_ic").setLevel(logging.ERROR)


class LocalEngine:
    """Worker processes on this machine (joblib's loky executor), started at once: they
    import the simulation's modules while the command checks its input.

    Args:
        jobs: Worker processes; -1 for one per core; 1 runs the points in this process.
        warm: The scenario and overrides whose world the workers build and whose kernels
            they load before the first point (see :func:`~unified_ic.sweep.point.warm_worker`).
    """

    def __init__(self, jobs: int, warm: tuple[str, tuple[str, ...]] | None = None) -> None:
        from joblib import cpu_count

        self.workers = cpu_count() if jobs == -1 else jobs
        self._executor: Any = None
        if self.workers > 1:
            from joblib.externals.loky import get_reusable_executor

            # workers stopped by a stop (Ctrl-C, SIGTERM) leave their queues' semaphores to
            # the resource tracker, which would warn about them on stderr after the command's
            # own one line; the tracker process takes its warning filters from this variable
            filters = [f for f in os.environ.get("PYTHONWARNINGS", "").split(",") if f]
            if _TRACKER_FILTER not in filters:
                os.environ["PYTHONWARNINGS"] = ",".join([*filters, _TRACKER_FILTER])
            self._executor = get_reusable_executor(
                max_workers=self.workers, initializer=_leave_stops_to_the_command
            )
            for _ in range(self.workers):
                self._executor.submit(warm_worker, *(warm or ()))

    def outcomes(self, tasks: Sequence[PointTask]) -> Generator[PointOutcome, None, None]:
        """Run ``tasks``, one point per dispatch, and yield their outcomes as they finish; a
        stop (Ctrl-C, SIGTERM) kills the workers."""
        if self._executor is None:
            for task in tasks:
                yield run_point(task)
            return
        from concurrent.futures import as_completed

        futures = [self._executor.submit(run_point, task) for task in tasks]
        try:
            for future in as_completed(futures):
                yield future.result()
        except BaseException:
            self.close(kill=True)
            raise

    def close(self, *, kill: bool = False) -> None:
        """Let the workers go (they stop when idle), or stop them now (``kill``), whatever
        they do."""
        if self._executor is None:
            return
        executor, self._executor = self._executor, None
        if not kill:
            executor.shutdown(wait=False)
            return
        # killing the workers races with loky's manager thread, which may then raise about
        # the work items it was handing out (its traceback would follow the command's one
        # line); the thread is joined before the hook is put back
        previous = threading.excepthook

        def quiet(args: Any) -> None:
            if args.thread is None or args.thread.name != "ExecutorManagerThread":
                previous(args)

        threading.excepthook = quiet
        try:
            executor.shutdown(wait=True, kill_workers=True)
        finally:
            threading.excepthook = previous


def local_outcomes(tasks: Sequence[PointTask], jobs: int) -> Generator[PointOutcome, None, None]:
    """Run ``tasks`` on ``jobs`` local worker processes (see :class:`LocalEngine`)."""
    yield from LocalEngine(jobs).outcomes(tasks)
