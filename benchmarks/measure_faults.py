"""Each kind of sensor fault injected into table_press, what the controller makes of it, and
the false alarms of the force-change check.

For the hybrid (n = 0.5) and for admittance on a 3e3 N/m table (where it is stable), a fault
of each kind starts at 5 s, in steady contact, and lasts 0.3 s (a 2 ms NaN too, a 200 N
spike on the 10 N contact for 10 ms and for 0.3 s, and a 5 N bias step for 1 s); the first
table gives the verdict, the bad samples seen (those bad for their force change alone),
those held over before the fallback, the time run by the impedance fallback, the largest
torque step of the run and its mean contact force, next to the run without a fault.

The second table runs every shipped scenario as it is (its controller, its sensor noise),
without noise, and table_press on every shipped robot, with no fault: the samples the
force-change check flags (a false alarm each) and the largest change of a good sample's
force as a fraction of what the check allowed it (the margin is its inverse). Run:

    python benchmarks/measure_faults.py [--json]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from _report import cell, markdown_table

FAULTS = {
    "none": None,
    "nan 2 ms": '{kind="nan", start=5.0, duration=0.002}',
    "nan 0.3 s": '{kind="nan", start=5.0, duration=0.3}',
    "dropout 0.3 s": '{kind="dropout", start=5.0, duration=0.3}',
    "spike 5e4 N, 0.3 s": '{kind="spike", start=5.0, duration=0.3, magnitude=5e4}',
    "spike 200 N, 10 ms": '{kind="spike", start=5.0, duration=0.01, magnitude=200}',
    "spike 200 N, 0.3 s": '{kind="spike", start=5.0, duration=0.3, magnitude=200}',
    "delay +20 ms, 0.3 s": '{kind="delay_spike", start=5.0, duration=0.3, magnitude=0.02}',
    "bias +5 N, 1 s": '{kind="bias_step", start=5.0, duration=1.0, magnitude=5.0}',
}
CONTROLLERS = {
    "hybrid n = 0.5": ["controller.kind=hybrid", "controller.n=0.5"],
    "admittance, 3e3 N/m": ["controller.kind=admittance", "world.table.stiffness=3000"],
}
SCENARIOS = ("table_press", "soft_pad", "wipe", "varying_stiffness")
ROBOTS = ("panda", "ur5", "kinova", "xarm7", "z1")


def measure() -> list[dict[str, object]]:
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    rows = []
    for controller, overrides in CONTROLLERS.items():
        for name, fault in FAULTS.items():
            extra = [] if fault is None else [f"sensor.faults=[{fault}]"]
            result = run_scenario(load_scenario("table_press", [*overrides, *extra]))
            s, tau = result.summary, result.log["tau_raw"]
            rows.append({
                "controller": controller, "fault": name, "verdict": s["verdict"],
                "fallback_s": s["sensor_fallback_time_s"], "bad": s["sensor_bad_samples"],
                "implausible": s["sensor_implausible_samples"],
                "held": s["sensor_held_samples"],
                "max_torque_step_Nm": float(np.abs(np.diff(tau, axis=0)).max()),
                "torque_finite": bool(np.isfinite(result.log["tau"]).all()),
                "contact_force_mean_N": s["contact_force_mean_N"],
            })  # fmt: skip
    return rows


def false_alarms() -> list[dict[str, object]]:
    from unified_ic.scenarios.build import build_scenario
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    cases = [(name, "as shipped", []) for name in SCENARIOS]
    cases += [(name, "no noise", ["sensor.noise_power=0"]) for name in SCENARIOS]
    cases += [("table_press", robot, [f'robot.name="{robot}"']) for robot in ROBOTS[1:]]
    rows = []
    for scenario, case, overrides in cases:
        spec = load_scenario(scenario, overrides)
        setup = build_scenario(spec)
        try:
            s = run_scenario(spec, setup=setup).summary
        finally:
            setup.world.close()
        assert setup.controller.monitor is not None
        largest = setup.controller.monitor.largest_change
        rows.append({
            "scenario": scenario, "case": case, "robot": spec.robot, "verdict": s["verdict"],
            "implausible": s["sensor_implausible_samples"], "largest_change": largest,
            "margin": 1.0 / largest if largest > 0 else None,
        })  # fmt: skip
    return rows


COLUMNS = [
    ("controller", "controller", ""),
    ("fault", "fault", ""),
    ("verdict", "verdict", ""),
    ("bad samples", "bad", ""),
    ("implausible", "implausible", ""),
    ("held", "held", ""),
    ("fallback [s]", "fallback_s", ".3f"),
    ("max torque step [N m]", "max_torque_step_Nm", ".3g"),
    ("contact force [N]", "contact_force_mean_N", ".3g"),
]
ALARM_COLUMNS = [
    ("scenario", "scenario", ""),
    ("case", "case", ""),
    ("verdict", "verdict", ""),
    ("flagged samples", "implausible", ""),
    ("largest change / allowed", "largest_change", ".3f"),
    ("margin", "margin", ".2f"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    tables = {"faults": (measure(), COLUMNS), "false_alarms": (false_alarms(), ALARM_COLUMNS)}
    if args.json:
        print(json.dumps({name: rows for name, (rows, _) in tables.items()}, indent=2))
        return
    for rows, columns in tables.values():
        body = [[cell(row[key], style) for _, key, style in columns] for row in rows]
        print(markdown_table([title for title, _, _ in columns], body) + "\n")


if __name__ == "__main__":
    main()
