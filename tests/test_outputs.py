"""Atomic outputs (modes, no leftovers, parents only on success), strict JSON, range checks."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from unified_ic import outputs
from unified_ic.exceptions import InvalidParameterError
from unified_ic.outputs import (
    atomic_directory,
    atomic_file,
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
    (holding its lock) removes it, and leaves another output's staging alone."""
    (tmp_path / ".run.partial-0123abcd").mkdir()
    (tmp_path / ".run.partial-0123abcd" / "log.npz").write_text("half")
    (tmp_path / ".map.partial-89abcdef.png").write_text("half")
    (tmp_path / ".map.partial-89abcdef.json").write_text("another output's")
    with atomic_directory(tmp_path / "run") as staging:
        (staging / "summary.json").write_text("{}")
    with atomic_file(tmp_path / "map.png") as temporary:
        temporary.write_text("png")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        ".map.partial-89abcdef.json", "map.png", "run",
    ]  # fmt: skip
