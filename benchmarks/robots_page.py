"""docs/robots.md from the measurements: the shipped robots' (benchmarks/measure_robots.py,
docs/robots.json) and the arms the project does not ship (benchmarks/measure_new_arms.py,
docs/robots_new_arms.json), one function per section."""

from __future__ import annotations

from _robot_runs import KINDS, cell, run_cells
from new_arms_page import new_arms_section

LOWEST = 1e2  # [N/m]: the lowest stiffness of the predicted borders

Results = dict[str, dict[str, object]]


def _physics(results: Results) -> list[str]:
    lines = [
        "## The simulated arm against the controller's model",
        "",
        "Largest relative errors of PyBullet against Pinocchio at 20 postures within 0.5 rad of"
        " home (both load the same derived URDF), and of the stiffness the probe feels on a"
        " table against the one set.",
        "",
        "| robot | joints (Pinocchio nq) | probe at home [m] | task mass at home [kg] |"
        " mass matrix | gravity | one step vs ABA | felt 5e4 N/m | felt 3e3 N/m |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row in results.items():
        p = row["physics"]
        a, felt = p["agreement"], p["felt_stiffness_relative_error"]
        lines.append(
            f"| {name} | {p['dof']} ({p['pinocchio_nq']}) |"
            f" ({', '.join(f'{v + 0.0:.3f}' for v in p['home_probe_m'])}) |"
            f" {p['home_task_mass_kg']:.3g} | {a['mass_matrix']:.1e} | {a['gravity']:.1e} |"
            f" {a['one_step']:.1e} | {felt['50000']:+.1e} | {felt['3000']:+.1e} |"
        )
    return lines


GAINS = (
    "What each robot's model sets, and what is the same on every robot: the inner position"
    " loop of admittance is K_p = w^2 Lambda(q), K_v = 2 zeta w Lambda(q) (w = 100 rad/s,"
    " zeta = 0.7: the same bandwidth in every direction of every arm, its gains scaled by"
    " the arm's inertia at every sample); the target impedance's M_d = Lambda and its"
    " damping D_d (ratio 0.7) come from Lambda at home; Lambda is bounded near"
    " singularities at 10 times its home value (the task mass column); the calibration"
    " press's hold is damped from Lambda. The rotational K_d and the null-space posture gains"
    ' are "auto" in the scenarios: 30 N m/rad, and 10 N m/rad and 1 N m s/rad (they act on'
    " the 7-joint arms only), wherever the arm's task inertia and null-space inertia hold them"
    " at 1 kHz (their fastest mode at most 0.5 rad per sample), lowered where they do not"
    " (unified_ic.controllers.model_gains): on every robot here they are these numbers. The"
    " translational K_d (800 N/m), the bandwidth, the damping ratios and the sampling (1 kHz)"
    " are the scenario's constants, the same on every arm. The table is placed relative to"
    ' the probe at home (`world.table.frame = "start"`): its top 9 cm below the probe'
    " centre, so the Z1, whose tool-down home keeps the probe at the height of its base"
    " (its wrist pitch is limited to +-87 deg), presses on a table below its mounting"
    " plate, as on a pedestal."
)


def _press(results: Results) -> list[str]:
    lines = [
        "## table_press on every robot",
        "",
        "`unified-ic compare table_press --robot NAME` (delta = 20 ms, 2 ms force delay, joint"
        " friction, the table 9 cm below the probe centre at home). Each cell: verdict,"
        " free-motion error [mm], contact-force oscillation [N].",
        "",
        "| robot | " + " | ".join(kind for kind, _ in KINDS) + " |",
        "|---|" + "---|" * len(KINDS),
    ]
    lines += [f"| {name} | " + " | ".join(run_cells(row["runs"])) + " |"
              for name, row in results.items()]  # fmt: skip
    notes = []
    for name, row in results.items():
        for kind, state in row["not_stable_rerun_without_joint_friction"].items():
            s = row["runs"][kind]
            notes.append(
                f"- {name}, {kind}: {s['verdict']} with joint friction (free-motion error"
                f" {cell(s['free_steady_state_error_m'], 1e3)} mm; the press goes 15 mm into"
                f" the table), {state} without it (`--set robot.friction_scale=0`)."
            )
    if notes:
        lines += ["", "The runs that are not stable, run again without joint friction:", ""]
        lines += notes
    lines += ["", "The paper's findings (Sec. V) on each robot:", ""]
    findings = list(next(iter(results.values()))["findings"])
    lines += ["| robot | " + " | ".join(findings) + " |", "|---|" + "---|" * len(findings)]
    for name, row in results.items():
        marks = ["yes" if row["findings"][f] else "**no**" for f in findings]
        lines.append(f"| {name} | " + " | ".join(marks) + " |")
    return lines


def _border_note(b: dict[str, object]) -> str | None:
    """The border's cell when it has no simulated value to compare, else ``None``."""
    if b["predicted"] is None:
        ((k, ok),) = b["simulated_stable_at"].items()
        return f"stable to 1e7 N/m; the simulation at {k} N/m is {'stable' if ok else 'unstable'}"
    if b.get("simulated_stable_at") is None:
        return None
    stable = [k for k, ok in b["simulated_stable_at"].items() if ok]
    slip = b["tangential_at_2000"]
    normal = "stable" if len(stable) == 2 else f"stable at {stable or 'neither'}"
    return (f"unstable at every stiffness (rho = {b['radius_at_lowest']:.4f} at"
            f" {LOWEST:g} N/m, a {b['predicted_frequency_Hz']:.1f} Hz tangential"
            " mode of the sticking contact point); in the simulation at 2000 N/m"
            f" the tangential force reaches {slip['tangential_over_cone']:.3f} of"
            " the friction cone, a stick-slip of"
            f" {slip['tangential_ptp_m'] * 1e6:.0f} um at"
            f" {slip['frequency_Hz']:.1f} Hz that sliding bounds, and the normal"
            f" force is {normal} at 300 and 2000 N/m")  # fmt: skip


def _borders(results: Results) -> list[str]:
    lines = [
        "## Admittance's border: predicted and simulated",
        "",
        "The first unstable table stiffness of admittance on `table_press` without joint"
        " friction and sensor noise: predicted by the linearized arm in contact"
        " (`unified-ic border --scenario table_press --robot NAME --controller admittance`), and"
        " found by bisection (to 3 %) on the verdict of the press held for 7 s.",
        "",
        "| robot | table | predicted [N/m] | simulated [N/m] | predicted / simulated - 1 |",
        "|---|---|---|---|---|",
    ]
    for name, row in results.items():
        tables = (("friction 0.5", "border"), ("frictionless", "border_frictionless_table"))
        for table, key in tables:
            b = row[key]
            note = _border_note(b)
            if note is not None:
                lines.append(f"| {name} | {table} | {note} | | |")
                continue
            lines.append(
                f"| {name} | {table} | {cell(b['predicted'])} | {cell(b['simulated'])} |"
                f" {'n/a' if b.get('error') is None else format(b['error'], '+.1%')} |"
            )
    return lines


def markdown(results: Results, new_arms: Results | None = None) -> str:
    """The whole page; ``new_arms``: the section of the arms the project does not ship."""

    lines = [
        "# Robots",
        "",
        "Every robot of `robots/` measured the same way by `python benchmarks/measure_robots.py`"
        " (which wrote this page and `docs/robots.json`), and arms the project does not ship,"
        " made by `unified-ic robots --new` (`python benchmarks/measure_new_arms.py`,"
        " `docs/robots_new_arms.json`). How to add a robot: [extending.md](extending.md).",
        "",
        *_physics(results),
        "",
        GAINS,
        "",
        *_press(results),
        "",
        *_borders(results),
    ]
    if new_arms:
        lines += ["", *new_arms_section(new_arms)]
    return "\n".join(lines) + "\n"
