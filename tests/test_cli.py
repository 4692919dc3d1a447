"""The command line: outputs, JSON, exit status 2 and no partial output on bad input.

Most calls run in-process through ``main`` (fast); a few run ``python -m unified_ic`` to see
a real exit status and that no traceback reaches stderr.
"""

from __future__ import annotations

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

_SIM = ["sim1d", "--controller", "hybrid", "--ke", "10"]
_MAP = ["stability-map", "--delta", "0.02"]


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "unified_ic", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


def strict_json(text: str) -> object:
    """Parse ``text``, failing on NaN, Infinity and -Infinity."""

    def reject(token: str) -> None:
        raise AssertionError(f"non-standard JSON constant {token}")

    return json.loads(text, parse_constant=reject)


def snapshot(root: Path) -> list[tuple[str, bool, int]]:
    return sorted((str(p.relative_to(root)), p.is_dir(), p.stat().st_mode) for p in root.rglob("*"))


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A current folder with a regular file ``file`` and a folder ``dir.png``."""
    (tmp_path / "file").write_text("keep me")
    (tmp_path / "dir.png").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_stability_json_reproduces_the_paper_triple(capsys):
    verdicts = []
    for ke in ("2e4", "2.5e4", "3e4"):
        args = ["stability", "--n", "0.4", "--delta", "0.02", "--ke", ke, "--json"]
        assert main([*args, "--analysis", "continuous"]) == 0
        result = strict_json(capsys.readouterr().out)
        assert result["stable"] == (result["spectral_radius"] < 1.0)
        verdicts.append(result["stable"])
    assert verdicts == [True, False, True]


def test_stability_options_override_the_nominal_parameters(capsys):
    main(["stability", "--n", "1", "--ke", "2e4", "--json"])
    base = json.loads(capsys.readouterr().out)
    main(["stability", "--n", "1", "--ke", "2e4", "--kp", "1e5", "--json"])
    softer = json.loads(capsys.readouterr().out)
    assert softer["parameters"]["k_p"] == 1e5
    assert softer["parameters"]["k_d"] == pytest.approx(2 * 0.7 * np.sqrt(1e5))
    assert softer["spectral_radius"] != pytest.approx(base["spectral_radius"])


def test_the_range_limits_themselves_are_allowed(capsys):
    # the paper's values and the ends of the documented ranges are accepted
    args = ["stability", "--ke", "1e9", "--kp", "1e9", "--m", "1e6", "--Md", "1e-6", "--json"]
    args += ["--dt", "1e-6", "--delta", "100", "--n", "0"]
    assert main([*args, "--analysis", "continuous"]) == 0
    assert strict_json(capsys.readouterr().out)["stable"] in (True, False)


def test_stability_underflowing_monodromy_is_stable_with_null_growth(capsys):
    args = ["stability", "--m", "1e-6", "--Kd", "1e9", "--delta", "100", "--n", "0"]
    args += ["--analysis", "continuous"]
    assert main([*args, "--json"]) == 0
    result = strict_json(capsys.readouterr().out)
    assert result["spectral_radius"] == 0.0 and result["stable"] is True
    assert result["discrete_equivalent_max_real_part"] is None
    assert main(args) == 0
    assert "-inf 1/s" in capsys.readouterr().out


_TINY_GRID = ["--n-points", "2", "--ke-points", "1", "--ke-min", "2e4", "--ke-max", "3e4"]
_OVERFLOW = ["stability", "--m", "1e-6", "--kp", "1e9", "--ke", "1e9", "--Kd", "0", "--kd", "0"]

BAD_INPUTS = [
    # ranges, checked by the argparse types
    (["stability", "--n", "1.5"], "--n: 1.5"),
    (["stability", "--n", "nan"], "--n: nan"),
    (["stability", "--delta", "0"], "--delta: 0"),
    (["stability", "--delta", "1e306"], "--delta: 1e306"),
    (
        ["stability", "--delta", "0.0105"],
        "--delta: 0.0105 is not allowed: expected a positive whole",
    ),
    (["stability", "--ke", "-3"], "--ke: -3"),
    (["stability", "--ke", "inf"], "--ke: inf"),
    (["stability", "--ke", "1e200"], "--ke: 1e200"),
    (["stability", "--kp", "-1"], "--kp: -1"),
    (["stability", "--kp", "1e300"], "--kp: 1e300"),
    (["stability", "--m", "1e-300"], "--m: 1e-300"),
    (["stability", "--m", "abc"], "--m: abc"),
    (["stability", "--Md", "1e-300"], "--Md: 1e-300"),
    ([*_OVERFLOW, "--Dd", "0", "--delta", "100"], "--delta: 100"),
    ([*_SIM, "--m", "1e-300"], "--m: 1e-300"),
    ([*_SIM, "--cv", "1e300"], "--cv: 1e300"),
    ([*_SIM, "--dt", "1e-300", "--delta", "1e-298", "--duration", "1e-297"], "--dt: 1e-300"),
    ([*_SIM, "--Kd", "0"], "--Kd: 0"),
    (["sim1d", "--controller", "hybrid", "--ke", "0", "--Kd", "0"], "--Kd: 0"),
    (["sim1d", "--controller", "pid", "--ke", "10"], "--controller: invalid choice: 'pid'"),
    ([*_SIM, "--n", "-0.2"], "--n: -0.2"),
    ([*_SIM, "--duration", "0.0005"], "--duration: 0.0005"),
    ([*_SIM, "--seed", "-1"], "--seed: -1"),
    # work limits
    ([*_SIM, "--duration", "1e9"], "--duration: 1e9"),
    ([*_SIM, "--duration", "20001"], "--duration: 20001 is not allowed: expected at most 2e7"),
    (["sim1d", "--controller", "hybrid", "--ke", "1e300"], "--ke: 1e300"),
    ([*_MAP, "--ke-points", "100000000"], "--ke-points: 100000000"),
    ([*_MAP, "--n-points", "1000000000"], "--n-points: 1000000000"),
    ([*_MAP, "--n-points", "100001", "--ke-points", "1000"], "--n-points: 100001"),
    (["paper", "--jobs", "0"], "--jobs: 0"),
    (["paper", "--jobs", "two"], "--jobs: two"),
    # options that do not apply, defaults that do not fit --dt
    (
        ["sim1d", "--controller", "impedance", "--ke", "10", "--n", "0.3"],
        "--n: 0.3 is not allowed: --n applies only to --controller hybrid",
    ),
    (
        ["sim1d", "--controller", "adaptive", "--ke", "10", "--n", "0.3"],
        "--n: 0.3 is not allowed: --n applies only",
    ),
    (
        ["sim1d", "--controller", "admittance", "--ke", "10", "--delta", "0.01"],
        "--delta: 0.01 is not allowed: --delta applies only",
    ),
    (
        [*_SIM, "--dt", "0.0015"],
        "--dt: 0.0015 is not allowed: the default delay 0.002 s is not a whole number of "
        "samples of --dt 0.0015 s",
    ),
    (
        [*_SIM, "--dt", "0.0015", "--delay", "0.003"],
        "--dt: 0.0015 is not allowed: the default --delta 0.02 s",
    ),
    # map grid and figure
    ([*_MAP, "--ke-min", "5", "--ke-max", "1"], "--ke-max: 1 is not allowed"),
    ([*_MAP, "--ke-min", "0"], "--ke-min: 0"),
    ([*_MAP, "--out", "map.txt"], "--out: map.txt"),
    (
        [*_MAP, *_TINY_GRID, "--out", "newdir/x.png"],
        "--ke-points: 1",
    ),
    # output collisions, found before computing
    ([*_SIM, "--out", "file"], "--out: file"),
    (["paper", "--out", "file"], "--out: file"),
    ([*_MAP, "--out", "dir.png"], "--out: dir.png"),
    ([*_MAP, "--out", "file/x.png"], "--out: file/x.png"),
    ([*_SIM, "--out", "file/run"], "--out: file/run"),
    ([*_MAP, "--out", "/proc/x.png"], "--out: /proc/x.png"),
    ([*_SIM, "--out", "/proc/run"], "--out: /proc/run"),
]


@pytest.mark.parametrize(("args", "fragment"), BAD_INPUTS)
def test_bad_input_exits_2_with_one_line_and_no_output(workdir, capsys, args, fragment):
    if args[0] == "sim1d" and "--out" not in args:
        args = [*args, "--out", "new/run"]  # its parents must not appear either
    before = snapshot(workdir)
    assert main(args) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    # "prog: error: argument --option: value is not allowed: ..."
    assert f"error: argument {fragment}" in lines[0] and "Traceback" not in captured.err
    assert captured.out == ""
    assert snapshot(workdir) == before


@pytest.mark.parametrize(
    "args",
    [
        ["stability", "--delta", "1e306"],
        ["sim1d", "--controller", "hybrid", "--ke", "0", "--Kd", "0", "--out", "new/run"],
        ["stability-map", "--delta", "0.02", "--out", "dir.png"],
    ],
)
def test_bad_input_in_a_real_process_exits_2_without_traceback(workdir, args):
    before = snapshot(workdir)
    result = run_cli(*args, cwd=workdir)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""
    assert snapshot(workdir) == before


def test_a_failure_while_writing_leaves_nothing_and_exits_2(workdir, capsys, monkeypatch):
    import unified_ic.casestudy.plots as plots

    def broken(*args, **kwargs):
        raise PermissionError(13, "Permission denied", "response.png")

    monkeypatch.setattr(plots, "plot_response", broken)
    before = snapshot(workdir)
    # --quiet: the progress bar (shown after 1 s, as while an empty kernel cache compiles) is
    # not what is checked here
    assert main([*_SIM, "--duration", "0.1", "--out", "deep/new/run", "--quiet"]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "Permission denied" in captured.err
    assert snapshot(workdir) == before


def test_sim1d_writes_log_summary_and_plot(tmp_path, capsys):
    out = tmp_path / "new" / "run"
    args = ["sim1d", "--controller", "hybrid", "--ke", "300", "--n", "0.6", "--duration", "2"]
    assert main([*args, "--out", str(out), "--json"]) == 0
    summary = strict_json(capsys.readouterr().out)
    assert summary["stable"] and abs(summary["steady_state_error"]) < 0.01
    assert summary["n"] == 0.6 and summary["delta_s"] == 0.02
    assert sorted(p.name for p in out.iterdir()) == ["log.npz", "response.png", "summary.json"]
    assert strict_json((out / "summary.json").read_text()) == summary
    log = np.load(out / "log.npz")
    assert log["t"].shape == (2001,) and log["position"].shape == (2001, 1)
    assert set(np.unique(log["mode"])) == {0, 1}
    assert sorted(p.name for p in tmp_path.rglob("*")) == [
        "log.npz",
        "new",
        "response.png",
        "run",
        "summary.json",
    ]


def test_sim1d_impedance_reports_no_duty_cycle(capsys):
    assert main(["sim1d", "--controller", "impedance", "--ke", "300", "--json"]) == 0
    summary = strict_json(capsys.readouterr().out)
    assert summary["n"] is None and summary["delta_s"] is None


def test_sim1d_admittance_stiff_reports_unstable(capsys):
    assert main(["sim1d", "--controller", "admittance", "--ke", "3200", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stable"] is False


def test_diverged_run_is_strict_json_with_null_metrics(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["sim1d", "--controller", "admittance", "--ke", "5e4", "--kp", "1e7"]
    assert main([*args, "--noise-power", "0", "--json", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "NaN" not in text and "Infinity" not in text
    summary = strict_json(text)
    assert summary["diverged"] is True and summary["stable"] is False
    assert summary["steady_state_error"] is None and summary["peak_to_peak_last"] is None
    assert summary["diverged_at_s"] > 0 and summary["max_abs_deviation"] > 1.0
    assert strict_json((out / "summary.json").read_text()) == summary


def test_diverged_text_summary_says_n_a_not_nan(capsys):
    args = ["sim1d", "--controller", "admittance", "--ke", "5e4", "--kp", "1e7"]
    assert main([*args, "--noise-power", "0"]) == 0
    line = capsys.readouterr().out
    assert "diverged; steady-state error n/a" in line and "nan" not in line


@pytest.mark.parametrize(
    ("stop", "status", "line"),
    [(signal.SIGTERM, 143, "terminated"), (signal.SIGHUP, 129, "hung up")],
)
def test_sigterm_removes_the_staged_output_and_exits_143(tmp_path, stop, status, line):
    """SIGTERM (and SIGHUP, a closed terminal) stop the command: exit 143 (129), one line,
    no staging folder and no lock left."""
    # a long sim1d (200 s simulated, several seconds of work) killed while it runs
    command = [sys.executable, "-m", "unified_ic", *_SIM, "--duration", "200", "--quiet",
               "--out", "run"]  # fmt: skip
    process = subprocess.Popen(command, cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not any(p.name.startswith(".run.partial-") for p in tmp_path.iterdir()):
        assert process.poll() is None and time.monotonic() < deadline, "no staging folder"
        time.sleep(0.05)
    process.send_signal(stop)
    _, err = process.communicate(timeout=60)
    assert process.returncode == status, err
    assert err.strip().endswith(line) and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_bar_whose_construction_was_interrupted_closes_quietly():
    """A stop can arrive while a bar is being made, before tqdm has set any attribute: its
    close (from __del__) must not raise, or Python prints "Exception ignored" on stderr."""
    from unified_ic import progress

    half_made = progress._Bar.__new__(progress._Bar)  # as if __init__ was cut off
    half_made.close()
    assert progress._STREAM.open_line is False


@pytest.mark.slow
def test_a_stop_during_a_progress_bar_is_reported_on_a_line_of_its_own(tmp_path):
    """Standard error to a pipe (a log file, CI): the progress bar's frames end their line
    when the bar closes, so "terminated" is a line of its own, not glued to the last frame."""
    command = [sys.executable, "-m", "unified_ic", "run", "table_press", "--out", "run"]
    process = subprocess.Popen(command, cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not any(p.name.startswith(".run.partial-") for p in tmp_path.iterdir()):
        assert process.poll() is None and time.monotonic() < deadline, "no staging folder"
        time.sleep(0.05)
    time.sleep(2.0)  # the bar draws every 0.5 s
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 143, err
    lines = err.splitlines()
    assert "step/s" in err and lines[-1] == "unified-ic run: terminated", err[-300:]


def test_stability_map_json_and_figure(tmp_path, capsys):
    figure = tmp_path / "map.png"
    args = ["stability-map", "--delta", "0.01", "0.02", "--n-points", "11", "--ke-points", "30"]
    args += ["--analysis", "continuous"]
    assert main([*args, "--out", str(figure), "--json"]) == 0
    data = strict_json(capsys.readouterr().out)
    radius = np.array(data["spectral_radius"])
    assert radius.shape == (2, 11, 30)
    assert figure.stat().st_size > 10_000 and figure.read_bytes()[:4] == b"\x89PNG"
    # n = 0 is impedance control: stable for every stiffness
    assert np.all(radius[:, 0, :] < 1.0)
    assert data["plain_admittance_limit_ke_N_per_m"] == pytest.approx(10_200, rel=1e-3)


def test_stability_map_overflow_is_null_in_json_and_counted_unstable(capsys):
    args = ["stability-map", "--delta", "10", "--ke-min", "1e2", "--ke-max", "1e9"]
    args += ["--ke-points", "30", "--n-points", "5"]
    assert main([*args, "--json"]) == 0
    data = strict_json(capsys.readouterr().out)
    values = [v for row in data["spectral_radius"][0] for v in row]
    assert any(v is None for v in values) and any(v is not None for v in values)
    assert main(args) == 0
    assert "overflows at" in capsys.readouterr().out


def test_stability_map_text_samples_unique_n_and_names_whole_grid_verdicts(capsys):
    small = ["stability-map", "--delta", "0.02", "--ke-points", "5", "--ke-min", "10"]
    assert main([*small, "--ke-max", "1000", "--n-points", "1"]) == 0
    out = capsys.readouterr().out
    assert out.count("n=0.00") == 1 and "stable on the whole grid" in out and "nan" not in out
    assert main([*small, "--ke-min", "2e4", "--ke-max", "1e5"]) == 0
    assert "plain admittance unstable on the whole grid" in capsys.readouterr().out


def test_chunked_map_equals_one_batch(monkeypatch):
    from unified_ic.casestudy.parameters import NOMINAL
    from unified_ic.casestudy.stability import case_study_map
    from unified_ic.cli import stability_map

    params = NOMINAL.nominal()
    ns = np.linspace(0.0, 1.0, 6)
    deltas = [0.005, 0.01, 0.02]
    monkeypatch.setattr(stability_map, "_BATCH", 6)  # one delta per call
    # 120 stiffnesses in 50 pieces; the admittance border (~1.02e4) lies inside the grid, and
    # with 2 stiffnesses in 2 pieces it lies between them
    for stiffnesses in (np.logspace(2, 6, 120), np.array([1e4, 1.1e4])):
        whole = case_study_map(deltas, ns, stiffnesses, params)
        parts = stability_map._chunked_map(
            deltas, ns, stiffnesses, params, progress=False, parts=50
        )
        np.testing.assert_array_equal(parts.deltas, whole.deltas)
        np.testing.assert_array_equal(parts.spectral_radius, whole.spectral_radius)
        assert parts.admittance_limit == whole.admittance_limit
        assert 1.0e4 < parts.admittance_limit < 1.1e4


def test_outputs_follow_the_umask_and_keep_a_replaced_mode(tmp_path, capsys):
    previous = os.umask(0o027)
    try:
        figure = tmp_path / "map.png"
        args = ["stability-map", "--delta", "0.02", "--n-points", "3", "--ke-points", "3"]
        assert main([*args, "--out", str(figure)]) == 0
        assert figure.stat().st_mode & 0o777 == 0o640
        figure.chmod(0o604)
        assert main([*args, "--out", str(figure)]) == 0
        assert figure.stat().st_mode & 0o777 == 0o604
        run = tmp_path / "sub" / "run"
        assert main([*_SIM, "--duration", "0.1", "--out", str(run)]) == 0
        assert (tmp_path / "sub").stat().st_mode & 0o777 == 0o750
        assert run.stat().st_mode & 0o777 == 0o750
        assert {p.stat().st_mode & 0o777 for p in run.iterdir()} == {0o640}
    finally:
        os.umask(previous)
    capsys.readouterr()


def test_sim1d_into_an_existing_folder_keeps_other_files(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "notes.txt").write_text("mine")
    (run / "summary.json").write_text("old")
    assert main([*_SIM, "--duration", "0.1", "--out", str(run)]) == 0
    assert (run / "notes.txt").read_text() == "mine"
    assert strict_json((run / "summary.json").read_text())["duration"] == 0.1
    assert sorted(p.name for p in tmp_path.rglob("*")) == [
        "log.npz",
        "notes.txt",
        "response.png",
        "run",
        "summary.json",
    ]
    capsys.readouterr()


def test_main_returns_the_status_of_help_and_version(capsys):
    assert main(["--version"]) == 0
    assert main(["sim1d", "--help"]) == 0
    assert "[1e-6, 1e6] kg" in capsys.readouterr().out


def test_plotting_leaves_matplotlib_global_state_alone(tmp_path):
    code = """
