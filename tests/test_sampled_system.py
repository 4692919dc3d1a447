"""The sampled-data model of the implementation against simulations of the controllers."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from unified_ic.analysis import LinearHybridSystem, SampledHybridSystem, sampled_stability_map
from unified_ic.casestudy.parameters import NOMINAL
from unified_ic.casestudy.stability import case_study_system, sampled_case_study_system
from unified_ic.controllers import AdmittanceController, HybridController, ImpedanceController
from unified_ic.controllers.hybrid import (
    handover_samples,
    handover_split,
    handover_weight,
    impedance_samples,
)
from unified_ic.gains import PositionLoopGains, TargetImpedance
from unified_ic.plants import MassSpringPlant, WrenchSensor
from unified_ic.references import ConstantReference
from unified_ic.simulation import simulate


def _simulated_period_map(controller_for, ke, mass, model_mass, dt, delta, delay_samples):
    """xi after ``delta`` [s] for basis initial states, with the sensor history at rest
    (the sensor starts with its first value, and the rate estimate starts at 0)."""
    d = 1
    columns = []
    for x0, v0 in ((1.0, 0.0), (0.0, 1.0)):
        plant = MassSpringPlant(
            mass, ke, dt=dt, initial_position=x0, initial_velocity=v0,
            sensor=WrenchSensor(dt, delay=delay_samples * dt),
        )  # fmt: skip
        log = simulate(plant, controller_for(), ConstantReference(0.0), delta,
                       model_inertia=[[model_mass]])  # fmt: skip
        # the wrench history: the spring's force now and at the delay's samples and one more
        history = [-ke * log.position[-1 - i, 0] for i in range(delay_samples + 2)]
        columns.append([log.position[-1, 0], log.velocity[-1, 0], *history])
    return np.array(columns).T, d


@pytest.mark.parametrize(
    ("md", "delay_samples", "n", "delta"),
    [(1.0, 0, 0.4, 0.02), (0.5, 0, 0.65, 0.02), (0.5, 2, 0.5, 0.01), (1.0, 2, 1.0, 0.005)],
)
def test_sampled_monodromy_is_the_implementations_period_map(md, delay_samples, n, delta):
    """With M_d != Lambda the measured force, its delay and its backward difference all act."""
    dt, ke, mass = 1e-3, 3000.0, 1.0
    target = TargetImpedance(md, 2 * 0.7 * np.sqrt(100.0 * md), 100.0)
    gains = PositionLoopGains(1e5, 2 * 0.7 * np.sqrt(1e5))

    def controller():
        return HybridController(
            ImpedanceController(target, dt), AdmittanceController(target, gains, dt), delta, n,
            handover_time=0.0,
        )  # fmt: skip

    simulated, _ = _simulated_period_map(controller, ke, mass, mass, dt, delta, delay_samples)
    system = SampledHybridSystem(
        LinearHybridSystem.create(plant_inertia=mass, target=target, position_gains=gains,
                                  environment_stiffness=ke),
        dt, delay_samples,
    )  # fmt: skip
    monodromy = system.monodromy(n, delta)
    # the basis states start with the history at rest: every wrench is -k_e e(0)
    start = np.zeros((system.state_size, 2))
    start[0, 0] = 1.0
    start[2:, 0] = -ke
    start[1, 1] = 1.0
    predicted = monodromy @ start
    np.testing.assert_allclose(predicted, simulated, rtol=1e-9, atol=1e-9 * np.abs(simulated).max())


@pytest.mark.parametrize(
    ("md", "delay_samples", "n", "delta", "handover"),
    [
        (1.0, 0, 0.5, 0.02, 0.006),  # 3 samples before the switch back, 3 after
        (0.5, 2, 0.5, 0.02, 0.015),  # 8 and 7
        (1.0, 2, 0.9, 0.02, 0.01),  # 9 and 1: the 2-sample impedance phase keeps one alone
        (0.5, 0, 0.2, 0.02, 0.01),  # 3 and 5: the 4-sample admittance phase has 3 after
        (1.0, 2, 1.0, 0.01, 0.004),  # n = 1: 4 before the reset, none after
    ],
)
def test_sampled_monodromy_is_the_implementations_period_map_with_a_handover(
    md, delay_samples, n, delta, handover
):
    """With a handover the monodromy starts where the handover ends, ``after`` samples into
    the period (from there the state is xi, the filter dropped): a controller started at a
    period's start (no handover under way) runs ``after`` impedance samples, then that map."""
    dt, ke, mass = 1e-3, 3000.0, 1.0
    target = TargetImpedance(md, 2 * 0.7 * np.sqrt(100.0 * md), 100.0)
    gains = PositionLoopGains(1e5, 2 * 0.7 * np.sqrt(1e5))

    def controller():
        return HybridController(
            ImpedanceController(target, dt), AdmittanceController(target, gains, dt), delta, n,
            handover_time=handover,
        )  # fmt: skip

    hybrid = controller()
    period = hybrid.samples_per_period
    impedance = impedance_samples(n, period)
    before, after = handover_split(hybrid.handover_samples, impedance, period - impedance)
    assert before + after == min(hybrid.handover_samples, before + after)
    assert (before, after) != (0, 0)
    system = SampledHybridSystem(
        LinearHybridSystem.create(plant_inertia=mass, target=target, position_gains=gains,
                                  environment_stiffness=ke),
        dt, delay_samples, handover_samples=hybrid.handover_samples,
    )  # fmt: skip
    simulated, _ = _simulated_period_map(
        controller, ke, mass, mass, dt, delta + after * dt, delay_samples
    )
    start = np.zeros((system.state_size, 2))
    start[0, 0] = 1.0
    start[2:, 0] = -ke
    start[1, 1] = 1.0
    lead = np.linalg.matrix_power(system.impedance_step, after)
    predicted = system.monodromy(n, delta) @ lead @ start
    np.testing.assert_allclose(predicted, simulated, rtol=1e-9, atol=1e-9 * np.abs(simulated).max())
    # the handover is part of the map: without it the prediction is another one
    paper = dataclasses.replace(system, handover_samples=0).monodromy(n, delta) @ lead @ start
    motion = slice(0, 2)  # (e, de): the wrench history's entries are larger
    assert np.abs(paper - simulated)[motion].max() > 1e-3 * np.abs(simulated)[motion].max()


