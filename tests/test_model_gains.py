"""The gains derived from an arm's model (unified_ic.controllers.model_gains) and the scenario
keys that ask for them ("auto"): closed forms, and the shipped arms' gains unchanged."""

from __future__ import annotations

import math

import numpy as np
import pytest

from unified_ic.controllers.model_gains import (
    MODE_LIMIT,
    fastest_mode,
    limited_nullspace_gains,
    limited_stiffness,
    nullspace_inertia,
    sampled_mode_limit,
)
from unified_ic.exceptions import InvalidParameterError
from unified_ic.models import load_robot
from unified_ic.robots import available_robots
from unified_ic.scenarios import load_scenario
from unified_ic.scenarios.controller_section import NOMINAL_NULLSPACE, NOMINAL_STIFFNESS
from unified_ic.scenarios.derived_gains import impedance_stiffness, nullspace_gains

DT = 1e-3


def _sampled_pd_radius(omega_dt: float, ratio: float) -> float:
    """The spectral radius of the 1-D sampled mode: the force from the state at the start of
    the sample, semi-implicit Euler, in (e, dt v)."""
    a, b = 2.0 * ratio * omega_dt, omega_dt**2
    step = np.array([[1.0 - b, 1.0 - a], [-b, 1.0 - a]])
    return float(np.abs(np.linalg.eigvals(step)).max())


@pytest.mark.parametrize("ratio", [0.3, 0.7, 1.0])
def test_the_sampled_mode_limit_is_where_the_sampled_pd_loses_stability(ratio):
    limit = sampled_mode_limit(ratio)
    assert _sampled_pd_radius(0.999 * limit, ratio) < 1.0 < _sampled_pd_radius(1.001 * limit, ratio)
    assert sampled_mode_limit(0.7) == pytest.approx(2.0 * (math.sqrt(1.49) - 0.7))
    assert _sampled_pd_radius(MODE_LIMIT, 0.7) < 0.9  # the derived gains' margin


def test_the_fastest_mode_of_a_diagonal_system_is_its_largest_frequency():
    inertia = np.diag([2.0, 2.0, 2.0, 1e-5, 2e-5, 4e-5])
    stiffness = np.diag(NOMINAL_STIFFNESS)
    omega, direction = fastest_mode(inertia, stiffness)
    assert omega == pytest.approx(math.sqrt(30.0 / 1e-5))
    np.testing.assert_allclose(np.abs(direction), np.eye(6)[3], atol=1e-12)


def test_auto_rotational_stiffness_is_lowered_to_the_mode_limit_only_where_needed():
    """On a light wrist (1e-5 kg m^2 about one axis) the three rotational entries are scaled
    by one factor until the fastest mode is 0.5 rad per sample: 0.25 / dt^2 * 1e-5 = 2.5 N m/rad
    about that axis; the translation keeps its 800 N/m; a heavy arm keeps every 30."""
    derived = [False] * 3 + [True] * 3
    light = np.diag([2.0, 2.0, 2.0, 1e-5, 2e-5, 4e-5])
    gains = limited_stiffness(light, NOMINAL_STIFFNESS, derived, DT)
    assert gains[:3] == NOMINAL_STIFFNESS[:3]
    np.testing.assert_allclose(gains[3:], [2.5] * 3, rtol=1e-9)
    assert fastest_mode(light, np.diag(gains))[0] * DT == pytest.approx(MODE_LIMIT, rel=1e-9)
    heavy = np.diag([2.0, 2.0, 2.0, 0.01, 0.01, 0.01])
    assert limited_stiffness(heavy, NOMINAL_STIFFNESS, derived, DT) == NOMINAL_STIFFNESS
    assert limited_stiffness(light, NOMINAL_STIFFNESS, [False] * 6, DT) == NOMINAL_STIFFNESS


def test_the_null_space_gains_are_capped_by_the_null_space_inertia():
    """J = [I_6 0]: the null space is the 7th joint alone, its inertia M_77; K_n <= (0.5/dt)^2
    M_77, D_n <= 2 * 0.7 * (0.5/dt) M_77; an arm without a null space keeps the nominal."""
    jacobian = np.hstack([np.eye(6), np.zeros((6, 1))])
    mass = np.diag([1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 1e-5])
    assert nullspace_inertia(mass, jacobian) == pytest.approx(1e-5)
    stiffness, damping = limited_nullspace_gains(mass, jacobian, *NOMINAL_NULLSPACE, DT)
    assert stiffness == pytest.approx(2.5e5 * 1e-5)
    assert damping == pytest.approx(700.0 * 1e-5)
    heavy = mass.copy()
    heavy[6, 6] = 0.2
    assert limited_nullspace_gains(heavy, jacobian, *NOMINAL_NULLSPACE, DT) == NOMINAL_NULLSPACE
    square = np.eye(6)
    assert nullspace_inertia(np.eye(6), square) is None
    assert limited_nullspace_gains(np.eye(6), square, 10.0, 1.0, DT) == (10.0, 1.0)


@pytest.mark.parametrize("robot", available_robots())
def test_auto_gains_are_the_old_constants_on_every_shipped_arm(robot):
    """The scenarios' "auto" keeps the shipped arms' results: K_d = (800, 800, 800, 30, 30, 30)
    and the null-space (10, 1), as before "auto" existed."""
    spec = load_scenario("table_press", [f"robot.name={robot}"])
    assert spec.controller.impedance_stiffness[3:] == ("auto",) * 3
    assert spec.controller.nullspace_stiffness == spec.controller.nullspace_damping == "auto"
    model = load_robot(robot)
    assert impedance_stiffness(spec, model) == NOMINAL_STIFFNESS
    assert nullspace_gains(spec, model) == NOMINAL_NULLSPACE


def test_a_number_where_auto_may_stand_is_kept_as_given():
    spec = load_scenario(
        "table_press",
        ["controller.impedance.stiffness=[700, 700, 700, 20, 'auto', 25]",
         "controller.nullspace.stiffness=4", "controller.nullspace.damping=auto"],
    )  # fmt: skip
    model = load_robot("panda")
    assert impedance_stiffness(spec, model) == (700.0, 700.0, 700.0, 20.0, 30.0, 25.0)
    assert nullspace_gains(spec, model) == (4.0, 1.0)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("controller.impedance.stiffness=[800, 800, 'auto', 30, 30, 30]",
         r"controller\.impedance\.stiffness = .*the last three, the rotational ones, may be"),
        ("controller.impedance.stiffness=[800, 800, 800, -1, 30, 30]", "6 numbers >= 0"),
        ("controller.impedance.stiffness=[800, 800, 800, 'soft', 30, 30]", "6 numbers >= 0"),
        ("controller.impedance.stiffness=[800, 800, 800, 30, 30]", "6 numbers >= 0"),
        ("controller.impedance.stiffness=[800, 800, 800, 2e7, 30, 30]", "0 <= value <= 1e"),
        ("controller.nullspace.damping=automatic", r'expected "auto" or a number >= 0'),
        ("controller.nullspace.stiffness=-2", r'expected "auto" or a number >= 0|>= 0'),
    ],
)  # fmt: skip
def test_a_bad_auto_key_is_named_in_one_line(override, message):
    with pytest.raises(InvalidParameterError, match=message) as caught:
        load_scenario("table_press", [override])
    assert "\n" not in str(caught.value)
