"""The section of docs/robots.md on the arms the project does not ship
(benchmarks/measure_new_arms.py's measurements)."""

from __future__ import annotations

from robots_page import KINDS, run_cells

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
