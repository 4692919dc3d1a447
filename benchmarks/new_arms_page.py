"""The section of docs/robots.md on the arms the project does not ship
(benchmarks/measure_new_arms.py's measurements)."""

from __future__ import annotations

from _robot_runs import KINDS, run_cells

Results = dict[str, dict[str, object]]


def _finding(row: dict[str, object]) -> str:
    """What the check says of table_press, in a few words."""
    needs = row["needs"]
    words = []
    unstable = [law for law, radius in needs["free_space_radius"].items() if radius >= 1.0]
    if unstable:
        radii = ", ".join(f"{law} {needs['free_space_radius'][law]:.3g}" for law in unstable)
        words.append(f"**problem**: unstable in free space (spectral radius {radii})")
    if needs["table_clearance_m"] < 0.0:
        depth_mm = -1e3 * needs["table_clearance_m"]
        words.append(f"warning: a link {depth_mm:.0f} mm into the table's top")
    lag, depth = needs["friction_lag_m"], needs["press_depth_m"]
    if lag is not None and depth is not None and lag >= 0.9 * depth:
        severity = "**problem**" if "impedance" in row["will_fail"] else "warning"
        words.append(f"{severity}: friction lag {1e3 * lag:.0f} mm, the press {1e3 * depth:.0f} mm")
    if needs["reset_noise_jump"] >= 0.2:
        words.append(f"warning: the reset's noise jump {needs['reset_noise_jump']:.2g}")
    if needs["conditioning"] < 0.05:
        words.append(f"warning: near a singularity (conditioning {needs['conditioning']:.3f})")
    if not needs["reached"]:
        words.append("**problem**: the motion is out of reach")
    return "; ".join(words) or "ok"


def new_arms_section(results: Results) -> list[str]:
    lines = [
        "## Arms the project does not ship: the check against the runs",
        "",
        "Each arm's robot file made in one command, `unified-ic robots --new URDF --tool LINK"
        " [--arm-joints ...]` (its home found by inverse kinematics, its limits from the URDF,"
        " friction and torque-rate limits assumed), then checked (`unified-ic robots --check"
        " FILE`: what table_press needs of it) and run (`unified-ic compare table_press --robot"
        " FILE`, with joint friction). The check predicts a controller's failure (a law"
        " unstable in free space: its per-sample map's spectral radius at 1 kHz; joint friction"
        " holding the probe off the table by twice the press's depth or more) or that it may"
        " fail (friction lag from 0.9 depths, a link's collision box below the table's top, a"
        " reset map that turns the sensor's noise into jumps of 0.2 rad or more);"
        " admittance on the stiff table is the paper's"
        " finding on every arm. They agree when every predicted failure happens (with joint"
        " friction or, the analysis having none, without it) and every failed run was"
        " predicted or flagged. Each run's cell: verdict, free-motion error [mm],"
        " contact-force oscillation [N].",
        "",
        "| arm | home conditioning | the check on table_press | "
        + " | ".join(kind for kind, _ in KINDS) + " | agree |",
        "|---|---|---|" + "---|" * len(KINDS) + "---|",
    ]  # fmt: skip
    for name, row in results.items():
        lines.append(
            f"| {name} | {row['home_conditioning']:.3f} | {_finding(row)} | "
            + " | ".join(run_cells(row["runs"]))
            + f" | {'yes' if row['agree'] else '**no**'} |"
        )
    lines += ["", *_reading(results)]
    notes = [
        f"- {name}, {kind}: {row['runs'][kind]['verdict']} with joint friction, {verdict}"
        " without it"
        for name, row in results.items()
        for kind, verdict in row["frictionless"].items()
    ]
    if notes:
        lines += ["", "The failed or predicted-to-fail runs again without joint friction:", ""]
        lines += notes
    return lines


def _reading(results: Results) -> list[str]:
    """The rows the issue was about, in words (numbers from the measurements)."""
    lines = []
    near = results.get("talos_arm at a near-singular home")
    found = results.get("talos_arm")
    if near and found:
        lines.append(
            f"- Talos' arm: from a home near its singularity (conditioning"
            f" {near['needs']['conditioning']:.3f} at the press) joint friction holds the probe"
            f" {1e3 * near['needs']['friction_lag_m']:.0f} mm off its reference, and every force"
            " controller misses the table, as the check says before any run; from the home"
            f" `robots --new` found (conditioning {found['needs']['conditioning']:.3f} along the"
            f" motion, friction lag {1e3 * found['needs']['friction_lag_m']:.0f} mm) every"
            " controller presses it."
        )
    fixed = results.get("tiago_arm with K_d rotation 30 N m/rad")
    auto = results.get("tiago_arm")
    if fixed and auto:
        lines.append(
            f"- Tiago's arm without its hand: {fixed['needs']['task_inertia_min']:.2g} kg m^2"
            " about the tool axis against K_rot = 30 N m/rad makes impedance and the hybrid"
            " unstable in free space (the check's problem); impedance, the hybrids and the"
            ' adaptive diverge without joint friction. "auto" lowers K_rot to'
            f" {auto['needs']['stiffness'][3]:.3g} N m/rad and the laws are stable; what stays is"
            " the check's warning that the reset map turns the sensor's moment noise into jumps"
            f" of {auto['needs']['reset_noise_jump']:.2g} rad of the filter's state: the"
            " hybrids at n >= 0.65 and the adaptive ring in contact (stable without the noise)."
        )
    return lines
