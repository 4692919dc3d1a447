"""Figures of scenario runs: one run's traces, and several controllers compared."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from unified_ic.plotting import shade_admittance
from unified_ic.scenarios.kinds import controller_kind
from unified_ic.scenarios.metrics import verdict
from unified_ic.scenarios.runner import ScenarioResult

__all__ = ["RUN_FIGURES", "plot_comparison", "plot_run"]

#: Files written by :func:`plot_run`.
RUN_FIGURES = ("position_error.png", "contact_force.png", "torques.png")


def _title(result: ScenarioResult) -> str:
    summary = result.summary
    state = verdict(summary)
    c = result.spec.controller
    kind, registered = c.kind, controller_kind(c.kind)
    if registered.fixed_duty_cycle:
        kind += f" n = {c.n:g}"
    if registered.switches:
        kind += f"{',' if registered.fixed_duty_cycle else ''} δ = {c.delta * 1e3:g} ms"
    return f"{result.spec.name}, {kind}: {state} (admittance samples shaded)"


def plot_run(result: ScenarioResult, folder: Path) -> list[Path]:
    """Position error, contact force and joint torques over time; returns the files."""
    log = result.log
    t, mode = log["t"], log["mode"]
    error = (log["x_ee"] - log["x0"]) * 1e3
    files = []

    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    for axis, name in enumerate("xyz"):
        ax.plot(t, error[:, axis], label=f"{name} - {name}_0", linewidth=1)
    ax.plot(t, np.linalg.norm(error, axis=1), "k", label="|x - x_0|", linewidth=1.2)
    ax.set_ylabel("probe position error [mm]")
    files.append((fig, ax, RUN_FIGURES[0]))

    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    ax.plot(t, log["f_contact"][:, 2], color="tab:blue", alpha=0.6, linewidth=0.8,
            label="measured (wrist sensor)")  # fmt: skip
    ax.plot(t, log["f_contact_true"][:, 2], color="k", linewidth=1.2, label="true (simulator)")
    ax.set_ylabel("normal contact force on the probe [N]")
    files.append((fig, ax, RUN_FIGURES[1]))

    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    for joint in range(log["tau"].shape[1]):
        ax.plot(t, log["tau"][:, joint], linewidth=1, label=f"joint {joint + 1}")
    ax.set_ylabel("commanded joint torque [N m]")
    files.append((fig, ax, RUN_FIGURES[2]))

    written = []
    for fig, ax, name in files:
        shade_admittance(ax, t, mode)
        ax.set_xlabel("time t [s]")
        ax.set_title(_title(result), fontsize=9)
        ax.grid(True, alpha=0.3)
        # a fixed place: matplotlib's "best" searches every vertex and shading rectangle
        # against each candidate place, which cost more than the rest of the plot
        ax.legend(fontsize=7, ncol=2, loc="upper right", framealpha=0.9)
        fig.tight_layout()
        fig.savefig(folder / name, dpi=110)
        written.append(folder / name)
    return written


def plot_comparison(results: Sequence[tuple[str, ScenarioResult]], path: Path) -> None:
    """Normal contact force and position error of several runs of one scenario."""
    fig = Figure(figsize=(9, 6.5))
    force_ax, error_ax = fig.subplots(2, 1, sharex=True)
    for label, result in results:
        log = result.log
        suffix = " (diverged)" if result.diverged else ""
        force_ax.plot(log["t"], log["f_contact_true"][:, 2], linewidth=1, label=label + suffix)
        error = np.linalg.norm(log["x_ee"] - log["x0"], axis=1) * 1e3
        error_ax.plot(log["t"], error, linewidth=1, label=label + suffix)
    spec = results[0][1].spec
    for ax in (force_ax, error_ax):
        for window, color in ((spec.metrics.free_window, "tab:green"),
                              (spec.metrics.contact_window, "tab:red")):  # fmt: skip
            ax.axvspan(*window, color=color, alpha=0.08, linewidth=0)
        ax.grid(True, alpha=0.3)
    force_ax.set_ylabel("true normal contact force [N]")
    force_ax.set_title(
        f"{spec.name}: controllers compared (green: free-motion window, red: contact window)",
        fontsize=9,
    )
    force_ax.legend(fontsize=7, ncol=2, loc="upper right", framealpha=0.9)
    error_ax.set_ylabel("|x - x_0| [mm]")
    error_ax.set_yscale("symlog", linthresh=1.0)
    error_ax.set_xlabel("time t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
