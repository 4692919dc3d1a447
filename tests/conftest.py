"""Shared fixtures: the case-study parameters and controller factories."""

from __future__ import annotations

import os
import tempfile

import numpy as np
import pytest

from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.controllers import (
    AdmittanceController,
    HybridController,
    ImpedanceController,
)
from unified_ic.gains import PositionLoopGains, TargetImpedance


def pytest_configure(config: pytest.Config) -> None:
    """Kernels of the executed notebooks (and Meshcat) keep their files in a temporary
    folder, not in the user's home."""
    scratch = tempfile.mkdtemp(prefix="unified-ic-tests-")
    for name in ("JUPYTER_RUNTIME_DIR", "JUPYTER_DATA_DIR", "IPYTHONDIR", "MPLCONFIGDIR"):
        os.environ.setdefault(name, os.path.join(scratch, name.lower()))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The executed notebooks and the real-browser tests are ``slow`` (the full suite runs
    them, ``-m "not slow"`` leaves them out), besides the tests marked so themselves."""
    slow = pytest.mark.slow
    for item in items:
        if item.path.suffix == ".ipynb" or "browser" in getattr(item, "fixturenames", ()):
            item.add_marker(slow)


@pytest.fixture
def nominal() -> CaseStudyParameters:
    """The ideal model of the stability analysis (m_hat = m = 1 kg, M_d = m_hat)."""
    return NOMINAL.nominal()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20081)


def make_hybrid(params: CaseStudyParameters, dt: float, delta: float, n, **kwargs):
    """A hybrid controller for the case-study gains at sampling period ``dt``."""
    target = TargetImpedance(params.desired_inertia, params.desired_damping, params.K_d)
    impedance = ImpedanceController(target, dt)
    admittance = AdmittanceController(
        target, PositionLoopGains(params.k_p, params.position_damping), dt
    )
    return HybridController(impedance, admittance, delta, n, **kwargs)
