"""The repository's promises: the README's commands are the ones CI runs."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _quickstart_commands() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Quickstart", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.+?)\n```", section)


def test_readme_quickstart_has_two_commands_install_run_and_test():
    commands = _quickstart_commands()
    assert len(commands) == 2
    assert "pip install ." in commands[0] and "unified-ic run" in commands[0]
    assert 'pip install -e ".[test]"' in commands[1] and "pytest" in commands[1]


def test_ci_runs_the_readme_commands_verbatim_and_in_order():
    """The main job first, then the test command, in the same .venv: the sequence a new user
    runs (an editable install over a regular one that has already run)."""
    ci_lines = (ROOT / ".ci" / "run").read_text().splitlines()
    main_job, test_command = _quickstart_commands()
    assert main_job in ci_lines and test_command in ci_lines
    assert ci_lines.index(main_job) < ci_lines.index(test_command)


def test_figures_of_the_readme_and_docs_exist():
    for document in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", document.read_text())
        if document.name == "README.md":
            assert images
        for image in images:
            assert (document.parent / image).is_file(), (document.name, image)


def test_no_placeholder_is_left_in_the_docs():
    for document in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = document.read_text()
        for marker in ("TABLE_PRESS_", "VARYING_", "SOFT_TABLE", "WIPE_TABLE", "ARM_FACTS",
                       "SPEED_TABLE"):  # fmt: skip
            assert marker not in text, (document.name, marker)


def test_every_package_is_listed_in_pyproject():
    import tomllib

    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(setuptools["packages"])
    folders = {path.parent for path in (ROOT / "unified_ic").rglob("*.py")}
    folders = {folder for folder in folders if "__pycache__" not in folder.parts}
    missing_init = [str(folder) for folder in folders if not (folder / "__init__.py").is_file()]
    assert not missing_init, missing_init  # a folder without it is left out of the wheel
    found = {".".join(folder.relative_to(ROOT).parts) for folder in folders}
    assert found <= listed, found - listed
    # the data folders ship inside the wheel under the names unified_ic.data looks up
    assert setuptools["package-dir"] == {
        "unified_ic.robot_files": "robots",
        "unified_ic.scenario_files": "scenarios",
    }
    assert {"unified_ic.robot_files", "unified_ic.scenario_files"} <= listed


def test_notebooks_are_stored_without_outputs():
    import json

    notebooks = sorted((ROOT / "notebooks").glob("*.ipynb"))
    assert len(notebooks) >= 3
    for path in notebooks:
        for cell in json.loads(path.read_text())["cells"]:
            if cell["cell_type"] == "code":
                assert cell.get("outputs") == [] and cell.get("execution_count") is None, path.name


def test_the_public_api_resolves_and_loads_the_arm_stack_lazily():
    import subprocess
    import sys

    code = (
        "import sys, unified_ic, unified_ic.scenarios as s\n"
        "heavy = [m for m in ('pybullet', 'meshcat', 'mujoco') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
        "for module in (unified_ic, s):\n"
        "    missing = [n for n in module.__all__ if not hasattr(module, n)]\n"
        "    assert not missing, missing\n"
        "assert 'pybullet' in sys.modules\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_help_and_list_import_none_of_the_heavy_dependencies():
    """``unified-ic --help`` and ``unified-ic list`` answer without SciPy, Numba, Pinocchio,
    PyBullet, Meshcat or matplotlib (the package and the command line load them lazily)."""
    import subprocess
    import sys

    code = (
        "import contextlib, io, sys\n"
        "from unified_ic.cli import main\n"
        "for argv in (['--help'], ['list'], ['run', '--help']):\n"
        "    with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        "        main(argv)\n"
        "    assert out.getvalue(), argv\n"
        "heavy = ('scipy', 'numba', 'pinocchio', 'pybullet', 'meshcat', 'matplotlib', 'mujoco',\n"
        "         'trimesh')\n"
        "loaded = [m for m in heavy if m in sys.modules]\n"
        "assert not loaded, loaded\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_docs_cli_names_every_command_and_every_option():
    """docs/cli.md is the reference of the command line: every subcommand and each of its
    long options appears in it (an option added without its documentation fails here)."""
    import argparse

    from unified_ic.cli import build_parser

    doc = (ROOT / "docs" / "cli.md").read_text()
    subparsers = next(
        a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)
    )
    missing = [
        f"{name} {option}"
        for name, parser in subparsers.choices.items()
        for option in [name]
        + [o for a in parser._actions for o in a.option_strings if o.startswith("--")]
        if option != "--help" and option not in doc
    ]
    assert not missing, missing


def test_the_readme_python_example_runs_and_presses_with_the_force_hookes_law_predicts(
    tmp_path,
):
    """The README's example, executed as a user would paste it: the controller in one's own
    loop presses the probe into the table; the printed force and depth obey the contact's
    spring (k = 5e4 N/m at rest, so force = k * depth) and the impedance's K_d z-stiffness
    bounds the force (800 N/m times the 1.5 cm commanded penetration); with the handover its
    largest torque step stays under 1 N m (the Panda's rate limit is 1 N m a sample), and
    the 40 N safety limit does not trip."""
    import subprocess
    import sys

    readme = (ROOT / "README.md").read_text()
    (example,) = re.findall(r"```python\n(.+?)\n```", readme, re.S)
    result = subprocess.run(
        [sys.executable, "-c", example], capture_output=True, text=True, cwd=tmp_path,
        timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    match = re.search(r"contact force ([\d.]+) N at ([\d.]+) mm depth", result.stdout)
    assert match, result.stdout
    force, depth = float(match[1]), float(match[2]) * 1e-3
    assert 0.0 < force < 800.0 * 0.015
    assert force == pytest.approx(5e4 * depth, rel=0.05)
    match = re.search(r"largest torque step ([\d.]+) N m, safe stop: None", result.stdout)
    assert match, result.stdout
    assert 0.05 < float(match[1]) < 1.0


def test_the_extending_guide_s_law_registers_and_runs(tmp_path):
    """docs/extending.md's example, run as pasted: a new kind from one registration, its own
    setting parsed from the override, run stable on table_press (named in the summary) and on
    the case study's 1-DoF mass, and offered to the linear analysis."""
    import subprocess
    import sys

    guide = (ROOT / "docs" / "extending.md").read_text()
    (example,) = re.findall(r"```python\n(.+?)\n```", guide, re.S)
    result = subprocess.run(
        [sys.executable, "-c", example], capture_output=True, text=True, cwd=tmp_path,
        timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    # stable on the arm and on the 1-DoF mass, and offered to the analysis
    assert result.stdout.split() == ["damped", "True", "True", "True"]


LIGHT_SCENARIO_MODULES = (
    "kinds", "keys", "schema", "spec", "library", "metrics", "motion", "checks", "fault_keys",
    "ringing", "controller_section", "builtin_kinds", "values", "torque_metrics",
)  # fmt: skip


@pytest.mark.parametrize("module", LIGHT_SCENARIO_MODULES)
def test_each_light_scenario_module_imports_on_its_own(module):
    """Imported first, in a fresh process (an import cycle shows only in some orders)."""
    import subprocess
    import sys

    name = f"unified_ic.scenarios.{module}"
    result = subprocess.run([sys.executable, "-c", f"import {name}"], capture_output=True,
                            text=True)  # fmt: skip
    assert result.returncode == 0, result.stderr


def test_the_house_keeps_its_limits():
    """No module of the package over 300 lines and no function over 80 (issue 25's house;
    `farm-studio look` draws the rest: no import circle, no arrow running up)."""
    import ast

    modules, functions = {}, {}
    for path in sorted((ROOT / "unified_ic").rglob("*.py")):
        text = path.read_text()
        name = str(path.relative_to(ROOT))
        modules[name] = len(text.splitlines())
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                assert node.end_lineno is not None
                functions[f"{name}:{node.name}"] = node.end_lineno - node.lineno + 1
    assert len(modules) > 100  # the whole package was read
    assert max(modules.values()) <= 300, {k: v for k, v in modules.items() if v > 300}
    assert max(functions.values()) <= 80, {k: v for k, v in functions.items() if v > 80}
