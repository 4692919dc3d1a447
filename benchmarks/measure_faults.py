"""Each kind of sensor fault injected into table_press, and what the controller makes of it.

For the hybrid (n = 0.5) and for admittance on a 3e3 N/m table (where it is stable), a fault
of each kind starts at 5 s, in steady contact, and lasts 0.3 s (a 2 ms NaN too, and a 5 N
bias step for 1 s); the table gives the verdict, the bad samples seen, those held over
before the fallback, the time run by the impedance fallback, the largest torque step of the
run and its mean contact force, next to the run without a fault. Run:

    python benchmarks/measure_faults.py [--json]
"""

from __future__ import annotations

import numpy as np
from _report import report

FAULTS = {
    "none": None,
    "nan 2 ms": '{kind="nan", start=5.0, duration=0.002}',
    "nan 0.3 s": '{kind="nan", start=5.0, duration=0.3}',
    "dropout 0.3 s": '{kind="dropout", start=5.0, duration=0.3}',
    "spike 5e4 N, 0.3 s": '{kind="spike", start=5.0, duration=0.3, magnitude=5e4}',
    "delay +20 ms, 0.3 s": '{kind="delay_spike", start=5.0, duration=0.3, magnitude=0.02}',
    "bias +5 N, 1 s": '{kind="bias_step", start=5.0, duration=1.0, magnitude=5.0}',
}
CONTROLLERS = {
    "hybrid n = 0.5": ["controller.kind=hybrid", "controller.n=0.5"],
    "admittance, 3e3 N/m": ["controller.kind=admittance", "world.table.stiffness=3000"],
}


def measure() -> list[dict[str, object]]:
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.metrics import verdict
    from unified_ic.scenarios.runner import run_scenario

    rows = []
    for controller, overrides in CONTROLLERS.items():
        for name, fault in FAULTS.items():
            extra = [] if fault is None else [f"sensor.faults=[{fault}]"]
            result = run_scenario(load_scenario("table_press", [*overrides, *extra]))
            s, tau = result.summary, result.log["tau_raw"]
            rows.append({
                "controller": controller, "fault": name, "verdict": verdict(s),
                "fallback_s": s["sensor_fallback_time_s"], "bad": s["sensor_bad_samples"],
                "held": s["sensor_held_samples"],
                "max_torque_step_Nm": float(np.abs(np.diff(tau, axis=0)).max()),
                "torque_finite": bool(np.isfinite(result.log["tau"]).all()),
                "contact_force_mean_N": s["contact_force_mean_N"],
            })  # fmt: skip
    return rows


COLUMNS = [
    ("controller", "controller", ""),
    ("fault", "fault", ""),
    ("verdict", "verdict", ""),
    ("bad samples", "bad", ""),
    ("held", "held", ""),
    ("fallback [s]", "fallback_s", ".3f"),
    ("max torque step [N m]", "max_torque_step_Nm", ".3g"),
    ("contact force [N]", "contact_force_mean_N", ".3g"),
]


def main() -> None:
    report(__doc__.splitlines()[0], measure, COLUMNS)


if __name__ == "__main__":
    main()
