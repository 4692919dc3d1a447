"""Shared fixtures: the case-study parameters and controller factories."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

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
    kwargs.setdefault("handover_time", 0.0)  # the paper's switch back unless a test asks
    return HybridController(impedance, admittance, delta, n, **kwargs)


#: A short table press (3 s: rest, down into the table, hold): the sweeps' test scenario.
QUICK_MOTION = """waypoints = [
    { time = 0.0, position = [0.0, 0.0, 0.0] },
    { time = 0.3, position = [0.0, 0.0, 0.0] },
    { time = 1.3, position = [0.0, 0.0, -0.09] },
    { time = 3.0, position = [0.0, 0.0, -0.09] },
]
"""


@pytest.fixture(scope="session")
def quick_press(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The path of a 3 s version of scenarios/table_press.toml."""
    from unified_ic.scenarios.library import scenario_path

    text = scenario_path("table_press").read_text()
    start = text.index("waypoints = [")
    end = text.index("\n]\n", start) + 3
    text = text[:start] + QUICK_MOTION + text[end:]
    text = text.replace("duration = 8.0", "duration = 3.0")
    text = text.replace("free_window = [2.0, 2.5]", "free_window = [0.1, 0.3]")
    text = text.replace("contact_window = [5.0, 6.5]", "contact_window = [2.0, 3.0]")
    path = tmp_path_factory.mktemp("scenarios") / "quick_press.toml"
    path.write_text(text)
    return str(path)


@pytest.fixture
def unwritable():
    """``unwritable(path)``: a context manager in which the folder or file ``path`` refuses
    writes (a new entry in a folder, an append to a file). For a user its permission bits do;
    root ignores them, so for root ``chattr +i`` (immutable) does, and the test is skipped
    where that is not possible. Undone at the end."""
    import contextlib
    import shutil
    import subprocess

    @contextlib.contextmanager
    def refusing(path: Path):
        chattr = shutil.which("chattr")
        if os.geteuid() != 0:
            mode = path.stat().st_mode & 0o777
            path.chmod(mode & ~0o222)
            undo = lambda: path.chmod(mode)  # noqa: E731
        else:
            done = chattr and subprocess.run([chattr, "+i", str(path)], capture_output=True)
            if not done or done.returncode != 0:
                pytest.skip("running as root, where only chattr +i makes a path unwritable")
            undo = lambda: subprocess.run([chattr, "-i", str(path)], check=True)  # noqa: E731
        try:
            try:  # it must bite, or the test proves nothing
                if path.is_dir():
                    (path / ".probe").touch()
                    (path / ".probe").unlink()
                else:
                    os.close(os.open(path, os.O_WRONLY | os.O_APPEND))
            except OSError:
                pass
            else:
                pytest.skip(f"{path} can still be written")
            yield path
        finally:
            undo()

    return refusing
