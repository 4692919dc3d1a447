"""The switched system of Section III: matrices, reset map, monodromy, A_eq."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from unified_ic.analysis import LinearHybridSystem
from unified_ic.casestudy.stability import PAPER_TRIPLE, case_study_system
from unified_ic.exceptions import InvalidParameterError
from unified_ic.gains import PositionLoopGains, TargetImpedance


def random_system(rng, *, ke=None):
    m = rng.uniform(0.5, 2.0)
    md, kd, dd = rng.uniform(0.3, 3.0), rng.uniform(10, 500), rng.uniform(1, 40)
    kp, kv = rng.uniform(1e4, 1e6), rng.uniform(50, 2000)
    ke = rng.uniform(10, 1e5) if ke is None else ke
    system = LinearHybridSystem.create(
        plant_inertia=m,
        target=TargetImpedance(md, dd, kd),
        position_gains=PositionLoopGains(kp, kv),
        environment_stiffness=ke,
    )
    return system, (m, md, kd, dd, kp, kv, ke)


def test_matrices_are_the_printed_ones(rng):
    for _ in range(5):
        system, (m, md, kd, dd, kp, kv, ke) = random_system(rng)
        a_i = np.array([[0, 1], [-(kd + ke) / md, -dd / md]])
        a_a = np.array(
            [
                [0, 1, 0, 0],
                [-(kp + ke) / m, -kv / m, kp / m, 0],
                [0, 0, 0, 1],
                [-ke / md, 0, -kd / md, -dd / md],
            ]
        )
        # A_i as printed assumes m_hat = m: the impedance law then gives M_d e'' + ... = F_ext
        np.testing.assert_allclose(system.A_i, a_i, rtol=1e-12)
        np.testing.assert_allclose(system.A_a, a_a, rtol=1e-12)
        np.testing.assert_array_equal(system.S_ia, np.hstack([np.eye(2), np.zeros((2, 2))]))


def test_reset_map_equals_closed_form_13(rng):
    for _ in range(50):
        system, (m, md, kd, dd, kp, kv, ke) = random_system(rng)
        s11 = 1 - ke / kp * (m / md - 1) - kd / kp * m / md
        s12 = kv / kp - dd / kp * m / md
        s21 = -m / md * (kd + ke) / kp * (kv / m - dd / md)
        s22 = 1 - ke / kp * (m / md - 1) - dd / md * (kv / kp - dd / kp * m / md) - kd / kp * m / md
        expected = np.vstack([np.eye(2), [[s11, s12], [s21, s22]]])
        np.testing.assert_allclose(system.S_ai, expected, rtol=1e-10, atol=1e-13)


def test_reset_map_equals_eq_11_with_a_numerical_force_derivative(rng):
    """(11) with F from (3) along the impedance motion and dF/dt by central differences."""
    for _ in range(10):
        system, (m, md, kd, dd, kp, kv, ke) = random_system(rng, ke=rng.uniform(10, 1e4))
        x_i = rng.normal(size=2)

        def force(state, m=m, md=md, dd=dd, kd=kd, ke=ke):
            e, de = state
            return (m / md - 1) * (-ke * e) - m / md * (dd * de + kd * e)

        h = 1e-6
        step = scipy.linalg.expm(system.A_i * h)
        force_rate = (force(step @ x_i) - force(np.linalg.solve(step, x_i))) / (2 * h)
        e, de = x_i
        f = force(x_i)
        e_d = e + (f + kv * de) / kp
        de_d = de + (force_rate + kv / m * (f - ke * e)) / kp
        np.testing.assert_allclose(system.S_ai @ x_i, [e, de, e_d, de_d], rtol=1e-6, atol=1e-9)


def _simulate_switched(system, n, delta, x_i, periods):
    """Integrate the hybrid ODEs (10) through the resets (12), (14) with an RK solver."""
    states = [np.array(x_i, dtype=float)]
    for _ in range(periods):
        x = states[-1]
        if n < 1:
            sol = scipy.integrate.solve_ivp(
                lambda t, y: system.A_i @ y,
                (0, (1 - n) * delta),
                x,
                rtol=1e-11,
                atol=1e-13,
                method="DOP853",
            )
            x = sol.y[:, -1]
        x_a = system.S_ai @ x
        if n > 0:
            sol = scipy.integrate.solve_ivp(
                lambda t, y: system.A_a @ y,
                (0, n * delta),
                x_a,
                rtol=1e-11,
                atol=1e-13,
                method="DOP853",
            )
            x_a = sol.y[:, -1]
        states.append(system.S_ia @ x_a)
    return np.array(states)


@pytest.mark.parametrize(("n", "ke"), [(0.4, 2e4), (0.7, 5e3), (1.0, 1.5e4), (0.0, 3e4)])
def test_monodromy_matches_time_domain_simulation(n, ke):
    system = case_study_system(ke)
    delta = 0.02
    x_i = np.array([1e-3, -0.05])
    states = _simulate_switched(system, n, delta, x_i, periods=5)
    monodromy = system.monodromy(n, delta)
    for k in range(6):
        predicted = np.linalg.matrix_power(monodromy, k) @ x_i
        np.testing.assert_allclose(states[k], predicted, rtol=1e-6, atol=1e-9 * np.abs(x_i).max())


def test_n_zero_is_impedance_control():
    system = case_study_system(3e4)
    np.testing.assert_allclose(
        system.monodromy(0.0, 0.02), scipy.linalg.expm(system.A_i * 0.02), rtol=1e-12, atol=1e-14
    )


def test_paper_triple_n04_delta20ms():
    radii = [
        case_study_system(k).spectral_radius(PAPER_TRIPLE.n, PAPER_TRIPLE.delta)
        for k in PAPER_TRIPLE.stiffnesses
    ]
    assert [r < 1.0 for r in radii] == list(PAPER_TRIPLE.stable)
    # not marginal: each verdict holds with a margin of at least 1 %
    assert all(abs(r - 1.0) > 0.01 for r in radii)


def test_discrete_equivalent_is_hurwitz_iff_spectral_radius_below_one():
    for ke, stable in zip(PAPER_TRIPLE.stiffnesses, PAPER_TRIPLE.stable, strict=True):
        system = case_study_system(ke)
        eigenvalues = np.linalg.eigvals(system.monodromy(0.4, 0.02))
        if np.any((np.abs(eigenvalues.imag) < 1e-12) & (eigenvalues.real < 0)):
            # 2.5e4 N/m: Phi has a negative real eigenvalue (-1.063), so no real logarithm
            with pytest.raises(InvalidParameterError, match="no real logarithm"):
                system.discrete_equivalent(0.4, 0.02)
            assert not stable and eigenvalues.real.min() == pytest.approx(-1.0629, abs=1e-4)
            continue
        a_eq = system.discrete_equivalent(0.4, 0.02)
        np.testing.assert_allclose(
            scipy.linalg.expm(a_eq * 0.02), system.monodromy(0.4, 0.02), rtol=1e-8, atol=1e-10
        )
        assert (np.max(np.linalg.eigvals(a_eq).real) < 0) == stable
        assert np.max(np.linalg.eigvals(a_eq).real) == pytest.approx(
            np.log(system.spectral_radius(0.4, 0.02)) / 0.02, rel=1e-8
        )


def test_uncertain_model_enters_the_impedance_phase():
    """With m_hat != m the impedance phase runs at the ratio m_hat / m of the target's gains."""
    target = TargetImpedance(0.8, 12.0, 100.0)
    system = LinearHybridSystem.create(
        plant_inertia=1.0,
        model_inertia=0.8,
        target=target,
        position_gains=PositionLoopGains(1e6, 1400.0),
        environment_stiffness=300.0,
    )
    np.testing.assert_allclose(system.A_i, [[0, 1], [-0.8 / 0.8 * 400 / 1.0, -12.0 / 1.0]])


def test_plant_damping_enters_both_phases_as_viscous_friction():
    """m e'' = F + F_ext - c_v e': c_v adds -c_v / m to the velocity column of each phase
    and nothing else (the laws do not see it)."""
    args = dict(
        plant_inertia=1.5, target=TargetImpedance(1.5, 20.0, 100.0),
        position_gains=PositionLoopGains(1e5, 600.0), environment_stiffness=3e3,
    )  # fmt: skip
    bare = LinearHybridSystem.create(**args)
    damped = LinearHybridSystem.create(**args, plant_damping=0.9)
    np.testing.assert_allclose(damped.A_i - bare.A_i, [[0, 0], [0, -0.9 / 1.5]], atol=1e-12)
    difference = np.zeros((4, 4))
    difference[1, 1] = -0.9 / 1.5
    np.testing.assert_allclose(damped.A_a - bare.A_a, difference, atol=1e-9)
    np.testing.assert_array_equal(damped.S_ai, bare.S_ai)
