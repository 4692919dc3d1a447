"""The hybrid's switch back to impedance with and without the handover: torque steps,
free-motion error, stability, and what the analysis predicts.

1. ``table_press`` as shipped (Panda, joint friction, noise, 2 ms delay) for each
   ``controller.handover_time`` of ``HANDOVERS`` and each hybrid (n = 0.2 ... 0.9, adaptive):
   the verdict, the free-motion error, the largest torque step at a switch back and over the
   whole run (before saturation; the Panda's rate limit is 1 N m a sample), and the fraction
   of samples the limits saturated. Impedance and admittance (no handover) for scale.
2. The same largest step for n = 0.9 and adaptive with the default handover on every robot
   of ``robots/``.
3. The predicted stable intervals of the table's stiffness (``unified-ic border --scenario
   table_press``, no joint friction) for n = 0.5, 0.9 and 1 with and without the handover.
4. The impedance law's share of a 20 ms period with the 15 ms handover, for each n (from the
   controller's split and weights; printed with ``--from-json`` too).
5. ``docs/figures/handover.png``: joint 4's torque around the impact and around a switch back
   in free motion (n = 0.9), with the paper's switch back and with the default handover.

Run:

    python benchmarks/measure_handover.py [--json] [--no-figure] [--from-json FILE]

(``--from-json`` prints the tables of an earlier ``--json`` run without running anything.)
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from _report import cell, markdown_table

ROOT = Path(__file__).resolve().parents[1]
HANDOVERS = (0.0, 0.005, 0.01, 0.015, 0.02)  # [s]
DEFAULT = 0.015
HYBRIDS = {
    **{f"hybrid n = {n:g}": ["controller.kind=hybrid", f"controller.n={n}"]
       for n in (0.2, 0.5, 0.65, 0.9)},
    "adaptive": ["controller.kind=adaptive"],
}  # fmt: skip
FIXED = {"impedance": ["controller.kind=impedance"], "admittance": ["controller.kind=admittance"]}
QUIET = ["robot.friction_scale=0", "sensor.noise_power=0"]


def _row(summary: dict[str, object]) -> dict[str, object]:
    from unified_ic.scenarios.metrics import verdict

    error = summary["free_steady_state_error_m"]
    return {
        "verdict": verdict(summary),
        "free_error_mm": None if error is None else 1e3 * float(error),  # type: ignore[arg-type]
        "jump_back_Nm": summary["max_torque_jump_back_Nm"],
        "max_step_Nm": summary["max_torque_step_Nm"],
        "saturated_fraction": summary["saturated_fraction"],
    }


def table_press() -> list[dict[str, object]]:
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    rows = []
    for name, overrides in FIXED.items():
        summary = run_scenario(load_scenario("table_press", overrides)).summary
        rows.append({"controller": name, "handover_ms": None, **_row(summary)})
    for name, overrides in HYBRIDS.items():
        for handover in HANDOVERS:
            overrides_here = [*overrides, f"controller.handover_time={handover}"]
            summary = run_scenario(load_scenario("table_press", overrides_here)).summary
            rows.append({"controller": name, "handover_ms": 1e3 * handover, **_row(summary)})
    return rows


def robots() -> list[dict[str, object]]:
    from unified_ic.robots import available_robots
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    rows = []
    for robot in available_robots():
        for name in ("hybrid n = 0.9", "adaptive"):
            spec = load_scenario("table_press", [f'robot.name="{robot}"', *HYBRIDS[name]])
            rows.append({"robot": robot, "controller": name, **_row(run_scenario(spec).summary)})
    return rows


def borders() -> list[dict[str, object]]:
    from unified_ic.scenarios.analysis import arm_contact_model
    from unified_ic.scenarios.library import load_scenario

    rows, posture = [], None
    for n in (0.5, 0.9, 1.0):
        for handover in (0.0, DEFAULT):
            spec = load_scenario("table_press", [
                "controller.kind=hybrid", f"controller.n={n}",
                f"controller.handover_time={handover}", *QUIET,
            ])  # fmt: skip
            model = arm_contact_model(spec, posture=posture)
            posture = model.posture
            intervals = [list(i) for i in model.borders(1e3, 1e7).stable_intervals]
            rows.append(
                {"n": n, "handover_ms": 1e3 * handover, "stable_intervals_N_per_m": intervals}
            )
    return rows


def impedance_shares(samples: int = 20, handover: int = 15) -> list[dict[str, float]]:
    """The impedance law's share of a period (its weight summed over the period's samples,
    over the samples) for each n of a period of ``samples`` samples and a handover of
    ``handover`` samples, from the controller's own split and weights (no run)."""
    from unified_ic.controllers.hybrid import handover_split, handover_weight, impedance_samples

    rows = []
    for n in (0.2, 0.5, 0.65, 0.9, 1.0):
        impedance = impedance_samples(n, samples)
        before, after = handover_split(handover, impedance, samples - impedance)
        blended = sum(handover_weight(j, before + after) for j in range(1, before + after + 1))
        share = (impedance - after + blended) / samples
        rows.append({"n": n, "impedance_samples": impedance, "before": before, "after": after,
                     "impedance_share": share})  # fmt: skip
    return rows


