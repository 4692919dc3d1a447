"""Sweeps: the folder (sweep.json, results.csv as points finish, resume), the local engine,
the reuse of worlds between points, stops, and bad input refused before any run."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from unified_ic.cli import main
from unified_ic.exceptions import InvalidParameterError
from unified_ic.sweep.grid import parse_axis
from unified_ic.sweep.point import PointOutcome
from unified_ic.sweep.results import SweepFolder, SweepPlan, read_results

#: Columns that differ between two runs of the same point (clocks).
TIMES = {"point_wall_time_s", "startup_s", "wall_time_s", "realtime_factor"}


def _plan(*axes: str, keys: tuple[str, ...] = ("verdict", "stable", "force")) -> SweepPlan:
    table = {"duration": 1.0, "controller": {"kind": "hybrid"}}
    return SweepPlan("demo", "demo.toml", table, ("controller.kind=hybrid",),
                     tuple(parse_axis(a) for a in axes), keys, "0.0")  # fmt: skip


def _outcome(index: int, force: float = 1.5, error: str = "") -> PointOutcome:
    summary = {} if error else {"verdict": "stable", "stable": True, "force": force}
    return PointOutcome(index, summary, error, wall_time=0.25, startup=0.05)


def _metrics(path: Path) -> list[dict[str, str]]:
    return [{k: v for k, v in row.items() if k not in TIMES} for row in read_results(path)]


def test_point_values_follow_the_grid_order_first_axis_slowest():
    plan = _plan("controller.n=0.2,0.5,0.9", "world.table.stiffness=1e3,1e4")
    points = plan.points()
    assert len(points) == 6
    for index, point in enumerate(points):
        values = plan.values(index)
        assert point == [f"controller.n={values[0]!r}", f"world.table.stiffness={values[1]!r}"]
    assert plan.values(3) == [0.5, 1e4]
    assert plan.columns[:4] == ["point", "controller.n", "world.table.stiffness", "verdict"]
    assert plan.columns[-3:] == ["point_wall_time_s", "startup_s", "error"]


def test_rows_are_appended_whole_and_rewritten_in_grid_order(tmp_path):
    plan = _plan("controller.n=0.2,0.5,0.9")
    folder = SweepFolder.open(tmp_path / "s", plan, resume=False)
    for outcome in (_outcome(2, 3.25), _outcome(0), _outcome(1, error="controller.n = x, bad")):
        folder.add(outcome)
        rows = read_results(tmp_path / "s" / "results.csv")  # valid after every row
        assert rows[-1]["point"] == str(outcome.index)
    folder.add(_outcome(2, 99.0))  # a point again (a lost worker's): recorded once only
    assert [row["point"] for row in rows] == ["2", "0", "1"]
    ordered = folder.finish()
    assert [row["point"] for row in ordered] == ["0", "1", "2"]
    assert read_results(tmp_path / "s" / "results.csv") == ordered
    assert ordered[2]["force"] == "3.25" and ordered[2]["controller.n"] == "0.9"
    assert ordered[1]["error"] == "controller.n = x, bad" and ordered[1]["verdict"] == ""
    assert ordered[0]["stable"] == "true" and float(ordered[0]["point_wall_time_s"]) == 0.25
    record = json.loads((tmp_path / "s" / "sweep.json").read_text())
    assert record["grid"] == [{"key": "controller.n", "values": [0.2, 0.5, 0.9]}]
    assert record["points"] == 3 and record["overrides"] == ["controller.kind=hybrid"]


def test_resume_drops_a_row_cut_short_and_knows_the_points_done(tmp_path):
    plan = _plan("controller.n=0.2,0.5,0.9")
    folder = SweepFolder.open(tmp_path / "s", plan, resume=False)
    folder.add(_outcome(1))
    results = tmp_path / "s" / "results.csv"
    with results.open("a") as handle:
        handle.write("2,0.9,stable,tr")  # a crash in the middle of a row
    assert [row["point"] for row in read_results(results)] == ["1"]
    again = SweepFolder.open(tmp_path / "s", plan, resume=True)
    assert again.done == {1}
    assert results.read_text().endswith("\n")
    again.add(_outcome(2))
    assert [row["point"] for row in read_results(results)] == ["1", "2"]


def test_a_folder_of_another_sweep_or_other_files_is_refused(tmp_path):
    plan = _plan("controller.n=0.2,0.5")
    SweepFolder.open(tmp_path / "s", plan, resume=False)
    with pytest.raises(InvalidParameterError, match="continue it with --resume"):
        SweepFolder.check(tmp_path / "s", plan, resume=False)
    other = _plan("controller.n=0.2,0.6")
    with pytest.raises(InvalidParameterError, match="differs in grid: choose"):
        SweepFolder.check(tmp_path / "s", other, resume=True)
    moved = dataclasses.replace(plan, source="elsewhere/demo.toml")  # the same table
    assert SweepFolder.check(tmp_path / "s", moved, resume=True) == set()
    (tmp_path / "files").mkdir()
    (tmp_path / "files" / "notes.txt").write_text("mine")
    with pytest.raises(InvalidParameterError, match="a new or empty folder"):
        SweepFolder.check(tmp_path / "files", plan, resume=True)
    (tmp_path / "s" / "sweep.json").write_text("{")
    with pytest.raises(InvalidParameterError, match=r"a readable sweep\.json"):
        SweepFolder.check(tmp_path / "s", plan, resume=True)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--grid", "controller.stiff=1,2"], "stiff"),
        (["--grid", "controller.n="], "a non-empty value"),
        (["--grid", "world.table.stiffness=log:1e3:0:4"], "log: ranges of positive numbers"),
        (["--grid", "world.table.stiffness=lin:1e3:1e4"], "log:START:STOP:COUNT"),
        (["--grid", "controller.n=0.5,1.5"], "controller.n = 1.5"),
        (["--grid", "controller.n=0.5", "--robot", "nope"], "nope"),
        (["--grid", "controller.n=0.5", "--jobs", "0"], "argument --jobs"),
        (["--grid", "controller.n=0.5", "--set", "controller.n"], "KEY=VALUE"),
    ],
)
def test_bad_input_exits_2_with_one_line_before_any_run(tmp_path, capsys, args, fragment):
    out = tmp_path / "out"
    assert main(["sweep", "table_press", *args, "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and fragment in error, error
    assert not out.exists()


def test_a_folder_holding_another_sweep_is_refused_before_any_run(tmp_path, capsys):
    out = tmp_path / "out"
    SweepFolder.open(out, _plan("controller.n=0.2"), resume=False)
    before = sorted(p.name for p in out.iterdir())
    for extra in ([], ["--resume"]):
        grid = ["--grid", "controller.n=0.3"]
        assert main(["sweep", "table_press", *grid, "--out", str(out), *extra]) == 2
        error = capsys.readouterr().err
        assert error.count("\n") == 1
        assert ("--resume" in error) if not extra else ("differs in" in error), error
    assert sorted(p.name for p in out.iterdir()) == before


@pytest.mark.slow
def test_a_reused_world_runs_a_point_bit_for_bit_as_a_new_one(quick_press):
    from unified_ic.scenarios.build import WorldCache, build_scenario
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    point = ["world.table.stiffness=2e4", "controller.n=0.8", "sensor.seed=3",
             "world.table.lateral_friction=0.3"]  # fmt: skip
    spec = load_scenario(quick_press, point)
    fresh = build_scenario(spec)
    expected = run_scenario(spec, setup=fresh).log
    fresh.world.close()
    cache = WorldCache()
    before = load_scenario(quick_press, ["world.table.stiffness=1e6", "controller.kind=admittance"])
    diverged = run_scenario(before, setup=build_scenario(before, cache=cache))
    assert diverged.diverged  # stopped in contact: the world is left in a state of its own
    setup = build_scenario(spec, cache=cache)
    assert setup.world is build_scenario(spec, cache=cache).world  # the same world reused
    log = run_scenario(spec, setup=setup).log
    for name, values in expected.items():
        assert np.array_equal(values, log[name], equal_nan=True), name
    moved = load_scenario(quick_press, ["world.table.height=-0.14"])
    assert build_scenario(moved, cache=cache).world is not setup.world  # another placement
    cache.close()


@pytest.mark.slow
def test_a_local_sweep_records_every_point_the_same_on_one_or_two_workers(
    quick_press, tmp_path, capsys
):
    grid = ["--grid", "world.dt=0.001,0.002", "--grid", "controller.delta=0.003,0.02"]
    outs = []
    for jobs in ("1", "2"):
        out = tmp_path / f"jobs{jobs}"
        status = main(["sweep", quick_press, *grid, "--jobs", jobs, "--out", str(out),
                       "--quiet", "--json", "--keep-logs"])  # fmt: skip
        captured = capsys.readouterr()
        assert status == 1  # one point cannot run (3 ms is no whole number of 2 ms samples)
        assert "1 of 4 points failed" in captured.err and captured.err.count("\n") == 1
        data = json.loads(captured.out)
        assert data["points"] == data["ran"] == 4 and data["failed"] == 1
        outs.append(out)
    rows = _metrics(outs[0] / "results.csv")
    assert rows == _metrics(outs[1] / "results.csv")  # the same numbers, to the last digit
    assert [row["point"] for row in rows] == ["0", "1", "2", "3"]
    assert [(row["world.dt"], row["controller.delta"]) for row in rows] == [
        ("0.001", "0.003"), ("0.001", "0.02"), ("0.002", "0.003"), ("0.002", "0.02")
    ]  # fmt: skip
    failed = rows[2]
    assert "whole number of samples" in failed["error"] and failed["verdict"] == ""
    for row in (rows[0], rows[1], rows[3]):
        assert row["error"] == "" and row["verdict"] in ("stable", "settling", "oscillating")
        assert float(row["delta_s"]) == float(row["controller.delta"])
        log = np.load(outs[0] / "logs" / f"point-{int(row['point']):06d}.npz")
        assert np.isclose(log["t"][1], float(row["world.dt"]))
        assert float(row["simulated_time_s"]) == pytest.approx(3.0)
    assert not (outs[0] / "logs" / "point-000002.npz").exists()
    assert not (outs[0] / "map.png").exists()  # not a stiffness x n (or delta) grid


@pytest.mark.slow
def test_a_stiffness_and_n_sweep_draws_its_map_and_resumes_what_is_missing(
    quick_press, tmp_path, capsys
):
    out = tmp_path / "map"
    grid = ["--grid", "world.table.stiffness=1e4,2e5", "--grid", "controller.n=0.2,0.9"]
    assert main(["sweep", quick_press, *grid, "--jobs", "2", "--out", str(out), "--quiet"]) == 0
    assert "4 points (4 run now" in capsys.readouterr().out
    assert (out / "map.png").stat().st_size > 10_000
    complete = _metrics(out / "results.csv")
    # cut the sweep back to one finished point and half a row, as a crash would leave it
    lines = (out / "results.csv").read_text().splitlines(keepends=True)
    (out / "results.csv").write_text("".join(lines[:2]) + lines[2][:20])
    (out / "map.png").unlink()
    command = ["sweep", quick_press, *grid, "--jobs", "1", "--out", str(out), "--quiet"]
    assert main([*command, "--resume"]) == 0
    assert "4 points (3 run now" in capsys.readouterr().out
    assert _metrics(out / "results.csv") == complete
    assert (out / "map.png").exists()


@pytest.mark.slow
@pytest.mark.parametrize(("number", "group"), [(signal.SIGTERM, False), (signal.SIGINT, True)])
def test_a_stopped_sweep_keeps_a_valid_results_file_and_resumes(
    quick_press, tmp_path, number, group
):
    """SIGTERM to the command, or a terminal's Ctrl-C (SIGINT to its whole process group,
    its workers too): the finished points stay, stderr says so in two lines, and --resume
    runs the others."""
    out = tmp_path / "stopped"
    command = [sys.executable, "-m", "unified_ic", "sweep", quick_press, "--jobs", "2",
               "--grid", "controller.n=lin:0.1:0.9:6", "--out", str(out), "--quiet"]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)  # fmt: skip
    results = out / "results.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if results.exists() and len(read_results(results)) >= 2:
            break
        time.sleep(0.05)
    if group:
        os.killpg(process.pid, number)
    else:
        process.send_signal(number)
    _, err = process.communicate(timeout=60)
    assert process.returncode == (143 if number == signal.SIGTERM else 130), err
    lines = err.splitlines()
    assert len(lines) == 2 and "continue with --resume" in lines[0], err
    assert lines[1].endswith("terminated" if number == signal.SIGTERM else "interrupted")
    with results.open(newline="") as handle:
        rows = list(csv.reader(handle))
    assert all(len(row) == len(rows[0]) for row in rows)  # a valid CSV: no row cut short
    finished = {row[0] for row in rows[1:]}
    assert 2 <= len(finished) < 6
    done = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"6 points ({6 - len(finished)} run now" in done.stdout
    assert [row["point"] for row in read_results(results)] == [str(i) for i in range(6)]
    assert not [p for p in os.listdir(out) if p.startswith(".")]  # no staging files left


def test_a_map_is_drawn_for_the_stiffness_and_n_or_delta_only():
    from unified_ic.sweep.maps import map_keys

    stiffness = "world.table.stiffness=1e3,1e4"
    assert map_keys(_plan(stiffness, "controller.n=0.2,0.5")) == (
        "controller.n", "world.table.stiffness"
    )  # fmt: skip
    assert map_keys(_plan("controller.delta=0.01,0.02", stiffness))[0] == "controller.delta"
    assert map_keys(_plan(stiffness, "sensor.delay=0.001,0.002")) is None
    assert map_keys(_plan(stiffness)) is None
    assert map_keys(_plan(stiffness, "controller.n=0.5", "controller.delta=0.02")) is None


def test_the_map_draws_every_verdict_a_run_can_have():
    from unified_ic.scenarios.metrics import VERDICTS
    from unified_ic.sweep.maps import _STYLES

    assert set(VERDICTS) | {""} == set(_STYLES)


def test_the_predicted_border_is_for_the_hybrid_only(quick_press):
    from unified_ic.scenarios.library import load_scenario_table
    from unified_ic.sweep.maps import predicted_map

    table, source = load_scenario_table(quick_press, ["controller.kind=impedance"])
    axes = tuple(parse_axis(a) for a in ("world.table.stiffness=1e3,1e4", "controller.n=0,1"))
    plan = SweepPlan("quick", source, table, (), axes, (), "0")
    assert predicted_map(plan) == "no predicted border: the analysis covers the hybrid " \
        "(impedance here)"  # fmt: skip


@pytest.mark.slow
def test_the_predicted_map_crosses_one_at_the_analysis_border(quick_press):
    from unified_ic.scenarios.analysis import arm_contact_model
    from unified_ic.scenarios.library import load_scenario_table
    from unified_ic.scenarios.spec import parse_scenario
    from unified_ic.sweep.maps import PredictedMap, predicted_map

    table, source = load_scenario_table(quick_press, ["controller.n=0.9"])
    axes = tuple(parse_axis(a) for a in ("world.table.stiffness=log:2e4:1e6:5",
                                         "controller.n=0.5,0.9"))  # fmt: skip
    predicted = predicted_map(SweepPlan("quick", source, table, (), axes, (), "0"))
    assert isinstance(predicted, PredictedMap)
    assert predicted.values.tolist() == [i / 20 for i in range(10, 19)]  # whole samples of 20
    assert predicted.radius.shape == (9, len(predicted.stiffnesses))
    border = arm_contact_model(parse_scenario(table, source)).borders(1e4, 2e6)
    row = predicted.radius[-1]  # n = 0.9
    first = predicted.stiffnesses[np.argmax(row >= 1.0)]
    step = predicted.stiffnesses[1] / predicted.stiffnesses[0]
    assert border.first_unstable_ke <= first < border.first_unstable_ke * step


def test_plan_sweep_checks_the_grid_as_the_command_does():
    """The Python entry point of a sweep's plan: the grid's points in order, the summary's
    keys as columns; an axis value that is no scenario value, or an unknown robot, is the
    package's one-line error before any run."""
    from unified_ic.exceptions import UnifiedICError
    from unified_ic.sweep import plan_sweep

    plan = plan_sweep(
        "table_press", ["controller.n=0.5,0.9", "world.table.stiffness=1e4,1e5"],
        ["controller.kind=hybrid"],
    )  # fmt: skip
    assert plan.points() == [
        ["controller.n=0.5", "world.table.stiffness=10000.0"],
        ["controller.n=0.5", "world.table.stiffness=100000.0"],
        ["controller.n=0.9", "world.table.stiffness=10000.0"],
        ["controller.n=0.9", "world.table.stiffness=100000.0"],
    ]
    assert plan.overrides == ("controller.kind=hybrid",) and "stable" in plan.summary_keys
    for grid, overrides, message in (
        (["controller.n=0.5,1.5"], [], "controller.n = 1.5 is not allowed"),
        (["controller.n=0.5"], ['robot.name="nope"'], "unknown robot 'nope'"),
    ):
        with pytest.raises(UnifiedICError, match=message) as caught:
            plan_sweep("table_press", grid, overrides)
        assert "\n" not in str(caught.value)


