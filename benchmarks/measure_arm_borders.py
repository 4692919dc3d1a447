"""The arm's stability borders: the linear sampled analysis against the simulation.

On table_press with the sensor's noise off and the scenario's press approached slowly and
held (:func:`unified_ic.scenarios.analysis.held_contact`: the impact of the scenario's own
approach can excite a bounce that no linear model sees), for admittance and the hybrid at
n = 0.9 (delta 20 ms):

- *predicted*: ``unified-ic border --scenario table_press`` (the linearized arm in contact,
  :mod:`unified_ic.scenarios.analysis`), to 1e-4;
- *simulated*: bisection (to 1 %) on the verdict of the held contact: unstable when its
  contact force still rings above 10 % of its mean at the end of the hold, or diverges
  (:func:`~unified_ic.scenarios.analysis.simulated_contact`);

first without joint friction (``robot.friction_scale=0``, as the linear model), then with it,
on one physics engine (``--engine``, PyBullet by default: the analysis models that engine's
contact).
Each case first scans the verdict at fixed fractions of the predicted border (with the
predicted and simulated growth rates), then bisects between the last stable fraction below 1
and the first unstable one above it; a run found oscillating below the predicted border is
run again for the smallest contact force and the saturated fraction in its hold (is it a
bounce off the table?). It also checks n = 0.5 at 1e6 N/m (predicted stable to 1e7 on
PyBullet) and, where a border of n = 0.5 is predicted (on MuJoCo), at 0.9 and 1.1 times it
and in the middle of its unstable band. Run:

    python benchmarks/measure_arm_borders.py [--engine pybullet|mujoco] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

from unified_ic.plants.engines import engine_names
from unified_ic.scenarios.analysis import (
    arm_contact_model,
    held_contact,
    simulated_contact,
)
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import run_scenario

CASES = {"admittance": ["controller.kind=admittance"],
         "hybrid n = 0.9": ["controller.kind=hybrid", "controller.n=0.9"]}  # fmt: skip
QUIET = ["sensor.noise_power=0"]


def _contact(spec, stiffness: float) -> tuple[float, str]:
    return simulated_contact(dataclasses.replace(held_contact(spec), table_stiffness=stiffness))


def _details(spec, stiffness: float) -> dict[str, float]:
    """Of the held contact's window: the smallest true normal force [N] (0: the probe left
    the table) and the fraction of samples with a saturated torque."""
    held = dataclasses.replace(held_contact(spec), table_stiffness=stiffness)
    log = run_scenario(held).log
    start, end = held.metrics.contact_window
    window = (log["t"] >= start) & (log["t"] <= end)
    return {
        "min_contact_force_N": float(log["f_contact_true"][window, 2].min()),
        "saturated_fraction": float(log["saturated"][window].mean()),
    }


def _unstable(spec, stiffness: float) -> bool:
    return _contact(spec, stiffness)[1] in ("oscillating", "diverged")


FACTORS = (0.5, 0.6, 0.7, 0.85, 0.95, 1.05, 1.15, 1.3, 1.5)


def simulated_border(spec, low: float, high: float, rtol: float = 0.01) -> float:
    """Bisection of the verdict between ``low`` (stable) and ``high`` (unstable)."""
    while high / low - 1.0 > rtol:
        middle = math.sqrt(low * high)
        if _unstable(spec, middle):
            high = middle
        else:
            low = middle
    return math.sqrt(low * high)


def measure(engine: str = "pybullet") -> list[dict[str, object]]:
    quiet = [*QUIET, f"world.engine={engine}"]
    rows = []
    for name, overrides in CASES.items():
        frictionless = load_scenario("table_press", [*overrides, *quiet, "robot.friction_scale=0"])
        model = arm_contact_model(frictionless)
        predicted = model.borders(1e3, 1e7).first_unstable_ke
        assert predicted is not None
        c = model.spec.controller  # the radius is per period for the hybrid, per sample else
        period = c.delta if c.kind == "hybrid" else model.spec.dt
        for friction in (0.0, 1.0):
            spec = load_scenario(
                "table_press", [*overrides, *quiet, f"robot.friction_scale={friction:g}"]
            )
            scan = {}
            for factor in FACTORS:
                rate, state = _contact(spec, factor * predicted)
                scan[f"{factor:g}"] = {
                    "verdict": state, "simulated_rate": rate,
                    "predicted_rate": math.log(model.spectral_radius(factor * predicted)) / period,
                }  # fmt: skip
                if state == "oscillating" and factor < 1.0:  # below the predicted border
                    scan[f"{factor:g}"] |= _details(spec, factor * predicted)
            # the border next to the prediction: the last stable factor below 1 and the first
            # unstable one above it
            stable = [f for f in FACTORS if scan[f"{f:g}"]["verdict"] in ("stable", "settling")]
            below = [f for f in stable if f < 1.0]
            simulated = None
            if below:
                start = max(below)
                above = [f for f in FACTORS if f > start and f"{f:g}" in scan
                         and scan[f"{f:g}"]["verdict"] in ("oscillating", "diverged")]  # fmt: skip
                if above:
                    simulated = simulated_border(spec, start * predicted, min(above) * predicted)
            rows.append({
                "controller": name, "friction_scale": friction, "predicted": predicted,
                "simulated": simulated,
                "error": None if simulated is None else predicted / simulated - 1.0,
                "scan": scan,
            })  # fmt: skip
    hybrid = load_scenario(
        "table_press", ["controller.kind=hybrid", "controller.n=0.5", *quiet,
                        "robot.friction_scale=0"],
    )  # fmt: skip
    borders = arm_contact_model(hybrid).borders(1e3, 1e7)
    border = borders.first_unstable_ke
    row = {
        "controller": "hybrid n = 0.5", "friction_scale": 0.0, "predicted": border,
        "stable_intervals": borders.stable_intervals, "simulated_at_1e6": _contact(hybrid, 1e6),
    }  # fmt: skip
    if border is not None:  # around it, and inside the unstable band
        later = [lo for lo, _ in borders.stable_intervals if lo > border]
        band = math.sqrt(border * later[0]) if later else 2.0 * border
        row["simulated_around"] = {
            f"{k:.4g}": _contact(hybrid, k) for k in (0.9 * border, 1.1 * border, band)
        }
    rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", choices=engine_names(), default="pybullet")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args()
    rows = measure(args.engine)
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
