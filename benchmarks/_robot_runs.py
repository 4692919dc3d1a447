"""The runs of table_press that docs/robots.md tabulates on every arm (the shipped robots' of
benchmarks/robots_page.py and the new arms' of benchmarks/new_arms_page.py), and their cells."""

from __future__ import annotations

#: (column, the scenario overrides of its controller)
KINDS = [
    ("impedance", ["controller.kind=impedance"]),
    ("admittance", ["controller.kind=admittance"]),
    *[(f"hybrid n = {n:g}", ["controller.kind=hybrid", f"controller.n={n}"])
      for n in (0.2, 0.5, 0.65, 0.9)],
    ("adaptive", ["controller.kind=adaptive"]),
]  # fmt: skip


def cell(value: object, scale: float = 1.0) -> str:
    return "n/a" if not isinstance(value, float) else f"{value * scale:.3g}"


def run_cells(runs: dict[str, dict[str, object]]) -> list[str]:
    """A row's cells: verdict, free-motion error [mm], contact-force oscillation [N]."""
    return [
        f"{s['verdict']}, {cell(s['free_steady_state_error_m'], 1e3)},"
        f" {cell(s['contact_force_oscillation_N'])}"
        for s in (runs[kind] for kind, _ in KINDS)
    ]
