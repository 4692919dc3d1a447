"""A sweep's points on the workers of a running dask.distributed scheduler.

:func:`connect` checks the address, asks whatever listens there who it is (bounded by
:data:`CONNECT_TIMEOUT_S`: a listener that accepts and never answers, or answers in another
protocol, is found out in that time), and only then makes the client. A problem with the
address is :class:`ClusterError` (the user's input: nothing has run). A cluster lost in the
middle of a sweep (the scheduler killed, the connection cut) is :class:`ClusterLostError`,
the sweep's failure: the points not finished are not the points' failures.
"""

from __future__ import annotations

import asyncio
import contextlib
import re
import threading
from collections.abc import Generator, Sequence
from concurrent.futures import CancelledError
from typing import Any

from unified_ic.exceptions import InvalidParameterError, UnifiedICError
from unified_ic.sweep.point import PointOutcome, PointTask, run_point, worker_version

__all__ = [
    "CONNECT_TIMEOUT_S",
    "ClusterError",
    "ClusterLostError",
    "check_address",
    "cluster_outcomes",
    "connect",
]

#: How long to wait for the scheduler to answer, and for a first worker to join [s].
CONNECT_TIMEOUT_S = 10.0
#: The schemes of a scheduler's address (dask.distributed's own comms).
SCHEMES = ("tcp", "tls", "ws", "wss")
_ADDRESS = re.compile(
    r"(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?"
    r"(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>[0-9]{1,5})"
)
_ALLOWED = (
    "a scheduler's address tcp://HOST:PORT (or tls://, ws://, wss://; HOST:PORT is tcp) with "
    "a port in [1, 65535]"
)


class ClusterError(UnifiedICError):
    """The Dask scheduler cannot be reached, is no scheduler, has no workers, or runs
    another version."""


class ClusterLostError(UnifiedICError, ConnectionError):
    """The Dask scheduler was lost in the middle of a sweep (not the points' failure)."""


def _one_line(error: BaseException) -> str:
    return " ".join(f"{type(error).__name__}: {error}".split()).rstrip(": ")


def check_address(address: str) -> str:
    """``address`` if it is a scheduler's address (see :data:`SCHEMES`), else
    :class:`~unified_ic.exceptions.InvalidParameterError` (an empty one too: it is not
    "no cluster")."""
    match = _ADDRESS.fullmatch(address)
    scheme = match and match["scheme"]
    if match is None or (scheme and scheme not in SCHEMES) or not 1 <= int(match["port"]) <= 65535:
        raise InvalidParameterError("--scheduler", address, _ALLOWED)
    return address


def _identity(address: str, timeout: float) -> Any:
    """What the listener at ``address`` says it is (Dask's ``identity``), asked in a thread
    of its own and given up after ``timeout``; raises what went wrong."""
    from distributed.comm import connect as open_comm
    from distributed.security import Security

    security = Security().get_connection_args("client")  # as the client gets it (dask config)

    async def ask() -> Any:
        # connecting gives up first (nothing listens: OSError), the whole question later (a
        # listener that accepts and never answers: TimeoutError)
        comm = await open_comm(address, timeout=0.8 * timeout, **security)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    async def bounded() -> Any:
        return await asyncio.wait_for(ask(), timeout)

    answer: list[Any] = []

    def run() -> None:
        try:
            answer.append(asyncio.run(bounded()))
        except BaseException as error:  # handed to the caller (e.g. MemoryError on garbage)
            answer.append(error)

    thread = threading.Thread(target=run, name="unified_ic-scheduler-probe", daemon=True)
    thread.start()
    thread.join(timeout + 1.0)
    if not answer:
        raise TimeoutError
    if isinstance(answer[0], BaseException):
        raise answer[0]
    return answer[0]


def _check_scheduler(address: str, timeout: float) -> None:
    """Raise :class:`ClusterError` unless a Dask scheduler answers at ``address``."""
    hint = "start one with 'dask scheduler' and its workers with 'dask worker ADDRESS'"
    try:
        identity = _identity(address, timeout)
    except TimeoutError:
        raise ClusterError(
            f"the listener at {address} did not answer as a Dask scheduler within {timeout:g} "
            f"s (it accepts connections but says nothing a scheduler says); {hint}"
        ) from None
    except OSError as error:
        raise ClusterError(
            f"cannot reach the Dask scheduler at {address} within {timeout:g} s "
            f"({_one_line(error)}); {hint}"
        ) from None
    except Exception as error:  # a listener speaking another protocol (Dask misreads it)
        raise ClusterError(
            f"the listener at {address} is not a Dask scheduler (its answer is not in "
            f"Dask's protocol: {type(error).__name__} reading it); {hint}"
        ) from None
    kind = identity.get("type") if isinstance(identity, dict) else None
    if kind != "Scheduler":
        raise ClusterError(
            f"{address} is {'a Dask ' + str(kind) if kind else 'no Dask scheduler'}, not a "
            f"scheduler; give the scheduler's address (its workers were started with it)"
        )


