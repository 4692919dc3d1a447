"""Stiffness sources and the stiffness-adaptive duty cycle."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.controllers import (
    KnownStiffness,
    RecursiveStiffnessEstimator,
    StiffnessAdaptiveDutyCycle,
)
from unified_ic.exceptions import InvalidParameterError
from unified_ic.task import TaskState, WrenchMeasurement


def _observe(estimator, positions, stiffness, rng, noise=0.0, rest=0.0):
    for k, x in enumerate(positions):
        force = -stiffness(k) * (x - rest) + noise * rng.standard_normal()
        estimator.observe(
            k * estimator.dt, TaskState(np.array([x]), np.zeros(1), np.eye(1)),
            WrenchMeasurement(np.array([force])),
        )  # fmt: skip


def test_estimate_converges_to_the_spring_constant_under_noise(rng):
    estimator = RecursiveStiffnessEstimator(1e-3, prior=2500.0, time_constant=0.05)
    positions = 0.05 + 0.01 * np.sin(np.arange(2000) * 1e-3 * 20)
    _observe(estimator, positions, lambda k: 800.0, rng, noise=1.0)
    assert estimator.estimate(2.0) == pytest.approx(800.0, rel=0.02)


def test_forgetting_tracks_a_stiffness_change_within_a_few_time_constants(rng):
    estimator = RecursiveStiffnessEstimator(1e-3, time_constant=0.05)
    positions = np.full(1000, 0.02)
    _observe(estimator, positions, lambda k: 2500.0 if k < 500 else 100.0, rng)
    # exponential forgetting: 0.5 s = 10 time constants after the change the old data weigh
    # lambda^500 = e^-10 against the new ones
    old = np.exp(-10.0)
    expected = (100.0 + 2500.0 * old) / (1.0 + old)
    assert estimator.estimate(1.0) == pytest.approx(expected, rel=1e-6)


def test_prior_before_any_deflection_and_clipping(rng):
    estimator = RecursiveStiffnessEstimator(1e-3, prior=2500.0, max_stiffness=1e4)
    assert estimator.estimate(0.0) == pytest.approx(2500.0)
    _observe(estimator, np.full(100, 0.01), lambda k: -500.0, rng)  # a pulling "spring"
    assert estimator.estimate(0.1) == 0.0
    _observe(estimator, np.full(100, 0.01), lambda k: 1e6, rng)
    assert estimator.estimate(0.2) == 1e4


def test_adaptive_duty_cycle_from_an_estimate(rng):
    estimator = RecursiveStiffnessEstimator(1e-3, prior=2500.0)
    schedule = StiffnessAdaptiveDutyCycle(estimator, 2500.0, n_max=0.9)
    assert schedule.duty_cycle(0.0) == 0.0  # conservative prior: impedance
    _observe(estimator, np.full(300, 0.5), lambda k: 10.0, rng)
    assert schedule.duty_cycle(0.3) == pytest.approx(0.9)  # soft: clipped at n_max
    schedule.reset()
    assert schedule.duty_cycle(0.0) == 0.0


def test_bad_estimator_and_schedule_settings():
    with pytest.raises(InvalidParameterError, match="direction"):
        RecursiveStiffnessEstimator(1e-3, direction=[0.0, 0.0])
    with pytest.raises(InvalidParameterError, match="time_constant"):
        RecursiveStiffnessEstimator(1e-3, time_constant=0.0)
    with pytest.raises(InvalidParameterError, match="n_min"):
        StiffnessAdaptiveDutyCycle(KnownStiffness(100.0), n_min=0.8, n_max=0.2)
    with pytest.raises(InvalidParameterError, match="stiffness"):
        KnownStiffness(-1.0)


def _contact_run(estimator, depths, stiffness, surface=0.3, noise=0.0, rng=None):
    """The probe at heights surface - depth (the table's normal points down into it)."""
    from unified_ic.spaces import PoseSpace, pose_array

    estimates = []
    for k, depth in enumerate(depths):
        pose = pose_array(np.eye(3), np.array([0.4, 0.0, surface - depth]))
        force_up = stiffness(k) * max(depth, 0.0) + (noise * rng.standard_normal() if rng else 0.0)
        estimator.observe(
            k * estimator.dt, TaskState(pose, np.zeros(6), np.eye(6)),
            WrenchMeasurement(np.array([0.0, 0.0, force_up, 0.0, 0.0, 0.0])),
        )  # fmt: skip
        estimates.append(estimator.estimate(k * estimator.dt))
    assert isinstance(estimator.space, PoseSpace)
    return np.array(estimates)


def test_contact_estimator_learns_the_stiffness_without_knowing_the_surface(rng):
    from unified_ic.controllers import ContactStiffnessEstimator
    from unified_ic.spaces import PoseSpace

    estimator = ContactStiffnessEstimator(1e-3, (0.0, 0.0, -1.0), prior=5e4, space=PoseSpace())
    # approach in free space, then press 0 -> 4 mm and hold
    depths = np.concatenate(
        [np.linspace(-0.01, 0.0, 200), np.linspace(0.0, 4e-3, 400), np.full(600, 4e-3)]
    )
    estimates = _contact_run(estimator, depths, lambda k: 3000.0, noise=0.2, rng=rng)
    assert np.all(estimates[:200] == 0.0)  # free space
    touching = np.flatnonzero(estimates > 0)[0]
    assert estimates[touching] == pytest.approx(5e4)  # the conservative prior at onset
    assert estimates[-1] == pytest.approx(3000.0, rel=0.05)
    # the long steady hold (no excitation) does not wind the estimate away
    assert np.ptp(estimates[-300:]) < 0.05 * 3000.0


def test_contact_estimator_follows_a_softer_surface(rng):
    from unified_ic.controllers import ContactStiffnessEstimator
    from unified_ic.spaces import PoseSpace

    estimator = ContactStiffnessEstimator(1e-3, (0.0, 0.0, -1.0), prior=5e4, space=PoseSpace())
    # sliding at a fixed command depth: the stiffness drops from 2e4 to 2e3 N/m at k = 1000,
    # the probe sinks in from 0.5 mm to 5 mm as the force settles
    depths = np.concatenate([np.linspace(0.0, 5e-4, 1000), np.linspace(5e-4, 5e-3, 1000)])
    estimates = _contact_run(estimator, depths, lambda k: 2e4 if k < 1000 else 2e3)
    assert estimates[990] == pytest.approx(2e4, rel=0.05)
    assert estimates[-1] == pytest.approx(2e3, rel=0.1)
