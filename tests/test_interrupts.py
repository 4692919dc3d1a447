"""A stop (SIGTERM, Ctrl-C) whose raise lands inside a ctypes callback (Numba compiling a
kernel) is swallowed by ctypes; it must still stop the command and leave no output."""

from __future__ import annotations

import ctypes
import os
import signal

import pytest

from unified_ic import interrupts
from unified_ic.cli import main
from unified_ic.outputs import atomic_directory

_CALLBACK = ctypes.CFUNCTYPE(None)


def _signal_inside_a_ctypes_callback(number: int) -> None:
    """Send ``number`` to this process from inside a C callback, as when a signal arrives
    while llvmlite calls back into Python; ctypes swallows what the handler raises."""

    def callback() -> None:
        os.kill(os.getpid(), number)
        for _ in range(1000):  # the handler runs between two bytecodes of this loop
            pass

    _CALLBACK(callback)()


@pytest.mark.parametrize(
    ("number", "stop"),
    [(signal.SIGTERM, interrupts.Terminated), (signal.SIGINT, KeyboardInterrupt)],
)
def test_a_swallowed_stop_is_raised_before_the_output_is_published(tmp_path, capsys, number, stop):
    target = tmp_path / "run"
    with interrupts.handling_stops(), pytest.raises(stop), atomic_directory(target) as staging:
        (staging / "log.txt").write_text("half")
        _signal_inside_a_ctypes_callback(number)  # swallowed here...
        (staging / "summary.txt").write_text("done")  # ...so the body goes on
    assert list(tmp_path.iterdir()) == []
    assert "Exception ignored" not in capsys.readouterr().err  # recorded stops are quiet
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_unrelated_unraisable_exceptions_still_reach_the_previous_hook(monkeypatch):
    seen = []
    monkeypatch.setattr("sys.unraisablehook", lambda unraisable: seen.append(unraisable.exc_value))

    def callback() -> None:
        raise ValueError("from a callback")

    with interrupts.handling_stops():
        _CALLBACK(callback)()
        interrupts.raise_if_requested()  # nothing was requested
    assert [type(error) for error in seen] == [ValueError]


def test_the_command_exits_143_when_sigterm_was_swallowed(tmp_path, monkeypatch, capsys):
    from unified_ic.casestudy import runs

    original = runs.run_step_response

    def run_with_a_swallowed_sigterm(*args, **kwargs):
        _signal_inside_a_ctypes_callback(signal.SIGTERM)
        return original(*args, **kwargs)

    monkeypatch.setattr(runs, "run_step_response", run_with_a_swallowed_sigterm)
    out = tmp_path / "run"
    argv = [
        "sim1d",
        "--controller",
        "hybrid",
        "--ke",
        "10",
        "--duration",
        "0.2",
        "--quiet",
        "--out",
        str(out),
    ]
    assert main(argv) == 143
    assert capsys.readouterr().err.strip() == "unified-ic sim1d: terminated"
    assert list(tmp_path.iterdir()) == []


def test_a_live_replay_ended_by_ctrl_c_is_not_a_stop():
    caught = False
    with interrupts.handling_stops():
        try:
            _signal_inside_a_ctypes_callback(signal.SIGINT)
            interrupts.raise_if_requested()
        except KeyboardInterrupt:
            caught = True
            interrupts.acknowledge()
        interrupts.raise_if_requested()  # acknowledged: nothing left to raise
    assert caught  # the swallowed Ctrl-C was raised again, then forgotten
