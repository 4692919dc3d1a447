"""Sweeps on a real dask.distributed cluster: a scheduler and two workers started here as
subprocesses on 127.0.0.1 (no dashboard), torn down after; the same points as the local
engine, to the bit; a worker killed in the middle of a sweep."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from unified_ic.cli import main
from unified_ic.sweep.results import read_results

pytestmark = pytest.mark.slow

DASK = str(Path(sys.executable).with_name("dask"))
TIMES = {"point_wall_time_s", "startup_s", "wall_time_s", "realtime_factor"}
GRID = ["--grid", "world.table.stiffness=1e4,2e5", "--grid", "controller.n=0.2,0.8"]


def _metrics(path: Path) -> list[dict[str, str]]:
    return [{k: v for k, v in row.items() if k not in TIMES} for row in read_results(path)]


def _wait(condition, seconds: float, what: str) -> None:
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{what} within {seconds:g} s")
        time.sleep(0.1)


class Cluster:
    """A scheduler and its workers, each a process of its own."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.file = folder / "scheduler.json"
        self.processes: list[subprocess.Popen] = []
        self.workers: list[subprocess.Popen] = []

    def _start(self, *args: str) -> subprocess.Popen:
        env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
        with (self.folder / f"process-{len(self.processes)}.log").open("w") as log:
            process = subprocess.Popen([DASK, *args], stdout=log, stderr=subprocess.STDOUT, env=env)
        self.processes.append(process)
        return process

    def start(self, workers: int) -> None:
        self._start("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                    "--scheduler-file", str(self.file))  # fmt: skip
        _wait(self.file.exists, 60, "the scheduler did not start")
        for _ in range(workers):
            self.add_worker()
        self.wait_for(workers)

    def add_worker(self) -> None:
        self.workers.append(self._start(
            "worker", "--scheduler-file", str(self.file), "--host", "127.0.0.1", "--nthreads",
            "1", "--no-nanny", "--no-dashboard", "--death-timeout", "60",
        ))  # fmt: skip

    @property
    def address(self) -> str:
        return json.loads(self.file.read_text())["address"]

    def wait_for(self, count: int) -> None:
        from distributed import Client

        with Client(self.address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(count, timeout=120)

    def stop(self) -> None:
        for process in reversed(self.processes):
            if process.poll() is None:
                process.terminate()
        for process in self.processes:
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(timeout=5)
            if process.poll() is None:
                process.kill()
                process.wait(timeout=20)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory) -> Iterator[Cluster]:
    running = Cluster(tmp_path_factory.mktemp("cluster"))
    try:
        running.start(workers=2)
        yield running
    finally:
        running.stop()


def test_the_cluster_gives_the_local_engine_s_numbers_to_the_bit(quick_press, tmp_path, cluster,
                                                                 capsys):  # fmt: skip
    local, remote = tmp_path / "local", tmp_path / "remote"
    assert main(["sweep", quick_press, *GRID, "--jobs", "2", "--out", str(local), "--quiet"]) == 0
    capsys.readouterr()
    command = ["sweep", quick_press, *GRID, "--scheduler", cluster.address, "--out", str(remote)]
    assert main([*command, "--quiet", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["points"] == data["ran"] == 4 and data["failed"] == 0
    assert _metrics(remote / "results.csv") == _metrics(local / "results.csv")
    assert (remote / "map.png").exists()


def test_a_sweep_completes_with_every_point_once_when_a_worker_dies(quick_press, tmp_path,
                                                                    cluster):  # fmt: skip
    out = tmp_path / "lost"
    grid = ["--grid", "world.table.stiffness=lin:1e4:1e5:3", "--grid", "controller.n=0.3,0.7"]
    command = [sys.executable, "-m", "unified_ic", "sweep", quick_press, *grid,
               "--scheduler", cluster.address, "--out", str(out), "--quiet"]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    results = out / "results.csv"
    try:
        _wait(lambda: results.exists() and len(read_results(results)) >= 1, 180, "no point")
        victim = cluster.workers[0]
        victim.send_signal(signal.SIGKILL)  # in the middle of its next point
        victim.wait(timeout=20)
        out_text, err = process.communicate(timeout=300)
    finally:
        if process.poll() is None:
            process.kill()
        cluster.add_worker()  # the next tests have two workers again
        cluster.wait_for(2)
    assert process.returncode == 0, err
    assert "6 points (6 run now" in out_text
    points = [row["point"] for row in read_results(results)]
    assert points == [str(i) for i in range(6)]  # every point, once
    assert all(row["error"] == "" for row in read_results(results))


def test_an_unreachable_scheduler_is_one_line_and_exit_2(quick_press, tmp_path, capsys,
                                                         monkeypatch):  # fmt: skip
    from unified_ic.sweep import cluster

    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT_S", 2.0)
    out = tmp_path / "none"
    command = ["sweep", quick_press, "--grid", "controller.n=0.5", "--out", str(out)]
    assert main([*command, "--scheduler", "tcp://127.0.0.1:9"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "cannot reach the Dask scheduler" in error, error
    assert not out.exists()


def test_a_scheduler_lost_mid_sweep_fails_the_sweep_not_its_points(quick_press, tmp_path):
    """The scheduler killed while points run: the command stops with status 1 and says how
    to go on; the finished rows stay and no point is recorded as failed; --resume runs the
    rest (here on local workers)."""
    lost = Cluster(tmp_path / "lost")
    lost.folder.mkdir()
    out = tmp_path / "sweep"
    grid = ["--grid", "controller.n=lin:0.2:0.8:4"]
    try:
        lost.start(workers=1)
        command = [sys.executable, "-m", "unified_ic", "sweep", quick_press, *grid,
                   "--out", str(out), "--quiet"]  # fmt: skip
        process = subprocess.Popen([*command, "--scheduler", lost.address], text=True,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
        results = out / "results.csv"
        try:
            _wait(lambda: results.exists() and len(read_results(results)) >= 1, 180, "no point")
            lost.processes[0].send_signal(signal.SIGKILL)  # the scheduler
            lost.processes[0].wait(timeout=20)
            _, err = process.communicate(timeout=120)
        finally:
            if process.poll() is None:
                process.kill()
                process.communicate(timeout=20)
    finally:
        lost.stop()
    assert process.returncode == 1, err
    lines = err.splitlines()
    assert len(lines) == 2 and "continue with --resume" in lines[0], err
    assert "lost the Dask scheduler at" in lines[1], err
    rows = read_results(results)
    assert 1 <= len(rows) < 4 and all(row["error"] == "" for row in rows), rows
    done = subprocess.run([*command, "--jobs", "1", "--resume"], capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert f"4 points ({4 - len(rows)} run now" in done.stdout
    assert [row["point"] for row in read_results(results)] == ["0", "1", "2", "3"]
    assert all(row["error"] == "" for row in read_results(results))
