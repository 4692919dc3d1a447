"""Helpers of the Franka tests: a simulated robot started and stopped by the test itself on
an address of 127.0.0.0/8, bounded in time, torn down by its pid; fake servers on port 1337;
the ``franka`` command in a subprocess."""

from __future__ import annotations

import contextlib
import json
import os
import random
import selectors
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

PORT = 1337
#: The quick press: 0.5 s hold, the move, the approach and 1 s in contact (as the robots
#: notebook's shortened table_press).
QUICK_PRESS = [
    "duration=3.0",
    "motion.waypoints=[{time=0.0, position=[0.0, 0.0, 0.0]}, "
    "{time=1.0, position=[0.05, 0.0, -0.04]}, {time=1.4, position=[0.05, 0.0, -0.04]}, "
    "{time=2.4, position=[0.05, 0.0, -0.09]}]",
    "metrics.free_window=[1.1, 1.4]",
    "metrics.contact_window=[2.4, 3.0]",
]


def free_loopback() -> str:
    """An address of 127.0.0.0/8 whose port 1337 is free (tests running at once on one
    machine take different ones)."""
    rng = random.Random()
    for _ in range(200):
        address = f"127.{rng.randint(100, 250)}.{rng.randint(0, 255)}.{rng.randint(1, 254)}"
        with socket.socket() as probe:
            try:
                probe.bind((address, PORT))
            except OSError:
                continue
        return address
    raise RuntimeError("no free loopback address with port 1337")


def sets(overrides: list[str]) -> list[str]:
    """``--set`` options."""
    return [item for override in overrides for item in ("--set", override)]


@contextlib.contextmanager
def simulated_robot(
    *options: str, scenario: str = "table_press", limit: float = 180.0, record: Path | None = None
) -> Iterator[tuple[str, subprocess.Popen[str]]]:
    """``unified-ic franka-sim`` on a free loopback address (yields it and the process),
    stopped by itself after ``limit`` seconds at the latest, else by the test (SIGINT, then
    SIGKILL), by its pid."""
    host = free_loopback()
    command = [sys.executable, "-m", "unified_ic", "franka-sim", scenario, "--robot", "fr3",
               "--host", host, "--stop-after", str(limit), *options]  # fmt: skip
    if record is not None:
        command += ["--record", str(record)]
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=os.environ.copy()
    )
    try:
        _wait_for_line(process, "listening on", 90.0)
        yield host, process
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(10)
        for stream in (process.stdout, process.stderr):
            if stream is not None:
                stream.close()


def _wait_for_line(process: subprocess.Popen[str], text: str, timeout: float) -> None:
    assert process.stdout is not None
    selector = selectors.DefaultSelector()
    selector.register(process.stdout, selectors.EVENT_READ)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not selector.select(max(0.0, deadline - time.monotonic())):
            break
        line = process.stdout.readline()
        if text in line:
            return
        if not line:  # the process ended
            error = process.stderr.read() if process.stderr else ""
            raise RuntimeError(f"franka-sim ended before listening: {error}")
    raise RuntimeError(f"franka-sim did not say {text!r} within {timeout} s")


def run_franka(
    host: str, out: Path, *options: str, scenario: str = "table_press", timeout: float = 240.0
) -> subprocess.CompletedProcess[str]:
    """``unified-ic franka`` against ``host`` with the FR3's robot file and the observer."""
    command = [sys.executable, "-m", "unified_ic", "franka", scenario, "--host", host,
               "--robot", "fr3", "--wrench", "observer", "--realtime-config", "ignore",
               "--out", str(out), "--quiet", *options]  # fmt: skip
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=False)


def summary(out: Path) -> dict[str, object]:
    return json.loads((out / "summary.json").read_text())


def log(out: Path) -> dict[str, np.ndarray]:
    with np.load(out / "log.npz") as data:
        return {name: data[name] for name in data.files}


@contextlib.contextmanager
def fake_server(answer: Callable[[socket.socket], None]) -> Iterator[tuple[str, list[bytes]]]:
    """A TCP listener on a free loopback address's port 1337 in a thread: each connection is
    handed to ``answer``; yields the address and the first bytes each connection sent."""
    host = free_loopback()
    listener = socket.create_server((host, PORT))
    listener.settimeout(0.2)
    received: list[bytes] = []
    done = threading.Event()

    def serve() -> None:
        while not done.is_set():
            try:
                connection, _ = listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            with connection:
                connection.settimeout(2.0)
                try:
                    received.append(connection.recv(64))
                    answer(connection)
                except OSError:
                    pass

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield host, received
    finally:
        done.set()
        thread.join(5)
        listener.close()
