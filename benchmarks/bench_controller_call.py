"""The controller step on a fixed state, in a tight loop, and what a compiled call costs.

- ``ArmController.step`` for impedance, admittance and the hybrid (n = 0.5) of table_press,
  called again and again on one state (best of 15 blocks of 5000 calls), the clock moving one
  sample a call and each wrench sample fresh (so the hybrid runs its periods, its switches and
  handovers, and the sensor monitor passes every sample: the same sample again would be a
  stale one, and the monitor would send the controller to its fallback): the cost of the
  controller's code with warm caches, apart from the physics that evicts them in a run
  (``bench_arm.py`` times it inside the run);
- with ``--ref REV``, the same in a worktree of revision ``REV``, in alternating processes
  (three each): the change of the step between the two trees;
- Numba's cost of a call with 12 array arguments returning a float, one new 7-array and
  three new arrays, against ``np.empty(7)``: why the control path's kernels write into
  arrays their callers make (the ``_into`` forms of ``unified_ic.kernels``).

    python benchmarks/bench_controller_call.py [--ref REV] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import timeit
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KINDS = ("impedance", "admittance", "hybrid")
BLOCKS, CALLS = 15, 5000


def _best(function: Callable[[], object]) -> float:
    """Best time of one call [us] over BLOCKS blocks of CALLS calls."""
    return min(timeit.repeat(function, number=CALLS, repeat=BLOCKS)) / CALLS * 1e6


class _Calls:
    """``controller.step`` at the next sample's time with a fresh copy of ``measurement``."""

    def __init__(self, controller, dt, q, v, reference, measurement) -> None:
        from unified_ic.task import WrenchMeasurement

        self.step, self.dt, self.args = controller.step, dt, (q, v, reference)
        self.wrench, self.make, self.k = measurement.wrench, WrenchMeasurement, 0

    def __call__(self) -> object:
        self.k += 1
        return self.step(self.k * self.dt, *self.args, self.make(self.wrench, None, self.k))


def step_times(overrides: tuple[str, ...] = ()) -> dict[str, float]:
    """ArmController.step [us] for each controller at one state of table_press (with the
    scenario keys ``overrides``)."""
    from unified_ic.scenarios.build import build_scenario
    from unified_ic.scenarios.library import load_scenario

    times = {}
    for kind in KINDS:
        spec = load_scenario(
            "table_press", [f"controller.kind={kind}", "controller.n=0.5", *overrides]
        )
        setup = build_scenario(spec)
        world, controller = setup.world, setup.controller
        world.reset()
        controller.reset()
        q, v = world.read_state()
        v = v + 0.1  # moving: every term of the dynamics is exercised
        reference, measurement = setup.motion(0.3), world.read_sensor()
        call = _Calls(controller, spec.dt, q, v, reference, measurement)
        for _ in range(60):  # past the first switches and the kernels' compilation
            call()
        times[kind] = _best(call)
        world.close()
    return times


def return_costs() -> dict[str, float]:
    """A 12-argument Numba call [us] returning a float, one and three new arrays."""
    from numba import njit

    @njit
    def scalar(a, b, c, d, e, f, g, h, i, j, k, m):
        return a[0]

    @njit
    def one(a, b, c, d, e, f, g, h, i, j, k, m):
        return np.empty(7)

    @njit
    def three(a, b, c, d, e, f, g, h, i, j, k, m):
        return np.empty(7), np.empty((6, 6)), np.empty(6)

    arguments = [np.zeros(7)] * 12
    costs = {}
    for name, kernel in (("float", scalar), ("one_array", one), ("three_arrays", three)):
        kernel(*arguments)  # compile
        costs[name] = _best(lambda k=kernel: k(*arguments))
    costs["empty"] = _best(partial(np.empty, 7))
    return costs


def _in_tree(tree: Path, overrides: tuple[str, ...] = ()) -> dict[str, float]:
    """step_times(overrides) in a fresh process importing unified_ic from ``tree``."""
    code = f"import json, sys; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); "
    code += f"import bench_controller_call as b; print(json.dumps(b.step_times({overrides!r})))"
    output = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": str(tree)}, cwd=tempfile.gettempdir(),
    ).stdout  # fmt: skip
    times: dict[str, float] = json.loads(output.strip().splitlines()[-1])
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ref", help="also time the step in this revision (a git worktree)")
    parser.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
        help="a scenario key for this tree's runs only (the reference runs its own scenario), "
        "e.g. sensor.rate_check=false: the step without a check the reference did not have",
    )  # fmt: skip
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    overrides = tuple(args.overrides)
    results: dict[str, dict[str, float]] = {"numba_call_us": return_costs()}
    if args.ref is None:
        results["step_us"] = step_times(overrides)
    else:
        with tempfile.TemporaryDirectory() as folder:
            reference = Path(folder) / "reference"
            added = subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(reference), args.ref],
                check=False, capture_output=True,
            )  # fmt: skip
            if added.returncode != 0:
                parser.error(f"--ref {args.ref!r}: not a revision of this repository")
            try:
                runs: dict[str, list[dict[str, float]]] = {"current": [], "reference": []}
                for _ in range(3):  # alternate: a spell of other load hits both
                    runs["reference"].append(_in_tree(reference))
                    runs["current"].append(_in_tree(ROOT, overrides))
            finally:
                subprocess.run(
                    ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(reference)],
                    check=False, capture_output=True,
                )  # fmt: skip
        for name, rows in runs.items():
            results[f"step_us_{name}"] = {kind: min(row[kind] for row in rows) for kind in KINDS}
    if args.json:
        print(json.dumps(results, indent=2))
        return
    costs = results["numba_call_us"]
    print(
        f"numba, 12 array arguments: returning a float {costs['float']:.2f} us, one new array "
        f"{costs['one_array']:.2f} us, three {costs['three_arrays']:.2f} us; "
        f"np.empty(7) {costs['empty']:.2f} us"
    )
    if args.ref is None:
        for kind, value in results["step_us"].items():
            print(f"ArmController.step, {kind}: {value:.1f} us")
        return
    for kind in KINDS:
        old, new = results["step_us_reference"][kind], results["step_us_current"][kind]
        print(
            f"ArmController.step, {kind}: {args.ref} {old:.1f} us, current {new:.1f} us "
            f"({new / old - 1.0:+.0%})"
        )


if __name__ == "__main__":
    main()
