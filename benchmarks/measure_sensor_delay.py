"""How many samples the simulated wrist sensor lags the true contact force (docs/arm.md).

Runs a scenario (default table_press) and compares the logged measured normal force with the
true one (from the simulator) shifted by 0 to 4 samples: the RMS difference is smallest at
the sensor's delay in samples if nothing else in the simulation adds delay. Run:

    python benchmarks/measure_sensor_delay.py [SCENARIO] [--json]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import run_scenario


def shift_errors(log: dict[str, np.ndarray], shifts: int = 5) -> list[float]:
    """RMS of measured(k) - true(k - s) [N] over the run, for s = 0 .. shifts - 1."""
    measured, true = log["f_contact"][:, 2], log["f_contact_true"][:, 2]
    return [float(np.sqrt(np.mean((measured[s:] - true[: len(true) - s]) ** 2)))
            for s in range(shifts)]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="table_press")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    spec = load_scenario(args.scenario)
    errors = shift_errors(run_scenario(spec).log)
    delay = round(spec.sensor_delay / spec.dt)
    if args.json:
        print(json.dumps({"delay_samples": delay, "rms_by_shift_N": errors}))
        return
    print(f"{spec.name}: sensor delay {delay} samples; RMS of measured - true shifted by "
          + ", ".join(f"{s}: {e:.3f} N" for s, e in enumerate(errors)))  # fmt: skip


if __name__ == "__main__":
    main()
