"""The scenario's controller on a simulated Franka, end to end through the libfranka protocol:
``unified-ic franka`` (pylibfranka) against ``unified-ic franka-sim`` (franky-sim), both
started here on an address of 127.0.0.0/8 and stopped by their pids.

The FR3's robot file on franky-sim's FR3, the wrench from the momentum observer (franky-sim
estimates none). Lock-step unless said otherwise: the runs do not depend on the load."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from franka_helpers import (
    QUICK_PRESS,
    log,
    run_franka,
    sets,
    simulated_robot,
    summary,
)

from unified_ic.robots import robot_settings
from unified_ic.scenarios.library import load_scenario

pytestmark = pytest.mark.slow

TABLE = 5e4  # table_press's table [N/m]


def _expected_force() -> float:
    """table_press's force at rest in contact: K_d, with x_0 a depth d below where the probe
    touches, in series with the table, F = K_d d k / (K_d + k)."""
    spec = load_scenario("table_press")
    stiffness = spec.controller.impedance_stiffness[2]
    touching = spec.table_height + robot_settings("fr3").tool.radius  # the probe centre
    depth = touching - spec.waypoints[-2][1][2]  # 15 mm
    return stiffness * depth * TABLE / (stiffness + TABLE)


def test_table_press_holds_approaches_and_presses_through_the_protocol(tmp_path):
    """The whole table_press with the hybrid: the hold at the start (gravity is the robot's:
    added twice, the arm would rise), the free move, the approach and the press; stable in
    contact and pressing the scenario's force within 10 % (franky-sim's own contact force),
    and the observer's wrench within 10 % of that force in steady contact."""
    record = tmp_path / "sim.npz"
    with simulated_robot(record=record) as (host, _):
        done = run_franka(host, tmp_path / "run")
    assert done.returncode == 0, done.stderr
    result, arrays = summary(tmp_path / "run"), log(tmp_path / "run")
    with np.load(record) as sim:
        truth, ticks, depth = sim["contact_force"], int(sim["ticks"]), sim["penetration"]
    assert result["stable"] and result["ended_by"] == "end"
    t = arrays["t"]
    assert len(t) == 8001 and ticks == 8001  # one physics step per state, and one before
    hold = t < 0.5
    drift = np.linalg.norm(arrays["x_ee"][hold] - arrays["x_ee"][0], axis=1).max()
    assert drift < 1e-3, drift
    assert result["free_steady_state_error_m"] < 5e-3
    window = (t >= 5.0) & (t <= 6.5)
    true_force = truth[window].mean()  # sample k read the state after k + 1 steps
    assert true_force == pytest.approx(_expected_force(), rel=0.10)
    # the table's stiffness realised exactly in franky-sim's scene: the depth is F / k
    assert depth[window].mean() == pytest.approx(true_force / TABLE, rel=0.01)
    observed = arrays["f_contact"][window, 2].mean()
    assert observed == pytest.approx(true_force, rel=0.10)
    assert result["loop_latency_median_us"] < 1000.0 and result["states_skipped"] == 0


def test_two_lockstep_runs_are_bit_identical(tmp_path):
    """The quick press twice, each on a new simulated robot: the same logs to the bit."""
    runs = []
    for index in range(2):
        with simulated_robot() as (host, _):
            done = run_franka(host, tmp_path / f"run{index}", *sets(QUICK_PRESS))
        assert done.returncode == 0, done.stderr
        runs.append(log(tmp_path / f"run{index}"))
    for name in ("t", "q", "dq", "tau", "tau_raw", "wrench_measured", "mode"):
        assert np.array_equal(runs[0][name], runs[1][name]), name
    assert runs[0]["f_contact"][-500:, 2].mean() > 5.0  # in contact: the runs pressed


def test_admittance_on_the_stiff_table_is_not_stable(tmp_path):
    """The paper's finding on the robot: pure admittance on the 5e4 N/m table."""
    with simulated_robot() as (host, _):
        done = run_franka(host, tmp_path / "run", *sets(QUICK_PRESS), "--controller",
                          "admittance")  # fmt: skip
    result = summary(tmp_path / "run")
    assert not result["stable"], result
    assert done.returncode in (0, 1)  # oscillating, or diverged and ended


def test_a_safety_trip_stops_the_robot(tmp_path):
    """A contact-force limit of 5 N trips during the press: the safe stop holds, the motion
    ends, exit status 3, the log kept; franky-sim's robot then stands still."""
    record = tmp_path / "sim.npz"
    limit = ["safety.max_contact_force=5.0", "safety.stop_duration=0.3"]
    with simulated_robot(record=record) as (host, _):
        done = run_franka(host, tmp_path / "run", *sets([*QUICK_PRESS, *limit]))
        time.sleep(1.0)  # the robot idles after the motion (lock-step: no steps)
    assert done.returncode == 3, done.stderr
    assert "a safety limit stopped the motion" in done.stderr
    result, arrays = summary(tmp_path / "run"), log(tmp_path / "run")
    assert "contact force" in str(result["stopped_by"]) and result["ended_by"] == "safety stop"
    assert arrays["t"][-1] == pytest.approx(result["stopped_at_s"] + 0.3, abs=2e-3)
    assert arrays["t"][-1] < 2.95  # before the scenario's end
    assert np.abs(arrays["dq"][-1]).max() < 0.05


