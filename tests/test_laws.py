"""The control laws of unified_ic.kernels.laws: eq. (3), eq. (4) and the reset map (11)."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.gains import InertiaShapedGains, PositionLoopGains, TargetImpedance
from unified_ic.kernels import (
    error_acceleration,
    impedance_force,
    impedance_force_rate,
    impedance_gains,
    loop_gains,
    loop_matrices,
    loop_stiffness_inverse,
    position_loop_force,
    reset_admittance_state,
    switch_sample,
)


def _gains(desired, damping, stiffness):
    return impedance_gains(TargetImpedance(desired, damping, stiffness).impedance_record)


def test_impedance_law_is_eq_3_in_one_dimension(rng):
    for _ in range(20):
        m, md, dd, kd = rng.uniform(0.2, 3.0, 4)
        e, de, fext, dde0 = rng.normal(size=4)
        expected = (m / md - 1) * fext + m * dde0 - m / md * (dd * de + kd * e)
        got = impedance_force(
            np.array([e]), np.array([de]), np.array([fext]), np.array([[m]]), np.array([dde0]),
            _gains(md, dd, kd),
        )  # fmt: skip
        assert got[0] == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_impedance_law_gives_the_target_dynamics_on_the_model(rng):
    """On a plant equal to the model, F of (3) makes (2) hold: M_d e'' + D_d e' + K_d e = F_ext."""
    d = 3
    a = rng.normal(size=(d, d))
    inertia = a @ a.T + np.eye(d)
    md, dd, kd = (np.diag(rng.uniform(0.5, 2.0, d)) for _ in range(3))
    e, de, fext = rng.normal(size=(3, d))
    force = impedance_force(e, de, fext, inertia, np.zeros(d), _gains(md, dd, kd))
    accel = np.linalg.solve(inertia, force + fext)
    np.testing.assert_allclose(md @ accel + dd @ de + kd @ e, fext, atol=1e-12)


def test_force_rate_matches_a_finite_difference_along_the_motion(rng):
    """Ḟ of the impedance law equals dF/dt for a motion e(t) and a spring force F_ext = -K_e e."""
    d = 2
    inertia = np.diag(rng.uniform(0.5, 2, d))
    md, dd, kd, ke = (np.diag(rng.uniform(0.5, 2.0, d)) for _ in range(4))
    gains = _gains(md, dd, kd)
    e0, de0 = rng.normal(size=(2, d))
    inverse = np.linalg.inv(inertia)

    def force_at(h):
        # motion under the model: e(h) ~ e0 + de0 h + 0.5 dde h^2 (second order is enough)
        fext0 = -ke @ e0
        f0 = impedance_force(e0, de0, fext0, inertia, np.zeros(d), gains)
        dde = error_acceleration(f0, fext0, inverse, np.zeros(d))
        e = e0 + de0 * h + 0.5 * dde * h * h
        de = de0 + dde * h
        return impedance_force(e, de, -ke @ e, inertia, np.zeros(d), gains), dde

    h = 1e-6
    f_plus, dde = force_at(h)
    f_minus, _ = force_at(-h)
    numeric = (f_plus - f_minus) / (2 * h)
    analytic = impedance_force_rate(de0, dde, -ke @ de0, inertia, gains)
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-6)


def test_reset_reproduces_force_and_force_rate(rng):
    d = 3
    kp = np.diag(rng.uniform(1e3, 1e5, d))
    kv = np.diag(rng.uniform(10, 100, d))
    e, de, force, force_rate, dde = rng.normal(size=(5, d))
    ed, ded = reset_admittance_state(e, de, force, force_rate, dde, kv, np.linalg.inv(kp))
    np.testing.assert_allclose(position_loop_force(e, de, ed, kv, kp), force, atol=1e-9)
    # derivative of (4): K_p (de_d - de) - K_v dde
    np.testing.assert_allclose(kp @ (ded - de) - kv @ dde, force_rate, atol=1e-9)


@pytest.mark.parametrize("shaped", [False, True], ids=["fixed gains", "inertia-shaped gains"])
def test_the_switch_continues_the_impedance_force_and_rate_through_the_loop(rng, shaped):
    """The switch recipe (11) with the loop's K_p^-1 (the fixed gains' own, or Lambda^-1 /
    omega^2): the position loop (4) from its filter state gives the impedance force (3), and
    its time derivative the impedance force's rate, for full (not diagonal) K_p and K_v."""
    d = 6
    a = rng.normal(size=(d, d))
    inertia = a @ a.T + d * np.eye(d)  # a task inertia Lambda, positive definite
    if shaped:
        gains = InertiaShapedGains(80.0, 0.7, dimension=d)
    else:
        b = rng.normal(size=(d, d))
        gains = PositionLoopGains(1e4 * (b @ b.T + d * np.eye(d)), 30.0 * inertia)
    loop = loop_gains(gains.loop_record)
    kv, kp = loop_matrices(inertia, loop)
    np.testing.assert_allclose(kp, gains.matrices(inertia)[0], rtol=1e-15)
    inverse = np.linalg.inv(inertia)
    np.testing.assert_allclose(loop_stiffness_inverse(inverse, loop) @ kp, np.eye(d), atol=1e-12)
    damping, stiffness = 40.0 * inertia, 900.0 * np.eye(d)
    impedance = _gains(None, damping, stiffness)
    e, de, wrench, wrench_rate, accel0 = rng.normal(size=(5, d))
    ed, ded = switch_sample(e, de, wrench, wrench_rate, inertia, inverse, accel0, impedance, loop)
    force = impedance_force(e, de, wrench, inertia, accel0, impedance)
    dde = error_acceleration(force, wrench, inverse, accel0)
    rate = impedance_force_rate(de, dde, wrench_rate, inertia, impedance)
    np.testing.assert_allclose(position_loop_force(e, de, ed, kv, kp), force, atol=1e-8)
    np.testing.assert_allclose(kp @ (ded - de) - kv @ dde, rate, rtol=1e-9, atol=1e-6)
