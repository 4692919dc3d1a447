"""``map.png`` of a sweep over the table's stiffness and the hybrid's n (or delta): the
simulated verdicts, and over them the border the sampled analysis of the arm predicts
(:mod:`unified_ic.scenarios.analysis`) for the sweep's physics engine (its contact), where it
applies (the hybrid with a fixed n)."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from unified_ic.sweep.results import SweepPlan

__all__ = [
    "MAP_FILE",
    "PredictedMap",
    "is_stiffness_key",
    "map_keys",
    "plot_sweep_map",
    "predicted_map",
]

MAP_FILE = "map.png"
#: The table's stiffness; a patch's is ``world.table.patches[i].stiffness`` (either can be a
#: map's stiffness axis).
STIFFNESS_KEY = "world.table.stiffness"
_PATCH_STIFFNESS = re.compile(r"^world\.table\.patches\[\d+\]\.stiffness$")
#: The keys a map can have on its other axis.
SWITCHING_KEYS = ("controller.n", "controller.delta")
#: How each verdict is drawn: marker, colour, label.
_STYLES = {
    "stable": ("o", "tab:green", "stable"),
    "settling": ("o", "yellowgreen", "settling (ringing dies out)"),
    "oscillating": ("s", "tab:orange", "oscillating"),
    "diverged": ("X", "tab:red", "diverged (stopped)"),
    "failed": ("P", "k", "failed inside (see its failure)"),
    "stopped": ("D", "tab:brown", "safety stop"),
    "no contact": ("^", "tab:gray", "no contact"),
    "other contact": ("v", "tab:purple", "another link on the table"),
    "": ("*", "k", "did not run (see its error)"),
}
#: The most switching periods [samples] or duty cycles the predicted border is drawn over.
_PREDICTED_STEPS = 41
_PREDICTED_STIFFNESSES = 49


def is_stiffness_key(key: str) -> bool:
    """``key`` is the table's stiffness or a patch's."""
    return key == STIFFNESS_KEY or _PATCH_STIFFNESS.match(key) is not None


def map_keys(plan: SweepPlan) -> tuple[str, str] | None:
    """``(switching key, stiffness key)`` when the grid is a surface's stiffness (the
    table's or a patch's) and n or delta (in either order), else ``None``."""
    keys = [axis.key for axis in plan.axes]
    stiffness = [key for key in keys if is_stiffness_key(key)]
    if len(keys) != 2 or len(stiffness) != 1:
        return None
    other = keys[1 - keys.index(stiffness[0])]
    return (other, stiffness[0]) if other in SWITCHING_KEYS else None


@dataclass(frozen=True)
class PredictedMap:
    """The predicted spectral radius over the map's plane.

    Attributes:
        key: The switching key (``controller.n`` or ``controller.delta``).
        values: Its values, shape (S,).
        stiffnesses: The table's stiffnesses [N/m], shape (K,).
        radius: :math:`\\rho(\\Phi_s)`, shape (S, K), stable below 1.
        engine: The physics engine whose contact the analysis modelled (the sweep's).
        stiffness_key: The stiffness the map varies: the surface's under the probe.
        caveats: What the prediction does not cover (the probe slides in the contact
            window, presses other surfaces there: :meth:`~unified_ic.scenarios.posture.
            ContactWindow.caveats`).
    """

    key: str
    values: np.ndarray
    stiffnesses: np.ndarray
    radius: np.ndarray
    engine: str = "pybullet"
    stiffness_key: str = STIFFNESS_KEY
    caveats: tuple[str, ...] = ()


def predicted_map(plan: SweepPlan, progress: Callable[[int], object] | None = None
                  ) -> PredictedMap | str:  # fmt: skip
    """The analysis' radius over the plane of the sweep's map, or why there is none.

    The arm is linearized at the contact posture of the scenario with the sweep's overrides
    (not the grid's), on the sweep's engine (``world.engine``: its contact plant), as
    :func:`~unified_ic.scenarios.analysis.arm_contact_model` does;
    the duty cycles (or periods) are every whole number of samples within the grid's range.
    The analysis varies the stiffness of the surface under the probe there: a grid of
    another surface's stiffness has no predicted border (it says which the probe presses).
    """
    from unified_ic.scenarios.analysis import arm_contact_model
    from unified_ic.scenarios.spec import parse_scenario
    from unified_ic.validation import samples_in

    keys = map_keys(plan)
    assert keys is not None
    key, stiffness_key = keys
    spec = parse_scenario(plan.table, plan.source)
    if spec.controller.kind != "hybrid":
        return f"no predicted border: the analysis covers the hybrid ({spec.controller.kind} here)"
    grid = {axis.key: np.array(axis.values, dtype=float) for axis in plan.axes}
    ks = grid[stiffness_key]
    stiffnesses = np.geomspace(ks.min() / 1.25, ks.max() * 1.25, _PREDICTED_STIFFNESSES)
    switching = grid[key]
    if key == "controller.n":
        period = samples_in("delta", spec.controller.delta, spec.dt)
        steps = np.arange(period + 1) / period
        ns = steps[(steps >= switching.min() - 1e-12) & (steps <= switching.max() + 1e-12)]
        ns = ns[:: max(1, math.ceil(len(ns) / _PREDICTED_STEPS))]
        deltas, values = np.array([spec.controller.delta]), ns
    else:
        low, high = (samples_in("delta", d, spec.dt) for d in (switching.min(), switching.max()))
        periods = np.unique(np.geomspace(low, high, _PREDICTED_STEPS).round().astype(int))
        ns, deltas = np.array([spec.controller.n]), periods * spec.dt
        values = deltas
    model = arm_contact_model(spec)
    pressed = model.pressed
    if pressed.key != stiffness_key:
        return (
            f"no predicted border: the probe presses {pressed.key} ({pressed.name}) in the "
            f"contact window, the grid varies {stiffness_key}"
        )
    smap = model.stability_map(ns, stiffnesses, deltas, progress=progress)
    radius = smap.spectral_radius[0] if key == "controller.n" else smap.spectral_radius[:, 0]
    return PredictedMap(
        key,
        values,
        stiffnesses,
        radius,
        spec.engine,
        stiffness_key,
        tuple(model.window.caveats(stiffness_key) if model.window is not None else ()),
    )


def plot_sweep_map(
    plan: SweepPlan,
    rows: Sequence[dict[str, str]],
    path: Path,
    predicted: PredictedMap | str | None,
    title: str,
) -> None:
    """The verdict of every row at (n or delta, stiffness), with ``predicted``'s border
    (rho = 1) over them (or its reason, if a text)."""
    from matplotlib.figure import Figure

    keys = map_keys(plan)
    assert keys is not None
    key, stiffness_key = keys
    scale = 1e3 if key == "controller.delta" else 1.0
    fig = Figure(figsize=(7.0, 5.2))
    ax = fig.subplots()
    note = ""
    if isinstance(predicted, PredictedMap):
        radius = np.ma.masked_invalid(predicted.radius.T)
        if len(predicted.values) >= 2 and radius.count() and radius.min() < 1.0 < radius.max():
            plane = predicted.values * scale
            ax.contourf(plane, predicted.stiffnesses, radius.filled(np.inf), levels=[1.0, np.inf],
                        colors=["tab:red"], alpha=0.12, zorder=1)  # fmt: skip
            ax.contour(plane, predicted.stiffnesses, radius, levels=[1.0], colors="k",
                       linewidths=1.5, zorder=2)  # fmt: skip
            from unified_ic.plants.engines import engine

            title = engine(predicted.engine).title
            ax.plot([], [], "k-", label=f"predicted border (sampled analysis, {title}'s contact)")
            ax.fill_between([], [], color="tab:red", alpha=0.12, label="predicted unstable")
            if any("slides" in line for line in predicted.caveats):
                note = "predicted for a sticking contact: the probe slides in the contact window"
        else:
            stable = bool(radius.count() and radius.max() < 1.0)
            note = f"predicted: {'stable' if stable else 'unstable'} everywhere on the map"
    elif isinstance(predicted, str):
        note = predicted
    for verdict, (marker, color, label) in _STYLES.items():
        chosen = [row for row in rows if row["verdict"] == verdict]
        if chosen:
            x = [float(row[key]) * scale for row in chosen]
            y = [float(row[stiffness_key]) for row in chosen]
            ax.scatter(x, y, marker=marker, color=color, s=46, label=label, zorder=3)
    if note:
        ax.text(0.01, 0.01, note, transform=ax.transAxes, fontsize=8, va="bottom")
    values = [float(row[key]) * scale for row in rows] or [0.0]
    pad = 0.04 * (max(values) - min(values)) or 0.05 * abs(values[0]) or 0.05
    ax.set_xlim(min(values) - pad, max(values) + pad)
    ax.set_yscale("log")
    ax.set_xlabel("duty cycle n [-]" if key == "controller.n" else "switching period δ [ms]")
    ax.set_ylabel(
        "table stiffness [N/m]" if stiffness_key == STIFFNESS_KEY else f"{stiffness_key} [N/m]"
    )
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3)
    top = 0.94 - 0.035 * title.count("\n")
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.22, top=top)
    fig.savefig(path, dpi=120)
