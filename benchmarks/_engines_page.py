"""The tables of benchmarks/measure_engines.py, written between the markers of docs/engines.md
(the measurement's rows: see that script)."""

from __future__ import annotations

from pathlib import Path

ENGINES = ("pybullet", "mujoco")
TITLES = {"pybullet": "PyBullet", "mujoco": "MuJoCo"}
#: The controllers of the runs (their names; measure_engines.py has their overrides).
KIND_NAMES = ("impedance", "admittance", "hybrid n = 0.5", "hybrid n = 0.9", "adaptive")
LOWEST = 1e2  # [N/m]: the lowest stiffness of the predicted borders
BEGIN, END = "<!-- measure_engines: begin -->", "<!-- measure_engines: end -->"


def _number(value: object, scale: float = 1.0, style: str = ".3g") -> str:
    return "n/a" if not isinstance(value, float) else format(value * scale, style)


def _relative(predicted: object, simulated: object) -> str:
    if not isinstance(predicted, float) or not isinstance(simulated, float):
        return "n/a"
    return format(predicted / simulated - 1.0, "+.1%")


def _border_cell(border: dict[str, object]) -> str:
    if border.get("simulated") is not None:
        return _number(border["simulated"], style=".4g")
    if "stable_at" in border:
        verdicts = ", ".join(f"{'stable' if ok else 'unstable'} at {k}"
                             for k, ok in border["stable_at"].items())  # fmt: skip
        return f"({verdicts} N/m)"
    return f"({border.get('bracket', 'n/a')})"


def _predicted_cell(value: object) -> str:
    if value is None:
        return "stable to 1e7"
    return "unstable at every k" if value <= LOWEST else _number(value, style=".4g")


def _table(intro: str, header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["", intro, "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def _runs_table(results: dict[str, dict[str, object]]) -> list[str]:
    def cell(row, kind):
        return " / ".join(
            f"{s['verdict']}, {_number(s['free_steady_state_error_m'], 1e3)}"
            for s in (row["runs"][engine]["on"][kind] for engine in ENGINES)
        )

    engines = " / ".join(TITLES[e] for e in ENGINES)
    return _table(
        "`table_press` as shipped (joint friction, 2 ms delay, noise); each cell: the verdict"
        f" and the free-motion error [mm] on {engines}.",
        ["arm", *(kind for kind in KIND_NAMES)],
        [[name, *(cell(row, kind) for kind in KIND_NAMES)] for name, row in results.items()],
    )


def _largest_gap(row, key: str, scale: float, friction: str) -> str:
    """The largest difference of ``key`` between the engines over the controllers (a force
    only where both runs are stable)."""
    gaps = []
    for kind in KIND_NAMES:
        pair = [row["runs"][e][friction][kind] for e in ENGINES]
        values = [p[key] for p in pair]
        steady = all(p["verdict"] == "stable" for p in pair)
        if all(isinstance(v, float) for v in values) and (steady or "error" in key):
            gaps.append(abs(values[0] - values[1]) * scale)
    return _number(max(gaps) if gaps else None, style=".2g")


def _differences_table(results: dict[str, dict[str, object]]) -> list[str]:
    rows = []
    for name, row in results.items():
        measured = (("free_steady_state_error_m", 1e3), ("contact_force_mean_N", 1.0))
        cells = [_largest_gap(row, key, scale, friction)
                 for key, scale in measured for friction in ("on", "off")]  # fmt: skip
        for friction in ("on", "off"):
            differ = [kind for kind in KIND_NAMES if len({row["runs"][e][friction][kind]["verdict"]
                                                        for e in ENGINES}) > 1]  # fmt: skip
            cells.append(", ".join(differ) or "none")
        rows.append([name, *cells])
    return _table(
        "Where the engines differ, with the joint friction and without it"
        " (`--set robot.friction_scale=0`): the largest difference of the free-motion error"
        " [mm] and of the mean contact force [N] over the five controllers (the force only"
        " where both runs are stable), and the controllers whose verdicts differ.",
        ["arm", "free error, friction on", "off", "contact force, on", "off",
         "verdicts differ, on", "off"], rows,
    )  # fmt: skip


def _impact_table(results: dict[str, dict[str, object]]) -> list[str]:
    keys = ("impact_c", "impact_c_plus_k_dt", "contact_c", "contact_c_plus_k_dt")
    return _table(
        "The impact without joint friction: the largest difference [N] of the two engines'"
        " normal contact forces over the second after the first touch and over the contact"
        " window, with MuJoCo's table damped by the table's c (as specified) and by"
        " c + k dt (the damping PyBullet's implicit contact shows over a step).",
        ["arm", "after the touch, c", "c + k dt", "contact window, c", "c + k dt"],
        [[name, *(_number(row["impact"][key], style=".2g") for key in keys)]
         for name, row in results.items()],
    )  # fmt: skip


def _borders_table(results: dict[str, dict[str, object]]) -> list[str]:
    rows = []
    for name, row in results.items():
        cells = [name]
        for engine in ENGINES:
            b = row["borders"][engine]
            cells += [_predicted_cell(b["predicted"]), _border_cell(b),
                      _relative(b["predicted"], b.get("simulated"))]  # fmt: skip
        rows.append(cells)
    return _table(
        "Admittance's border [N/m] without joint friction and noise: predicted by each"
        " engine's sampled plant, simulated by bisection (3 %) of the held press's verdict.",
        ["arm", "PyBullet predicted", "simulated", "error", "MuJoCo predicted", "simulated",
         "error"], rows,
    )  # fmt: skip


def _why_table(results: dict[str, dict[str, object]]) -> list[str]:
    rows = []
    for name, row in results.items():
        why, borders = row["borders"]["why"], row["borders"]
        cells = [_predicted_cell(why[key]) for key in
                 ("mujoco", "no_added_mass", "hard_sticking", "implicit",
                  "implicit_one_more_sample")]  # fmt: skip
        cells += [_predicted_cell(borders["mujoco_1ms"]["predicted"]),
                  _border_cell(borders["mujoco_1ms"]),
                  _predicted_cell(borders["pybullet"]["predicted"]),
                  _border_cell(borders["pybullet"])]  # fmt: skip
        rows.append([name, *cells])
    return _table(
        "Why MuJoCo's admittance border [N/m] differs, its model changed one piece at a time"
        " (at MuJoCo's contact posture), and MuJoCo with the sensor's delay one sample shorter"
        " (1 ms) against PyBullet with 2 ms:",
        ["arm", "MuJoCo's plant", "no added mass", "hard sticking",
         "PyBullet's implicit contact", "PyBullet's, one more sample of delay",
         "MuJoCo 1 ms: predicted", "simulated", "PyBullet 2 ms: predicted", "simulated"], rows,
    )  # fmt: skip


def markdown(results: dict[str, dict[str, object]]) -> str:
    """The tables of ``results`` between the markers."""
    lines = [BEGIN]
    for table in (_runs_table, _differences_table, _impact_table, _borders_table, _why_table):
        lines += table(results)
    return "\n".join([*lines, "", END])


def write_page(results: dict[str, dict[str, object]], page: Path) -> None:
    """The tables between the markers of ``page`` (appended if it has none)."""
    text = page.read_text()
    tables = markdown(results)
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        text = head + tables + rest.split(END, 1)[1]
    else:
        text = text.rstrip("\n") + "\n\n" + tables + "\n"
    page.write_text(text)
