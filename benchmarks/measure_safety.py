"""Each safety limit tripped on table_press, and the safe stop that follows.

For each case: which limit tripped and when, how long the run went on (the safe stop's
0.5 s), the largest torque step in the stop (the robot's rate limit is 1 N m a sample) and
how far the probe moved in it. Run:

    python benchmarks/measure_safety.py [--json]
"""

from __future__ import annotations

import numpy as np
from _report import report

CASES = {
    "hybrid, contact force > 8 N": ["safety.max_contact_force=8"],
    "hybrid, a joint above 5 % of its speed limit": ["safety.joint_velocity_scale=0.05"],
    "hybrid, probe 6 cm below its start":
        ["safety.workspace=[[-0.1, -0.1, -0.06], [0.1, 0.1, 0.1]]"],
    "hybrid, torque rate > half the limit": ["safety.torque_rate_scale=0.5"],
    "admittance (diverges in the table), contact force > 30 N":
        ["controller.kind=admittance", "safety.max_contact_force=30"],
}  # fmt: skip


def measure() -> list[dict[str, object]]:
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.metrics import verdict
    from unified_ic.scenarios.runner import run_scenario

    rows = []
    for name, overrides in CASES.items():
        result = run_scenario(load_scenario("table_press", overrides))
        s, log = result.summary, result.log
        after = log["t"] >= s["stopped_at_s"]
        rows.append({
            "case": name, "verdict": verdict(s), "stopped_by": s["stopped_by"],
            "stopped_at_s": s["stopped_at_s"], "end_s": float(log["t"][-1]),
            "max_torque_step_in_stop_Nm": float(np.abs(np.diff(log["tau"][after], axis=0)).max()),
            "probe_moved_in_stop_mm": 1e3 * float(np.linalg.norm(
                log["x_ee"][after] - log["x_ee"][after][0], axis=1).max()),
        })  # fmt: skip
    return rows


COLUMNS = [
    ("case", "case", ""),
    ("tripped at [s]", "stopped_at_s", ".3f"),
    ("by", "stopped_by", ""),
    ("run ends [s]", "end_s", ".3f"),
    ("largest torque step in the stop [N m]", "max_torque_step_in_stop_Nm", ".3g"),
    ("probe moved in the stop [mm]", "probe_moved_in_stop_mm", ".2g"),
]


def main() -> None:
    report(__doc__.splitlines()[0], measure, COLUMNS)


if __name__ == "__main__":
    main()
