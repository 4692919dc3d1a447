"""The Meshcat paths of the command line: ``run --meshcat``, ``run --html`` and ``replay``.

The runs are 0.3 s of soft_pad (301 samples, 10 animation frames), so every test is cheap.
No browser is needed: a saved page is checked by decoding the scene commands it embeds.
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import re
import select
import shutil
import signal
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import unified_ic.viewer
from unified_ic.cli import main

SHORT = [
    "soft_pad", "--quiet", "--set", "duration=0.3",
    "--set", "metrics.free_window=[0.1, 0.2]", "--set", "metrics.contact_window=[0.2, 0.3]",
]  # fmt: skip
FRAMES = 10  # samples 0, 33, ..., 297 of 301
TIMEOUT_S = 300  # of a command in a child process (it starts in a few seconds)


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "unified_ic", *args],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        stdin=subprocess.DEVNULL,
    )


def page_commands(page: str) -> list[dict[str, Any]]:
    """The scene commands a static Meshcat page embeds, decoded."""
    import umsgpack  # meshcat's own encoding

    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([^"]*)"\)', page)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


def animation(page: str) -> dict[str, Any]:
    (command,) = [c for c in page_commands(page) if c["type"] == "set_animation"]
    return command


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory) -> tuple[Path, Path, dict[str, Any]]:
    """A short run with ``--json --html``: its folder, its page and its summary."""
    root = tmp_path_factory.mktemp("viewing")
    out, html = root / "run", root / "run.html"
    stdout = io.StringIO()  # capsys is per test, this fixture per module
    with contextlib.redirect_stdout(stdout):
        assert main(["run", *SHORT, "--json", "--out", str(out), "--html", str(html)]) == 0
    return out, html, json.loads(stdout.getvalue())


def test_run_html_saves_a_self_contained_replay_of_the_run(saved_run):
    out, html, summary = saved_run
    page = html.read_text()
    assert page.lstrip().startswith("<!DOCTYPE html>") and "new MeshCat.Viewer(" in page
    # 0.3 s end before the contact: a complete run, not diverged, and not in contact
    assert summary["diverged"] is False and summary["in_contact"] is False
    assert summary["simulated_time_s"] == pytest.approx(0.3)
    # nothing is fetched from elsewhere: the viewer's code and the meshes are inside
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", page)
    objects = {c["path"] for c in page_commands(page) if c["type"] == "set_object"}
    links = {f"/meshcat/unified_ic/robot/visuals/panda_link{i}_0" for i in range(8)}
    assert links | {"/meshcat/unified_ic/table", "/meshcat/unified_ic/patches/0"} <= objects
    # the animation is the run's log: one frame in 33 samples, at the simulated time's speed
    tracks = {a["path"]: a["clip"] for a in animation(page)["animations"]}
    x0 = tracks["/meshcat/unified_ic/x0"]
    assert x0["fps"] == pytest.approx(1 / 0.033)
    (position,) = [track for track in x0["tracks"] if track["name"] == ".position"]
    assert [key["time"] for key in position["keys"]] == list(range(FRAMES))
    log = np.load(out / "log.npz")
    np.testing.assert_allclose([key["value"] for key in position["keys"]], log["x0"][::33])


@pytest.mark.slow
def test_run_meshcat_json_keeps_stdout_pure_json(tmp_path):
    """In a real process: Meshcat's own messages and the URL go to stderr."""
    result = run_cli("run", *SHORT, "--meshcat", "--json", "--out", str(tmp_path / "run"))
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)  # all of stdout is one JSON document
    assert summary["scenario"] == "soft_pad" and summary["diverged"] is False
    assert re.search(r"^Meshcat: http://127\.0\.0\.1:\d+/static/$", result.stderr, re.MULTILINE)
    assert (tmp_path / "run" / "log.npz").is_file()


