"""The README's two commands in their order, as a new user runs them: a regular install that
runs the package (and so caches its compiled kernels), then an editable install over it.

Nothing the package writes at run time may land in its installed folder: a file there that
pip does not own survives the reinstall and turns ``site-packages/unified_ic`` into a
namespace package that shadows the editable install for every process started outside the
checkout. This test installs into a throw-away environment that reuses this one's
dependencies (a ``.pth`` line), so only the project itself is built and installed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_SKIP = shutil.ignore_patterns(
    ".venv", ".git", "results", "build", "dist", "*.egg-info", "__pycache__", ".*_cache"
)
_COMPILE_ONE = (
    "import numpy as np, unified_ic\n"
    "from unified_ic import kernels\n"
    "kernels.saturate(np.array([3.0]), np.zeros(1), False, np.ones((2, 1)))\n"
    "print(unified_ic.__file__)\n"
)


def _run(command: list[str], cwd: Path, env: dict[str, str]) -> str:
    result = subprocess.run(
        command, cwd=cwd, env=env, capture_output=True, text=True, timeout=600, check=False
    )
    assert result.returncode == 0, f"{command}:\n{result.stdout}\n{result.stderr}"
    return result.stdout


def _record(site: Path) -> set[Path]:
    """The files pip installed for unified-ic, from its RECORD."""
    (info,) = site.glob("unified_ic-*.dist-info")
    lines = (info / "RECORD").read_text().splitlines()
    return {(site / line.split(",")[0]).resolve() for line in lines if line}


@pytest.mark.slow
def test_regular_run_then_editable_reinstall_then_uninstall(tmp_path):
    source = tmp_path / "src"
    shutil.copytree(ROOT, source, ignore=_SKIP)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = str(venv / "bin" / "python")
    site = Path(
        _run(
            [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            tmp_path,
            dict(os.environ),
        ).strip()
    )
    # this environment's dependencies, seen by the new one after its own site-packages, with
    # their .pth hooks (cmeel's adds Pinocchio) but not this environment's unified_ic
    dependencies = Path(np.__file__).parents[1]
    hooks = [
        line
        for pth in sorted(dependencies.glob("*.pth"))
        for line in pth.read_text().splitlines()
        if line.startswith("import ") and "unified_ic" not in line and "distutils" not in line
    ]
    lines = [str(dependencies), *hooks]
    (site / "_unified_ic_test_dependencies.pth").write_text("\n".join(lines) + "\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("UNIFIED_IC_CACHE", "PYTHONPATH")}
    env.update(HOME=str(tmp_path / "home"), XDG_CACHE_HOME="")
    pip = [sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps"]

    _run([*pip, str(source)], tmp_path, env)
    installed = _record(site)
    printed = _run([python, "-c", _COMPILE_ONE], elsewhere, env)
    assert Path(printed.strip()).resolve().parent == site / "unified_ic"
    package_files = {path.resolve() for path in (site / "unified_ic").rglob("*") if path.is_file()}
    assert package_files - installed == set(), "the run wrote into the installed package"
    cache = tmp_path / "home" / ".cache" / "unified_ic" / "numba"
    assert any(cache.rglob("arm.saturate-*.nbi")), "the kernels' cache is not in ~/.cache"

    _run([*pip, "-e", str(source)], tmp_path, env)
    printed = _run([python, "-c", _COMPILE_ONE], elsewhere, env)
    assert Path(printed.strip()).resolve() == source / "unified_ic" / "__init__.py"
    listed = _run([str(venv / "bin" / "unified-ic"), "list"], elsewhere, env)
    assert "table_press" in listed

    _run(
        [sys.executable, "-m", "pip", "--python", python, "uninstall", "-q", "-y", "unified-ic"],
        tmp_path,
        env,
    )
    assert not (site / "unified_ic").exists()
    assert not list(site.glob("unified_ic-*")) and not list(site.glob("__editable__*unified_ic*"))
