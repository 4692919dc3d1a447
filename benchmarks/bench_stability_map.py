"""Stability-map speed: batched DES evaluations against a plain per-point SciPy loop.

Both compute the spectral radius of the monodromy matrix (16) for the paper's nominal
system; the loop uses scipy.linalg.expm and numpy.linalg.eigvals per grid point. Run:

    python benchmarks/bench_stability_map.py [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import scipy.linalg

from unified_ic.casestudy.stability import case_study_map, case_study_system


def per_point(deltas, ns, stiffnesses) -> np.ndarray:
    out = np.empty((len(deltas), len(ns), len(stiffnesses)))
    for k, stiffness in enumerate(stiffnesses):
        system = case_study_system(stiffness)
        a_i, a_a, s_ai, s_ia = system.A_i, system.A_a, system.S_ai, system.S_ia
        for i, delta in enumerate(deltas):
            for j, n in enumerate(ns):
                phi = (
                    s_ia
                    @ scipy.linalg.expm(a_a * n * delta)
                    @ s_ai
                    @ scipy.linalg.expm(a_i * (1 - n) * delta)
                )
                out[i, j, k] = np.max(np.abs(np.linalg.eigvals(phi)))
    return out


def best_of(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    deltas = [0.002, 0.005, 0.01, 0.02]
    ns = np.linspace(0, 1, 101)
    stiffnesses = np.logspace(2, 6, 200)
    points = len(deltas) * len(ns) * len(stiffnesses)

    batched_time = best_of(lambda: case_study_map(deltas, ns, stiffnesses), 5)
    # the per-point loop on a 20-stiffness slice of the same grid (same work per point)
    slice_k = stiffnesses[::10]
    loop_points = len(deltas) * len(ns) * len(slice_k)
    loop_time = best_of(lambda: per_point(deltas, ns, slice_k), 1)
    reference = case_study_map(deltas, ns, slice_k).spectral_radius
    max_difference = float(np.max(np.abs(per_point(deltas, ns, slice_k[:3]) - reference[:, :, :3])))
    result = {
        "grid": [len(deltas), len(ns), len(stiffnesses)],
        "batched_full_grid_s": batched_time,
        "batched_evaluations_per_s": points / batched_time,
        "loop_evaluations_per_s": loop_points / loop_time,
        "speedup": (points / batched_time) / (loop_points / loop_time),
        "max_abs_difference": max_difference,
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"grid {len(deltas)} deltas x {len(ns)} n x {len(stiffnesses)} k_e = {points} points")
        print(
            f"batched: {batched_time:.3f} s for the grid, "
            f"{result['batched_evaluations_per_s']:,.0f} DES/s"
        )
        print(f"per-point scipy loop: {result['loop_evaluations_per_s']:,.0f} DES/s")
        print(f"speedup {result['speedup']:.1f}x, max |difference| {max_difference:.1e}")


if __name__ == "__main__":
    main()
