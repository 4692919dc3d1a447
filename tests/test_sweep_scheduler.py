"""The address given to ``sweep --scheduler``: every problem with it is one line and exit
status 2 within the connect timeout, before anything is written: a malformed or empty
address, nothing listening, a listener that accepts and never speaks, one that speaks
another protocol. The listeners are started here on 127.0.0.1 and closed after."""

from __future__ import annotations

import contextlib
import socket
import subprocess
import sys
import threading
from collections.abc import Iterator

import pytest

from unified_ic.cli import main
from unified_ic.sweep import cluster

#: The connect timeout in these tests [s] (the command's is 10 s).
TIMEOUT_S = 2.0
#: How long a command may take here before it counts as hanging [s]: its start-up and plan,
#: and the timeout, with room for a loaded machine.
HANG_S = 90.0


@contextlib.contextmanager
def listener(mode: str) -> Iterator[str]:
    """A TCP listener on 127.0.0.1 that accepts and then says nothing (``silent``) or answers
    as a web server would (``http``); its address; closed at the end."""
    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(0.1)
    stop = threading.Event()
    connections: list[socket.socket] = []

    def serve() -> None:
        while not stop.is_set():
            try:
                connection, _ = server.accept()
            except TimeoutError:
                continue
            connections.append(connection)
            if mode == "http":
                connection.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        stop.set()
        thread.join(10)
        for connection in connections:
            connection.close()
        server.close()


def _closed_port() -> str:
    with socket.create_server(("127.0.0.1", 0)) as probe:
        port = probe.getsockname()[1]
    return f"tcp://127.0.0.1:{port}"  # nothing listens there now


def _sweep(quick_press: str, out, scheduler: str) -> int:
    """``sweep --scheduler`` in a thread of its own, which must end within :data:`HANG_S`."""
    status: list[int] = []
    command = ["sweep", quick_press, "--grid", "controller.n=0.5", "--scheduler", scheduler,
               "--out", str(out), "--quiet"]  # fmt: skip
    thread = threading.Thread(target=lambda: status.append(main(command)), daemon=True)
    thread.start()
    thread.join(HANG_S)
    assert not thread.is_alive(), f"the sweep still waits after {HANG_S:g} s"
    assert status, "the sweep raised"
    return status[0]


@pytest.mark.parametrize(
    ("address", "fragment"),
    [
        ("", "argument --scheduler: '' is not allowed"),
        ("foo", "argument --scheduler: 'foo' is not allowed"),
        ("http://127.0.0.1:8786", "argument --scheduler: 'http://127.0.0.1:8786' is not"),
        ("tcp://127.0.0.1", "expected a scheduler's address tcp://HOST:PORT"),
        ("tcp://127.0.0.1:0", "with a port in [1, 65535]"),
        ("tcp://127.0.0.1:70000", "with a port in [1, 65535]"),
        ("tcp://127.0.0.1:8786/x", "is not allowed"),
    ],
)
def test_a_malformed_or_empty_address_is_bad_input(quick_press, tmp_path, capsys, address,
                                                   fragment):  # fmt: skip
    """An empty address (an unset variable) is no address, not "no cluster": it does not
    run the sweep on local workers."""
    out = tmp_path / "out"
    assert _sweep(quick_press, out, address) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and fragment in error, error
    assert not out.exists()


@pytest.mark.parametrize(
    ("where", "fragment"),
    [
        ("nothing", "cannot reach the Dask scheduler at"),
        ("silent", f"did not answer as a Dask scheduler within {TIMEOUT_S:g} s"),
        ("http", "is not a Dask scheduler (its answer is not in Dask's protocol"),
    ],
)
def test_an_address_where_no_scheduler_answers_is_one_line_within_the_timeout(
    quick_press, tmp_path, capsys, monkeypatch, where, fragment
):
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT_S", TIMEOUT_S)
    out = tmp_path / "out"
    with contextlib.ExitStack() as stack:
        address = _closed_port() if where == "nothing" else stack.enter_context(listener(where))
        assert _sweep(quick_press, out, address) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and fragment in error and address in error, error
    assert not out.exists()


def test_a_malformed_address_in_a_real_process_prints_one_line_and_no_traceback(tmp_path):
    """What the user sees: the process's own stderr, where a half-made Dask client used to
    add an "Exception ignored" traceback on its way out."""
    out = tmp_path / "out"
    command = [sys.executable, "-m", "unified_ic", "sweep", "table_press", "--grid",
               "controller.n=0.5", "--scheduler", "foo", "--out", str(out)]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.count("\n") == 1 and "'foo' is not allowed" in result.stderr
    assert not out.exists()


def test_the_address_check_names_what_is_allowed():
    for good in ("tcp://127.0.0.1:8786", "tls://scheduler.example:8786", "10.0.0.1:8786",
                 "tcp://[::1]:8786", "ws://host-1.lan:80"):  # fmt: skip
        assert cluster.check_address(good) == good
    with pytest.raises(ValueError, match=r"--scheduler = 'udp://h:1' is not allowed"):
        cluster.check_address("udp://h:1")
