"""The force sensor model: delay, band-limited white noise, bias, seeding."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.exceptions import InvalidParameterError
from unified_ic.plants import WrenchSensor


def test_delay_is_a_whole_number_of_samples():
    sensor = WrenchSensor(1e-3, delay=2e-3)
    readings = [sensor.measure(np.array([float(k)])).wrench[0] for k in range(6)]
    assert readings == [0.0, 0.0, 0.0, 1.0, 2.0, 3.0]


def test_noise_variance_is_power_over_sample_time():
    """Simulink's Band-Limited White Noise: variance = power / sample time (here 1 N^2)."""
    sensor = WrenchSensor(1e-3, noise_power=1e-3, seed=5)
    samples = np.array([sensor.measure(np.zeros(1)).wrench[0] for _ in range(20000)])
    assert samples.var() == pytest.approx(1.0, rel=0.04)
    assert abs(samples.mean()) < 4 * 1.0 / np.sqrt(20000)
    # white: the lag-1 correlation is negligible
    assert abs(np.corrcoef(samples[:-1], samples[1:])[0, 1]) < 0.03


def test_noise_is_held_over_its_sample_time_and_seeded():
    sensor = WrenchSensor(1e-3, noise_power=1e-3, noise_sample_time=5e-3, seed=1, bias=0.5)
    first = np.array([sensor.measure(np.zeros(1)).wrench[0] for _ in range(50)])
    assert np.all(first.reshape(10, 5) == first.reshape(10, 5)[:, :1])
    assert np.var(first - 0.5) > 0.01  # variance 0.2 per held value
    sensor.reset()
    again = np.array([sensor.measure(np.zeros(1)).wrench[0] for _ in range(50)])
    np.testing.assert_array_equal(first, again)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"delay": 1.5e-3},
        {"noise_power": -1.0},
        {"noise_sample_time": 2.5e-3},
        {"noise_power": 1e-3, "provide_rate": True},
    ],
)
def test_bad_sensor_settings_raise(kwargs):
    with pytest.raises(InvalidParameterError):
        WrenchSensor(1e-3, **kwargs)


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.002, 0.004])
def test_the_arm_sensor_lags_the_true_contact_force_by_its_delay_and_no_more(delay):
    """On the arm in contact the measured normal force matches the simulator's true force of
    exactly delay / dt samples back best: nothing else in the simulation adds delay."""
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    spec = load_scenario(
        "table_press",
        [f"sensor.delay={delay}", "duration=5.0", "metrics.contact_window=[4.5, 5.0]"],
    )
    log = run_scenario(spec).log
    measured, true = log["f_contact"][:, 2], log["f_contact_true"][:, 2]
    assert true.max() > 5.0  # in contact
    errors = [np.sqrt(np.mean((measured[s:] - true[: len(true) - s]) ** 2)) for s in range(7)]
    assert int(np.argmin(errors)) == round(delay / spec.dt)
