"""Safety stops: a tripped limit holds the arm where it is, the torque rate limited, and ends
the run with its log kept."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.metrics import verdict
from unified_ic.scenarios.runner import run_scenario


@pytest.mark.parametrize(
    ("overrides", "reason"),
    [
        (["safety.max_contact_force=8"], "contact force"),
        (["safety.joint_velocity_scale=0.05"], "joint 2 speed"),
        (["safety.workspace=[[-0.1, -0.1, -0.06], [0.1, 0.1, 0.1]]"], "probe z"),
        (["safety.torque_rate_scale=0.5"], "torque rate"),
        (["controller.kind=admittance", "safety.max_contact_force=30"], "contact force"),
    ],
)
def test_a_tripped_limit_holds_the_arm_and_ends_the_run(overrides, reason):
    """The trip's reason and time are in the summary; the run ends stop_duration (0.5 s)
    later, not diverged (admittance is stopped before it diverges in the stiff table); in the
    stop the torque moves by at most the robot's rate limit (1000 N m/s, 1 N m a sample)
    and the probe stays within millimetres of where it tripped."""
    result = run_scenario(load_scenario("table_press", overrides))
    summary, log = result.summary, result.log
    assert reason in summary["stopped_by"]
    trip = summary["stopped_at_s"]
    assert log["t"][-1] == pytest.approx(trip + 0.5, abs=1.5e-3)
    assert verdict(summary) == "stopped" and not summary["diverged"] and not summary["stable"]
    after = log["t"] >= trip
    steps = np.abs(np.diff(log["tau"][after], axis=0))
    assert steps.max() <= 1.0 + 1e-9
    moved = np.linalg.norm(log["x_ee"][after] - log["x_ee"][after][0], axis=1)
    assert moved.max() < 0.005


def test_no_limit_no_stop_and_a_run_unchanged():
    """The safety checks off (the default) or far from the run's values change nothing."""
    plain = run_scenario(load_scenario("table_press", ["sensor.noise_power=0"]))
    loose = run_scenario(
        load_scenario(
            "table_press",
            [
                "sensor.noise_power=0",
                "safety.max_contact_force=1e3",
                "safety.joint_velocity_scale=5",
            ],
        )
    )
    assert plain.summary["stopped_by"] is None and loose.summary["stopped_by"] is None
    np.testing.assert_array_equal(plain.log["tau"], loose.log["tau"])


def test_a_divergence_during_the_safe_stop_is_reported_as_one(monkeypatch):
    """The stop holds the arm; if it diverges all the same (here: a held reference 0.5 m
    away), the run is reported as diverged, not as stopped."""
    import unified_ic.controllers.arm as arm

    original = arm.TaskReference

    def far(position, velocity, acceleration):
        moved = np.array(position, dtype=float)
        moved[:, 3] += np.array([0.0, 0.0, 0.5])
        return original(moved, velocity, acceleration)

    monkeypatch.setattr(arm, "TaskReference", far)
    result = run_scenario(load_scenario("table_press", ["safety.max_contact_force=8"]))
    assert result.summary["stopped_by"] is not None
    assert result.summary["diverged"] is True and verdict(result.summary) == "diverged"
