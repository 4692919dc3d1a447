"""Controllers on the 1-DoF plant: impedance, admittance, the hybrid switching and resets."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import make_hybrid

from unified_ic import kernels
from unified_ic.casestudy.parameters import NOMINAL
from unified_ic.controllers import (
    ADMITTANCE,
    IMPEDANCE,
    AdmittanceController,
    ConstantDutyCycle,
    HybridController,
    ImpedanceController,
    KnownStiffness,
    StiffnessAdaptiveDutyCycle,
    TimeVaryingDutyCycle,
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


def _filter_run(target, dt, seconds, inertia):
    """x_d after ``seconds`` of the admittance controller's filter from rest with 2 N held
    and x_0 = 1 (the position loop's force does not reach the filter)."""
    controller = AdmittanceController(target, PositionLoopGains(1e4, 100.0), dt)
    state = TaskState(np.zeros(1), np.zeros(1), np.array([[inertia]]))
    reference = TaskReference(np.array([1.0]), np.zeros(1), np.zeros(1))
    controller.start_at_motion(state)
    for _ in range(round(seconds / dt)):
        controller.sample(state, reference, WrenchMeasurement(np.array([2.0])))
    return controller.filter_position[0], controller.filter_velocity[0]


def test_admittance_filter_is_the_exact_zoh_solution():
    x_d, v_d = _filter_run(TargetImpedance(0.8, 12.5, 100.0), 1e-3, 0.5, 2.0)
    x, v = 0.0, 0.0
    for _ in range(500):
        x, v = propagate_linear(x, v, 1e-3, 0.8, 12.5, 100.0, 2.0 + 100.0 * 1.0)
    assert x_d == pytest.approx(x, rel=1e-10)
    assert v_d == pytest.approx(v, rel=1e-9, abs=1e-12)


def test_filter_with_the_model_inertia_converges_to_the_exact_solution():
    """M_d = Lambda: the trapezoidal advance is second-order accurate."""
    x, _ = propagate_linear(0.0, 0.0, 0.5, 0.8, 12.5, 100.0, 2.0 + 100.0)
    errors = [
        abs(_filter_run(TargetImpedance(None, 12.5, 100.0), dt, 0.5, 0.8)[0] - x)
        for dt in (1e-3, 5e-4)
    ]
    assert errors[0] < 1e-5 and errors[0] / errors[1] == pytest.approx(4.0, rel=0.1)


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
    controller = HybridController(
        impedance, admittance, 0.02, 0.5, reset_map=reset_map, handover_time=0.0
    )
    gains = kernels.impedance_gains(target.impedance_record)
    loop = kernels.loop_gains(admittance.loop_record)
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
            error, error_rate = position - target_ref.position, velocity - target_ref.velocity
            accel = np.linalg.solve(inertia, force + measurement.wrench)
            df_imp = kernels.impedance_force_rate(
                error_rate, np.linalg.solve(inertia, f_imp + measurement.wrench),
                measurement.rate, inertia, gains,
            )  # fmt: skip
            # the filter state the reset set (the kernel that the switch sample runs), and
            # the admittance force rate from it: K_p (de_d - de) - K_v dde
            _, reset_rate = kernels.switch_sample(
                error, error_rate, measurement.wrench, measurement.rate, inertia,
                np.linalg.inv(inertia), target_ref.acceleration, gains, loop,
            )  # fmt: skip
            de_d = reset_rate if reset_map == "continuous" else error_rate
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
        results[reset_map] = (at_switch.max(), np.median(steps), np.abs(log.force).max())
    continuous, naive = results["continuous"], results["position"]
    assert continuous[0] < 0.01 * naive[0]
    # at 1 kHz the paper's reset leaves a jump of about 1 % of the force (the O(dt) mismatch
    # of a 1000 rad/s inner loop sampled at 1 ms); the naive reset jumps by most of the force
    assert continuous[0] < 0.02 * continuous[2]
    assert naive[0] > 0.3 * naive[2] and naive[0] > 100.0 * naive[1]


def _steps_at_switches_back(log, before, after):
    """At each switch back (the first impedance sample after an admittance sample, after the
    reference's step has passed): the force step into it, and the largest step into the
    samples of a handover of ``before`` and ``after`` samples around it and the sample after
    it."""
    steps = np.abs(np.diff(log.force[:, 0]))
    backs = np.flatnonzero((log.mode[1:] == IMPEDANCE) & (log.mode[:-1] == ADMITTANCE)) + 1
    backs = backs[(backs > 100) & (backs + after < len(steps))]
    around = [steps[b - before - 1 : b + after].max() for b in backs]
    return steps[backs - 1], np.array(around)


def test_a_handover_spreads_the_switch_back_over_its_samples():
    """Section IV-A's plant with friction and the sensor's delay, in contact with 300 N/m:
    the paper's switch back jumps from the admittance force to the impedance force (by 3 N
    at most switches here, 13 N at the largest); a 10 ms handover (5 samples on each side at
    n = 0.5) takes it in 11 steps. The stiff position loop (k_p = 1e6 N/m) pushes back
    against the blend before the switch, so the steps are not equal: the largest around a
    switch back is at most half of the paper's jump there (under a third at most of them),
    the step at the switch a tenth."""
    params = NOMINAL
    steps = {}
    for handover in (0.0, 0.01):
        controller = make_hybrid(params, params.dt, 0.02, 0.5, handover_time=handover)
        plant = MassSpringPlant(
            params.m, 300.0, viscous_friction=1.0, coulomb_friction=3.0,
            sensor=WrenchSensor(params.dt, delay=params.delay),
        )  # fmt: skip
        log = simulate(plant, controller, StepReference(0, 1), 1.0, model_inertia=[[params.m_hat]])
        half = controller.handover_samples // 2
        assert half == round(handover / params.dt / 2)
        steps[handover] = _steps_at_switches_back(log, half, half)
    (paper, _), (at_switch, around) = steps[0.0], steps[0.01]
    assert paper.max() > 10.0 and np.median(paper) > 2.5  # the paper's S_ia jumps by newtons
    assert at_switch.max() < 0.15 * paper.max() and np.median(at_switch / paper) < 0.05
    assert np.all(around < 0.5 * paper) and np.median(around / paper) < 0.3


def test_with_a_handover_the_next_n_is_read_before_the_handover_starts():
    """The handover's part after a switch back is planned with the next period's n: it is
    read from the schedule min(N_h, N - 1) samples before that period (at the first sample
    without a handover), so a jump of n between periods does not cut the handover short."""

    class Recording(TimeVaryingDutyCycle):
        def __init__(self, function):
            super().__init__(function)
            self.times = []

        def duty_cycle(self, t):
            self.times.append(round(t * 1000))
            return super().duty_cycle(t)

    for handover, lead in ((0.0, 0), (0.006, 6), (0.03, 19)):
        schedule = Recording(lambda t: 0.5 if t < 0.05 else 1.0)
        controller = make_hybrid(NOMINAL, 1e-3, 0.02, schedule, handover_time=handover)
        plant = MassSpringPlant(
            1.0, 300.0, coulomb_friction=3.0, sensor=WrenchSensor(1e-3, delay=2e-3)
        )
        log = simulate(plant, controller, StepReference(0, 1), 0.1, model_inertia=[[0.8]])
        assert schedule.times == [0] + [20 * k - lead for k in range(1, 6)]
        expected = [0.5 if 20 * k - lead < 50 else 1.0 for k in (1, 2, 3, 4)]
        np.testing.assert_array_equal(log.duty_cycle[[20, 40, 60, 80]], expected)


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
    from unified_ic.exceptions import DimensionError
    from unified_ic.spaces import PoseSpace

    with pytest.raises(DimensionError, match="space"):
        AdmittanceController(
            TargetImpedance(None, 1.0, 1.0), PositionLoopGains(1.0, 1.0), 1e-3, PoseSpace()
        )


def test_impedance_with_model_inertia_needs_no_force():
    target = TargetImpedance(None, 10.0, 100.0)
    controller = ImpedanceController(target, 1e-3)
    state = TaskState(np.array([0.1]), np.array([0.0]), np.array([[2.0]]))
    reference = TaskReference(np.zeros(1), np.zeros(1), np.zeros(1))
    a = controller.step(0.0, state, reference, WrenchMeasurement(np.array([5.0])))
    b = controller.step(0.0, state, reference, WrenchMeasurement(np.array([-7.0])))
    np.testing.assert_array_equal(a, b)
    assert a[0] == pytest.approx(-10.0)


def _commanded_force_slopes(dt, reset_map="continuous"):
    """One-sided slopes of the commanded force before and after each impedance -> admittance
    switch, on the ideal plant, with M_d != m_hat so that every term of the reset acts."""
    params = NOMINAL.nominal()
    target = TargetImpedance(0.5, 2 * 0.7 * np.sqrt(100.0 * 0.5), 100.0)
    controller = HybridController(
        ImpedanceController(target, dt),
        AdmittanceController(target, PositionLoopGains(params.k_p, params.position_damping), dt),
        0.02, 0.5, reset_map=reset_map, handover_time=0.0,
    )  # fmt: skip
    plant = _ideal_plant(params, 3200.0, dt)
    log = simulate(plant, controller, StepReference(0, 1), 0.2, model_inertia=[[params.m]])
    force = log.force[:, 0]
    switches = np.flatnonzero(log.switched)[1:]
    before = (force[switches] - force[switches - 1]) / dt
    after = (force[switches + 1] - force[switches]) / dt
    return np.abs(after - before), np.abs(before)


@pytest.mark.slow
def test_force_slope_is_continuous_across_switches_in_the_limit():
    """Finite differences of the commanded force itself (not of the reset formula): the slope
    mismatch across a switch shrinks with the sampling period, the naive reset's does not."""
    coarse, scale = _commanded_force_slopes(1e-4)
    fine, _ = _commanded_force_slopes(1e-5)
    assert fine.max() < 0.2 * coarse.max()
    assert fine.max() < 0.05 * scale.max()
    naive, _ = _commanded_force_slopes(1e-5, reset_map="position")
    assert naive.min() > 1e3 * fine.max()


def test_three_decoupled_axes_equal_three_one_dimensional_runs():
    """The controllers are dimension-generic: a 3-D task with diagonal gains is three 1-D ones."""
    dt, delta = 1e-3, 0.02
    stiffnesses = (10.0, 300.0, 3200.0)
    one_d = []
    for ke in stiffnesses:
        controller = make_hybrid(NOMINAL, dt, delta, 0.6)
        plant = MassSpringPlant(1.0, ke, sensor=WrenchSensor(dt, delay=2e-3))
        one_d.append(simulate(plant, controller, StepReference(0, 1), 0.5, model_inertia=[[0.8]]))
    p = NOMINAL
    target = TargetImpedance(p.desired_inertia, p.desired_damping, p.K_d, dimension=3)
    gains = PositionLoopGains(p.k_p, p.position_damping, dimension=3)
    controller = HybridController(
        ImpedanceController(target, dt), AdmittanceController(target, gains, dt), delta, 0.6,
        handover_time=0.0,
    )  # fmt: skip
    plants = [MassSpringPlant(1.0, ke, sensor=WrenchSensor(dt, delay=2e-3)) for ke in stiffnesses]
    for plant in plants:
        plant.reset()
    reference = StepReference(0.0, 1.0, dimension=3)
    inertia = 0.8 * np.eye(3)
    for k in range(501):
        t = k * dt
        states = [plant.read_state() for plant in plants]
        state = TaskState(
            np.array([s[0][0] for s in states]), np.array([s[1][0] for s in states]), inertia
        )
        wrench = np.array([plant.read_sensor().wrench[0] for plant in plants])
        force = controller.step(t, state, reference(t), WrenchMeasurement(wrench))
        for axis, plant in enumerate(plants):
            assert force[axis] == pytest.approx(one_d[axis].force[k, 0], rel=1e-9, abs=1e-9)
            plant.step(force[axis : axis + 1])


def test_time_varying_schedule_changes_n_between_periods(nominal):
    from unified_ic.controllers import TimeVaryingDutyCycle

    schedule = TimeVaryingDutyCycle(lambda t: 0.25 if t < 0.05 else 0.75)
    controller = make_hybrid(nominal, 1e-3, 0.02, schedule)
    log = simulate(_ideal_plant(nominal, 300.0, 1e-3), controller, StepReference(0, 1), 0.12,
                   model_inertia=np.eye(1))  # fmt: skip
    admittance_per_period = log.mode[:120].reshape(6, 20).sum(axis=1)
    assert admittance_per_period.tolist() == [5, 5, 5, 15, 15, 15]
    np.testing.assert_allclose(log.duty_cycle[[0, 59, 60, 119]], [0.25, 0.25, 0.75, 0.75])
    bad = make_hybrid(nominal, 1e-3, 0.02, TimeVaryingDutyCycle(lambda t: float("nan")))
    with pytest.raises(InvalidParameterError, match="n"):
        simulate(_ideal_plant(nominal, 300.0, 1e-3), bad, StepReference(0, 1), 0.01,
                 model_inertia=np.eye(1))  # fmt: skip


def test_duty_cycle_quantization_rounds_halves_to_impedance_and_logs_the_effective_n(nominal):
    from unified_ic.controllers.hybrid import impedance_samples

    assert [impedance_samples(n, 4) for n in (0.125, 0.375, 0.625)] == [4, 3, 2]
    assert impedance_samples(0.5, 5) == 3 and impedance_samples(0.65, 20) == 7
    controller = make_hybrid(nominal, 1e-3, 0.004, 0.375)
    log = simulate(_ideal_plant(nominal, 300.0, 1e-3), controller, StepReference(0, 1), 0.02,
                   model_inertia=np.eye(1))  # fmt: skip
    assert log.duty_cycle[0] == 0.25 and controller.requested_duty_cycle == 0.375


def test_the_sensor_delay_reaches_the_controller_through_the_plant():
    plant = MassSpringPlant(1.0, 100.0, initial_position=0.1, sensor=WrenchSensor(1e-3, delay=3e-3))
    log = simulate(plant, ImpedanceController(TargetImpedance(1.0, 10.0, 0.0), 1e-3),
                   ConstantReference(0.0), 0.05, model_inertia=[[1.0]])  # fmt: skip
    true, measured = log.wrench_true[:, 0], log.wrench_measured[:, 0]
    np.testing.assert_array_equal(measured[3:], true[:-3])
    np.testing.assert_array_equal(measured[:3], np.full(3, true[0]))


def test_hybrid_rejects_two_different_targets():
    dt = 1e-3
    with pytest.raises(InvalidParameterError, match="target"):
        HybridController(
            ImpedanceController(TargetImpedance(1.0, 10.0, 100.0), dt),
            AdmittanceController(
                TargetImpedance(1.0, 10.0, 200.0), PositionLoopGains(1e5, 600.0), dt
            ),
            0.02,
            0.5,
        )


def test_the_backward_difference_at_a_switch_uses_the_previous_sample(nominal, rng):
    """Without a measured rate the reset map differentiates the wrench over the last sample:
    the same forces as a sensor that reports that difference, over periods whose n changes
    (n = 1 switches at a period's first sample, after the previous period's last); a sample
    the controller did not see gives a rate of 0, as at the first sample."""
    from unified_ic.controllers import TimeVaryingDutyCycle

    duty = [0.5, 1.0, 0.0, 1.0, 0.25, 0.7]

    def schedule():
        return TimeVaryingDutyCycle(lambda t: duty[min(round(t / 0.01), len(duty) - 1)])

    estimated, measured = (make_hybrid(nominal, 1e-3, 0.01, schedule()) for _ in "ab")
    wrenches = rng.normal(size=(60, 1))
    switches = []
    for k in range(60):
        state = TaskState(rng.normal(size=1), rng.normal(size=1), np.eye(1))
        reference = TaskReference(np.zeros(1), np.zeros(1), np.zeros(1))
        rate = (wrenches[k] - wrenches[max(k - 1, 0)]) / 1e-3
        forces = [
            estimated.step(k * 1e-3, state, reference, WrenchMeasurement(wrenches[k])),
            measured.step(k * 1e-3, state, reference, WrenchMeasurement(wrenches[k], rate)),
        ]
        np.testing.assert_array_equal(forces[0], forces[1])
        switches.append(estimated.switched)
    assert np.flatnonzero(switches).tolist() == [5, 10, 30, 48, 53]
    # a skipped sample before a switch: the rate is 0 there
    skipping, still = (make_hybrid(nominal, 1e-3, 0.01, 0.5) for _ in "ab")
    for k in [*range(4), 5]:
        state = TaskState(np.full(1, 1e-3 * k), np.zeros(1), np.eye(1))
        reference = TaskReference(np.zeros(1), np.zeros(1), np.zeros(1))
        forces = [
            skipping.step(k * 1e-3, state, reference, WrenchMeasurement(wrenches[k])),
            still.step(k * 1e-3, state, reference, WrenchMeasurement(wrenches[k], np.zeros(1))),
        ]
    assert skipping.switched
    np.testing.assert_array_equal(forces[0], forces[1])
