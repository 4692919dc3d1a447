"""Atomic outputs (modes, no leftovers, parents only on success), strict JSON, range checks."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from unified_ic import outputs
from unified_ic.exceptions import InvalidParameterError
from unified_ic.outputs import (
    OutputBusyError,
    atomic_directory,
    atomic_file,
    exclusive_output,
    finite_json,
    json_text,
    output_problem,
)
from unified_ic.validation import check_integer, check_range, format_number, samples_in


def tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.fixture
def umask():
    """Set a umask for the test and restore the old one."""
    previous = os.umask(0o022)

    def set_mask(mask: int) -> None:
        os.umask(mask)

    yield set_mask
    os.umask(previous)


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_new_file_and_folder_modes_follow_the_umask(tmp_path, umask, mask):
    umask(mask)
    with atomic_file(tmp_path / "a.txt") as temporary:
        temporary.write_text("x")
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o666 & ~mask
    with atomic_directory(tmp_path / "run") as staging:
        (staging / "b.txt").write_text("y")
    assert (tmp_path / "run").stat().st_mode & 0o777 == 0o777 & ~mask
    assert (tmp_path / "run" / "b.txt").stat().st_mode & 0o777 == 0o666 & ~mask


def test_a_replaced_file_keeps_its_mode_and_gets_the_new_content(tmp_path, umask):
    umask(0o022)
    target = tmp_path / "a.txt"
    target.write_text("old")
    target.chmod(0o600)
    with atomic_file(target) as temporary:
        assert temporary.suffix == ".txt" and temporary.read_text() == ""
        temporary.write_text("new")
    assert target.read_text() == "new" and target.stat().st_mode & 0o777 == 0o600
    assert tree(tmp_path) == ["a.txt"]


def test_failures_leave_no_parents_and_no_staging(tmp_path):
    for manager, target in (
        (atomic_file, tmp_path / "a" / "b" / "x.png"),
        (atomic_directory, tmp_path / "a" / "b" / "run"),
    ):
        with pytest.raises(RuntimeError), manager(target) as staging:
            # staged in the nearest existing folder, which is tmp_path
            assert staging.parent == tmp_path and staging.name.startswith(".")
            raise RuntimeError("work failed")
        assert tree(tmp_path) == []


def test_success_makes_the_parents_only_at_the_end(tmp_path):
    with atomic_file(tmp_path / "a" / "b" / "x.txt") as temporary:
        temporary.write_text("x")
        assert not (tmp_path / "a").exists()
    assert (tmp_path / "a" / "b" / "x.txt").read_text() == "x"
    with atomic_directory(tmp_path / "c" / "run") as staging:
        (staging / "y.txt").write_text("y")
        assert not (tmp_path / "c").exists()
    assert tree(tmp_path) == ["a", "a/b", "a/b/x.txt", "c", "c/run", "c/run/y.txt"]


def test_a_failed_commit_removes_the_parents_it_made(tmp_path, monkeypatch):
    def refuse(*args):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(outputs.os, "replace", refuse)
    with pytest.raises(PermissionError), atomic_file(tmp_path / "a" / "b" / "x.txt") as t:
        t.write_text("x")
    monkeypatch.setattr(outputs.os, "rename", refuse)
    with pytest.raises(PermissionError), atomic_directory(tmp_path / "c" / "run") as staging:
        (staging / "y.txt").write_text("y")
    assert tree(tmp_path) == []


def test_an_existing_folder_keeps_other_files_and_replaces_same_names(tmp_path):
    run = tmp_path / "run"
    (run / "sub").mkdir(parents=True)
    (run / "keep.txt").write_text("keep")
    (run / "sub" / "old.txt").write_text("old")
    with atomic_directory(run) as staging:
        assert staging.parent == run  # staged inside: the parent need not be writable
        (staging / "sub").mkdir()
        (staging / "sub" / "new.txt").write_text("new")
    assert tree(tmp_path) == ["run", "run/keep.txt", "run/sub", "run/sub/new.txt"]


def test_output_problem_names_what_is_wrong(tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "dir.png").mkdir()
    assert output_problem(tmp_path / "file", directory=True) == (
        "it is an existing file (expected a folder)"
    )
    assert output_problem(tmp_path / "dir.png", directory=False) == (
        "it is an existing folder (expected a file name)"
    )
    assert "is a file, not a folder" in output_problem(tmp_path / "file" / "x.png", directory=False)
    assert output_problem(tmp_path / "dir.png", directory=True) is None
    assert output_problem(tmp_path / "new" / "x.png", directory=False) is None
    assert output_problem(tmp_path / "file", directory=False) is None  # replaced
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere" / "deeper")
    assert "broken symbolic link" in output_problem(tmp_path / "dangling" / "x", directory=True)
    # through a folder that does not exist yet and back: fine, and written where it points
    assert output_problem(tmp_path / "new" / ".." / "run", directory=True) is None
    with atomic_directory(tmp_path / "new" / ".." / "run") as staging:
        (staging / "y.txt").write_text("y")
    assert (tmp_path / "run" / "y.txt").read_text() == "y" and not (tmp_path / "new").exists()
    assert not (tmp_path / "nowhere").exists()


def test_unwritable_place_fails_before_any_work(tmp_path):
    with pytest.raises(OSError), atomic_file(Path("/proc/x.png")):
        pytest.fail("the body must not run")


def test_json_is_strict_with_null_for_non_finite_numbers():
    data = {
        "nan": float("nan"),
        "inf": float("inf"),
        "numpy": np.float64("-inf"),
        "array": np.array([1.0, np.nan]),
        "nested": [(np.int64(3), math.inf), {"ok": 0.5, "flag": np.bool_(True)}],
        "path": Path("a/b"),
    }
    text = json_text(data)
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {
        "nan": None,
        "inf": None,
        "numpy": None,
        "array": [1.0, None],
        "nested": [[3, None], {"ok": 0.5, "flag": True}],
        "path": "a/b",
    }
    assert finite_json(2.5) == 2.5 and finite_json(True) is True
    with pytest.raises(TypeError):
        json_text({"object": object()})


def test_range_checks_name_the_whole_interval():
    assert check_range("m", "1e-6", 1e-6, 1e6) == 1e-6
    assert check_range("delta", 100, 0.0, 100.0, low_open=True) == 100.0
    for bad in ("0", "nan", "inf", "abc", None):
        with pytest.raises(InvalidParameterError, match=r"expected a number in \(0, 100\]"):
            check_range("delta", bad, 0.0, 100.0, low_open=True)
    assert check_integer("points", "7", 1, 10) == 7
    assert check_integer("points", np.int64(7), 1) == 7
    for bad in ("0", "11", "2.5", 2.5, "x"):
        with pytest.raises(InvalidParameterError, match=r"an integer in \[1, 10\]"):
            check_integer("points", bad, 1, 10)


def test_format_number_is_short_and_exact():
    assert [format_number(v) for v in (1e9, 1e-6, 3200.0, 0.02, 20000.001, 2e7)] == [
        "1e9",
        "1e-6",
        "3200",
        "0.02",
        "20000.001",
        "2e7",
    ]


def test_samples_in_rejects_an_overflowing_ratio():
    assert samples_in("delta", 0.02, 1e-3) == 20
    with pytest.raises(InvalidParameterError, match="whole number of samples"):
        samples_in("delta", 1e306, 1e-3)
    with pytest.raises(InvalidParameterError, match="dt"):
        samples_in("delta", 0.02, 0.0)


def test_a_second_writer_of_the_same_output_is_refused_while_the_first_works(tmp_path):
    """Two commands into the same --out would race (the last one's files win, mixed with the
    first's): while one writes, the other is refused before any work, and the lock leaves
    nothing behind."""
    from unified_ic.cli import main
    from unified_ic.outputs import OutputBusyError

    target = tmp_path / "run"
    with atomic_directory(target) as staging:
        (staging / "a.txt").write_text("first")
        with pytest.raises(OutputBusyError), atomic_directory(target):
            pass
        with pytest.raises(OutputBusyError), atomic_file(tmp_path / "run"):
            pass
        assert main(["paper", "--out", str(target)]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert (target / "a.txt").read_text() == "first"
    with atomic_directory(target) as staging:  # free again
        (staging / "b.txt").write_text("second")
    assert sorted(p.name for p in target.iterdir()) == ["a.txt", "b.txt"]


def test_a_broken_symbolic_link_as_the_output_is_named_before_any_work(tmp_path):
    link = tmp_path / "out"
    link.symlink_to(tmp_path / "nowhere")
    assert output_problem(link, directory=True) == "it is a broken symbolic link"
    assert output_problem(link, directory=False) == "it is a broken symbolic link"


def test_staging_left_by_a_killed_command_is_removed_by_the_next_writer(tmp_path):
    """SIGKILL leaves a staging area nobody removes: the next command for the same output
    (holding its lock) removes it, and leaves another output's staging alone, a live one of
    another output of the same name included."""
    script = (
        "import sys, time\n"
        "from pathlib import Path\n"
        "from unified_ic.outputs import atomic_directory\n"
        "with atomic_directory(Path(sys.argv[1])) as staging:\n"
        "    (staging / 'log.npz').write_text('half')\n"
        "    print(staging, flush=True)\n"
        "    time.sleep(60)\n"
    )
    command = [sys.executable, "-c", script, str(tmp_path / "new" / "run")]
    with subprocess.Popen(command, stdout=subprocess.PIPE, text=True) as process:
        try:
            killed = Path(process.stdout.readline().strip())
        finally:
            process.kill()
            process.wait(timeout=20)
    assert killed.parent == tmp_path and (killed / "log.npz").exists()
    (tmp_path / ".map.partial-89abcdef.json").write_text("another output's")
    with atomic_directory(tmp_path / "other" / "run") as live:  # another output named run
        with atomic_directory(tmp_path / "new" / "run") as staging:
            (staging / "summary.json").write_text("{}")
        with atomic_file(tmp_path / "map.png") as temporary:
            temporary.write_text("png")
        assert not killed.exists() and live.is_dir()
        (live / "mine.txt").write_text("mine")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        ".map.partial-89abcdef.json", "map.png", "new", "other",
    ]  # fmt: skip
    assert (tmp_path / "other" / "run" / "mine.txt").read_text() == "mine"


_MANAGERS = {"folder": atomic_directory, "file": atomic_file, "in place": exclusive_output}


@pytest.mark.parametrize("manager", ["folder", "file"])
def test_concurrent_writers_of_different_outputs_of_the_same_name_both_finish(tmp_path, manager):
    """``out/a/run`` and ``out/b/run`` (neither folder there yet) are staged side by side in
    ``out``: the second writer, while the first works, must not take the first's staging
    area for a stale one, and both results arrive whole."""
    name = "run" if manager == "folder" else "map.png"
    first_in, second_done = threading.Event(), threading.Event()
    errors: list[BaseException] = []

    def write(target: Path, text: str, first: bool) -> None:
        try:
            with _MANAGERS[manager](target) as staged:
                path = staged / "result.txt" if manager == "folder" else staged
                with path.open("w") as stream:  # as a figure or an archive is written
                    if first:
                        first_in.set()
                        assert second_done.wait(20)  # the other one writes meanwhile
                    stream.write(text)
        except BaseException as error:
            errors.append(error)
        finally:
            if not first:
                second_done.set()

    first = threading.Thread(target=write, args=(tmp_path / "a" / name, "a", True))
    first.start()
    assert first_in.wait(20)
    write(tmp_path / "b" / name, "b", False)
    first.join(30)
    assert errors == []
    for folder in ("a", "b"):
        target = tmp_path / folder / name
        assert (target / "result.txt" if manager == "folder" else target).read_text() == folder
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b"]


def _spellings(tmp_path: Path) -> dict[str, Path]:
    (tmp_path / "sub").mkdir()
    (tmp_path / "link").symlink_to(tmp_path)
    return {"dotdot": tmp_path / "sub" / ".." / "x", "symlink": tmp_path / "link" / "x",
            "relative": Path(os.path.relpath(tmp_path / "x"))}  # fmt: skip


@pytest.mark.parametrize("manager", list(_MANAGERS))
@pytest.mark.parametrize("spelling", ["dotdot", "symlink", "relative"])
def test_equal_outputs_spelled_differently_are_one_output(tmp_path, manager, spelling):
    """Two writers at once of ``x`` and of the same folder spelled ``sub/../x`` or through a
    symbolic link to its parent: exactly one is refused as busy, the other's result is
    whole."""
    targets = [tmp_path / "x", _spellings(tmp_path)[spelling]]
    tried = [threading.Event(), threading.Event()]
    refused: list[int] = []
    errors: list[BaseException] = []

    def write(me: int) -> None:
        try:
            with _MANAGERS[manager](targets[me]) as staged:
                tried[me].set()
                assert tried[1 - me].wait(20)  # hold it while the other one tries
                if manager == "folder":
                    (staged / "result.txt").write_text(str(me))
                elif manager == "file":
                    staged.write_text(str(me))
        except OutputBusyError:
            refused.append(me)
            tried[me].set()
        except BaseException as error:
            errors.append(error)
            tried[me].set()

    threads = [threading.Thread(target=write, args=(me,)) for me in (0, 1)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(30)
    assert errors == [] and len(refused) == 1
    winner = 1 - refused[0]
    if manager == "folder":
        assert (tmp_path / "x" / "result.txt").read_text() == str(winner)
    elif manager == "file":
        assert (tmp_path / "x").read_text() == str(winner)
    assert sorted(p.name for p in tmp_path.iterdir()) == (
        ["link", "sub"] if manager == "in place" else ["link", "sub", "x"]
    )


def test_a_released_lock_is_never_held_twice(tmp_path, monkeypatch):
    """A writer that opened the lock file just before the holder released it takes the lock
    on that file; a third writer then must find it taken (a lock file removed on release
    would give the third a new file and a second lock)."""
    from unified_ic import output_locks

    real_flock = output_locks.fcntl.flock
    opened, released = threading.Event(), threading.Event()

    def slow_flock(handle: int, operation: int) -> None:
        if threading.current_thread().name == "late":
            opened.set()
            assert released.wait(20)
        real_flock(handle, operation)

    monkeypatch.setattr(output_locks.fcntl, "flock", slow_flock)
    target = tmp_path / "run"
    late_in, late_may_leave = threading.Event(), threading.Event()

    def late() -> None:
        with exclusive_output(target):
            late_in.set()
            late_may_leave.wait(20)

    with exclusive_output(target):
        thread = threading.Thread(target=late, name="late")
        thread.start()
        assert opened.wait(20)
    released.set()
    try:
        assert late_in.wait(20)
        with pytest.raises(OutputBusyError), exclusive_output(target):
            pass
    finally:
        late_may_leave.set()
        thread.join(30)


def test_a_writable_output_folder_under_a_read_only_parent_is_written(tmp_path, unwritable):
    """The lock goes to the cache, not beside the output: an existing writable output folder
    whose parent takes no new entries (read-only; immutable when the tests run as root) is
    written (as a folder, a file in it, in place)."""
    parent = tmp_path / "parent"
    run = parent / "run"
    run.mkdir(parents=True)
    (run / "old.txt").write_text("old")
    with unwritable(parent):
        with atomic_directory(run) as staging:
            (staging / "new.txt").write_text("new")
        with atomic_file(run / "map.png") as temporary:
            temporary.write_text("png")
        with exclusive_output(run):
            (run / "row.csv").write_text("1")
        assert sorted(p.name for p in parent.iterdir()) == ["run"]
    assert sorted(p.name for p in run.iterdir()) == ["map.png", "new.txt", "old.txt", "row.csv"]


def test_an_unwritable_cache_puts_the_locks_elsewhere_with_one_warning(tmp_path, monkeypatch,
                                                                       caplog):  # fmt: skip
    """With a cache folder that cannot be made (a file where a folder should be: this bites
    as root too), the locks go to a folder of this user in the temporary folder, said once;
    they still lock."""
    import tempfile

    from unified_ic import output_locks

    (tmp_path / "file").write_text("x")
    monkeypatch.setenv("UNIFIED_IC_CACHE", str(tmp_path / "file" / "cache"))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    monkeypatch.setattr(output_locks, "_WARNED", [])
    (tmp_path / "tmp").mkdir()
    with caplog.at_level("WARNING", logger="unified_ic"):
        with atomic_directory(tmp_path / "run") as staging:
            (staging / "a.txt").write_text("a")
            with pytest.raises(OutputBusyError), atomic_directory(tmp_path / "run"):
                pass
        with atomic_file(tmp_path / "map.png") as temporary:
            temporary.write_text("png")
    warnings = [record.getMessage() for record in caplog.records]
    assert len(warnings) == 1 and "cannot write the cache folder" in warnings[0], warnings
    assert str(tmp_path / "tmp" / f"unified_ic-{os.geteuid()}" / "locks") in warnings[0]
    assert (tmp_path / "run" / "a.txt").read_text() == "a"
