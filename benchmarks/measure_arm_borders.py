"""The arm's stability borders: the linear sampled analysis against the simulation.

On table_press with the sensor's noise off and the scenario's press approached slowly and
held (:func:`unified_ic.scenarios.analysis.held_contact`: the impact of the scenario's own
approach can excite a bounce that no linear model sees), for admittance and the hybrid at
n = 0.9 (delta 20 ms):

- *predicted*: ``unified-ic border --scenario table_press`` (the linearized arm in contact,
  :mod:`unified_ic.scenarios.analysis`), to 1e-4;
- *simulated*: bisection (to 1 %) on the sign of the growth rate of the contact force's
  ringing in the held contact (:func:`~unified_ic.scenarios.analysis.simulated_growth_rate`);

first without joint friction (``robot.friction_scale=0``, as the linear model), then with it.
It also prints the predicted and simulated growth rates 5 % on each side of each predicted
border, and checks n = 0.5 at the largest stiffness the scenario allows. Run:

    python benchmarks/measure_arm_borders.py [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

from unified_ic.scenarios.analysis import (
    arm_contact_model,
    held_contact,
    simulated_growth_rate,
)
from unified_ic.scenarios.library import load_scenario

CASES = {"admittance": ["controller.kind=admittance"],
         "hybrid n = 0.9": ["controller.kind=hybrid", "controller.n=0.9"]}  # fmt: skip
QUIET = ["sensor.noise_power=0"]


def _rate(spec, stiffness: float) -> float:
    return simulated_growth_rate(dataclasses.replace(held_contact(spec), table_stiffness=stiffness))


def simulated_border(spec, low: float, high: float, rtol: float = 0.01) -> float | None:
    """The stiffness where the simulated growth rate turns positive, or None if the bracket
    does not bracket it."""
    if _rate(spec, low) > 0.0 or _rate(spec, high) <= 0.0:
        return None
    while high / low - 1.0 > rtol:
        middle = math.sqrt(low * high)
        if _rate(spec, middle) > 0.0:
            high = middle
        else:
            low = middle
    return math.sqrt(low * high)


def measure() -> list[dict[str, object]]:
    rows = []
    for name, overrides in CASES.items():
        frictionless = load_scenario("table_press", [*overrides, *QUIET, "robot.friction_scale=0"])
        model = arm_contact_model(frictionless)
        predicted = model.borders(1e3, 1e7).first_unstable_ke
        assert predicted is not None
        rates = {
            f"{factor:g}": {
                "predicted": math.log(model.spectral_radius(factor * predicted)) / model.spec.dt,
                "simulated": _rate(frictionless, factor * predicted),
            }
            for factor in (0.95, 1.05)
        }
        for friction in (0.0, 1.0):
            spec = load_scenario(
                "table_press", [*overrides, *QUIET, f"robot.friction_scale={friction:g}"]
            )
            simulated = simulated_border(spec, 0.6 * predicted, 1.8 * predicted)
            rows.append({
                "controller": name, "friction_scale": friction, "predicted": predicted,
                "simulated": simulated,
                "error": None if simulated is None else predicted / simulated - 1.0,
                "rates_at_0.95_and_1.05": rates if friction == 0.0 else None,
            })  # fmt: skip
    hybrid = load_scenario(
        "table_press", ["controller.kind=hybrid", "controller.n=0.5", *QUIET,
                        "robot.friction_scale=0"],
    )  # fmt: skip
    border = arm_contact_model(hybrid).borders(1e3, 1e7).first_unstable_ke
    rows.append({
        "controller": "hybrid n = 0.5", "friction_scale": 0.0, "predicted": border,
        "simulated_rate_at_1e6": _rate(hybrid, 1e6),
    })  # fmt: skip
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args()
    rows = measure()
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