@pytest.mark.parametrize("place", ["folder", "results.csv"])
def test_resume_into_a_folder_it_cannot_write_is_refused_before_any_point(
    quick_press, tmp_path, capsys, unwritable, place
):
    """A sweep to resume whose folder (or results.csv) cannot be written: one line, exit 2,
    before any point runs (it used to run points and fail when writing them or at the end).
    Read-only for a user; immutable when the tests run as root."""
    from unified_ic.sweep import plan_sweep

    grid = ["controller.n=0.2,0.5"]
    out = tmp_path / "out"
    SweepFolder.open(out, plan_sweep(quick_press, grid), resume=False)
    before = (out / "results.csv").read_bytes()
    command = ["sweep", quick_press, "--grid", grid[0], "--jobs", "1", "--out", str(out),
               "--quiet", "--resume"]  # fmt: skip
    with unwritable(out if place == "folder" else out / "results.csv"):
        assert main(command) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "a folder this command can write" in error, error
    assert (out / "results.csv").read_bytes() == before  # no point ran
    assert sorted(p.name for p in out.iterdir()) == ["results.csv", "sweep.json"]


def test_a_new_sweep_under_a_folder_it_cannot_write_is_refused_before_any_point(
    quick_press, tmp_path, capsys, unwritable
):
    parent = tmp_path / "parent"
    parent.mkdir()
    with unwritable(parent):
        command = ["sweep", quick_press, "--grid", "controller.n=0.2", "--jobs", "1",
                   "--out", str(parent / "new" / "out"), "--quiet"]  # fmt: skip
        assert main(command) == 2
        assert list(parent.iterdir()) == []
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "cannot write" in error, error


