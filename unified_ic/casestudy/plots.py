"""Plots of single case-study results: a run's response, a stability map.

The figures are :class:`matplotlib.figure.Figure` objects saved directly: no pyplot and no
backend selection, so that importing this module leaves matplotlib's global state (e.g. a
notebook's inline backend) alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from unified_ic.analysis import StabilityMap
from unified_ic.casestudy.runs import CaseStudyRun
from unified_ic.plotting import shade_admittance

__all__ = ["plot_response", "plot_stability_map"]

_COLORS = ("tab:blue", "tab:green", "tab:orange", "tab:red", "tab:purple", "tab:brown")


def plot_response(run: CaseStudyRun, path: Path) -> None:
    """Position vs ideal trajectory, normalized deviation, and force, admittance shaded."""
    log = run.log
    fig = Figure(figsize=(8, 7))
    axes = fig.subplots(3, 1, sharex=True)
    axes[0].plot(log.t, log.position[:, 0], label="x")
    axes[0].plot(log.t, run.x_ref, "k--", label="x_ref (28)")
    axes[0].plot(log.t, log.reference[:, 0], color="gray", linestyle=":", label="x_0")
    axes[0].set_ylabel("position [m]")
    axes[1].plot(log.t, run.deviation, color="tab:red")
    axes[1].set_ylabel("(x - x_ref) / x_ref,final [-]")
    axes[2].plot(log.t, log.force[:, 0], label="commanded F")
    axes[2].plot(log.t, log.wrench_measured[:, 0], alpha=0.6, label="measured F_ext")
    axes[2].set_ylabel("force [N]")
    axes[2].set_xlabel("time t [s]")
    for ax in axes:
        shade_admittance(ax, log.t, log.mode)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower right")  # "best" is slow on long logs
    axes[2].legend(fontsize=8, loc="upper right")
    status = "diverged" if log.diverged else ("stable" if run.metrics()["stable"] else "unsettled")
    axes[0].set_title(f"{run.kind}: {status} (admittance samples shaded)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def plot_stability_map(
    smap: StabilityMap,
    path: Path,
    title: str,
    *,
    log_stiffness: bool = True,
    points: Sequence[tuple[float, float, bool]] = (),
) -> None:
    """Contours rho(Phi) = 1 in the (n, k_e) plane, one per delta, with the plain
    admittance limit; ``points`` (n, k_e, stable) are marked o (stable) or x (unstable)."""
    fig = Figure(figsize=(7, 4.5))
    ax = fig.subplots()
    # a contour needs a grid of at least 2 x 2; points where rho overflowed are left out
    drawable = len(smap.ns) >= 2 and len(smap.stiffnesses) >= 2
    for i, delta in enumerate(smap.deltas):
        color = _COLORS[i % len(_COLORS)]
        radius = np.ma.masked_invalid(smap.spectral_radius[i].T)
        if drawable and radius.count() and radius.min() < 1.0 < radius.max():
            ax.contour(smap.ns, smap.stiffnesses, radius, levels=[1.0], colors=color)
        ax.plot([], [], color=color, label=f"δ = {delta * 1e3:g} ms")
    if np.isfinite(smap.admittance_limit):
        ax.axhline(
            smap.admittance_limit,
            color="k",
            linestyle="--",
            label=f"plain admittance limit ({smap.admittance_limit:.3g} N/m)",
        )
    for n, stiffness, stable in points:
        ax.plot(n, stiffness, "o" if stable else "x", color="k", markersize=7)
    if points:
        ax.plot([], [], "ko", label="checked point: stable")
        ax.plot([], [], "kx", label="checked point: unstable")
    if log_stiffness:
        ax.set_yscale("log")
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel("duty cycle n [-]")
    ax.set_ylabel("environment stiffness k_e [N/m]")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
