"""Progress bars on a standard error that is no terminal (a pipe, a log file): the final
state is written once, the bar's line is ended, and a command's last line (an error, a
stop) is a line of its own with nothing of a bar after it. Each case runs in a process of
its own whose standard error is a pipe."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import pytest

TIMEOUT_S = 120  # of a child process (it starts in a second or two)


def _run(script: str) -> tuple[int, str]:
    """The exit status and standard error (carriage returns kept) of ``script``."""
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], capture_output=True,
                            timeout=TIMEOUT_S)  # fmt: skip
    return result.returncode, result.stderr.decode()


@pytest.mark.parametrize(
    "options",
    [
        "mininterval=0",  # every update drawn, the last one too
        "mininterval=3600",  # only the first frame drawn before the close
        "mininterval=0, leave=False",  # a bar that erases itself on a terminal
    ],
)
def test_a_bar_on_a_pipe_writes_its_final_state_once_and_ends_its_line(options):
    status, err = _run(f"""
        import sys
        from unified_ic.progress import progress_bar
        with progress_bar(total=3, desc="demo", {options}) as bar:
            for _ in range(3):
                bar.update(1)
        sys.stderr.write("next line\\n")
    """)
    assert status == 0, err
    assert err.count("3/3") == 1, err
    assert err.endswith("\nnext line\n") and "\n\r" not in err, err


def test_a_stopped_command_s_line_is_its_own_and_no_bar_writes_after_it(tmp_path):
    """A bar its command still holds when a stop arrives (as paper holds its runs' bar):
    it is closed before the one line "terminated", not when it is collected after it."""
    status, err = _run(f"""
        import os, signal, time
        from unified_ic.casestudy import figures
        from unified_ic.cli import main
        from unified_ic.progress import progress_bar

        def paper_figures(*args, **kwargs):
            runs = iter(progress_bar(range(5), desc="case-study runs", mininterval=0))
            next(runs)  # the bar stays open, held by this frame as paper's is by its own
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(30)

        figures.paper_figures = paper_figures
        raise SystemExit(main(["paper", "--out", {str(tmp_path / "paper")!r}]))
    """)
    assert status == 143, err
    lines = err.split("\n")
    assert lines[-2:] == ["unified-ic paper: terminated", ""], err
    assert "case-study runs" in lines[-3] and err.count("\n") == 2, err
    assert not (tmp_path / "paper").exists()


@pytest.mark.slow
def test_paper_stopped_while_its_runs_go_says_so_on_a_line_of_its_own(tmp_path):
    command = [sys.executable, "-m", "unified_ic", "paper", "--out", str(tmp_path / "p"),
               "--jobs", "1"]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert process.stderr is not None
    try:
        seen = b""
        deadline = time.monotonic() + TIMEOUT_S
        while b"case-study runs" not in seen and time.monotonic() < deadline:
            seen += process.stderr.read1(4096)  # the bar's first frame
        process.send_signal(signal.SIGTERM)
        _, rest = process.communicate(timeout=TIMEOUT_S)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate(timeout=20)
    err = (seen + rest).decode()
    assert process.returncode == 143, err
    lines = err.split("\n")
    assert lines[-2:] == ["unified-ic paper: terminated", ""], err[-300:]
    assert err.count("\n") == 2 and "case-study runs" in lines[0], err[-300:]
