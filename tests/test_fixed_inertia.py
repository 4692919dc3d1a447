"""A fixed desired inertia M_d on the arm (force feedback through the wrist sensor).

With an ideal sensor and no joint friction the fixed-M_d laws must behave as designed: the
impedance (3) settles on its target, the hybrid's reset (11) keeps the torque continuous,
and the free motion is exact. (With the scenarios' friction and sensor they oscillate: see
docs/arm.md, "What is left".)
"""

from __future__ import annotations

import pytest

from unified_ic.scenarios import load_scenario, run_scenario

IDEAL = [
    "robot.friction_scale=0", "sensor.noise_power=0", "sensor.delay=0",
    "controller.impedance.inertia=[5.0, 5.0, 5.0, 0.5, 0.5, 0.5]",
]  # fmt: skip


@pytest.mark.parametrize(
    "controller", [["controller.kind=impedance"], ["controller.kind=hybrid", "controller.n=0.5"]]
)
def test_fixed_desired_inertia_on_the_arm(controller):
    summary = run_scenario(load_scenario("table_press", [*IDEAL, *controller])).summary
    assert summary["stable"] is True and summary["in_contact"] is True
    assert summary["free_steady_state_error_m"] < 1e-5  # no friction: exact in free motion
    # at rest in contact the force is the target stiffness's, F_z = K_d,z (z - z_0)
    # (measured: 1e-7 N for the impedance, 0.01 N for the hybrid, of 11.6 N)
    assert summary["impedance_error_rms_N"] < 0.05
    if summary["max_torque_jump_at_switch_Nm"] is not None:
        # the largest is at the impact, where impedance alone steps by 0.37 N m
        assert summary["max_torque_jump_at_switch_Nm"] < 0.5
        assert summary["max_torque_step_Nm"] < 1.0  # the switches back too (the handover)
