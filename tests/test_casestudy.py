"""The case study of Section IV: the implementation against the analysis and the paper's text."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from conftest import make_hybrid

from unified_ic.casestudy.parameters import NOMINAL
from unified_ic.casestudy.profiles import VARYING_DURATION, varying_stiffness
from unified_ic.casestudy.runs import ideal_response, run_step_response
from unified_ic.casestudy.stability import (
    PAPER_TRIPLE,
    case_study_system,
    sampled_case_study_system,
    time_domain_decay,
)
from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.plants import MassSpringPlant, WrenchSensor
from unified_ic.references import ConstantReference
from unified_ic.simulation import simulate


def _one_period_map(params, ke, n, delta, dt):
    columns = []
    for x0, v0 in ((1.0, 0.0), (0.0, 1.0)):
        plant = MassSpringPlant(
            params.m,
            ke,
            dt=dt,
            initial_position=x0,
            initial_velocity=v0,
            sensor=WrenchSensor(dt, provide_rate=True),
        )
        log = simulate(
            plant,
            make_hybrid(params, dt, delta, n),
            ConstantReference(0.0),
            delta,
            model_inertia=[[params.m]],
        )
        columns.append([log.position[-1, 0], log.velocity[-1, 0]])
    return np.array(columns).T


def test_sampled_implementation_converges_to_the_monodromy_matrix(nominal):
    """The controllers, sampled ever faster on the ideal plant, reproduce Phi of (16) at first
    order in the sampling period."""
    ke, n, delta = 2e4, 0.4, 0.02
    monodromy = case_study_system(ke).monodromy(n, delta)
    errors = [
        np.abs(_one_period_map(nominal, ke, n, delta, dt) - monodromy).max()
        / np.abs(monodromy).max()
        for dt in (4e-5, 2e-5)
    ]
    assert errors[1] < 5e-3
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.1)


@pytest.mark.slow
def test_paper_triple_in_the_time_domain():
    """n = 0.4, delta = 20 ms, controllers sampled at 0.1 ms: the simulated state decays at
    2e4 N/m, grows at 2.5e4 and decays again at 3e4, at the rate of the sampled analysis."""
    for ke, stable in zip(PAPER_TRIPLE.stiffnesses, PAPER_TRIPLE.stable, strict=True):
        rate = time_domain_decay(ke, PAPER_TRIPLE.n, PAPER_TRIPLE.delta, dt=1e-4, periods=100)
        rho = sampled_case_study_system(ke, 1e-4).spectral_radius(
            PAPER_TRIPLE.n, PAPER_TRIPLE.delta
        )
        assert (rate < 1.0) == stable
        assert rate == pytest.approx(rho, abs=0.005)


def test_at_the_papers_1ms_sampling_the_third_point_is_unstable():
    """A difference from the paper's (continuous) analysis: sampled at 1 kHz, 3e4 N/m does
    not come back to stability; it does from about 0.2 ms sampling on."""
    radius = {
        dt: sampled_case_study_system(3e4, dt).spectral_radius(0.4, 0.02)
        for dt in (1e-3, 5e-4, 2e-4, 1e-4)
    }
    assert radius[1e-3] > 1.02 and radius[5e-4] > 1.0
    assert radius[2e-4] < 1.0 and radius[1e-4] < 1.0
    assert sampled_case_study_system(2e4).spectral_radius(0.4, 0.02) < 1.0
    assert sampled_case_study_system(2.5e4).spectral_radius(0.4, 0.02) > 1.0


def test_ideal_response_matches_the_closed_form():
    p = NOMINAL
    ke = 300.0
    times = np.arange(2001) * p.dt
    x_ref = ideal_response(p, ke, times)
    wn = math.sqrt((p.K_d + ke) / p.desired_inertia)
    zeta = p.desired_damping / (2 * math.sqrt((p.K_d + ke) * p.desired_inertia))
    wd = wn * math.sqrt(1 - zeta**2)
    final = p.K_d / (p.K_d + ke)
    closed = final * (
        1
        - np.exp(-zeta * wn * times)
        * (np.cos(wd * times) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * times))
    )
    np.testing.assert_allclose(x_ref, closed, atol=1e-12)


@pytest.fixture(scope="module")
def soft_runs():
    runs = {
        "impedance": run_step_response("impedance", 10.0),
        "admittance": run_step_response("admittance", 10.0),
    }
    for n in (0.2, 0.4, 0.6, 0.8):
        runs[n] = run_step_response("hybrid", 10.0, n=n, delta=0.02)
    return {key: run.metrics() for key, run in runs.items()}


def test_soft_contact_admittance_accurate_impedance_friction_error(soft_runs):
    # impedance stops where the spring forces fall inside the friction band:
    # |K_d (x - 1) + k_e x| <= F_c, i.e. an error of at most F_c / (K_d + k_e) / x_ref_final
    band = NOMINAL.F_c / (NOMINAL.K_d + 10.0) / (NOMINAL.K_d / (NOMINAL.K_d + 10.0))
    impedance = soft_runs["impedance"]["steady_state_error"]
    assert 0.5 * band < abs(impedance) <= band * 1.001
    assert abs(soft_runs["admittance"]["steady_state_error"]) < 0.1 * abs(impedance)
    assert all(m["stable"] for m in soft_runs.values())


def test_soft_contact_hybrids_lie_in_between_ordered_by_n(soft_runs):
    errors = [abs(soft_runs[n]["steady_state_error"]) for n in (0.2, 0.4, 0.6, 0.8)]
    assert all(a > b for a, b in itertools.pairwise(errors)), errors
    assert errors[0] < abs(soft_runs["impedance"]["steady_state_error"])
    peaks = [soft_runs[n]["max_abs_deviation"] for n in (0.2, 0.4, 0.6, 0.8)]
    assert soft_runs["impedance"]["max_abs_deviation"] > peaks[0] > peaks[-1]
    assert peaks[-1] > soft_runs["admittance"]["max_abs_deviation"]


def test_stiff_contact_admittance_oscillates_impedance_and_small_n_do_not():
    admittance = run_step_response("admittance", 3200.0).metrics()
    assert not admittance["stable"]
    assert admittance["peak_to_peak_last"] > 0.5  # a sustained oscillation of +-25 % and more
    for kind, n in (("impedance", 0.0), ("hybrid", 0.2), ("hybrid", 0.4)):
        metrics = run_step_response(kind, 3200.0, n=n).metrics()
        assert metrics["stable"], (kind, n)
        assert metrics["peak_to_peak_last"] < 0.01


def test_adaptive_duty_cycle_beats_fixed_laws_on_varying_stiffness():
    estimated = {"adaptive": {"stiffness": "estimated"}}
    rms = {
        kind: run_step_response(
            kind, varying_stiffness, n=0.5, duration=VARYING_DURATION
        ).metrics()["rms_error_m"]
        for kind in ("impedance", "admittance", "hybrid", "adaptive")
    }
    rms["adaptive-estimated"] = run_step_response(
        "adaptive", varying_stiffness, duration=VARYING_DURATION, settings=estimated
    ).metrics()["rms_error_m"]
    assert rms["adaptive"] < min(rms["impedance"], rms["admittance"], rms["hybrid"])
    assert rms["adaptive-estimated"] < 1.1 * rms["adaptive"]
    assert rms["impedance"] > rms["hybrid"] > rms["admittance"]


def test_divergence_is_detected_and_the_log_kept():
    params = NOMINAL.with_overrides(k_p=1e7, noise_power=0.0)
    run = run_step_response("admittance", 5e4, params, duration=3.0)
    metrics = run.metrics()
    assert metrics["diverged"] and not metrics["stable"]
    assert 0 < len(run.log.t) < 3001
    assert np.all(np.isfinite(run.log.position))


def test_bad_case_study_inputs():
    with pytest.raises(UnknownNameError, match="impedance"):
        run_step_response("pid", 10.0)
    with pytest.raises(InvalidParameterError, match="n"):
        run_step_response("hybrid", 10.0, n=-0.1)
    with pytest.raises(InvalidParameterError, match="m_hat"):
        NOMINAL.with_overrides(m_hat=-1.0)
