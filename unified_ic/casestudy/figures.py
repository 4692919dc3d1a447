"""The case-study figures of Sections IV-B and IV-C (Figs. 5-15) and their metrics.

The figures are :class:`matplotlib.figure.Figure` objects saved directly (no pyplot, no
backend selection). The metrics files are written by :mod:`unified_ic.casestudy.summary`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from joblib import Parallel, delayed
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.casestudy.plots import plot_stability_map
from unified_ic.casestudy.profiles import (
    ENVIRONMENTS,
    VARYING_DURATION,
    varying_stiffness,
)
from unified_ic.casestudy.runs import CaseStudyRun, ideal_response, run_step_response
from unified_ic.casestudy.stability import (
    PAPER_TRIPLE,
    case_study_map,
    case_study_system,
    sampled_case_study_system,
    time_domain_decay,
)
from unified_ic.casestudy.summary import summary_markdown, write_metrics
from unified_ic.progress import progress_bar

__all__ = ["FIGURE_FILES", "RunSpec", "paper_figures", "summary_markdown"]

FIGURE_FILES = {
    "fig05": "fig05_stability_borders.png",
    "fig06": "fig06_stability_borders_15_20ms.png",
    "fig07": "fig07_ideal_trajectories.png",
    "fig08": "fig08_soft_duty_cycle.png",
    "fig09": "fig09_soft_period.png",
    "fig10": "fig10_intermediate_duty_cycle.png",
    "fig11": "fig11_stiff_duty_cycle.png",
    "fig12": "fig12_stiffness_profile.png",
    "fig13": "fig13_ideal_varying.png",
    "fig14": "fig14_varying_hybrid.png",
    "fig15": "fig15_varying_adaptive.png",
}

_DUTY_CYCLES = (0.2, 0.4, 0.6, 0.8)
_PERIODS = (0.002, 0.004, 0.010, 0.020)
_HYBRID_COLORS = ("magenta", "green", "c", "blue")
_STEP_DURATION = 3.0


@dataclass(frozen=True)
class RunSpec:
    """One simulation behind a figure."""

    figure: str
    label: str
    kind: str
    environment: str
    n: float = 0.5
    delta: float = 0.02
    #: the kinds' own settings over the case study's, e.g. the adaptive law's estimate
    settings: Mapping[str, Mapping[str, Any]] | None = None


def _period_label(delta: float) -> str:
    label = f"hybrid δ = {delta * 1e3:g} ms"
    # n = 0.5 of two samples is one admittance sample, whose force is the reset's, i.e. the
    # impedance force: at 1 kHz this hybrid is exactly impedance control
    return label + " (= impedance at 1 kHz)" if round(delta / NOMINAL.dt) == 2 else label


def _specs() -> list[RunSpec]:
    specs: list[RunSpec] = []
    for figure, environment in (("fig08", "soft"), ("fig10", "intermediate"), ("fig11", "stiff")):
        specs.append(RunSpec(figure, "impedance", "impedance", environment))
        specs.append(RunSpec(figure, "admittance", "admittance", environment))
        specs += [
            RunSpec(figure, f"hybrid n = {n}", "hybrid", environment, n=n) for n in _DUTY_CYCLES
        ]
    specs += [
        RunSpec("fig09", _period_label(delta), "hybrid", "soft", n=0.5, delta=delta)
        for delta in _PERIODS
    ]
    specs += [
        RunSpec("fig14", "impedance", "impedance", "varying"),
        RunSpec("fig14", "admittance", "admittance", "varying"),
        RunSpec("fig14", "hybrid n = 0.5", "hybrid", "varying", n=0.5),
        RunSpec("fig15", "adaptive n = 1 - k_e/2500 (known k_e)", "adaptive", "varying"),
        RunSpec(
            "fig15",
            "adaptive, estimated k_e",
            "adaptive",
            "varying",
            settings={"adaptive": {"stiffness": "estimated"}},
        ),
    ]
    return specs


def _run(spec: RunSpec, params: CaseStudyParameters, seed: int) -> CaseStudyRun:
    if spec.environment == "varying":
        stiffness: float | Callable[[float], float] = varying_stiffness
        duration = VARYING_DURATION
    else:
        stiffness, duration = ENVIRONMENTS[spec.environment], _STEP_DURATION
    return run_step_response(
        spec.kind, stiffness, params, n=spec.n, delta=spec.delta, duration=duration, seed=seed,
        settings=spec.settings,
    )  # fmt: skip


def _deviation_axes(ax: Axes, title: str, ylabel: str) -> None:
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")  # "best" is slow on long logs


def _plot_group(
    runs: Sequence[tuple[RunSpec, CaseStudyRun]], title: str, path: Path, *, normalized: bool
) -> None:
    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    hybrid_index = 0
    for spec, run in runs:
        style: dict[str, Any]
        if spec.kind == "impedance":
            style = {"color": "red", "linestyle": "--"}
        elif spec.kind == "admittance":
            style = {"color": "blue", "linestyle": ":", "linewidth": 1.8}
        elif spec.kind == "adaptive":
            style = {"color": "orange"} if spec.settings else {"color": "black"}
        else:
            style = {"color": _HYBRID_COLORS[hybrid_index % 4]}
            if spec.figure == "fig14":
                style = {"color": "black"}
            hybrid_index += 1
        y = run.deviation if normalized else (run.log.position[:, 0] - run.x_ref) * 1e3
        line: dict[str, Any] = {"linewidth": 1.2, **style}
        ax.plot(run.log.t, y, label=spec.label, **line)
    ylabel = "(x - x_ref) / x_ref,final  [-]" if normalized else "x - x_ref [mm]"
    _deviation_axes(ax, title, ylabel)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def _fig05(path: Path) -> dict[str, object]:
    deltas = (0.001, 0.002, 0.005, 0.010)
    smap = case_study_map(deltas, np.linspace(0, 1, 201), np.logspace(3, 6, 400))
    plot_stability_map(smap, path, "Fig. 5: stability borders ρ(Φ) = 1 (stable below / left)")
    border = smap.first_unstable_stiffness()
    large = case_study_map((0.05, 0.5), np.array([1.0]), np.logspace(3.9, 4.2, 600))
    return {
        "delta_s": list(deltas),
        "plain_admittance_limit_ke_N_per_m": smap.admittance_limit,
        "first_unstable_ke_at_n1_large_delta_N_per_m": {
            f"{d:g}": float(b)
            for d, b in zip(large.deltas, large.first_unstable_stiffness()[:, 0], strict=True)
        },
        "first_unstable_ke_at_n1_N_per_m": [float(b[-1]) for b in border],
        "stable_fraction_of_grid": [float(smap.stable[i].mean()) for i in range(len(deltas))],
    }


def _fig06(path: Path) -> dict[str, object]:
    deltas = (0.015, 0.020)
    smap = case_study_map(deltas, np.linspace(0, 1, 201), np.linspace(1e3, 6e4, 400))
    triple: dict[str, object] = {}
    marks: list[tuple[float, float, bool]] = []
    for k, expected in zip(PAPER_TRIPLE.stiffnesses, PAPER_TRIPLE.stable, strict=True):
        rho = case_study_system(k).spectral_radius(PAPER_TRIPLE.n, PAPER_TRIPLE.delta)
        growth = time_domain_decay(k, PAPER_TRIPLE.n, PAPER_TRIPLE.delta, dt=1e-4)
        sampled = {
            f"{dt * 1e3:g} ms": sampled_case_study_system(k, dt).spectral_radius(
                PAPER_TRIPLE.n, PAPER_TRIPLE.delta
            )
            for dt in (1e-3, 1e-4)
        }
        triple[f"{k:g}"] = {
            "spectral_radius": rho,
            "stable": rho < 1.0,
            "paper_stable": expected,
            "time_domain_rate_per_period_at_0.1ms": growth,
            "sampled_spectral_radius": sampled,
            "sampled_stable_at_1ms": sampled["1 ms"] < 1.0,
        }
        marks.append((PAPER_TRIPLE.n, k, rho < 1.0))
    plot_stability_map(
        smap,
        path,
        "Fig. 6: stability borders for δ = 15 ms and 20 ms; n = 0.4 at δ = 20 ms marked",
        log_stiffness=False,
        points=marks,
    )
    return {"delta_s": list(deltas), "n_0.4_delta_20ms": triple}


def _fig07(path: Path, params: CaseStudyParameters) -> None:
    times = np.arange(round(_STEP_DURATION / params.dt) + 1) * params.dt
    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    for name, k in ENVIRONMENTS.items():
        x_ref = ideal_response(params, k, times)
        ax.plot(times, x_ref / (params.K_d / (params.K_d + k)), label=f"{name}: k_e = {k:g} N/m")
    _deviation_axes(
        ax, "Fig. 7: ideal trajectories x_ref (28), normalized", "x_ref / x_ref,final [-]"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def _fig12_13(path12: Path, path13: Path, params: CaseStudyParameters) -> None:
    times = np.arange(round(VARYING_DURATION / params.dt) + 1) * params.dt
    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    shown = np.concatenate([[-0.25, -params.dt], times])
    ax.plot(shown, [varying_stiffness(max(t, 0.0)) for t in shown], color="k", label="k_e(t)")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("environment stiffness k_e [N/m]")
    twin = ax.twinx()
    twin.plot(
        shown, np.where(shown >= 0, 1.0, 0.0), color="tab:blue", linestyle="--", label="x_0(t)"
    )
    twin.set_ylabel("virtual equilibrium x_0 [m]")
    twin.set_ylim(-0.05, 1.2)
    ax.set_title("Fig. 12: time-varying stiffness and commanded equilibrium", fontsize=10)
    ax.grid(True, alpha=0.3)
    handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    ax.legend(handles=handles, fontsize=8, loc="center right")
    fig.tight_layout()
    fig.savefig(path12, dpi=120)
    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    ax.plot(times, ideal_response(params, varying_stiffness, times), color="k", label="x_ref")
    _deviation_axes(ax, "Fig. 13: ideal motion x_ref for the varying stiffness", "x_ref [m]")
    fig.tight_layout()
    fig.savefig(path13, dpi=120)


def paper_figures(
    out_dir: Path,
    params: CaseStudyParameters = NOMINAL,
    *,
    seed: int = 0,
    jobs: int = -1,
    progress: bool = True,
) -> dict[str, object]:
    """Write Figs. 5-15 as PNG into ``out_dir`` and return the metrics (also written as
    ``metrics.json``). The simulations run in parallel on ``jobs`` processes (joblib)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = _specs()
    iterator = progress_bar(specs, desc="case-study runs", disable=not progress, unit="run")
    runs = Parallel(n_jobs=jobs, return_as="generator")(
        delayed(_run)(spec, params, seed) for spec in specs
    )
    results = list(zip(specs, (run for run, _ in zip(runs, iterator, strict=True)), strict=True))
    metrics: dict[str, object] = {
        "parameters": params.__dict__
        | {
            "k_d_effective": params.position_damping,
            "M_d_effective": params.desired_inertia,
            "D_d_effective": params.desired_damping,
        },
        "seed": seed,
    }
    metrics["fig05"] = _fig05(out_dir / FIGURE_FILES["fig05"])
    metrics["fig06"] = _fig06(out_dir / FIGURE_FILES["fig06"])
    _fig07(out_dir / FIGURE_FILES["fig07"], params)
    _fig12_13(out_dir / FIGURE_FILES["fig12"], out_dir / FIGURE_FILES["fig13"], params)
    titles = {
        "fig08": ("Fig. 8: soft environment k_e = 10 N/m, δ = 20 ms", True),
        "fig09": ("Fig. 9: soft environment, hybrid n = 0.5, varying δ", True),
        "fig10": ("Fig. 10: intermediate environment k_e = 300 N/m, δ = 20 ms", True),
        "fig11": ("Fig. 11: stiff environment k_e = 3200 N/m, δ = 20 ms", True),
        "fig14": ("Fig. 14: varying stiffness, hybrid n = 0.5 vs impedance/admittance", False),
        "fig15": ("Fig. 15: varying stiffness, adaptive n", False),
    }
    for figure, (title, normalized) in titles.items():
        group = [(s, r) for s, r in results if s.figure == figure]
        borrowed = {"fig09": "fig08", "fig15": "fig14"}.get(figure)  # their plain laws
        if borrowed is not None:
            group = [(s, r) for s, r in results if s.figure == borrowed and s.kind != "hybrid"]
            group += [(s, r) for s, r in results if s.figure == figure]
        _plot_group(group, title, out_dir / FIGURE_FILES[figure], normalized=normalized)
        metrics[figure] = [{"label": s.label, **r.metrics()} for s, r in group]
    metrics["files"] = FIGURE_FILES
    write_metrics(out_dir, metrics)
    return metrics
