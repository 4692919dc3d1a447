"""Gains: validation and the damping-ratio construction."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.exceptions import DimensionError, InvalidParameterError, UnifiedICError
from unified_ic.gains import PositionLoopGains, TargetImpedance, damping_for_ratio


def test_scalar_diagonal_and_full_forms():
    target = TargetImpedance(2.0, [1.0, 2.0, 3.0], np.diag([4.0, 5.0, 6.0]))
    assert target.dimension == 3
    np.testing.assert_array_equal(target.inertia, 2.0 * np.eye(3))
    np.testing.assert_array_equal(target.damping, np.diag([1.0, 2.0, 3.0]))


def test_damping_ratio_closed_form_in_one_dimension():
    target = TargetImpedance.with_damping_ratio(0.8, 100.0, 0.7)
    assert target.damping[0, 0] == pytest.approx(2 * 0.7 * np.sqrt(100.0 * 0.8), rel=1e-12)


def test_damping_ratio_matrix_gives_that_ratio_on_every_mode(rng):
    a = rng.normal(size=(3, 3))
    inertia = a @ a.T + 3 * np.eye(3)
    b = rng.normal(size=(3, 3))
    stiffness = b @ b.T + np.eye(3)
    damping = damping_for_ratio(inertia, stiffness, 0.3)
    # modes of M^-1/2 K M^-1/2: the damping in modal coordinates is 2 zeta omega
    w, v = np.linalg.eigh(inertia)
    root_inv = v @ np.diag(w**-0.5) @ v.T
    omega_sq, modes = np.linalg.eigh(root_inv @ stiffness @ root_inv)
    modal_damping = modes.T @ root_inv @ damping @ root_inv @ modes
    np.testing.assert_allclose(modal_damping, np.diag(2 * 0.3 * np.sqrt(omega_sq)), atol=1e-10)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"inertia": -1.0, "damping": 1.0, "stiffness": 1.0}, "M_d"),
        ({"inertia": 1.0, "damping": -1.0, "stiffness": 1.0}, "D_d"),
        ({"inertia": 1.0, "damping": 1.0, "stiffness": float("nan")}, "K_d"),
        ({"inertia": [[1.0, 2.0], [0.0, 1.0]], "damping": 1.0, "stiffness": 1.0}, "M_d"),
    ],
)
def test_bad_target_values_name_the_gain(kwargs, name):
    with pytest.raises(InvalidParameterError) as info:
        TargetImpedance(**kwargs)
    assert info.value.name == name
    assert name in str(info.value) and "expected" in str(info.value)
    assert isinstance(info.value, ValueError) and isinstance(info.value, UnifiedICError)


def test_position_gains_need_positive_stiffness_and_matching_shapes():
    with pytest.raises(InvalidParameterError, match="K_p"):
        PositionLoopGains(0.0, 1.0)
    with pytest.raises(DimensionError, match="K_v"):
        PositionLoopGains([1.0, 2.0], [1.0, 2.0, 3.0])


def test_gain_matrices_cannot_be_changed_behind_the_validation():
    target = TargetImpedance(1.0, 2.0, 3.0)
    with pytest.raises(ValueError, match="read-only"):
        target.stiffness[0, 0] = -1.0
    gains = PositionLoopGains(1e5, 600.0)
    with pytest.raises(ValueError, match="read-only"):
        gains.stiffness[0, 0] = -1.0


def test_errors_survive_pickling_across_processes():
    """Sweeps run in worker processes: their errors must come back intact."""
    import pickle

    from unified_ic.exceptions import DimensionError, UnknownNameError
    from unified_ic.robots.settings import SettingsFileError

    for error in (
        InvalidParameterError("n", 1.5, "0 <= n <= 1"),
        DimensionError("q", (3,), "(7,)"),
        UnknownNameError("robot", "ur7", ["panda", "ur5"]),
        SettingsFileError("robots/x.toml", "is not valid TOML"),
    ):
        copy = pickle.loads(pickle.dumps(error))
        assert type(copy) is type(error) and str(copy) == str(error)