def test_a_robot_file_is_recorded_relative_to_the_sweep_folder(quick_press, tmp_path,
                                                               monkeypatch):  # fmt: skip
    """sweep.json and the map's subtitle name a robot file by its path relative to --out,
    not by the absolute path the points run with: the same from any working directory (a
    resume from elsewhere is the same sweep), and no home folder in a shared record."""
    import shutil

    from unified_ic.cli import sweep as sweep_command
    from unified_ic.cli.scenario_commands import scenario_overrides
    from unified_ic.data import data_folder
    from unified_ic.sweep import maps, plan_sweep

    arms = tmp_path / "arms"
    arms.mkdir()
    shutil.copy(data_folder("robots") / "panda.toml", arms / "arm.toml")
    (tmp_path / "runs").mkdir()
    grid = ["world.table.stiffness=1e4,2e4", "controller.n=0.5"]

    def plan_from(cwd: Path, robot: str, out: str):
        monkeypatch.chdir(cwd)
        args = argparse.Namespace(set=[], robot=robot, prog="unified-ic sweep")
        return plan_sweep(quick_press, grid, scenario_overrides(args)), Path(out)

    plan, out = plan_from(tmp_path, "arms/arm.toml", "runs/s")
    assert plan.table["robot"]["name"] == str(arms / "arm.toml")  # what the points run with
    SweepFolder.open(out, plan, resume=False)
    record = json.loads((out / "sweep.json").read_text())
    assert record["table"]["robot"]["name"] == "../../arms/arm.toml"
    assert record["overrides"] == ['robot.name="../../arms/arm.toml"']
    assert str(tmp_path) not in json.dumps({k: v for k, v in record.items() if k != "source"})
    # the same sweep, asked for from the runs folder: its record is the same
    again, out = plan_from(tmp_path / "runs", "../arms/arm.toml", "s")
    assert SweepFolder.check(out, again, resume=True) == set()
    titles: list[str] = []
    monkeypatch.setattr(maps, "plot_sweep_map", lambda *args: titles.append(args[-1]))

    class NoPrediction:
        def get(self) -> str:
            return "no predicted border: not computed here"

    sweep_command._write_map(again, [], out, NoPrediction())
    assert titles[0].splitlines()[1] == 'robot.name="../../arms/arm.toml"'