def connect(address: str) -> Any:
    """A client of the scheduler at ``address`` with at least one worker, all of them running
    this version of unified_ic.

    Raises:
        InvalidParameterError: ``address`` is not a scheduler's address.
        ClusterError: No scheduler answers within :data:`CONNECT_TIMEOUT_S` (nothing
            listens, or something that is not a scheduler), no worker joins within it, or a
            worker runs another version.
    """
    from distributed import Client

    from unified_ic import __version__

    check_address(address)
    timeout = CONNECT_TIMEOUT_S
    _check_scheduler(address, timeout)
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except Exception as error:
        raise ClusterError(
            f"cannot connect to the Dask scheduler at {address} ({_one_line(error)})"
        ) from None
    try:
        client.wait_for_workers(1, timeout=timeout)
        versions = client.run(worker_version)
    except (OSError, TimeoutError) as error:
        _let_go(client, [])
        raise ClusterError(
            f"the Dask scheduler at {address} has no worker after {timeout:g} s "
            f"({type(error).__name__}); start one with 'dask worker {address}'"
        ) from None
    other = {worker: version for worker, version in versions.items() if version != __version__}
    if other:
        worker, version = next(iter(other.items()))
        _let_go(client, [])
        raise ClusterError(
            f"the Dask worker {worker} runs unified_ic {version}, this is {__version__}: "
            "install the same version on every worker"
        )
    return client


def _let_go(client: Any, futures: list[Any]) -> None:
    """Cancel ``futures`` (if the scheduler is still there) and close ``client``, bounded
    in time whatever state the connection is in."""
    if futures and client.status == "running":
        with contextlib.suppress(Exception):
            client.cancel(futures)
    with contextlib.suppress(Exception):
        client.close(timeout=CONNECT_TIMEOUT_S)


def _outcome(future: Any, index: int, client: Any, address: str) -> PointOutcome:
    """The outcome of ``future`` (point ``index``); a lost cluster raises."""
    from distributed import KilledWorker

    try:
        return future.result()
    except KilledWorker as error:  # the point kills every worker it is given: its failure
        return PointOutcome(index, error=f"internal error: {_one_line(error)}")
    except Exception as error:
        if isinstance(error, CancelledError | OSError | TimeoutError) or client.status != "running":
            raise ClusterLostError(
                f"lost the Dask scheduler at {address} ({_one_line(error)})"
            ) from None
        return PointOutcome(index, error=f"internal error: {_one_line(error)}")


def cluster_outcomes(
    tasks: Sequence[PointTask], client: Any
) -> Generator[PointOutcome, None, None]:
    """Run ``tasks`` on the workers of ``client``'s scheduler (see :func:`connect`) and yield
    their outcomes as they finish; the client is closed at the end.

    A worker lost in the middle of a point is replaced: the scheduler runs the point again
    elsewhere, and it is yielded once. A point that kills every worker it is given (Dask's
    ``allowed-failures``) is yielded with its error.

    Raises:
        ClusterLostError: The scheduler was lost (killed, cut off, or the points
            cancelled): the points not yielded have not run to the end.
    """
    from distributed import as_completed

    address = str(getattr(client.scheduler, "address", None) or "the scheduler")
    futures: dict[Any, int] = {}
    try:
        try:
            with client.as_current():
                submitted = client.map(run_point, list(tasks), pure=False)
                futures = dict(zip(submitted, (task.index for task in tasks), strict=True))
                completed = as_completed(submitted)
        except Exception as error:
            raise ClusterLostError(
                f"lost the Dask scheduler at {address} ({_one_line(error)})"
            ) from None
        for future in completed:
            outcome = _outcome(future, futures[future], client, address)
            future.release()
            yield outcome
    finally:
        _let_go(client, list(futures))
