"""The command line: outputs, JSON, exit status 2 and no partial output on bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from unified_ic.cli import main


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "unified_ic", *args], capture_output=True, text=True, timeout=300
    )


def test_stability_json_reproduces_the_paper_triple(capsys):
    verdicts = []
    for ke in ("2e4", "2.5e4", "3e4"):
        assert main(["stability", "--n", "0.4", "--delta", "0.02", "--ke", ke, "--json"]) == 0
        result = json.loads(capsys.readouterr().out)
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


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["stability", "--n", "1.5"], "--n: 1.5"),
        (["stability", "--delta", "0"], "--delta: 0"),
        (["stability", "--delta", "0.0105"], "whole number of samples"),
        (["stability", "--ke", "-3"], "--ke: -3"),
        (["stability", "--ke", "inf"], "--ke: inf"),
        (["stability", "--kp", "-1"], "--kp: -1"),
        (["stability", "--m", "abc"], "--m"),
        (["sim1d", "--controller", "pid", "--ke", "10"], "pid"),
        (["sim1d", "--controller", "hybrid", "--ke", "10", "--n", "-0.2"], "--n: -0.2"),
        (["sim1d", "--controller", "hybrid", "--ke", "10", "--duration", "0.0005"], "--duration"),
        (["stability-map", "--delta", "0.02", "--ke-min", "5", "--ke-max", "1"], "--ke-max"),
        (["stability-map", "--delta", "0.02", "--out", "map.txt"], "--out"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_output(tmp_path, args, fragment):
    out = tmp_path / "results"
    if args[0] == "sim1d":
        args = [*args, "--out", str(out)]
    result = subprocess.run(
        [sys.executable, "-m", "unified_ic", *args], capture_output=True, text=True, cwd=tmp_path
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert fragment in lines[0] and "Traceback" not in result.stderr
    assert result.stdout == ""
    assert list(tmp_path.iterdir()) == []


def test_sim1d_writes_log_summary_and_plot(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(
            [
                "sim1d",
                "--controller",
                "hybrid",
                "--ke",
                "300",
                "--n",
                "0.6",
                "--duration",
                "2",
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["stable"] and abs(summary["steady_state_error"]) < 0.01
    assert sorted(p.name for p in out.iterdir()) == ["log.npz", "response.png", "summary.json"]
    assert json.loads((out / "summary.json").read_text()) == summary
    log = np.load(out / "log.npz")
    assert log["t"].shape == (2001,) and log["position"].shape == (2001, 1)
    assert set(np.unique(log["mode"])) == {0, 1}
    assert not list(tmp_path.glob(".*partial*"))


def test_sim1d_admittance_stiff_reports_unstable(capsys):
    assert main(["sim1d", "--controller", "admittance", "--ke", "3200", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stable"] is False


def test_stability_map_json_and_figure(tmp_path, capsys):
    figure = tmp_path / "map.png"
    assert (
        main(
            [
                "stability-map",
                "--delta",
                "0.01",
                "0.02",
                "--n-points",
                "11",
                "--ke-points",
                "30",
                "--out",
                str(figure),
                "--json",
            ]
        )
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    radius = np.array(data["spectral_radius"])
    assert radius.shape == (2, 11, 30)
    assert figure.stat().st_size > 10_000 and figure.read_bytes()[:4] == b"\x89PNG"
    # n = 0 is impedance control: stable for every stiffness
    assert np.all(radius[:, 0, :] < 1.0)


def test_paper_command_writes_every_figure_and_metrics(tmp_path):
    out = tmp_path / "paper"
    result = run_cli("paper", "--out", str(out), "--quiet")
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    for name in metrics["files"].values():
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    triple = metrics["fig06"]["n_0.4_delta_20ms"]
    assert [triple[k]["stable"] for k in ("20000", "25000", "30000")] == [True, False, True]
    stiff = {m["label"]: m for m in metrics["fig11"]}
    assert not stiff["admittance"]["stable"] and stiff["impedance"]["stable"]
    soft = {m["label"]: m for m in metrics["fig08"]}
    assert abs(soft["admittance"]["steady_state_error"]) < abs(
        soft["impedance"]["steady_state_error"]
    )