def test_a_server_that_vanishes_gives_one_line_a_kept_log_and_exit_1(tmp_path):
    """franky-sim killed mid-run (SIGKILL by its pid): libfranka's UDP receive times out."""
    out = tmp_path / "run"
    with simulated_robot() as (host, server):
        command = [sys.executable, "-m", "unified_ic", "franka", "table_press", "--host", host,
                   "--robot", "fr3", "--wrench", "observer", "--realtime-config", "ignore",
                   "--out", str(out), "--quiet"]  # fmt: skip
        client = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True)  # fmt: skip
        try:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and not any(tmp_path.iterdir()):
                time.sleep(0.1)  # the output is staged right before connecting
            time.sleep(3.0)  # well into the motion
            os.kill(server.pid, signal.SIGKILL)
            _, error = client.communicate(timeout=60)
        finally:
            if client.poll() is None:
                client.kill()
                client.wait(10)
    assert client.returncode == 1, error
    lines = error.strip().splitlines()
    assert "the run failed inside at t = " in lines[-1] and "libfranka" in lines[-1]
    assert len([line for line in lines if "franka:" in line]) == 1, lines
    arrays = log(out)
    assert 0.5 < arrays["t"][-1] < 7.9 and summary(out)["ended_by"] == "failure"


@pytest.mark.parametrize(
    ("number", "status", "word"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
)
def test_ctrl_c_or_sigterm_ends_the_motion_and_keeps_the_log(tmp_path, number, status, word):
    out = tmp_path / "run"
    with simulated_robot() as (host, _):
        command = [sys.executable, "-m", "unified_ic", "franka", "table_press", "--host", host,
                   "--robot", "fr3", "--wrench", "observer", "--realtime-config", "ignore",
                   "--out", str(out), "--quiet"]  # fmt: skip
        client = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True)  # fmt: skip
        try:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and not any(tmp_path.iterdir()):
                time.sleep(0.1)
            time.sleep(2.0)
            client.send_signal(number)
            _, error = client.communicate(timeout=60)
        finally:
            if client.poll() is None:
                client.kill()
                client.wait(10)
    assert client.returncode == status, error
    line = [line for line in error.splitlines() if "franka:" in line]
    assert len(line) == 1 and f"{word}: the motion was ended at t = " in line[0]
    result = summary(out)
    assert result["ended_by"] == word and 0.2 < log(out)["t"][-1] < 7.9


def test_a_robot_away_from_its_home_is_refused_before_anything_is_sent(tmp_path):
    """The robot file's home 0.2 rad away from where the robot stands: exit 2, one line; the
    robot took no step (nothing was sent)."""
    text = (Path(__file__).parent.parent / "robots" / "fr3.toml").read_text()
    moved = text.replace("home = [0.0, ", "home = [0.2, ")
    robot = tmp_path / "fr3_moved.toml"
    robot.write_text(moved)
    record = tmp_path / "sim.npz"
    with simulated_robot(record=record) as (host, _):
        command = [sys.executable, "-m", "unified_ic", "franka", "table_press", "--host", host,
                   "--robot", str(robot), "--realtime-config", "ignore",
                   "--out", str(tmp_path / "run"), "--quiet"]  # fmt: skip
        done = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 2
    lines = [line for line in done.stderr.splitlines() if "franka" in line]
    assert len(lines) == 1 and "0.200 rad from the robot file's home at joint 1" in lines[0]
    assert not (tmp_path / "run").exists()
    with np.load(record) as sim:
        assert int(sim["ticks"]) == 1  # lock-step: the first step only, no command came


def test_a_realtime_run(tmp_path):
    """franky-sim's 1 kHz wall clock: a short hold runs to its end; the loop's timing and
    the states skipped are in the summary."""
    hold = ["duration=1.5", "motion.waypoints=[{time=0.0, position=[0.0, 0.0, 0.0]}]",
            "metrics.free_window=[1.0, 1.5]", "metrics.contact_window=[1.0, 1.5]"]  # fmt: skip
    with simulated_robot("--realtime") as (host, _):
        done = run_franka(host, tmp_path / "run", *sets(hold))
    assert done.returncode == 0, done.stderr
    result = summary(tmp_path / "run")
    assert result["ended_by"] == "end" and result["simulated_time_s"] >= 1.49
    assert result["states_skipped"] >= 0 and result["loop_latency_median_us"] < 1000.0
    assert result["free_steady_state_error_m"] < 2e-3
    assert "states" in done.stdout and "late" in done.stdout
