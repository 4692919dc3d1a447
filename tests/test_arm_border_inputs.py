"""``border --scenario`` and ``stability-map --scenario`` before and around their analysis
(issue 24, items 7 and 11): the sensor delay bounded in samples as the 1-DoF commands bound
it, a diverging impedance run reported as such (where and how), and the progress of the
border's search."""

from __future__ import annotations

import json

import numpy as np
import pytest

from unified_ic.analysis.sampled_system import MAX_DELAY_SAMPLES, SampledHybridSystem
from unified_ic.cli import main
from unified_ic.exceptions import InvalidParameterError


@pytest.mark.parametrize(
    "command",
    [
        ["border", "--scenario", "table_press"],
        ["stability-map", "--scenario", "table_press", "--delta", "0.02"],
    ],
)
@pytest.mark.parametrize("delay", ["1.0", "0.201"])
def test_an_arm_analysis_refuses_a_delay_beyond_its_samples_in_one_line(capfd, command, delay):
    """1 s of delay was accepted and computed for hours at 2.5 GB; it is refused before the
    contact posture's run, with the key and its allowed range, as ``stability --delay``."""
    assert main([*command, "--set", f"sensor.delay={delay}"]) == 2
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1, captured.err
    assert f"sensor.delay = {delay} is not allowed: expected at most 200 samples" in captured.err
    assert "world.dt = 0.001 s (<= 0.2 s)" in captured.err


def test_the_sampled_system_itself_bounds_its_delay():
    from unified_ic.casestudy.parameters import NOMINAL
    from unified_ic.casestudy.stability import sampled_case_study_system

    system = sampled_case_study_system(1e4, 1e-3, NOMINAL, delay=MAX_DELAY_SAMPLES * 1e-3)
    assert system.delay_samples == MAX_DELAY_SAMPLES
    with pytest.raises(InvalidParameterError, match="delay_samples = 201 is not allowed"):
        SampledHybridSystem(system.continuous, 1e-3, MAX_DELAY_SAMPLES + 1)


def test_a_diverging_impedance_run_is_reported_with_where_and_how(capfd, quick_press):
    """The impedance run of the posture diverges in free space (a controller model with 5 %
    of the arm's inertia): the command says so, when and by which bound, with status 1 (the
    run failed inside; not "expected a scenario that touches the table", not status 2)."""
    args = ["--scenario", quick_press, "--controller", "impedance"]
    assert main(["border", *args, "--set", "robot.model_inertia_scale=0.05"]) == 1
    err = capfd.readouterr().err
    assert err.count("\n") == 1, err
    assert (
        "its impedance run (without joint friction) at t = 2.5 s, but that run diverged at" in err
    )
    time, how = err.split("diverged at t = ")[1].split(" s: ")
    assert 0.0 < float(time) < 2.5
    assert "times its velocity limit" in how or "from its reference" in how
    assert "is not allowed" not in err


def test_the_border_of_a_scenario_shows_its_progress_and_quiet_hides_it(
    capfd, monkeypatch, quick_press
):
    """The search's bar on stderr (shown at once here: it waits a second otherwise) reaches
    its count, the scan's 81 points from 1e5 to 1e7 and the bisections; ``--quiet`` leaves
    stderr empty; the result is the same."""
    import unified_ic.progress

    bar = unified_ic.progress.progress_bar
    monkeypatch.setattr(
        unified_ic.progress, "progress_bar", lambda *a, **k: bar(*a, **{**k, "delay": 0.0})
    )
    args = ["border", "--scenario", quick_press, "--ke-min", "1e5", "--json"]
    results = []
    for quiet in ([], ["--quiet"]):
        assert main([*args, *quiet]) == 0
        captured = capfd.readouterr()
        results.append(json.loads(captured.out))
        frames = [f for f in captured.err.replace("\r", "\n").splitlines() if f.strip()]
        if quiet:
            assert frames == []
        else:
            assert frames and all(f.startswith("border:") for f in frames), frames
            done, total = frames[-1].split("|")[2].split()[0].split("/")
            assert done == total and int(total) >= 81, frames[-1]
    assert results[0] == results[1]
    assert np.isfinite(results[0]["task_inertia"]).all()
