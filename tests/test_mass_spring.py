"""The 1-DoF plant: exact integration, stick-slip friction, convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from unified_ic.exceptions import InvalidParameterError
from unified_ic.plants import MassSpringPlant, propagate_linear
from unified_ic.plants.mass_spring import first_velocity_zero


@pytest.mark.parametrize(
    ("mass", "damping", "stiffness"),
    [
        (1.0, 1.0, 300.0),
        (0.5, 80.0, 100.0),
        (1.0, 20.0, 100.0),
        (2.0, 3.0, 0.0),
        (1.0, 0.0, 0.0),
        (1.0, 0.0, 3e4),
    ],
)
def test_propagate_linear_matches_an_ode_solver(mass, damping, stiffness):
    """Under-, over- and critically damped (c^2 = 4 k m for the third), and k = 0 branches."""
    force, x0, v0, tau = 2.5, 0.1, -0.3, 0.037
    sol = scipy.integrate.solve_ivp(
        lambda t, y: [y[1], (force - damping * y[1] - stiffness * y[0]) / mass],
        (0, tau),
        [x0, v0],
        rtol=1e-12,
        atol=1e-14,
        method="DOP853",
    )
    x, v = propagate_linear(x0, v0, tau, mass, damping, stiffness, force)
    assert x == pytest.approx(sol.y[0, -1], rel=1e-9, abs=1e-12)
    assert v == pytest.approx(sol.y[1, -1], rel=1e-9, abs=1e-12)


def test_frictionless_plant_is_the_exact_zoh_discretization():
    mass, stiffness, dt = 1.0, 2e4, 1e-3
    plant = MassSpringPlant(mass, stiffness, viscous_friction=1.0, initial_position=0.01, dt=dt)
    a = np.array([[0, 1, 0], [-stiffness / mass, -1.0 / mass, 1.0 / mass], [0, 0, 0]])
    transition = scipy.linalg.expm(a * dt)
    state = np.array([0.01, 0.0])
    rng = np.random.default_rng(3)
    for _ in range(200):
        force = rng.normal() * 50
        plant.step(np.array([force]))
        state = (transition @ np.array([*state, force]))[:2]
    position, velocity = plant.read_state()
    assert position[0] == pytest.approx(state[0], rel=1e-9, abs=1e-13)
    assert velocity[0] == pytest.approx(state[1], rel=1e-9, abs=1e-11)


def test_coulomb_damped_oscillator_closed_form():
    """m x'' + k x = -F_c sign(x'): the amplitude drops by 2 F_c / k every half period
    pi sqrt(m/k), and the mass stops at the first turning point with |x| <= F_c / k."""
    mass, stiffness, coulomb, dt = 1.0, 100.0, 3.0, 1e-3
    plant = MassSpringPlant(mass, stiffness, coulomb_friction=coulomb, initial_position=0.2, dt=dt)
    positions, velocities = [], []
    for _ in range(2000):
        plant.step(np.array([0.0]))
        x, v = plant.read_state()
        positions.append(x[0])
        velocities.append(v[0])
    positions, velocities = np.array(positions), np.array(velocities)
    # turning points 0.2 -> -0.14 -> 0.08 -> -0.02, then stuck (|-0.02| <= 0.03)
    assert positions[-1] == pytest.approx(-0.02, abs=1e-12)
    assert velocities[-1] == 0.0
    half_period = math.pi * math.sqrt(mass / stiffness)
    stop_index = np.flatnonzero(velocities != 0.0)[-1] + 1
    assert (stop_index + 1) * dt == pytest.approx(3 * half_period, abs=dt)
    extrema = positions[np.flatnonzero(np.diff(np.sign(velocities)) != 0)]
    assert extrema[0] == pytest.approx(-0.14, abs=2e-4)
    assert extrema[1] == pytest.approx(0.08, abs=2e-4)


def test_stiction_holds_below_and_slips_above_the_coulomb_level():
    plant = MassSpringPlant(1.0, 0.0, coulomb_friction=3.0)
    for _ in range(100):
        plant.step(np.array([2.9]))
    assert plant.read_state()[0][0] == 0.0
    plant = MassSpringPlant(1.0, 0.0, coulomb_friction=3.0)
    plant.step(np.array([4.0]))
    x, v = plant.read_state()
    assert v[0] == pytest.approx(1.0 * 1e-3, rel=1e-9)  # a = (F - F_c) / m = 1 m/s^2
    assert x[0] == pytest.approx(0.5e-6, rel=1e-9)


def _varying_run(substeps, coulomb=3.0):
    plant = MassSpringPlant(
        1.0,
        lambda t: 2500.0 * (1.0 + 0.8 * math.sin(7.0 * t)),
        viscous_friction=1.0,
        coulomb_friction=coulomb,
        substeps=substeps,
    )
    rng = np.random.default_rng(11)
    for force in 100.0 + 50.0 * rng.standard_normal(500):
        plant.step(np.array([force]))
    return plant.read_state()[0][0]


@pytest.mark.slow
def test_time_varying_stiffness_converges_at_second_order():
    """k_e frozen at each piece's midpoint: halving the piece divides the error by about 4."""
    reference = _varying_run(128, coulomb=0.0)
    errors = np.array([abs(_varying_run(s, coulomb=0.0) - reference) for s in (1, 2, 4, 8)])
    ratios = errors[:-1] / errors[1:]
    assert np.all(ratios > 3.0) and np.all(ratios < 5.0), ratios


def test_one_substep_is_already_converged_with_stick_slip():
    reference = _varying_run(64)
    assert abs(_varying_run(1) - reference) < 1e-5 * abs(reference)


def test_bad_plant_values_raise():
    with pytest.raises(InvalidParameterError, match="k_e"):
        MassSpringPlant(1.0, -5.0)
    with pytest.raises(InvalidParameterError, match="mass"):
        MassSpringPlant(0.0, 5.0)
    with pytest.raises(InvalidParameterError, match="F_c"):
        MassSpringPlant(1.0, 5.0, coulomb_friction=-1.0)
    plant = MassSpringPlant(1.0, lambda t: -1.0 if t > 0.0005 else 1.0)
    with pytest.raises(InvalidParameterError, match="k_e"):
        plant.step(np.array([0.0]))


@pytest.mark.parametrize(
    ("damping", "stiffness"),
    [(1.0, 300.0), (80.0, 100.0), (20.0, 100.0), (3.0, 0.0), (0.0, 0.0), (0.0, 3e4), (1.0, 1e-9)],
)
def test_first_velocity_zero_matches_a_bracketed_search(rng, damping, stiffness):
    """Under-, over- and critically damped, k = 0 and tiny k: the closed-form first zero of
    the velocity agrees with a grid search refined by bisection on the exact solution."""
    mass, horizon = 1.0, 2.0
    grid = np.linspace(0.0, horizon, 801)[1:]
    for _ in range(20):
        x0, v0, force = rng.normal(), rng.normal(), 5 * rng.normal()
        if rng.uniform() < 0.2:
            v0 = 0.0

        def velocity(t, x0=x0, v0=v0, force=force):
            return propagate_linear(x0, v0, t, mass, damping, stiffness, force)[1]

        zero = first_velocity_zero(x0, v0, mass, damping, stiffness, force)
        start = np.sign(v0) if v0 != 0.0 else np.sign(velocity(1e-9))
        changed = [t for t in grid if np.sign(velocity(t)) not in (start, 0.0)]
        if not changed:
            assert zero >= horizon - grid[0], (zero, x0, v0, force)
            continue
        high = changed[0]
        low = max(high - grid[0], 0.0)
        for _ in range(60):
            middle = 0.5 * (low + high)
            low, high = (middle, high) if np.sign(velocity(middle)) == start else (low, middle)
        assert zero == pytest.approx(high, abs=1e-9 * max(1.0, high))


def test_tiny_stiffness_keeps_full_precision():
    """k tau^2 / m far below machine precision: the closed form would cancel all digits."""
    for stiffness in (1e-12, 1e-9, 1e-6):
        x, v = propagate_linear(0.0, 0.0, 1e-3, 1.0, 0.0, stiffness, 3.0)
        assert x == pytest.approx(1.5e-6, rel=1e-9)
        assert v == pytest.approx(3e-3, rel=1e-9)


def test_a_stiff_spring_costs_one_event_per_half_period_then_sticks(monkeypatch):
    """The work of a sample is its stick-slip events (each one solve for the next zero of
    the velocity): one per half period of the spring the sample holds, plus one for the end
    of the sample, whatever the stiffness. Coulomb friction takes 2 F_c / k_e of the
    amplitude each half period, so a spring 1e6 times stiffer sticks within a bounded number
    of samples and costs nothing after."""
    import unified_ic.plants.mass_spring as mass_spring

    events: list[int] = []

    def counted(*args):
        events[-1] += 1
        return first_velocity_zero(*args)

    monkeypatch.setattr(mass_spring, "first_velocity_zero", counted)
    friction, start = 3.0, 1e-6
    for stiffness in (1e3, 1e9):
        plant = MassSpringPlant(1.0, stiffness, coulomb_friction=friction, initial_position=start)
        per_sample = []
        for _ in range(300):
            events.append(0)
            plant.step(np.array([1.0]))
            per_sample.append(events[-1])
        assert plant.read_state()[1][0] == 0.0  # stuck at the end
        half_periods = plant.dt * math.sqrt(stiffness / plant.mass) / math.pi  # per sample
        assert max(per_sample) <= half_periods + 2
        # the half periods until the spring force is within the friction, over a sample's
        slipping = math.ceil(stiffness * start / (2 * friction) / max(half_periods, 1.0)) + 1
        assert sum(per_sample[slipping:]) == 0, (stiffness, per_sample[: slipping + 3])
        assert stiffness < 1e6 or per_sample[0] >= math.floor(half_periods)  # it does ring
