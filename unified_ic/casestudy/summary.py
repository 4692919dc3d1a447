"""The metrics files of the case study: metrics.json (strict JSON) and summary.md."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from unified_ic.outputs import json_text

__all__ = ["summary_markdown", "write_metrics"]


def write_metrics(out_dir: Path, metrics: dict[str, Any]) -> None:
    """Write ``metrics.json`` (non-finite numbers as null) and ``summary.md`` into
    ``out_dir``."""
    (out_dir / "metrics.json").write_text(json_text(metrics))
    (out_dir / "summary.md").write_text(summary_markdown(metrics))


def summary_markdown(metrics: dict[str, Any]) -> str:
    """Markdown tables of the metrics of :func:`unified_ic.casestudy.figures.paper_figures`."""
    lines = [
        "# Case-study metrics",
        "",
        "Written by `unified-ic paper`; deviations are "
        "normalized by the final value of x_ref except the RMS error.",
        "",
    ]
    triple = metrics["fig06"]["n_0.4_delta_20ms"]
    lines += [
        "## Stability, n = 0.4, δ = 20 ms (Section IV-B)",
        "",
        "| k_e [N/m] | ρ(Φ) continuous | stable | paper | ρ(Φ_s) at 0.1 ms | simulated rate at "
        "0.1 ms | ρ(Φ_s) at 1 ms | stable at 1 ms |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for stiffness, row in triple.items():
        lines.append(
            f"| {float(stiffness):g} | {row['spectral_radius']:.4f} | {row['stable']} "
            f"| {row['paper_stable']} | {row['sampled_spectral_radius']['0.1 ms']:.4f} "
            f"| {row['time_domain_rate_per_period_at_0.1ms']:.4f} "
            f"| {row['sampled_spectral_radius']['1 ms']:.4f} | {row['sampled_stable_at_1ms']} |"
        )
    fig5 = metrics["fig05"]
    lines += [
        "",
        "## Fig. 5: first unstable k_e at n = 1",
        "",
        f"Plain admittance is stable up to k_e = {fig5['plain_admittance_limit_ke_N_per_m']:.5g}"
        " N/m.",
        "",
        "| δ [ms] | first unstable k_e at n = 1 [N/m] | stable share of grid |",
        "|---|---|---|",
    ]
    for delta, border, share in zip(
        fig5["delta_s"],
        fig5["first_unstable_ke_at_n1_N_per_m"],
        fig5["stable_fraction_of_grid"],
        strict=True,
    ):
        lines.append(f"| {delta * 1e3:g} | {border:.4g} | {share:.1%} |")
    for delta, border in fig5["first_unstable_ke_at_n1_large_delta_N_per_m"].items():
        lines.append(f"| {float(delta) * 1e3:g} | {border:.4g} | (n = 1 only) |")
    for figure in ("fig08", "fig09", "fig10", "fig11", "fig14", "fig15"):
        lines += [
            "",
            f"## {figure.replace('fig', 'Fig. ').replace('Fig. 0', 'Fig. ')}",
            "",
            "| controller | steady-state error | max abs deviation | RMS error [mm] | stable |",
            "|---|---|---|---|---|",
        ]
        for row in metrics[figure]:
            lines.append(
                f"| {row['label']} | {row['steady_state_error']:+.4f} | "
                f"{row['max_abs_deviation']:.4f} | {row['rms_error_m'] * 1e3:.2f} | "
                f"{row['stable']} |"
            )
    return "\n".join(lines) + "\n"
