"""Batched stability maps and the findings of Section IV-B (Figs. 5 and 6)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from unified_ic.analysis import monodromy_batch, spectral_radius_batch
from unified_ic.casestudy.stability import case_study_map, case_study_system
from unified_ic.exceptions import InvalidParameterError


def test_batched_map_equals_per_point_computation(rng):
    deltas = [0.002, 0.01, 0.02]
    ns = np.linspace(0, 1, 11)
    stiffnesses = np.logspace(2, 6, 9)
    smap = case_study_map(deltas, ns, stiffnesses)
    for _ in range(40):
        i, j, k = rng.integers(3), rng.integers(11), rng.integers(9)
        expected = case_study_system(stiffnesses[k]).spectral_radius(ns[j], deltas[i])
        assert smap.spectral_radius[i, j, k] == pytest.approx(expected, rel=1e-9)


def test_batched_monodromy_equals_scipy_expm():
    system = case_study_system(2.5e4)
    ns = np.array([0.0, 0.3, 0.65, 1.0])
    batch = monodromy_batch(system, ns, 0.015)
    for index, n in enumerate(ns):
        np.testing.assert_allclose(batch[index], system.monodromy(n, 0.015), rtol=1e-9, atol=1e-12)


def test_closed_form_spectral_radius_of_2x2(rng):
    matrices = rng.normal(size=(200, 2, 2))
    expected = np.max(np.abs(np.linalg.eigvals(matrices)), axis=-1)
    np.testing.assert_allclose(spectral_radius_batch(matrices), expected, rtol=1e-12)


@pytest.fixture(scope="module")
def fig5_map():
    return case_study_map(
        [0.001, 0.002, 0.005, 0.01, 0.02], np.linspace(0, 1, 51), np.logspace(3, 6, 240)
    )


def test_smaller_delta_gives_larger_stable_region(fig5_map):
    fractions = [fig5_map.stable[i].mean() for i in range(len(fig5_map.deltas))]
    assert all(a > b for a, b in itertools.pairwise(fractions)), fractions


def test_periodic_reset_at_n1_is_more_stable_than_plain_admittance(fig5_map):
    border_at_n1 = fig5_map.first_unstable_stiffness()[:, -1]
    assert np.all(border_at_n1 > fig5_map.admittance_limit)
    # and the smaller delta, the more the reset helps
    assert np.all(np.diff(border_at_n1) < 0)


def test_n1_border_tends_to_plain_admittance_for_large_delta():
    smap = case_study_map([0.05, 0.5], np.array([1.0]), np.logspace(3.9, 4.2, 600))
    border = smap.first_unstable_stiffness()[:, 0]
    gaps = (border - smap.admittance_limit) / smap.admittance_limit
    assert gaps[1] < gaps[0] and gaps[1] < 0.01


def test_plain_admittance_limit_is_where_A_a_loses_hurwitz():
    smap = case_study_map([0.02], [0.5], np.logspace(3, 5, 7))
    limit = smap.admittance_limit
    assert case_study_system(limit * (1 - 1e-6)).admittance_is_stable()
    assert not case_study_system(limit * (1 + 1e-6)).admittance_is_stable()


def test_bad_grid_values_raise():
    with pytest.raises(InvalidParameterError, match="n"):
        case_study_map([0.02], [0.5, 1.2])
    with pytest.raises(InvalidParameterError, match="delta"):
        case_study_map([0.0])
