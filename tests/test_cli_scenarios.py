"""The scenario commands: list, run, compare."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from unified_ic.cli import main
from unified_ic.cli.scenario_commands import summary_line


def test_list_shows_every_scenario_with_a_description(capsys):
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    names = {line.split()[0] for line in lines}
    assert {"table_press", "soft_pad", "varying_stiffness", "wipe"} <= names
    assert all(len(line.split(maxsplit=1)) == 2 for line in lines)


def test_run_writes_log_summary_and_plots(tmp_path, capsys):
    out = tmp_path / "press"
    assert main(["run", "--quiet", "--json", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["scenario"] == "table_press" and summary["controller"] == "hybrid"
    assert summary["stable"] is True and summary["verdict"] == "stable"  # as printed
    for key in ("free_steady_state_error_m", "contact_force_std_N", "max_contact_force_N",
                "max_torque_jump_at_switch_Nm", "realtime_factor"):  # fmt: skip
        assert isinstance(summary[key], float), key
    files = sorted(p.name for p in out.iterdir())
    assert files == ["contact_force.png", "log.npz", "position_error.png", "scenario.json",
                     "summary.json", "torques.png"]  # fmt: skip
    log = np.load(out / "log.npz")
    for name in ("t", "q", "dq", "tau", "mode", "n", "x_ee", "x0", "f_contact"):
        assert log[name].shape[0] == 8001, name
    assert set(np.unique(log["mode"])) == {0, 1}
    written = json.loads((out / "summary.json").read_text())
    assert written["stable"] is True and written["verdict"] == "stable"


def test_a_diverging_run_is_reported_unstable_and_keeps_its_log(tmp_path, capsys):
    out = tmp_path / "adm"
    assert main(["run", "--quiet", "--json", "--controller", "admittance", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["stable"] is False and summary["diverged"] is True
    log = np.load(out / "log.npz")
    assert 0 < log["t"].shape[0] < 8001 and np.all(np.isfinite(log["q"]))


def test_a_run_that_diverges_at_once_keeps_its_short_log(tmp_path, capsys):
    # an equilibrium 5 m away: the error limit stops the run in its first samples, fewer
    # than the 50 ms window of the oscillation metric
    out = tmp_path / "far"
    far = "motion.waypoints=[{time = 0.0, position = [5.0, 0.0, 0.0]}]"
    assert main(["run", "--quiet", "--json", "--set", far, "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["diverged"] is True and summary["stable"] is False
    log = np.load(out / "log.npz")
    assert 0 < log["t"].shape[0] < 50
    assert summary["diverged_at_s"] == pytest.approx(log["t"][-1])


def test_empty_or_enclosing_output_folders_are_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for out in ("", ".", ".."):
        assert main(["run", "--out", out]) == 2, out
        error = capsys.readouterr().err
        assert len(error.splitlines()) == 1 and "--out" in error
    assert list(tmp_path.iterdir()) == []


#: A patch 2 m beyond the probe's start (the table reaches 0.5 m beyond it): named with its
#: key and the values as given, not those placed in the world.
OFF_THE_TABLE = 'world.table.patches=[{name="p", center=[2.0, 0], size=[0.1, 0.1], stiffness=1e3}]'


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["run", "table_pres"], "table_pres"),
        (["run", "--controller", "pid"], "pid"),
        (["run", "--n", "1.5"], "--n: 1.5"),
        (["run", "--controller", "impedance", "--n", "0.5"], "--n applies only"),
        (["run", "--delta", "0.0105"], "--delta"),
        (["run", "--set", "world.table.stiffnes=1e4"], "stiffnes"),
        (["run", "--set", "world.table.stiffness=-5"], "world.table.stiffness"),
        (["run", "--set", "controller.n"], "KEY=VALUE"),
        (["run", "broken.toml"], "broken.toml"),
        (["run", "--set", "world.dt=1e-9"], "world.dt"),
        (["run", "--set", "duration=1e9"], "duration"),
        (["run", "--set", "world.dt=0.003"], "world.dt = 0.003"),  # the 2 ms sensor delay
        (["run", "--set", "controller.reset_map=sideways"], "sideways"),
        (["run", "--html", "broken.toml/x.html"], "argument --html"),
        (["compare", "--n", "0.2", "7"], "--n: 7"),
        (["compare", "--set", "controller.reset_map=sideways"], "sideways"),
        (["compare", "--delta", "0.0105"], "--delta"),
        (["compare", "--jobs", "0"], "--jobs: 0"),
        (["compare", "--controllers", "impedance", "--n", "0.3"], "--n: not allowed"),
        (["compare", "--controllers", "admittance", "--delta", "0.01"], "--delta: not allowed"),
        (["run", "--set", 'name="../up"'], "name = '../up'"),
        (["run", "--set", 'name=".."'], "name = '..'"),
        (["run", "--set", "metrics.free_window=[0.1001, 0.1009]"], "at least world.dt"),
        (
            ["run", "--set", 'sensor.faults=[{kind="nan", start=100, duration=1}]'],
            "sensor.faults[0] (nan) = [100.0, 101.0] is not allowed",
        ),
        (
            ["run", "--set", 'sensor.faults=[{kind="spike", start=1, duration=1}]'],
            "sensor.faults[0].magnitude",
        ),
        (["run", "folder.toml"], "a folder, not a scenario file"),
        (["run", "--set", OFF_THE_TABLE], "world.table.patches[0] (p) = {'center': (2.0, 0.0)"),
        (["run", "--set", "safety.max_contact_force=0"], "safety.max_contact_force = 0"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_output(tmp_path, monkeypatch, capsys, args,
                                                      fragment):  # fmt: skip
    """In-process (the command line's own entry point, as the console script calls it);
    the test below runs a few of the same cases in a real process."""
    (tmp_path / "broken.toml").write_text("duration = [")
    (tmp_path / "folder.toml").mkdir()
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main([*args, "--out", str(tmp_path / "out")]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and fragment in lines[0], captured.err
    assert captured.out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["run", "--set", "world.table.stiffness=-5"], "world.table.stiffness"),
        (["compare", "--controllers", "admittance", "--delta", "0.01"], "--delta: not allowed"),
    ],
)
def test_bad_input_in_a_real_process_exits_2_with_one_line(tmp_path, args, fragment):
    result = subprocess.run(
        [sys.executable, "-m", "unified_ic", *args, "--out", str(tmp_path / "out")],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert result.returncode == 2, result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in result.stderr
    assert result.stdout == "" and list(tmp_path.iterdir()) == []


def test_summary_line_says_n_a_for_missing_and_non_finite_metrics():
    line = summary_line({"free_steady_state_error_m": float("nan"), "realtime_factor": 2.0,
                         "max_contact_force_N": float("inf"), "diverged": True})  # fmt: skip
    assert "free-motion error n/a" in line and "max n/a" in line and "2x real time" in line
    assert "nan" not in line and "inf" not in line


def test_summary_line_says_what_the_sensor_monitor_saw():
    """A run whose sensor failed printed the same line as one whose sensor did not."""
    base = {"diverged": False, "stable": True, "in_contact": True}
    clean = summary_line({**base, "sensor_bad_samples": 0})
    assert "sensor" not in clean
    line = summary_line({**base, "sensor_bad_samples": 10, "sensor_implausible_samples": 10,
                         "sensor_fallback_time_s": 0.054, "first_sensor_fault_s": 5.0})  # fmt: skip
    assert line.endswith(
        "; sensor: 10 bad samples from 5 s, 10 of them implausible, 0.054 s in the impedance "
        "fallback"
    )


def test_an_output_path_through_a_new_folder_and_back_is_written_where_it_points(tmp_path):
    # new/../run is run: the parents are resolved before the run, not found out after it
    result = subprocess.run(
        [sys.executable, "-m", "unified_ic", "run", "soft_pad", "--quiet", "--set",
         "duration=0.3", "--set", "metrics.free_window=[0.1, 0.2]", "--set",
         "metrics.contact_window=[0.2, 0.3]", "--out", "new/../run"],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert (tmp_path / "run" / "summary.json").is_file()


@pytest.mark.slow
def test_compare_tabulates_the_controllers(tmp_path, capsys):
    out = tmp_path / "cmp"
    args = ["compare", "soft_pad", "--controllers", "impedance", "hybrid", "--n", "0.9", "0.9",
            "--delta", "0.01", "--jobs", "1", "--quiet", "--json", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    labels = [run["label"] for run in data["runs"]]
    assert labels == ["impedance", "hybrid n = 0.9"]  # the repeated n runs once
    # --delta is the hybrid's; the impedance run has no switching period
    assert [run["delta_s"] for run in data["runs"]] == [None, 0.01]
    free = {run["label"]: run["free_steady_state_error_m"] for run in data["runs"]}
    # at delta = 10 ms: 3.3 mm against 3.9 mm; the default 15 ms handover takes 8 of the 9
    # admittance samples of a period here (2.5 mm without it, 2.5 mm at the scenario's 20 ms)
    assert free["hybrid n = 0.9"] < 0.9 * free["impedance"]
    assert sorted(p.name for p in out.iterdir()) == [
        "comparison.json", "comparison.md", "comparison.png",
    ]  # fmt: skip
    assert "| hybrid n = 0.9 |" in (out / "comparison.md").read_text()
