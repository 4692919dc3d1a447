"""The control laws: eq. (3), eq. (4) and the reset map (11)."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.controllers.laws import (
    error_acceleration,
    impedance_force,
    impedance_force_rate,
    position_loop_force,
    reset_admittance_state,
)
from unified_ic.gains import InertiaShapedGains, PositionLoopGains


def test_impedance_law_is_eq_3_in_one_dimension(rng):
    for _ in range(20):
        m, md, dd, kd = rng.uniform(0.2, 3.0, 4)
        e, de, fext, dde0 = rng.normal(size=4)
        expected = (m / md - 1) * fext + m * dde0 - m / md * (dd * de + kd * e)
        got = impedance_force(
            np.array([e]),
            np.array([de]),
            np.array([fext]),
            np.array([[m / md]]),
            np.array([[m]]),
            np.array([dde0]),
            np.array([[dd]]),
            np.array([[kd]]),
        )
        assert got[0] == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_impedance_law_gives_the_target_dynamics_on_the_model(rng):
    """On a plant equal to the model, F of (3) makes (2) hold: M_d e'' + D_d e' + K_d e = F_ext."""
    d = 3
    a = rng.normal(size=(d, d))
    inertia = a @ a.T + np.eye(d)
    md, dd, kd = (np.diag(rng.uniform(0.5, 2.0, d)) for _ in range(3))
    e, de, fext = rng.normal(size=(3, d))
    force = impedance_force(e, de, fext, inertia @ np.linalg.inv(md), inertia, np.zeros(d), dd, kd)
    accel = np.linalg.solve(inertia, force + fext)
    np.testing.assert_allclose(md @ accel + dd @ de + kd @ e, fext, atol=1e-12)


def test_force_rate_matches_a_finite_difference_along_the_motion(rng):
    """Ḟ of the impedance law equals dF/dt for a motion e(t) and a spring force F_ext = -K_e e."""
    d = 2
    inertia = np.diag(rng.uniform(0.5, 2, d))
    md, dd, kd, ke = (np.diag(rng.uniform(0.5, 2.0, d)) for _ in range(4))
    ratio = inertia @ np.linalg.inv(md)
    e0, de0 = rng.normal(size=(2, d))

    def force_at(h):
        # motion under the model: e(h) ~ e0 + de0 h + 0.5 dde h^2 (second order is enough)
        fext0 = -ke @ e0
        f0 = impedance_force(e0, de0, fext0, ratio, inertia, np.zeros(d), dd, kd)
        dde = error_acceleration(f0, fext0, inertia, np.zeros(d))
        e = e0 + de0 * h + 0.5 * dde * h * h
        de = de0 + dde * h
        return impedance_force(e, de, -ke @ e, ratio, inertia, np.zeros(d), dd, kd), f0, dde

    h = 1e-6
    f_plus, _, dde = force_at(h)
    f_minus, _, _ = force_at(-h)
    numeric = (f_plus - f_minus) / (2 * h)
    analytic = impedance_force_rate(de0, dde, -ke @ de0, ratio, dd, kd)
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-6)


def test_reset_reproduces_force_and_force_rate(rng):
    d = 3
    kp = np.diag(rng.uniform(1e3, 1e5, d))
    kv = np.diag(rng.uniform(10, 100, d))
    e, de, force, force_rate, dde = rng.normal(size=(5, d))
    ed, ded = reset_admittance_state(e, de, force, force_rate, dde, kp, kv)
    np.testing.assert_allclose(position_loop_force(e, de, ed, kp, kv), force, atol=1e-9)
    # derivative of (4): K_p (de_d - de) - K_v dde
    np.testing.assert_allclose(kp @ (ded - de) - kv @ dde, force_rate, atol=1e-9)


@pytest.mark.parametrize("shaped", [False, True], ids=["fixed gains", "inertia-shaped gains"])
def test_reset_with_the_gains_stiffness_inverse_reproduces_force_and_rate(rng, shaped):
    """The reset map's products with K_p^-1 from the gains give what its solves give, and so
    the force and force rate of (4), for full (not diagonal) K_p and K_v."""
    d = 6
    a = rng.normal(size=(d, d))
    inertia = a @ a.T + d * np.eye(d)  # a task inertia Lambda, positive definite
    if shaped:
        gains = InertiaShapedGains(80.0, 0.7, dimension=d)
    else:
        b = rng.normal(size=(d, d))
        gains = PositionLoopGains(1e4 * (b @ b.T + d * np.eye(d)), 30.0 * inertia)
    kp, kv = gains.matrices(inertia)
    given = None if not shaped else np.linalg.inv(inertia)  # the model's Lambda^-1, or none
    inverse = gains.stiffness_inverse(inertia, given)
    np.testing.assert_allclose(inverse @ kp, np.eye(d), atol=1e-12)
    e, de, force, force_rate, dde = rng.normal(size=(5, d))
    solved = reset_admittance_state(e, de, force, force_rate, dde, kp, kv)
    ed, ded = reset_admittance_state(e, de, force, force_rate, dde, kp, kv, inverse)
    np.testing.assert_allclose(ed, solved[0], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ded, solved[1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(position_loop_force(e, de, ed, kp, kv), force, atol=1e-9)
    np.testing.assert_allclose(kp @ (ded - de) - kv @ dde, force_rate, atol=1e-9)
    if shaped:  # without the model's inverse the gains invert Lambda themselves
        np.testing.assert_allclose(gains.stiffness_inverse(inertia), inverse, rtol=1e-12)
