"""The 1-DoF stability borders: the analyses against sim1d (docs/stability.md).

For delta in {5, 20} ms and n in {0.4, 0.8, 1}, on sim1d's plant without Coulomb friction or
noise, the first unstable k_e:

- *simulated*: bisection (relative tolerance 1e-3) on the sign of the growth rate of sim1d's
  step response (:func:`unified_ic.casestudy.stability.simulated_growth_rate`, 4 s runs);
- *sampled*: ``unified-ic border`` (the default analysis), to 1e-4;
- *continuous*: ``unified-ic border --analysis continuous``, the paper's (16)-(18).

Two plants: the ideal one (m_hat = m = 1 kg, no viscous friction, no delay) and the ideal
one with sim1d's 2 ms force delay. Run:

    python benchmarks/measure_1dof_borders.py [--json]
"""

from __future__ import annotations

import argparse
import json

from unified_ic.casestudy.parameters import NOMINAL
from unified_ic.casestudy.stability import case_study_borders, simulated_border

CASES = [(delta, n) for delta in (0.005, 0.02) for n in (0.4, 0.8, 1.0)]
PLANTS = {
    "ideal, no delay": dict(delay=0.0),
    "ideal, 2 ms delay": dict(delay=0.002),
}


def measure() -> list[dict[str, object]]:
    rows = []
    for plant, overrides in PLANTS.items():
        params = NOMINAL.nominal().with_overrides(**overrides)
        continuous_params = NOMINAL.nominal()
        for delta, n in CASES:
            sampled = case_study_borders(n, delta, params).first_unstable_ke
            continuous = case_study_borders(
                n, delta, continuous_params, analysis="continuous"
            ).first_unstable_ke
            assert sampled is not None
            simulated = simulated_border(n, delta, params, 0.8 * sampled, 1.25 * sampled)
            rows.append({
                "plant": plant, "delta_s": delta, "n": n, "simulated": simulated,
                "sampled": sampled, "continuous": continuous,
                "sampled_error": sampled / simulated - 1.0,
                "continuous_error": None if continuous is None else continuous / simulated - 1.0,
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
    print("| plant | delta [ms] | n | simulated [N/m] | sampled [N/m] (error) "
          "| continuous [N/m] (error) |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for row in rows:
        continuous = (
            "stable" if row["continuous"] is None
            else f"{row['continuous']:.4g} ({row['continuous_error']:+.1%})"
        )  # fmt: skip
        print(
            f"| {row['plant']} | {row['delta_s'] * 1e3:g} | {row['n']:g} | "
            f"{row['simulated']:.5g} | {row['sampled']:.5g} ({row['sampled_error']:+.2%}) | "
            f"{continuous} |"
        )


if __name__ == "__main__":
    main()
