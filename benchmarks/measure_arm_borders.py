"""The arm's stability borders: the linear sampled analysis against the simulation, on both
measurement protocols.

On table_press with the sensor's noise off, for admittance and the hybrid at n = 0.9
(delta 20 ms), each measured two ways (``metrics.protocol``, ``--protocol``):

- ``plain``: the scenario as given (its 1.5 s approach, an 8 s run, the contact window
  [5, 6.5] s);
- ``held``: its press approached slowly and held
  (:func:`unified_ic.scenarios.spec.held_contact`: the impact of the scenario's own
  approach can excite a bounce that no linear model sees, and leave a ringing that has not
  died out in a short window), the window the last 6 s of a 7 s hold.

For each:

- *predicted*: ``unified-ic border --scenario table_press --protocol P`` (the linearized arm
  in contact at the protocol's contact posture, :mod:`unified_ic.scenarios.analysis`), to
  1e-4;
- *simulated*: bisection (to 1 %) on the verdict: unstable when it is ``oscillating`` (the
  ringing above 10 % of the force and not decaying, or growing below it) or ``diverged``
  (:func:`~unified_ic.scenarios.analysis.simulated_contact`);

first without joint friction (``robot.friction_scale=0``, as the linear model), then with it,
on one physics engine (``--engine``, PyBullet by default: the analysis models that engine's
contact). Each case first scans the verdict at fixed fractions of the predicted border (with the
predicted and simulated growth rates and the ringing's trend), then bisects between the last
stable fraction below 1 and the first unstable one above it; a run found oscillating below
the predicted border is run again for the smallest contact force and the saturated fraction
in its window (is it a bounce off the table?). It also checks n = 0.5 held at 1e6 N/m
(predicted stable to 1e7 on PyBullet) and, where a border of n = 0.5 is predicted (on
MuJoCo), at 0.9 and 1.1 times it and in the middle of its unstable band. Run:

    python benchmarks/measure_arm_borders.py [--engine pybullet|mujoco]
        [--protocol plain|held] [--json | --markdown]

``--markdown`` prints the table of docs/stability.md. ``--wipe`` measures instead wipe's
press and its two sliding phases (each as the contact window) at fractions of the sticking
contact's predicted border: the analysis' contact sticks, wipe's probe slides.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

from unified_ic.plants.engines import engine_names
from unified_ic.scenarios.analysis import arm_contact_model, simulated_contact
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.protocol import PROTOCOLS
from unified_ic.scenarios.runner import run_scenario

CASES = {"admittance": ["controller.kind=admittance"],
         "hybrid n = 0.9": ["controller.kind=hybrid", "controller.n=0.9"]}  # fmt: skip
QUIET = ["sensor.noise_power=0"]
FACTORS = (0.5, 0.6, 0.7, 0.85, 0.95, 1.05, 1.15, 1.3, 1.5)
UNSTABLE = ("oscillating", "diverged")


def _at(spec, stiffness: float):
    return dataclasses.replace(spec, table_stiffness=stiffness)


def _contact(spec, stiffness: float) -> tuple[float, str]:
    return simulated_contact(_at(spec, stiffness))


def _details(spec, stiffness: float) -> dict[str, object]:
    """Of the contact window: the smallest true normal force [N] (0: the probe left the
    table), the fraction of samples with a saturated torque, and the ringing's trend."""
    run = run_scenario(_at(spec, stiffness))
    log, window = run.log, spec.metrics.contact_window
    inside = (log["t"] >= window[0]) & (log["t"] <= window[1])
    return {
        "min_contact_force_N": float(log["f_contact_true"][inside, 2].min()),
        "saturated_fraction": float(log["saturated"][inside].mean()),
        "ringing_end_ptp_N": run.summary["contact_ringing_end_ptp_N"],
        "trend": run.summary["contact_ringing_trend"],
    }


def simulated_border(spec, low: float, high: float, rtol: float = 0.01) -> float:
    """Bisection of the verdict between ``low`` (stable) and ``high`` (unstable)."""
    while high / low - 1.0 > rtol:
        middle = math.sqrt(low * high)
        if _contact(spec, middle)[1] in UNSTABLE:
            high = middle
        else:
            low = middle
    return math.sqrt(low * high)


def _scan(spec, model, predicted: float) -> tuple[dict[str, dict[str, object]], float | None]:
    """The verdicts at :data:`FACTORS` of ``predicted`` [N/m], and the simulated border next
    to it (``None`` if the scan has no stable factor below 1 and unstable one above it)."""
    c = model.spec.controller  # the radius is per period for the hybrid, per sample else
    period = c.delta if c.kind == "hybrid" else model.spec.dt
    scan: dict[str, dict[str, object]] = {}
    for factor in FACTORS:
        rate, state = _contact(spec, factor * predicted)
        scan[f"{factor:g}"] = {
            "verdict": state, "simulated_rate": rate,
            "predicted_rate": math.log(model.spectral_radius(factor * predicted)) / period,
        }  # fmt: skip
        if state == "oscillating" and factor < 1.0:  # below the predicted border
            scan[f"{factor:g}"] |= _details(spec, factor * predicted)
    below = [f for f in FACTORS if f < 1.0 and scan[f"{f:g}"]["verdict"] not in UNSTABLE]
    if not below:
        return scan, None
    start = max(below)
    above = [f for f in FACTORS if f > start and scan[f"{f:g}"]["verdict"] in UNSTABLE]
    if not above:
        return scan, None
    return scan, simulated_border(spec, start * predicted, min(above) * predicted)