def figure(path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    logs = {}
    for handover in (0.0, DEFAULT):
        overrides = ["controller.n=0.9", f"controller.handover_time={handover}"]
        logs[handover] = run_scenario(load_scenario("table_press", overrides)).log
    windows = (("the impact", 3.43, 3.53), ("free motion", 2.30, 2.40))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), constrained_layout=True)
    for axis, (title, start, end) in zip(axes, windows, strict=True):
        for handover, log in logs.items():
            t = log["t"]
            keep = (t >= start) & (t <= end)
            label = "paper's switch back" if handover == 0.0 else f"{1e3 * handover:g} ms handover"
            axis.step(t[keep], log["tau_raw"][keep, 3], where="post", label=label)
        mode = logs[DEFAULT]["mode"]
        t = logs[DEFAULT]["t"]
        backs = t[1:][(mode[1:] == 0) & (mode[:-1] == 1)]
        for back in backs[(backs >= start) & (backs <= end)]:
            axis.axvline(back, color="0.8", lw=0.8, zorder=0)
        axis.set(title=f"n = 0.9, {title}", xlabel="t [s]", ylabel="joint 4 torque [N m]")
    axes[0].legend(loc="best", fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--no-figure", action="store_true")
    parser.add_argument("--from-json", type=Path, metavar="FILE")
    args = parser.parse_args()
    if args.from_json is not None:
        result = json.loads(args.from_json.read_text())
    else:
        result = {"table_press": table_press(), "robots": robots(), "borders": borders()}
        if not args.no_figure:
            figure(ROOT / "docs" / "figures" / "handover.png")
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(markdown_table(
        ["controller", "handover [ms]", "verdict", "free-motion error [mm]", "jump back [N m]",
         "largest step [N m]", "saturated"],
        [[r["controller"], cell(r["handover_ms"], "g"), r["verdict"],
          cell(r["free_error_mm"], ".3g"), cell(r["jump_back_Nm"], ".3g"),
          cell(r["max_step_Nm"], ".3g"), cell(r["saturated_fraction"], ".2%")]
         for r in result["table_press"]],
    ))  # fmt: skip
    print()
    print(markdown_table(
        ["robot", "controller", "verdict", "free-motion error [mm]", "largest step [N m]"],
        [[r["robot"], r["controller"], r["verdict"], cell(r["free_error_mm"], ".3g"),
          cell(r["max_step_Nm"], ".3g")] for r in result["robots"]],
    ))  # fmt: skip
    print()
    print(markdown_table(
        ["n", "handover [ms]", "predicted stable table stiffness [N/m]"],
        [[cell(r["n"], "g"), cell(r["handover_ms"], "g"),
          ", ".join(f"[{lo:.3g}, {hi:.3g}]" for lo, hi in r["stable_intervals_N_per_m"]) or "none"]
         for r in result["borders"]],
    ))  # fmt: skip
    print()
    print(markdown_table(
        ["n", "impedance samples", "handover before / after the switch",
         "impedance law's share of a period"],
        [[cell(r["n"], "g"), str(r["impedance_samples"]), f"{r['before']} / {r['after']}",
          cell(r["impedance_share"], ".3g")] for r in impedance_shares()],
    ))  # fmt: skip


if __name__ == "__main__":
    main()