import sys
import matplotlib
matplotlib.use("svg")
import unified_ic.cli, unified_ic.casestudy.figures, unified_ic.casestudy.plots
from unified_ic.casestudy.plots import plot_stability_map
from unified_ic.casestudy.stability import case_study_map
import numpy as np
smap = case_study_map([0.02], np.linspace(0, 1, 5), np.logspace(3, 5, 5))
plot_stability_map(smap, sys.argv[1], "t")
assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
assert "matplotlib.pyplot" not in sys.modules
"""
    figure = tmp_path / "map.png"
    result = subprocess.run(
        [sys.executable, "-c", code, str(figure)], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert figure.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_paper_command_writes_every_figure_and_metrics(tmp_path):
    out = tmp_path / "new" / "paper"
    result = run_cli("paper", "--out", str(out), "--quiet", "--jobs", "2")
    assert result.returncode == 0, result.stderr
    metrics = strict_json((out / "metrics.json").read_text())
    for name in metrics["files"].values():
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    assert (out / "summary.md").read_text().startswith("# Case-study metrics")
    triple = metrics["fig06"]["n_0.4_delta_20ms"]
    assert [triple[k]["stable"] for k in ("20000", "25000", "30000")] == [True, False, True]
    stiff = {m["label"]: m for m in metrics["fig11"]}
    assert not stiff["admittance"]["stable"] and stiff["impedance"]["stable"]
    soft = {m["label"]: m for m in metrics["fig08"]}
    assert abs(soft["admittance"]["steady_state_error"]) < abs(
        soft["impedance"]["steady_state_error"]
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new"]


def test_a_stability_map_without_a_figure_imports_no_matplotlib():
    """``stability-map --json`` (no ``--out``) draws nothing: matplotlib, a large part of
    the command's time, is not imported; with ``--out`` it is, and the figure is written."""
    code = (
        "import contextlib, io, json, sys\n"
        "from unified_ic.cli import main\n"
        "argv = ['stability-map', '--delta', '0.02', '--n-points', '3', '--ke-points', '3',\n"
        "        '--json', '--quiet'] + sys.argv[1:]\n"
        "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        "    main(argv)\n"
        "assert json.loads(out.getvalue())['spectral_radius']\n"
        "print('matplotlib' in sys.modules)\n"
    )
    plain = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert plain.returncode == 0, plain.stderr
    assert plain.stdout.split()[-1] == "False"
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        figure = f"{folder}/map.png"
        drawn = subprocess.run(
            [sys.executable, "-c", code, "--out", figure], capture_output=True, text=True
        )
        assert drawn.returncode == 0, drawn.stderr
        assert drawn.stdout.split()[-1] == "True"
        assert Path(figure).stat().st_size > 1000
