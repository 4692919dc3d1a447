"""The controllers on the simulated Panda: contact force, switch continuity, saturation."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import run_scenario

IDEAL = ["robot.friction_scale=0", "sensor.noise_power=0", "sensor.delay=0"]


def test_impedance_in_contact_settles_to_the_force_its_stiffness_predicts():
    """x_0 is d below where the probe touches: K_d and the table act in series,
    F = K_d d k_e / (K_d + k_e) (no friction, exact model)."""
    spec = load_scenario("table_press", [*IDEAL, "controller.kind=impedance"])
    result = run_scenario(spec)
    stiffness_d, stiffness_e = spec.controller.impedance_stiffness[2], spec.table_stiffness
    radius = 0.015  # the probe's, robots/panda.toml
    depth = spec.table_height + radius - result.log["x0"][-2000, 2]  # about 14.7 mm
    expected = stiffness_d * depth * stiffness_e / (stiffness_d + stiffness_e)
    assert result.summary["contact_force_mean_N"] == pytest.approx(expected, rel=1e-3)
    assert result.summary["contact_force_std_N"] < 0.01 * expected
    # and the probe is where the series springs put it
    t = result.log["t"]
    penetration = result.log["penetration"][(t > 5.0) & (t < 6.5)].mean()
    assert penetration == pytest.approx(expected / stiffness_e, rel=0.02)


def test_torque_is_continuous_at_switches_against_a_naive_reset():
    """Without the torque-rate limit (which would cap both): with the paper's reset the largest
    torque jump at a switch in contact (at the impact) is 0.2 N m, the median none; the naive
    reset x_d = x jumps by several N m at every switch."""
    overrides = [*IDEAL, "controller.limits.torque_rate=false", "controller.n=0.5"]
    jumps = {}
    for reset_map in ("continuous", "position"):
        log = run_scenario(
            load_scenario("table_press", [*overrides, f"controller.reset_map={reset_map}"])
        ).log
        steps = np.abs(np.diff(log["tau"], axis=0)).max(axis=1)
        switches = np.flatnonzero(log["switched"][1:]) + 1
        in_contact = log["f_contact_true"][switches, 2] > 1.0
        jumps[reset_map] = steps[switches - 1][in_contact]
        jumps[reset_map + " median"] = np.median(steps)
    assert jumps["continuous"].max() < 0.25
    assert jumps["continuous"].max() < 0.05 * np.median(jumps["position"])
    assert np.median(jumps["continuous"]) < 1e-3 * np.median(jumps["position"])
    assert np.median(jumps["position"]) > 3.0


def test_saturation_holds_the_torque_and_its_rate():
    spec = load_scenario("table_press", ["controller.n=0.9"])
    log = run_scenario(spec).log
    limits = np.array([87.0, 87, 87, 87, 12, 12, 12])
    assert np.all(np.abs(log["tau"]) <= limits + 1e-9)
    assert np.all(np.abs(np.diff(log["tau"], axis=0)) <= 1000.0 * spec.dt + 1e-9)
    assert log["saturated"].any()  # the limits were active in this run
    assert np.abs(log["tau_raw"]).max() >= np.abs(log["tau"]).max()


def test_a_diverging_run_is_stopped_and_its_log_kept():
    result = run_scenario(load_scenario("table_press", ["controller.kind=admittance"]))
    assert result.diverged and not result.summary["stable"]
    assert result.summary["diverged_at_s"] < 8.0
    assert len(result.log["t"]) < 8001 and np.all(np.isfinite(result.log["q"]))
    # admittance was accurate in free motion before the contact
    assert result.summary["free_steady_state_error_m"] < 5e-4
