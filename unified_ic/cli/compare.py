"""``unified-ic compare``: one scenario under several controllers, in parallel."""

from __future__ import annotations

import argparse
from typing import Any

from unified_ic.cli.arguments import MAX_JOBS, bounded, fail, jobs
from unified_ic.cli.output import output_target, print_json
from unified_ic.cli.scenario_commands import (
    add_engine_option,
    add_scenario_options,
    check_switching_options,
    load_run_spec,
    scenario_overrides,
)
from unified_ic.outputs import json_text
from unified_ic.scenarios.metrics import verdict

__all__ = ["register"]

_DEFAULT_NS = (0.2, 0.5, 0.65, 0.9)
_COLUMNS = (
    ("verdict", "verdict", None),
    ("free-motion error [mm]", "free_steady_state_error_m", 1e3),
    ("contact force mean [N]", "contact_force_mean_N", 1.0),
    ("contact force std [N]", "contact_force_std_N", 1.0),
    ("oscillation [N]", "contact_force_oscillation_N", 1.0),
    ("ringing p-p at end [N]", "contact_ringing_end_ptp_N", 1.0),
    ("ringing decay [1/s]", "contact_decay_rate_per_s", 1.0),
    ("impedance residual RMS [N]", "impedance_error_rms_N", 1.0),
    ("max contact force [N]", "max_contact_force_N", 1.0),
    ("torque jump at reset [N m]", "max_torque_jump_at_switch_Nm", 1.0),
    ("torque step after reset [N m]", "max_torque_step_after_switch_Nm", 1.0),
    ("torque jump back [N m]", "max_torque_jump_back_Nm", 1.0),
    ("largest torque step [N m]", "max_torque_step_Nm", 1.0),
    ("mean n", "mean_duty_cycle", 1.0),
)


def _runs(args: argparse.Namespace) -> list[tuple[str, list[str]]]:
    from unified_ic.scenarios.kinds import controller_kind

    runs = []
    for kind in args.controllers:
        if controller_kind(kind).fixed_duty_cycle:  # one run for each --n
            runs += [(f"{kind} n = {n:g}", [f"controller.kind={kind}", f"controller.n={n!r}"])
                     for n in dict.fromkeys(args.n or _DEFAULT_NS)]  # fmt: skip
        else:
            runs.append((kind, [f"controller.kind={kind}"]))
    return runs


def _one(name: str, overrides: list[str]) -> Any:
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    return run_scenario(load_scenario(name, overrides))


def comparison_markdown(name: str, rows: list[tuple[str, dict[str, Any]]]) -> str:
    """The comparison table in markdown."""
    header = "| controller | " + " | ".join(title for title, _, _ in _COLUMNS) + " |"
    lines = [f"# {name}: controllers compared", "", "Written by `unified-ic compare`.", "",
             header, "|---" * (len(_COLUMNS) + 1) + "|"]  # fmt: skip
    for label, summary in rows:
        cells = []
        for _, key, scale in _COLUMNS:
            value: Any = verdict(summary) if key == "verdict" else summary.get(key)
            if scale is None or value is None or isinstance(value, bool):
                cells.append("n/a" if value is None else str(value))
            else:
                cells.append(f"{value * scale:.3g}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _compare(args: argparse.Namespace) -> int:
    from joblib import Parallel, delayed

    from unified_ic.progress import progress_bar
    from unified_ic.scenarios.build import build_scenario
    from unified_ic.scenarios.kinds import controller_kind, controller_kinds
    from unified_ic.scenarios.plots import plot_comparison

    kinds = [controller_kind(name) for name in controller_kinds()]
    with_n = [kind.name for kind in kinds if kind.fixed_duty_cycle]
    switching = [kind.name for kind in kinds if kind.switches]
    if args.n is not None and not set(with_n) & set(args.controllers):
        fail(args.prog, f"argument --n: not allowed without {' or '.join(with_n)} in "
             "--controllers (only they take a fixed duty cycle)")  # fmt: skip
    if args.delta is not None and not set(switching) & set(args.controllers):
        fail(args.prog, f"argument --delta: not allowed without {' or '.join(switching)} in "
             "--controllers (only they switch)")  # fmt: skip
    base = scenario_overrides(args)
    runs = [(label, base + extra) for label, extra in _runs(args)]
    for _, overrides in runs:  # validate (and build) every run before any work starts
        _, spec = load_run_spec(args, overrides)
        if controller_kind(spec.controller.kind).switches:  # --delta is for those only
            check_switching_options(args, spec.controller.kind, spec.dt)
        build_scenario(spec).world.close()
    out = args.out if args.out is not None else f"results/compare-{spec.name}"
    with output_target(args.prog, out, directory=True) as staging:
        assert staging is not None
        outputs = Parallel(n_jobs=args.jobs, return_as="generator")(
            delayed(_one)(args.scenario, overrides) for _, overrides in runs
        )
        results = list(progress_bar(outputs, total=len(runs), disable=args.quiet, unit="run",
                            desc=f"{spec.name}", leave=False))  # fmt: skip
        labelled = [(label, result) for (label, _), result in zip(runs, results, strict=True)]
        rows = [(label, result.summary) for label, result in labelled]
        data = {"scenario": spec.name, "overrides": base,
                "runs": [{"label": label, **summary} for label, summary in rows]}  # fmt: skip
        (staging / "comparison.json").write_text(json_text(data))
        (staging / "comparison.md").write_text(comparison_markdown(spec.name, rows))
        plot_comparison(labelled, staging / "comparison.png")
    if args.json:
        print_json(data)
    else:
        print(comparison_markdown(spec.name, rows), end="")
        print(f"wrote {out}/comparison.json, comparison.md, comparison.png")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``compare``."""
    from unified_ic.scenarios.kinds import controller_kinds

    p = subparsers.add_parser(
        "compare",
        help="run one scenario with several controllers and tabulate the metrics",
        description="Runs every registered controller kind on a scenario (those with a fixed "
        "duty cycle, the hybrid, once for each --n), in parallel, and writes comparison.json, "
        "comparison.md and comparison.png.",
    )
    add_scenario_options(p, json_help="print the comparison as JSON")
    add_engine_option(p)
    kinds = controller_kinds()
    p.add_argument("--controllers", nargs="+", choices=kinds, default=list(kinds),
                   help="controllers to run (default all)")  # fmt: skip
    p.add_argument("--n", nargs="+", type=bounded("n"), default=None,
                   help="duty cycles of the hybrid runs (default 0.2 0.5 0.65 0.9)")  # fmt: skip
    p.add_argument("--out", default=None, help="output folder (default results/compare-<scenario>)")
    p.add_argument(
        "--jobs",
        type=jobs,
        default=-1,
        help=f"parallel processes: -1 for all cores (default) or 1 to {MAX_JOBS}",
    )
    p.set_defaults(handler=_compare)
