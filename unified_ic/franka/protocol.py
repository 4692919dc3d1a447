"""Is there a Franka at HOST that speaks our protocol? Asked before anything else is sent.

libfranka opens a TCP connection to port 1337 of the robot (the Franka Control Interface)
and sends a ``Connect`` request with its protocol version (the *robot server version*) and
the UDP port it receives the states on; the robot answers with a status (0 success, 1
incompatible library version) and its own version. This module sends that request alone,
with short timeouts, and closes the connection again: nothing else reaches the robot, and a
host that is not reachable, a server that is no Franka or a robot of another version is
named in one line before pylibfranka connects (which would wait a minute for a silent
server, and read a state of the wrong layout from a robot of another version).
"""

from __future__ import annotations

import socket
import struct
from dataclasses import dataclass

from unified_ic.exceptions import RobotConnectionError

__all__ = [
    "COMMAND_PORT",
    "ROBOT_SERVER_VERSION",
    "RobotAnswer",
    "libfranka_server_version",
    "probe_robot",
]

#: The TCP port of the Franka Control Interface (libfranka's ``kCommandPort``; fixed).
COMMAND_PORT = 1337
#: The robot server version that libfranka 0.18 ... 0.21 speaks (research_interface::robot::
#: kVersion; the float-based robot state).
ROBOT_SERVER_VERSION = 10
#: The pylibfranka releases whose robot server version is known, as (major, minor) ranges.
_KNOWN_RELEASES = (((0, 18), (0, 21), ROBOT_SERVER_VERSION),)

_HEADER = struct.Struct("<III")  # command, command id, size of the whole message
_CONNECT = 0  # the Connect command
_STATUS = ("success", "incompatible library version")


@dataclass(frozen=True)
class RobotAnswer:
    """What the robot answered to ``Connect``.

    Attributes:
        host: The robot's address.
        version: Its robot server version.
    """

    host: str
    version: int


def libfranka_server_version(release: str) -> int:
    """The robot server version pylibfranka ``release`` (e.g. ``"0.21.3"``) speaks; one line
    naming the known releases if it is not one of them."""
    try:
        major, minor = (int(part) for part in release.split(".")[:2])
    except ValueError:
        major, minor = -1, -1
    for low, high, version in _KNOWN_RELEASES:
        if low <= (major, minor) <= high:
            return version
    known = ", ".join(f"{a[0]}.{a[1]} ... {b[0]}.{b[1]}" for a, b, _ in _KNOWN_RELEASES)
    raise RobotConnectionError(
        f"pylibfranka {release} is not a release whose protocol is known here (known: {known}"
        "; pip install 'unified-ic[franka]' installs one)"
    )


def probe_robot(host: str, version: int, timeout: float = 3.0) -> RobotAnswer:
    """Send libfranka's ``Connect`` request (protocol ``version``) to ``host`` and read the
    answer, within ``timeout`` [s] for each of connecting, sending and reading; the
    connection is closed again. Raises :class:`RobotConnectionError` (one line) if the host
    cannot be reached, does not answer as a Franka does, or speaks another version."""
    where = f"{host}:{COMMAND_PORT}"
    try:
        connection = socket.create_connection((host, COMMAND_PORT), timeout=timeout)
    except socket.gaierror as error:
        raise RobotConnectionError(
            f"cannot reach the robot at {host}: the name does not resolve ({error.strerror})"
        ) from None
    except ConnectionRefusedError:
        raise RobotConnectionError(
            f"cannot reach the robot at {where}: connection refused (no Franka Control "
            "Interface there: is the address right, and FCI enabled in Desk?)"
        ) from None
    except TimeoutError:
        raise RobotConnectionError(
            f"cannot reach the robot at {where}: no answer within {timeout:g} s"
        ) from None
    except OSError as error:
        raise RobotConnectionError(
            f"cannot reach the robot at {where}: {error.strerror or error}"
        ) from None
    with connection, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as states:
        states.bind(("", 0))  # where the robot would send the states (it is closed at once)
        request = _HEADER.pack(_CONNECT, 0, _HEADER.size + 4)
        request += struct.pack("<HH", version, states.getsockname()[1])
        try:
            connection.sendall(request)
            header = _read(connection, _HEADER.size)
            command, _, size = _HEADER.unpack(header)
            if command != _CONNECT or not _HEADER.size + 4 <= size <= 1024:
                raise ValueError(f"a message of command {command} and size {size}")
            status, answered = struct.unpack("<HH", _read(connection, size - _HEADER.size)[:4])
        except TimeoutError:
            raise RobotConnectionError(
                f"{where} is no Franka: it accepted the connection but did not answer "
                f"libfranka's Connect within {timeout:g} s"
            ) from None
        except (OSError, ValueError, struct.error) as error:
            raise RobotConnectionError(
                f"{where} is no Franka: its answer to libfranka's Connect is not a Franka's "
                f"({error})"
            ) from None
    if status != 0 or answered != version:
        said = _STATUS[status] if status < len(_STATUS) else f"status {status}"
        raise RobotConnectionError(
            f"the robot at {host} speaks robot server version {answered} ({said}); "
            f"pylibfranka here speaks version {version}: install the pylibfranka release "
            "for the robot's system version (see docs/robot.md)"
        )
    return RobotAnswer(host, answered)


def _read(connection: socket.socket, size: int) -> bytes:
    """Exactly ``size`` bytes (the peer closing first is an error)."""
    data = b""
    while len(data) < size:
        chunk = connection.recv(size - len(data))
        if not chunk:
            raise ValueError(f"the connection closed after {len(data)} of {size} bytes")
        data += chunk
    return data
