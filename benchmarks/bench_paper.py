"""Wall time of `unified-ic paper` (all case-study figures) and of one 1-DoF run.

    python benchmarks/bench_paper.py [--json]

The 1-DoF run is timed against a bare loop over the same plant with a constant force in the
same process, which gives the controller + logging overhead as a ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from unified_ic.casestudy.parameters import NOMINAL
from unified_ic.casestudy.runs import build_plant, run_step_response


def bare_plant_loop(samples: int) -> float:
    plant = build_plant(NOMINAL, 300.0)
    force = np.array([10.0])
    start = time.perf_counter()
    for _ in range(samples):
        plant.read_state()
        plant.read_sensor()
        plant.step(force)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    duration = 3.0
    samples = round(duration / NOMINAL.dt)
    runs = []
    for _ in range(3):
        start = time.perf_counter()
        run_step_response("hybrid", 300.0, n=0.5, delta=0.02, duration=duration)
        runs.append(time.perf_counter() - start)
    bare = min(bare_plant_loop(samples) for _ in range(3))
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-m",
                "unified_ic",
                "paper",
                "--out",
                os.path.join(folder, "p"),
                "--quiet",
            ],
            check=True,
        )
        paper = time.perf_counter() - start
    result = {
        "sim1d_hybrid_3s_wall_s": min(runs),
        "sim1d_realtime_factor": duration / min(runs),
        "bare_plant_loop_s": bare,
        "closed_loop_over_bare_plant": min(runs) / bare,
        "paper_command_wall_s": paper,
        "cpu_count": os.cpu_count(),
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(
            f"1-DoF hybrid run, 3 s simulated: {min(runs):.3f} s wall "
            f"({result['sim1d_realtime_factor']:.0f}x real time)"
        )
        print(
            f"  bare plant loop {bare:.3f} s; "
            f"closed loop / bare plant = {result['closed_loop_over_bare_plant']:.1f}"
        )
        print(f"unified-ic paper: {paper:.1f} s wall on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