def test_a_handover_splits_around_the_switch_back_within_the_phases():
    assert handover_split(15, 10, 10) == (8, 7)  # centred
    assert handover_split(15, 2, 18) == (14, 1)  # one impedance sample alone before the reset
    assert handover_split(15, 0, 20) == (15, 0)  # n = 1: all before the reset
    assert handover_split(4, 16, 4) == (2, 2)
    assert handover_split(15, 16, 4) == (3, 7)  # after the admittance phase's reset sample
    assert handover_split(15, 20, 0) == (0, 0)  # no admittance, no switch back
    assert handover_split(0, 10, 10) == (0, 0)
    assert [handover_weight(j, 3) for j in (1, 2, 3)] == [0.25, 0.5, 0.75]
    assert handover_samples(0.015, 1e-3) == 15 and handover_samples(0.0, 1e-3) == 0


def test_sampled_radius_converges_to_the_continuous_one():
    continuous = case_study_system(2e4).spectral_radius(0.4, 0.02)
    gaps = [
        abs(sampled_case_study_system(2e4, dt).spectral_radius(0.4, 0.02) - continuous)
        for dt in (1e-3, 2e-4, 4e-5)
    ]
    assert gaps[0] > gaps[1] > gaps[2]
    # first order in dt: dividing dt by 5 divides the gap by about 5
    assert gaps[0] / gaps[1] == pytest.approx(5.0, rel=0.2)
    assert gaps[1] / gaps[2] == pytest.approx(5.0, rel=0.2)


def test_n_zero_sampled_is_the_zoh_impedance_loop():
    system = sampled_case_study_system(3200.0)
    np.testing.assert_allclose(
        system.monodromy(0.0, 0.01), np.linalg.matrix_power(system.impedance_step, 10)
    )


def test_sampled_map_equals_per_point():
    ns = np.linspace(0, 1, 6)
    stiffnesses = [3e3, 2e4]
    radius = sampled_stability_map(
        lambda k: sampled_case_study_system(k), stiffnesses, ns, [0.01, 0.02]
    ).spectral_radius
    for i, delta in enumerate((0.01, 0.02)):
        for j, n in enumerate(ns):
            for k, ke in enumerate(stiffnesses):
                expected = sampled_case_study_system(ke).spectral_radius(n, delta)
                assert radius[i, j, k] == pytest.approx(expected, rel=1e-9)


def test_the_papers_delay_leaves_stiff_admittance_barely_damped_at_1khz():
    """Why Fig. 11's admittance oscillates: with Section IV-A's gains (M_d = m_hat = 0.8 kg)
    and 2 ms of force delay at 1 kHz, plain admittance at 3200 N/m has a per-sample spectral
    radius within 2e-4 of 1 (a decay time of seconds; friction and noise keep it going), and
    is unstable at 5000 N/m. Without the delay it is clearly damped."""
    params = NOMINAL.with_overrides(c_v=0.0, F_c=0.0)

    def admittance_radius(ke, delay):
        step = sampled_case_study_system(ke, 1e-3, params, delay=delay).admittance_step
        return float(np.max(np.abs(np.linalg.eigvals(step))))

    assert 0.9998 < admittance_radius(3200.0, 2e-3) < 1.0
    assert admittance_radius(5000.0, 2e-3) > 1.0
    assert admittance_radius(3200.0, 0.0) < 0.997
    impedance = sampled_case_study_system(3200.0, 1e-3, params, delay=2e-3).impedance_step
    assert np.max(np.abs(np.linalg.eigvals(impedance))) < 0.999
