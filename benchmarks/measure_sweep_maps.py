"""The simulated (n, table stiffness) maps of table_press on the Panda at delta = 20 ms, with
joint friction off and on, beside the border the sampled analysis predicts.

Each map is ``unified-ic sweep table_press --grid controller.n=0,0.2,0.4,0.6,0.8,0.9,1
--grid world.table.stiffness=log:1e3:1e6:12 --set controller.delta=0.02`` (84 points; friction
off: ``--set robot.friction_scale=0``) on 2 local workers; its map.png is copied to
docs/figures/. The friction-off map is also run on 1 worker, for the scaling. For every point
it compares the simulated verdict (stable or settling against oscillating or diverged) with
the predicted one (the spectral radius of the linearized arm in contact, < 1 stable; joint
friction is not in the model). Run:

    python benchmarks/measure_sweep_maps.py [--out FOLDER] [--json]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from unified_ic.scenarios.analysis import arm_contact_model
from unified_ic.scenarios.library import load_scenario
from unified_ic.sweep.results import read_results

ROOT = Path(__file__).resolve().parents[1]
NS = "0,0.2,0.4,0.6,0.8,0.9,1"
STIFFNESSES = "log:1e3:1e6:12"
CASES = {"friction off": ["robot.friction_scale=0"], "friction on": []}
STABLE = {"stable", "settling"}


def _sweep(overrides: list[str], jobs: int, out: Path) -> float:
    sets = [item for override in ["controller.delta=0.02", *overrides]
            for item in ("--set", override)]  # fmt: skip
    command = [sys.executable, "-m", "unified_ic", "sweep", "table_press", "--quiet",
               "--grid", f"controller.n={NS}", "--grid", f"world.table.stiffness={STIFFNESSES}",
               *sets, "--jobs", str(jobs), "--out", str(out)]  # fmt: skip
    start = time.perf_counter()
    subprocess.run(command, check=True, cwd=out.parent, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def _agreement(overrides: list[str], rows: list[dict[str, str]]) -> dict[str, object]:
    """How many points the prediction gets right, and the others: (n, stiffness [N/m],
    verdict, predicted spectral radius)."""
    spec = load_scenario("table_press", ["controller.delta=0.02", *overrides])
    model = arm_contact_model(spec)
    counts = {"agree": 0, "stable, predicted unstable": 0, "unstable, predicted stable": 0}
    others = []
    for row in rows:
        n, stiffness = float(row["controller.n"]), float(row["world.table.stiffness"])
        radius = model.radius_of(model.system(stiffness).monodromy(n, 0.02))
        simulated, predicted = row["verdict"] in STABLE, radius < 1.0
        if simulated == predicted:
            counts["agree"] += 1
            continue
        counts["stable, predicted unstable" if simulated else "unstable, predicted stable"] += 1
        others.append((n, float(f"{stiffness:.3g}"), row["verdict"], round(radius, 4)))
    return {**counts, "disagreeing": others}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    parser.add_argument("--keep", type=Path, default=None,
                        help="keep the sweeps' folders in this folder")  # fmt: skip
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results: dict[str, dict[str, object]] = {}
    walls: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="sweep-maps-") as temporary:
        scratch = temporary if args.keep is None else args.keep
        Path(scratch).mkdir(parents=True, exist_ok=True)
        for name, overrides in CASES.items():
            folder = Path(scratch) / name.replace(" ", "-")
            wall = walls[name] = _sweep(overrides, 2, folder)
            rows = read_results(folder / "results.csv")
            slug = name.replace(" ", "_")
            shutil.copy(folder / "map.png", args.out / f"sweep_map_{slug}.png")
            verdicts: dict[str, int] = {}
            for row in rows:
                verdicts[row["verdict"]] = verdicts.get(row["verdict"], 0) + 1
            point = sum(float(row["point_wall_time_s"]) for row in rows) / len(rows)
            results[name] = {
                "points": len(rows), "wall_time_2_workers_s": wall,
                "mean_point_wall_time_s": point, "verdicts": verdicts,
                "agreement": _agreement(overrides, rows),
            }  # fmt: skip
        alone = Path(scratch) / "one-worker"
        one = _sweep(CASES["friction off"], 1, alone)
        rows = read_results(alone / "results.csv")
        results["friction off"]["wall_time_1_worker_s"] = one
        results["friction off"]["mean_point_wall_time_1_worker_s"] = sum(
            float(row["point_wall_time_s"]) for row in rows
        ) / len(rows)
        results["friction off"]["one_over_two_workers"] = one / walls["friction off"]
    if args.json:
        print(json.dumps(results, indent=2))
        return
    for name, result in results.items():
        agreement = result["agreement"]
        assert isinstance(agreement, dict)
        print(f"{name}: {result['points']} points in {result['wall_time_2_workers_s']:.0f} s on "
              f"2 workers (a point {result['mean_point_wall_time_s']:.2f} s); verdicts "
              f"{result['verdicts']}; against the prediction: {agreement}")  # fmt: skip
    print(f"friction off on 1 worker: {one:.0f} s, 1 / 2 workers = "
          f"{one / walls['friction off']:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