@pytest.mark.parametrize("realtime", [False, True])
def test_run_meshcat_draws_the_run_live_and_closes_the_viewer(
    tmp_path, capsys, monkeypatch, realtime
):
    shown, closed = [], []
    show, close = unified_ic.viewer.ScenarioViewer.show, unified_ic.viewer.ScenarioViewer.close

    def spy_show(self, q, *args):
        shown.append(np.array(q))
        show(self, q, *args)

    def spy_close(self):
        closed.append(self)
        close(self)

    monkeypatch.setattr(unified_ic.viewer.ScenarioViewer, "show", spy_show)
    monkeypatch.setattr(unified_ic.viewer.ScenarioViewer, "close", spy_close)
    extra = ["--realtime"] if realtime else []
    assert main(["run", *SHORT, "--meshcat", "--json", *extra, "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert "Meshcat: http://127.0.0.1:" in captured.err and len(closed) == 1
    log = np.load(tmp_path / "log.npz")
    np.testing.assert_allclose(shown[0], log["q"][0])  # the first sample, drawn live
    if realtime:
        # one frame per 1/30 s of simulated time (t = 0, 0.034, ... 0.3 s), then the
        # animation's first frame; the run kept to the wall clock
        assert len(shown) == 10 + 1
        np.testing.assert_allclose(shown[-2], log["q"][300])
        assert summary["realtime_factor"] <= 1.0 + 1e-3
    else:
        assert len(shown) >= 2


@pytest.mark.parametrize(
    "args",
    [["--realtime"], ["--realtime", "--html", "x.html"], ["--meshcat-fallback"]],
)
def test_live_view_options_without_meshcat_are_refused(tmp_path, capsys, args):
    assert main(["run", *SHORT, *args, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"argument {args[0]}" in err and "--meshcat" in err
    assert not (tmp_path / "run").exists()


def test_replay_html_reproduces_the_runs_animation(saved_run, tmp_path, capsys):
    out, html, _ = saved_run
    target = tmp_path / "replay.html"
    assert main(["replay", str(out), "--html", str(target)]) == 0
    assert capsys.readouterr().out == f"wrote {target} ({FRAMES} frames)\n"
    assert animation(target.read_text()) == animation(html.read_text())


def test_replay_of_a_diverged_log_with_non_finite_values_draws_its_finite_part(
    saved_run, tmp_path, capsys
):
    """A diverged run's log can end in inf or nan: the replay draws the samples before them
    (a non-finite force as no arrow), no traceback."""
    import shutil

    out, _, _ = saved_run
    broken = tmp_path / "diverged"
    shutil.copytree(out, broken)
    log = dict(np.load(broken / "log.npz"))
    log["q"][-3:] = np.nan
    log["f_contact"][5] = np.inf
    np.savez(broken / "log.npz", **log)
    target = tmp_path / "diverged.html"
    assert main(["replay", str(broken), "--html", str(target)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {target} (")
    assert target.read_text().lstrip().startswith("<!DOCTYPE html>")


@pytest.mark.slow
def test_replay_serves_the_run_until_interrupted(saved_run):
    out, _, _ = saved_run
    command = [sys.executable, "-m", "unified_ic", "replay", str(out)]
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          stdin=subprocess.DEVNULL, text=True) as process:  # fmt: skip
        try:
            ready, _, _ = select.select([process.stdout], [], [], TIMEOUT_S)
            assert ready, "replay printed nothing"
            line = process.stdout.readline()
            match = re.fullmatch(rf"replaying {FRAMES} frames at (\S+); Ctrl-C to stop\n", line)
            assert match, line
            with urllib.request.urlopen(match[1], timeout=60) as response:
                assert response.status == 200 and b"MeshCat" in response.read()
            process.send_signal(signal.SIGINT)
            _, err = process.communicate(timeout=60)
        finally:
            if process.poll() is None:
                process.kill()
                process.communicate()
    assert process.returncode == 0 and "Traceback" not in err, err
    with pytest.raises(urllib.error.URLError):  # the Meshcat server is gone too
        urllib.request.urlopen(match[1], timeout=10).close()


def _corrupt(folder: Path, case: str) -> None:
    log = dict(np.load(folder / "log.npz"))
    scenario = folder / "scenario.json"
    if case == "malformed json":
        scenario.write_text('{"name": ')
    elif case == "json list":
        scenario.write_text("[1, 2]")
    elif case == "invalid scenario":
        scenario.write_text(json.dumps({**json.loads(scenario.read_text()), "duration": -1}))
    elif case == "text log":
        (folder / "log.npz").write_text("not an archive")
    elif case == "empty log":
        (folder / "log.npz").write_bytes(b"")
    elif case == "single array":
        with open(folder / "log.npz", "wb") as file:
            np.save(file, log["q"])
    elif case == "log without q":
        del log["q"]
        np.savez(folder / "log.npz", **log)
    elif case == "q of the wrong size":
        np.savez(folder / "log.npz", **{**log, "q": log["q"][:, :3]})
    elif case == "no log":
        (folder / "log.npz").unlink()
    elif case == "q beyond memory":
        _declared_log(folder / "log.npz", log, "q", (10**12, 7))  # 56 TB
    elif case == "t beyond the run":
        _declared_log(folder / "log.npz", log, "t", (4 * 10**8,))  # 3.2 GB of zeros
    elif case == "one sample too many":
        np.savez(folder / "log.npz", **{name: np.concatenate([a, a[-1:]]) for name, a in
                                        log.items()})  # fmt: skip


def _declared_log(path: Path, log: dict[str, np.ndarray], name: str, shape: tuple) -> None:
    """A small log.npz whose array ``name`` declares ``shape`` (its data: 1 MB of zeros):
    read as declared, it would take far more memory than the file's size."""
    import zipfile

    np.savez(path, **{key: value for key, value in log.items() if key != name})
    header = io.BytesIO()
    np.lib.format.write_array_header_2_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": shape}
    )
    with (
        zipfile.ZipFile(path, "a", zipfile.ZIP_DEFLATED) as archive,
        archive.open(f"{name}.npy", "w", force_zip64=True) as member,
    ):
        member.write(header.getvalue())
        member.write(bytes(2**20))


BAD_RUNS = {
    "malformed json": "scenario.json is not valid JSON: Expecting value at line 1 column 10",
    "json list": "scenario.json is not a JSON object",
    "invalid scenario": "scenario.json: duration = -1 is not allowed",
    "text log": "log.npz is not a NumPy archive",
    "empty log": "log.npz is not a NumPy archive",
    "single array": "log.npz is a single array",
    "log without q": "log.npz has no array q",
    "q of the wrong size": "q of log.npz has shape (301, 3): expected (301, 7)",
    "no log": "no log.npz there",
    "q beyond memory": "q of log.npz has shape (1000000000000, 7): expected (301, 7)",
    "t beyond the run": "t of log.npz has shape (400000000,): expected (samples,) with at most "
    "301 samples",
    "one sample too many": "t of log.npz has shape (302,): expected (samples,) with at most 301",
}


@pytest.mark.parametrize("case", list(BAD_RUNS))
def test_replay_of_a_bad_folder_exits_2_with_one_line_before_any_viewer(
    saved_run, tmp_path, capsys, monkeypatch, case
):
    out, _, _ = saved_run
    folder = tmp_path / "run"
    shutil.copytree(out, folder)
    _corrupt(folder, case)

    def no_viewer(*args, **kwargs):
        pytest.fail("a viewer was started for a bad folder")

    monkeypatch.setattr(unified_ic.viewer, "ScenarioViewer", no_viewer)
    target = tmp_path / "replay.html"
    assert main(["replay", str(folder), "--html", str(target)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1, captured.err
    assert captured.err.startswith(f"unified-ic replay: error: argument DIR: {folder} is not ")
    assert BAD_RUNS[case] in captured.err
    assert not target.exists()


def test_replay_of_a_log_without_q_in_a_real_process(saved_run, tmp_path):
    """The exit status and stderr of the process itself: no traceback, no Meshcat server."""
    out, _, _ = saved_run
    folder = tmp_path / "run"
    shutil.copytree(out, folder)
    _corrupt(folder, "log without q")
    result = run_cli("replay", str(folder))
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.count("\n") == 1 and "log.npz has no array q" in result.stderr
    assert "Traceback" not in result.stderr and "http://" not in result.stderr