def measure(engine: str = "pybullet", protocols: tuple[str, ...] = PROTOCOLS) -> list[dict]:
    quiet = [*QUIET, f"world.engine={engine}"]
    rows = []
    for name, overrides in CASES.items():
        for protocol in protocols:
            chosen = [*overrides, *quiet, f"metrics.protocol={protocol}"]
            model = arm_contact_model(
                load_scenario("table_press", [*chosen, "robot.friction_scale=0"])
            )
            predicted = model.borders(1e3, 1e7).first_unstable_ke
            assert predicted is not None
            for friction in (0.0, 1.0):
                spec = load_scenario("table_press", [*chosen, f"robot.friction_scale={friction:g}"])
                scan, simulated = _scan(spec, model, predicted)
                rows.append({
                    "controller": name, "protocol": protocol, "friction_scale": friction,
                    "predicted": predicted, "simulated": simulated,
                    "simulated_vs_predicted": (
                        None if simulated is None else simulated / predicted - 1.0
                    ),
                    "scan": scan,
                })  # fmt: skip
    rows.append(_half(quiet))
    return rows


def _half(quiet: list[str]) -> dict[str, object]:
    """n = 0.5 held: its predicted border (if any), the verdict at 1e6 N/m and around it."""
    hybrid = load_scenario(
        "table_press", ["controller.kind=hybrid", "controller.n=0.5", *quiet,
                        "robot.friction_scale=0", "metrics.protocol=held"],
    )  # fmt: skip
    borders = arm_contact_model(hybrid).borders(1e3, 1e7)
    border = borders.first_unstable_ke
    row = {
        "controller": "hybrid n = 0.5", "protocol": "held", "friction_scale": 0.0,
        "predicted": border, "stable_intervals": borders.stable_intervals,
        "simulated_at_1e6": _contact(hybrid, 1e6),
    }  # fmt: skip
    if border is not None:  # around it, and inside the unstable band
        later = [lo for lo, _ in borders.stable_intervals if lo > border]
        band = math.sqrt(border * later[0]) if later else 2.0 * border
        row["simulated_around"] = {
            f"{k:.4g}": _contact(hybrid, k) for k in (0.9 * border, 1.1 * border, band)
        }
    return row


#: wipe's phases: the press (0.5 s before the slide), the slide out and the slide back [s].
WIPE_WINDOWS = {"press": (4.0, 4.5), "slide out": (4.75, 6.5), "slide back": (6.75, 8.5)}


def wipe(engine: str = "pybullet") -> list[dict[str, object]]:
    """Wipe's phases (:data:`WIPE_WINDOWS`, each as the contact window) at fractions of the
    sticking contact's predicted border (table_press's, without joint friction), with and
    without joint friction: the verdict, the ringing's trend and rate."""
    rows = []
    for name, overrides in CASES.items():
        quiet = [*overrides, *QUIET, f"world.engine={engine}"]
        border = (
            arm_contact_model(load_scenario("wipe", [*quiet, "robot.friction_scale=0"]))
            .borders(1e3, 1e7)
            .first_unstable_ke
        )
        assert border is not None
        for friction in (0.0, 1.0):
            for phase, (start, end) in WIPE_WINDOWS.items():
                for factor in (0.4, 0.6, 0.8, 0.9, 1.0):
                    spec = load_scenario("wipe", [
                        *quiet, f"robot.friction_scale={friction:g}",
                        f"metrics.contact_window=[{start}, {end}]",
                    ])  # fmt: skip
                    summary = run_scenario(_at(spec, factor * border)).summary
                    rows.append({
                        "controller": name, "friction_scale": friction, "phase": phase,
                        "factor": factor, "predicted": border, "verdict": summary["verdict"],
                        "trend": summary["contact_ringing_trend"],
                        "rate": summary["contact_decay_rate_per_s"],
                        "ringing_end_ptp_N": summary["contact_ringing_end_ptp_N"],
                    })  # fmt: skip
    return rows


def markdown(rows: list[dict]) -> str:
    """The table of docs/stability.md: each case's predicted and simulated border."""
    lines = [
        "| controller (δ = 20 ms) | protocol | joint friction | predicted [N/m] | "
        "simulated [N/m] | simulated − predicted |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        if "scan" not in row:
            continue
        friction = "on" if row["friction_scale"] else "off"
        predicted = f"{row['predicted']:.4g}"
        if row["simulated"] is None:
            stable = all(v["verdict"] not in UNSTABLE for v in row["scan"].values())
            simulated = "stable on the scan" if stable else "no border on the scan"
            error = ""
        else:
            simulated = f"{row['simulated']:.4g}"
            error = f"{100 * row['simulated_vs_predicted']:+.1f} %"
        lines.append(
            f"| {row['controller']} | {row['protocol']} | {friction} | {predicted} | "
            f"{simulated} | {error} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", choices=engine_names(), default="pybullet")
    parser.add_argument("--protocol", choices=PROTOCOLS, default=None,
                        help="one protocol (default: both)")  # fmt: skip
    parser.add_argument("--wipe", action="store_true",
                        help="wipe's press and sliding phases instead (JSON rows)")  # fmt: skip
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="print the rows as JSON")
    output.add_argument("--markdown", action="store_true", help="print the docs' table")
    args = parser.parse_args()
    if args.wipe:
        for row in wipe(args.engine):
            print(json.dumps(row))
        return
    protocols = PROTOCOLS if args.protocol is None else (args.protocol,)
    rows = measure(args.engine, protocols)
    if args.json:
        print(json.dumps(rows, indent=2))
    elif args.markdown:
        print(markdown(rows))
    else:
        for row in rows:
            print(json.dumps(row))
        print(markdown(rows))


if __name__ == "__main__":
    main()
