"""Controllers on the 1-DoF plant: impedance, admittance, the hybrid switching and resets."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import make_hybrid

from unified_ic.casestudy.parameters import NOMINAL
from unified_ic.controllers import (
    ADMITTANCE,
    IMPEDANCE,
    AdmittanceController,
    AdmittanceFilter,
    ConstantDutyCycle,
    HybridController,
    ImpedanceController,
    KnownStiffness,
    StiffnessAdaptiveDutyCycle,
)
from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.gains import PositionLoopGains, TargetImpedance
from unified_ic.plants import MassSpringPlant, WrenchSensor, propagate_linear
from unified_ic.references import ConstantReference, StepReference
from unified_ic.simulation import simulate
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement


def _ideal_plant(params, ke, dt, **kwargs):
    return MassSpringPlant(
        params.m, ke, dt=dt, sensor=WrenchSensor(dt, provide_rate=True), **kwargs
    )


def test_admittance_filter_is_the_exact_zoh_solution():
    target = TargetImpedance(0.8, 12.5, 100.0)
    filt = AdmittanceFilter(target, 1e-3)
    filt.set_state(np.array([0.0]), np.array([0.0]))
    x, v = 0.0, 0.0
    for _ in range(500):
        filt.advance(np.array([2.0]), np.array([1.0]), np.zeros(1), np.zeros(1))
        x, v = propagate_linear(x, v, 1e-3, 0.8, 12.5, 100.0, 2.0 + 100.0 * 1.0)
    assert filt.position[0] == pytest.approx(x, rel=1e-10)
    assert filt.velocity[0] == pytest.approx(v, rel=1e-9, abs=1e-12)


def test_mode_pattern_and_duty_cycle_quantization(nominal):
    dt, delta = 1e-3, 0.02
    controller = make_hybrid(nominal, dt, delta, 0.65)
    plant = _ideal_plant(nominal, 300.0, dt)
    log = simulate(plant, controller, StepReference(0, 1), 0.1, model_inertia=np.eye(1))
    period = log.mode[:20]
    assert list(period) == [IMPEDANCE] * 7 + [ADMITTANCE] * 13
    np.testing.assert_array_equal(log.mode[:100].reshape(5, 20), np.tile(period, (5, 1)))
    assert np.flatnonzero(log.switched)[:3].tolist() == [7, 27, 47]


def test_n_zero_is_exactly_impedance_control():
    params = NOMINAL
    runs = []
    for controller in (
        make_hybrid(params, params.dt, 0.02, 0.0),
        ImpedanceController(
            TargetImpedance(params.desired_inertia, params.desired_damping, params.K_d), params.dt
        ),
    ):
        plant = MassSpringPlant(
            params.m,
            300.0,
            viscous_friction=params.c_v,
            coulomb_friction=params.F_c,
            sensor=WrenchSensor(params.dt, delay=params.delay, noise_power=params.noise_power),
        )
        runs.append(
            simulate(plant, controller, StepReference(0, 1), 1.0, model_inertia=[[params.m_hat]])
        )
    np.testing.assert_array_equal(runs[0].force, runs[1].force)
    assert not runs[0].mode.any()


def _switch_continuity(params, ke, md, reset_map="continuous", dt=1e-3):
    """Force and force rate of both laws at every impedance -> admittance switch."""
    target = TargetImpedance(md, 2 * 0.7 * np.sqrt(params.K_d * md), params.K_d)
    impedance = ImpedanceController(target, dt)
    admittance = AdmittanceController(
        target, PositionLoopGains(params.k_p, params.position_damping), dt
    )
    controller = HybridController(impedance, admittance, 0.02, 0.5, reset_map=reset_map)
    reset_states = []
    original = admittance.start_at_force

    def recording_start(*args):
        original(*args)
        reset_states.append(admittance.filter.velocity)

    admittance.start_at_force = recording_start
    plant = _ideal_plant(params, ke, dt)
    reference = StepReference(0.0, 1.0)
    inertia = np.array([[params.m_hat]])
    controller.reset()
    plant.reset()
    jumps, rate_gaps, scale, rate_scale = [], [], 0.0, 0.0
    for k in range(600):
        t = k * dt
        position, velocity = plant.read_state()
        state = TaskState(position, velocity, inertia)
        target_ref = reference(t)
        measurement = plant.read_sensor()
        force = controller.step(t, state, target_ref, measurement)
        if controller.switched:
            f_imp = impedance.force(state, target_ref, measurement)
            df_imp = impedance.force_rate(state, target_ref, measurement, f_imp, measurement.rate)
            # admittance force rate from the state just set: K_p (de_d - de) - K_v dde
            accel = np.linalg.solve(inertia, force + measurement.wrench)
            de_d = (
                reset_states[-1] if reset_map == "continuous" else velocity
            ) - target_ref.velocity
            df_adm = params.k_p * (de_d - velocity) - params.position_damping * accel
            jumps.append(abs(force - f_imp)[0])
            rate_gaps.append(abs(df_adm - df_imp)[0])
            scale = max(scale, abs(f_imp[0]))
            rate_scale = max(rate_scale, abs(df_imp[0]))
        plant.step(force)
    return np.array(jumps), np.array(rate_gaps), scale, rate_scale


@pytest.mark.parametrize(("ke", "md"), [(300.0, 0.8), (3200.0, 0.5), (10.0, 2.0)])
def test_force_and_its_derivative_are_continuous_at_every_switch(ke, md):
    params = NOMINAL.nominal()
    jumps, rate_gaps, scale, rate_scale = _switch_continuity(params, ke, md)
    assert len(jumps) == 30
    assert jumps.max() <= 1e-9 * max(scale, 1.0)
    assert rate_gaps.max() <= 1e-8 * max(rate_scale, 1.0)


def test_naive_reset_jumps_where_the_paper_reset_does_not():
    params = NOMINAL.nominal()
    jumps, _, scale, _ = _switch_continuity(params, 300.0, 0.8, reset_map="position")
    # x_d = x, dx_d = dx commands F = -K_v de instead of the impedance force
    assert jumps.max() > 0.5 * scale


def test_switch_jump_in_commanded_force_is_small_against_sample_to_sample_change():
    params = NOMINAL
    results = {}
    for reset_map in ("continuous", "position"):
        controller = make_hybrid(params, params.dt, 0.02, 0.5, reset_map=reset_map)
        plant = MassSpringPlant(
            params.m,
            300.0,
            viscous_friction=1.0,
            coulomb_friction=3.0,
            sensor=WrenchSensor(params.dt),
        )
        log = simulate(plant, controller, StepReference(0, 1), 1.0, model_inertia=[[params.m_hat]])
        steps = np.abs(np.diff(log.force[:, 0]))
        at_switch = steps[np.flatnonzero(log.switched)[1:] - 1]
        results[reset_map] = (at_switch.max(), np.median(steps))
    continuous, naive = results["continuous"], results["position"]
    assert continuous[0] < 0.01 * naive[0]


def test_impedance_in_contact_settles_to_the_force_its_stiffness_predicts():
    """Frictionless: K_d (x - x0) + k_e x = 0 at rest, i.e. F_ext = -k_e K_d x0 / (K_d + k_e)."""
    params = NOMINAL.nominal()
    ke = 3200.0
    controller = make_hybrid(params, params.dt, 0.02, 0.0)
    plant = _ideal_plant(params, ke, params.dt)
    log = simulate(plant, controller, StepReference(0, 1), 3.0, model_inertia=[[params.m]])
    expected = -ke * params.K_d / (params.K_d + ke)
    assert log.wrench_true[-1, 0] == pytest.approx(expected, rel=1e-6)


def test_n_one_still_resets_every_period(nominal):
    controller = make_hybrid(nominal, 1e-3, 0.01, 1.0)
    log = simulate(
        _ideal_plant(nominal, 300.0, 1e-3),
        controller,
        StepReference(0, 1),
        0.1,
        model_inertia=np.eye(1),
    )
    assert log.mode.all()
    assert np.flatnonzero(log.switched).tolist() == list(range(0, 101, 10))


def test_adaptive_schedule_follows_the_known_stiffness():
    schedule = StiffnessAdaptiveDutyCycle(KnownStiffness(lambda t: 1000.0 * t), 2500.0)
    assert schedule.duty_cycle(0.0) == 1.0
    assert schedule.duty_cycle(1.0) == pytest.approx(0.6)
    assert schedule.duty_cycle(5.0) == 0.0


def test_hybrid_reads_the_schedule_once_per_period(nominal):
    seen = []

    class Recorder(ConstantDutyCycle):
        def duty_cycle(self, t):
            seen.append(round(t, 9))
            return super().duty_cycle(t)

    controller = make_hybrid(nominal, 1e-3, 0.02, Recorder(0.5))
    simulate(
        _ideal_plant(nominal, 10.0, 1e-3),
        controller,
        ConstantReference(0.1),
        0.1,
        model_inertia=np.eye(1),
    )
    assert seen == [0.0, 0.02, 0.04, 0.06, 0.08, 0.1]


def test_bad_controller_settings_raise(nominal):
    with pytest.raises(InvalidParameterError, match="n"):
        make_hybrid(nominal, 1e-3, 0.02, 1.5)
    with pytest.raises(InvalidParameterError, match="delta"):
        make_hybrid(nominal, 1e-3, 0.0105, 0.5)
    with pytest.raises(InvalidParameterError, match="delta"):
        make_hybrid(nominal, 1e-3, -0.02, 0.5)
    with pytest.raises(UnknownNameError, match="continuous"):
        make_hybrid(nominal, 1e-3, 0.02, 0.5, reset_map="teleport")
    with pytest.raises(InvalidParameterError, match="M_d"):
        AdmittanceController(TargetImpedance(None, 1.0, 1.0), PositionLoopGains(1.0, 1.0), 1e-3)


def test_impedance_with_model_inertia_needs_no_force():
    target = TargetImpedance(None, 10.0, 100.0)
    controller = ImpedanceController(target, 1e-3)
    state = TaskState(np.array([0.1]), np.array([0.0]), np.array([[2.0]]))
    reference = TaskReference(np.zeros(1), np.zeros(1), np.zeros(1))
    a = controller.step(0.0, state, reference, WrenchMeasurement(np.array([5.0])))
    b = controller.step(0.0, state, reference, WrenchMeasurement(np.array([-7.0])))
    np.testing.assert_array_equal(a, b)
    assert a[0] == pytest.approx(-10.0)
