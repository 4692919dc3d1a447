"""The client loop against a simulated Franka: its latency, the states skipped and the late
commands, in lock-step and in realtime mode (docs/robot.md).

Each round starts ``unified-ic franka-sim`` on a free loopback address, runs ``unified-ic
franka`` (the FR3's robot file, the momentum observer) on ``table_press`` against it, and
reads the client's summary and the simulator's record::

    python benchmarks/bench_franka.py                 # both clocks, one round each
    python benchmarks/bench_franka.py --rounds 3 --clock realtime
"""

from __future__ import annotations

import argparse
import json
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

KEYS = ("loop_latency_median_us", "loop_latency_p99_us", "loop_latency_p999_us",
        "loop_latency_max_us", "late_commands", "states_skipped", "state_interval_median_ms",
        "state_interval_p99_ms", "realtime_factor", "contact_force_mean_N", "stable")  # fmt: skip


def _free_loopback() -> str:
    for _ in range(200):
        host = f"127.{random.randint(100, 250)}.{random.randint(0, 255)}.{random.randint(1, 254)}"
        with socket.socket() as probe:
            try:
                probe.bind((host, 1337))
            except OSError:
                continue
        return host
    raise RuntimeError("no free loopback address")


def one_round(clock: str, scenario: str, folder: Path) -> dict[str, object]:
    host, record = _free_loopback(), folder / f"sim-{clock}.npz"
    server = subprocess.Popen(
        [sys.executable, "-m", "unified_ic", "franka-sim", scenario, "--robot", "fr3", "--host",
         host, f"--{clock}", "--record", str(record), "--stop-after", "300"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert server.stdout is not None
        while "listening" not in server.stdout.readline():
            if server.poll() is not None:
                raise RuntimeError("franka-sim did not start")
        out = folder / f"run-{clock}"
        started = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "unified_ic", "franka", scenario, "--host", host, "--robot",
             "fr3", "--wrench", "observer", "--realtime-config", "ignore", "--out", str(out),
             "--quiet"],
            check=False, capture_output=True, timeout=600,
        )  # fmt: skip
        wall = time.perf_counter() - started
    finally:
        server.send_signal(signal.SIGINT)
        server.wait(60)
    summary = json.loads((out / "summary.json").read_text())
    with np.load(record) as sim:
        reused, ticks = int(sim["reused"]), int(sim["ticks"])
        t = json.loads((out / "summary.json").read_text())["simulated_time_s"]
        # the steps under torque control, from the motion's first (t = 0 of the client's log)
        force = sim["contact_force"][sim["torque_control"]]
        truth = float(force[5000:6500].mean()) if force.size > 6500 else float("nan")
    return {
        "clock": clock, **{key: summary.get(key) for key in KEYS},
        "server_ticks": ticks, "server_reused_command": reused, "robot_time_s": t,
        "client_wall_s": wall, "sim_contact_force_5_to_6.5_s_N": truth,
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clock", choices=("lockstep", "realtime", "both"), default="both")
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--scenario", default="table_press")
    args = parser.parse_args()
    clocks = ("lockstep", "realtime") if args.clock == "both" else (args.clock,)
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(args.rounds):
            for clock in clocks:
                print(json.dumps(one_round(clock, args.scenario, Path(folder))), flush=True)


if __name__ == "__main__":
    main()
