"""The checks before anything is sent to a robot: the host, a Franka's answer, the protocol
version, the robot file's joints, and the missing extra (fast: fake servers, no simulator)."""

from __future__ import annotations

import socket
import struct
import sys

import pytest
from franka_helpers import fake_server, free_loopback

from unified_ic.cli import main
from unified_ic.exceptions import RobotConnectionError
from unified_ic.franka.protocol import (
    ROBOT_SERVER_VERSION,
    libfranka_server_version,
    probe_robot,
)

HEADER = struct.Struct("<III")


def _connect_reply(status: int, version: int):
    def answer(connection: socket.socket) -> None:
        reply = struct.pack("<HH4x", status, version)
        connection.sendall(HEADER.pack(0, 0, HEADER.size + len(reply)) + reply)
        connection.recv(1)  # until the client closes

    return answer


def test_the_probe_sends_libfranka_s_connect_and_reads_the_version():
    """A robot of our version passes; the request is libfranka's Connect (command 0, the
    version, a UDP port)."""
    with fake_server(_connect_reply(0, ROBOT_SERVER_VERSION)) as (host, received):
        answer = probe_robot(host, ROBOT_SERVER_VERSION, timeout=2.0)
    assert answer.version == ROBOT_SERVER_VERSION and answer.host == host
    command, _, size = HEADER.unpack(received[0][:12])
    version, port = struct.unpack("<HH", received[0][12:16])
    assert (command, size, version) == (0, 16, ROBOT_SERVER_VERSION) and port > 0


def test_a_robot_of_another_version_is_named_with_both_versions():
    """As a real Franka does: status 1 (incompatible) with its own version, 5 (libfranka
    0.9's); and a server that accepts but says another version."""
    for status in (1, 0):
        with (
            fake_server(_connect_reply(status, 5)) as (host, _),
            pytest.raises(RobotConnectionError) as error,
        ):
            probe_robot(host, ROBOT_SERVER_VERSION, timeout=2.0)
        message = str(error.value)
        assert "speaks robot server version 5" in message
        assert f"pylibfranka here speaks version {ROBOT_SERVER_VERSION}" in message


def test_a_host_that_is_no_franka_or_is_not_there_is_named_in_one_line():
    host = free_loopback()  # nothing listens there
    with pytest.raises(RobotConnectionError, match="connection refused"):
        probe_robot(host, ROBOT_SERVER_VERSION, timeout=1.0)
    silent = r"is no Franka: .* did not answer .* 0.5 s"
    with (
        fake_server(lambda c: c.recv(1)) as (host, _),  # accepts, never answers
        pytest.raises(RobotConnectionError, match=silent),
    ):
        probe_robot(host, ROBOT_SERVER_VERSION, timeout=0.5)
    with (
        fake_server(lambda c: c.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")) as (host, _),
        pytest.raises(RobotConnectionError, match="is no Franka: its answer"),
    ):
        probe_robot(host, ROBOT_SERVER_VERSION, timeout=1.0)
    with pytest.raises(RobotConnectionError, match="does not resolve"):
        probe_robot("no-such-robot.invalid", ROBOT_SERVER_VERSION, timeout=1.0)


def test_pylibfranka_releases_map_to_their_protocol_version():
    assert libfranka_server_version("0.21.3") == 10
    assert libfranka_server_version("0.18.0") == 10
    with pytest.raises(RobotConnectionError, match=r"pylibfranka 0\.9\.2 is not a release"):
        libfranka_server_version("0.9.2")


def _franka(capsys, tmp_path, *arguments: str) -> tuple[int, list[str]]:
    """``unified-ic franka`` in this process: its status and stderr's lines."""
    status = main(["franka", *arguments, "--realtime-config", "ignore",
                   "--out", str(tmp_path / "out"), "--quiet"])  # fmt: skip
    return status, capsys.readouterr().err.strip().splitlines()


def test_the_command_names_a_bad_robot_in_one_line_exit_2_and_writes_nothing(capsys, tmp_path):
    """Nothing listening, no Franka, another version: one line each, exit 2, no output."""
    cases = {
        "connection refused": None,
        "is no Franka": lambda c: c.sendall(b"garbage that is no header"),
        "speaks robot server version 5": _connect_reply(1, 5),
    }
    for expected, answer in cases.items():
        if answer is None:
            status, lines = _franka(capsys, tmp_path, "table_press", "--host", free_loopback())
        else:
            with fake_server(answer) as (host, _):
                status, lines = _franka(capsys, tmp_path, "table_press", "--host", host)
        assert status == 2, lines
        assert len(lines) == 1 and expected in lines[0], lines
        assert lines[0].startswith("unified-ic franka: error:")
        assert list(tmp_path.iterdir()) == []


def test_a_robot_file_without_7_joints_is_refused_before_connecting(capsys, tmp_path):
    """The UR5's 6 joints: refused before anything reaches the robot (no connection)."""
    with fake_server(_connect_reply(0, ROBOT_SERVER_VERSION)) as (host, received):
        status, lines = _franka(capsys, tmp_path, "table_press", "--robot", "ur5", "--host", host)
    assert status == 2 and len(lines) == 1
    assert "has 6 arm joints" in lines[0] and "a Franka has 7" in lines[0]
    assert received == [] and list(tmp_path.iterdir()) == []


def test_without_pylibfranka_the_command_says_what_to_install(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "pylibfranka", None)  # import pylibfranka fails
    status = main(["franka", "table_press", "--host", "127.0.0.1", "--out", str(tmp_path / "o")])
    error = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(error) == 1
    assert "pylibfranka is not installed" in error[0] and "unified-ic[franka]" in error[0]


def test_the_torque_limits_cannot_be_turned_off_on_a_robot(capsys, tmp_path):
    """writeOnce sends the torque unfiltered: the controller's limits are the only ones."""
    with fake_server(_connect_reply(0, ROBOT_SERVER_VERSION)) as (host, received):
        for key in ("torque", "torque_rate"):
            status, lines = _franka(capsys, tmp_path, "table_press", "--robot", "fr3", "--host",
                                    host, "--set", f"controller.limits.{key}=false")  # fmt: skip
            assert status == 2 and len(lines) == 1
            assert f"controller.limits.{key} = false is not allowed on a robot" in lines[0]
    assert received == [] and list(tmp_path.iterdir()) == []
