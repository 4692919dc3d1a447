"""What the compiled kernels cost once and what they changed: the figures quoted in the README.

- compilation: ``table_press`` with the hybrid controller run in fresh processes, first with an
  empty kernel cache (``NUMBA_CACHE_DIR`` set to a new folder: Numba compiles every kernel),
  then with that cache filled; the wall time of each process and the real-time factor of its
  run (the runner compiles before its clock starts); and the import time of numba itself;
- agreement with a reference revision (default ``b7ca818``, the last commit before the
  kernels, where the per-sample algebra was NumPy): the six runs below in both trees, and the
  largest difference of the probe position, the torques and the true contact force, plus the
  samples where each run stopped.

    python benchmarks/measure_compiled_path.py [--ref REV] [--skip-reference]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RUNS = {
    "table_press impedance": ["table_press", "--controller", "impedance"],
    "table_press admittance": ["table_press", "--controller", "admittance"],
    "table_press hybrid 0.5": ["table_press", "--controller", "hybrid", "--n", "0.5"],
    "table_press adaptive": ["table_press", "--controller", "adaptive"],
    "varying_stiffness adaptive": ["varying_stiffness", "--controller", "adaptive"],
    "wipe hybrid 0.9": ["wipe", "--controller", "hybrid", "--n", "0.9"],
}


def _run(source: Path, arguments: list[str], out: Path, env: dict[str, str]) -> float:
    """``unified-ic run`` from the tree ``source``; returns the process's wall time [s]."""
    command = [sys.executable, "-m", "unified_ic", "run", *arguments, "--quiet", "--out", str(out)]
    start = time.perf_counter()
    subprocess.run(
        command, check=True, cwd=out.parent, stdout=subprocess.DEVNULL,
        env={**env, "PYTHONPATH": str(source), "MPLBACKEND": "Agg"},
    )  # fmt: skip
    return time.perf_counter() - start


def compilation(work: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(work / "numba-cache")}
    for label in ("empty kernel cache", "filled kernel cache"):
        out = work / label.replace(" ", "-")
        wall = _run(ROOT, [], out, env)
        factor = json.loads((out / "summary.json").read_text())["realtime_factor"]
        print(f"{label}: process {wall:.1f} s, run {factor:.1f}x real time")
    code = "import time; t = time.perf_counter(); import numba; print(time.perf_counter() - t)"
    seconds = [
        float(subprocess.check_output([sys.executable, "-c", code], text=True)) for _ in range(3)
    ]
    print(f"import numba: {min(seconds):.2f} s (best of 3)")


def agreement(work: Path, ref: str) -> None:
    reference = work / "reference"
    subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(reference), ref],
        check=True, capture_output=True,
    )  # fmt: skip
    try:
        for label, arguments in RUNS.items():
            logs = []
            for name, source in (("reference", reference), ("current", ROOT)):
                out = work / f"{label.replace(' ', '-')}-{name}"
                _run(source, arguments, out, dict(os.environ))
                logs.append(np.load(out / "log.npz"))
            old, new = logs
            count = min(len(old["t"]), len(new["t"]))
            diffs = {
                key: float(np.abs(old[key][:count] - new[key][:count]).max())
                for key in ("x_ee", "tau", "f_contact_true")
            }
            print(
                f"{label}: samples {len(old['t'])} / {len(new['t'])}; max |diff| probe "
                f"{diffs['x_ee']:.1e} m, torque {diffs['tau']:.1e} N m, contact force "
                f"{diffs['f_contact_true']:.1e} N"
            )
    finally:
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(reference)],
            check=False, capture_output=True,
        )  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ref", default="b7ca818", help="the reference revision (NumPy path)")
    parser.add_argument("--skip-reference", action="store_true", help="compilation figures only")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        compilation(work)
        if not args.skip_reference:
            agreement(work, args.ref)


if __name__ == "__main__":
    main()
