"""Sweeps: two local workers against one, Dask against the local engine, and a point's
start-up inside a worker against its simulation. Ratios measured in one run.

- *workers*: the whole ``unified-ic sweep SCENARIO --grid controller.n=lin:0.1:0.8:POINTS``
  process with ``--jobs 1`` and with ``--jobs 2``, alternated, each timed from its start to
  its exit (worker start-up and imports included; a grid without a map), and its points
  phase (from the first dispatch to the last result). Issue target: jobs 1 / jobs 2 >= 1.7
  on at least 8 points.
- *dask*: a scheduler and two single-thread workers started here (subprocesses on
  127.0.0.1, no dashboard), against joblib's two local workers, in this process, both warm
  (a first round imports and builds every worker's world), alternated. The per-point
  overhead is (dask - local) x 2 / POINTS against a point's mean wall time in its worker.
  Issue target: <= 5 %.
- *start-up*: in every point of the timed local rounds, the point's time outside the
  simulation loop (parsing, reusing the world, warming up the controller, the summary)
  against the loop's; and the first point of each worker of a fresh ``--jobs 2`` process
  (imports, the world built) likewise. Issue target: <= 0.3.

Every process starts in a folder outside the checkout. Run:

    python benchmarks/bench_sweep.py [SCENARIO] [--points 8] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from unified_ic.scenarios.library import load_scenario_table
from unified_ic.sweep.engines import cluster_outcomes, connect, local_outcomes
from unified_ic.sweep.grid import parse_axis
from unified_ic.sweep.results import SweepPlan, read_results

DASK = str(Path(sys.executable).with_name("dask"))


def _sweep_process(
    scenario: str, points: int, jobs: int, folder: Path
) -> tuple[float, float, Path]:
    """The process's wall time, its points' (from the first dispatch to the last result, as
    its --json says) and its output folder."""
    out = folder / f"jobs{jobs}-{time.monotonic_ns()}"
    command = [sys.executable, "-m", "unified_ic", "sweep", scenario, "--quiet", "--json",
               "--grid", f"controller.n=lin:0.1:0.8:{points}", "--jobs", str(jobs),
               "--out", str(out)]  # fmt: skip
    start = time.perf_counter()
    done = subprocess.run(command, check=True, cwd=folder, capture_output=True, text=True)
    wall = time.perf_counter() - start
    return wall, json.loads(done.stdout)["wall_time_s"], out


@contextlib.contextmanager
def _cluster(folder: Path, workers: int) -> Iterator[str]:
    """A scheduler and ``workers`` workers on 127.0.0.1; yields the scheduler's address."""
    file = folder / "scheduler.json"
    processes = []
    logs = [(folder / f"dask-{i}.log").open("w") for i in range(workers + 1)]
    try:
        processes.append(subprocess.Popen(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(file)], stdout=logs[0], stderr=subprocess.STDOUT,
        ))  # fmt: skip
        deadline = time.monotonic() + 60
        while not file.exists():
            if time.monotonic() > deadline:
                raise TimeoutError("the scheduler did not start")
            time.sleep(0.1)
        for i in range(workers):
            processes.append(subprocess.Popen(
                [DASK, "worker", "--scheduler-file", str(file), "--host", "127.0.0.1",
                 "--nthreads", "1", "--no-nanny", "--no-dashboard"],
                stdout=logs[i + 1], stderr=subprocess.STDOUT,
            ))  # fmt: skip
        yield json.loads(file.read_text())["address"]
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in processes:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=20)
        for log in logs:
            log.close()


def _timed(outcomes: Iterator) -> tuple[float, list]:
    start = time.perf_counter()
    finished = list(outcomes)
    return time.perf_counter() - start, finished


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenario", nargs="?", default="table_press")
    parser.add_argument("--points", type=int, default=8)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as scratch:
        folder = Path(scratch)
        # workers: whole processes, alternated
        times: dict[int, list[float]] = {1: [], 2: []}
        phases: dict[int, list[float]] = {1: [], 2: []}
        first_points: list[float] = []
        for _ in range(args.repeat):
            for jobs in (1, 2):
                wall, phase, out = _sweep_process(args.scenario, args.points, jobs, folder)
                times[jobs].append(wall)
                phases[jobs].append(phase)
                if jobs == 2:  # the slowest start-up of each worker: its first point
                    rows = read_results(out / "results.csv")
                    ratios = sorted(
                        float(r["startup_s"]) / (float(r["point_wall_time_s"])
                                                 - float(r["startup_s"]))
                        for r in rows
                    )  # fmt: skip
                    first_points.extend(ratios[-2:])
        ratio = [one / two for one, two in zip(times[1], times[2], strict=True)]
        phase_ratio = [one / two for one, two in zip(phases[1], phases[2], strict=True)]
        # dask against local, both warm, in this process
        table, source = load_scenario_table(args.scenario)
        axis = parse_axis(f"controller.n=lin:0.1:0.8:{args.points}")
        plan = SweepPlan(args.scenario, source, table, (), (axis,), (), "")
        tasks = plan.tasks(range(args.points), keep_log=False)
        with _cluster(folder, 2) as address:
            client = connect(address)
            client.wait_for_workers(2, timeout=120)
            list(cluster_outcomes(tasks[:2], client))  # warm: imports and worlds
            list(local_outcomes(tasks[:2], 2))
            overheads, startups = [], []
            for _ in range(args.repeat):
                local, done = _timed(local_outcomes(tasks, 2))
                remote, _ = _timed(cluster_outcomes(tasks, connect(address)))
                point = float(np.mean([o.wall_time for o in done]))
                overheads.append((remote - local) * 2 / args.points / point)
                startups += [o.startup / (o.wall_time - o.startup) for o in done]
    result = {
        "scenario": args.scenario, "points": args.points, "rounds": args.repeat,
        "jobs1_over_jobs2": float(np.median(ratio)), "jobs1_over_jobs2_runs": ratio,
        "jobs1_over_jobs2_points_phase": float(np.median(phase_ratio)),
        "dask_overhead_per_point": float(np.median(overheads)),
        "dask_overhead_per_point_runs": overheads,
        "startup_over_simulation_warm_median": float(np.median(startups)),
        "startup_over_simulation_warm_max": float(np.max(startups)),
        "startup_over_simulation_first_point_median": float(np.median(first_points)),
    }  # fmt: skip
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"{args.scenario}, {args.points} points, {args.repeat} rounds")
    print(f"jobs 1 / jobs 2: whole process {np.median(ratio):.2f}, points phase "
          f"{np.median(phase_ratio):.2f}  (target >= 1.7)")  # fmt: skip
    print(f"Dask overhead per point / a point's wall time: {np.median(overheads):+.1%}  "
          "(target <= 5 %)")  # fmt: skip
    print(f"start-up / simulation in a warm worker: {np.median(startups):.3f} (max "
          f"{np.max(startups):.3f}); a worker's first point: {np.median(first_points):.2f}  "
          "(target <= 0.3)")  # fmt: skip


if __name__ == "__main__":
    main()
