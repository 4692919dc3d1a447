"""Meshcat views, checked in a real browser (Debian's chromium driven by Playwright).

Without chromium the browser tests are skipped, unless UNIFIED_IC_REQUIRE_BROWSER=1 (set by
.ci/run, which installs chromium), where they fail instead.

A page is read only once it has applied every command of the scene (counted in the page) and
rendered them: a screenshot taken earlier would show a blank canvas or a half-loaded scene.
Every wait has a generous but finite timeout, and fails the test when it runs out.
"""

from __future__ import annotations

import html
import io
import os
import shutil

import numpy as np
import pytest

from unified_ic.exceptions import DimensionError
from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario
from unified_ic.viewer import ScenarioViewer, ViewerError, check_replay_log

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run",
]  # fmt: skip
#: Limit of every wait for a page [ms]: loading the 15 MB scene takes about 6 s on 2 cores.
TIMEOUT_MS = 120_000
VIEWPORT = {"width": 900, "height": 700}

#: Counts, in ``window.__applied``, the scene commands the page has applied. MeshCat's viewer
#: decodes each command (from the websocket, or embedded in a static page) in
#: ``handle_command_bytearray``; this wraps it as soon as the MeshCat module is defined.
COUNT_COMMANDS = """
window.__applied = 0;
Object.defineProperty(window, "MeshCat", {
  configurable: true,
  get() { return window.__meshcat; },
  set(module) {
    const prototype = module.Viewer.prototype;
    const apply = prototype.handle_command_bytearray;
    prototype.handle_command_bytearray = function (bytes) {
      const result = apply.call(this, bytes);
      window.__applied += 1;
      return result;
    };
    window.__meshcat = module;
  },
});
"""


@pytest.fixture(scope="module")
def browser():
    if not os.path.exists(CHROMIUM):
        if os.environ.get("UNIFIED_IC_REQUIRE_BROWSER") == "1":
            pytest.fail("chromium is required for the browser tests but not installed")
        pytest.skip("chromium is not installed")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        instance = playwright.chromium.launch(executable_path=CHROMIUM, args=FLAGS, headless=True)
        yield instance
        instance.close()


@pytest.fixture(scope="module")
def scene():
    spec = load_scenario("soft_pad")
    setup = build_scenario(spec)
    viewer = ScenarioViewer(spec, setup.model)
    yield spec, setup, viewer
    viewer.close()


def scene_commands(page_html: str) -> int:
    """The number of scene commands in a static page: also what a live page receives from
    the server that made it (the server sends its scene tree in both cases)."""
    return page_html.count('fetch("data:')


def wait_until(target, condition: str, what: str) -> None:
    """Wait until the JavaScript ``condition`` holds in ``target`` (a page or a frame); fail
    the test if it does not within TIMEOUT_MS."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        target.wait_for_function(condition, timeout=TIMEOUT_MS)
    except PlaywrightTimeout:
        pytest.fail(f"timed out after {TIMEOUT_MS / 1000:g} s waiting for {what}")


def open_scene(browser, url: str, commands: int):
    """A new page at ``url``, once it has applied the ``commands`` scene commands."""
    page = browser.new_page(viewport=VIEWPORT)
    page.add_init_script(COUNT_COMMANDS)
    page.goto(url, timeout=TIMEOUT_MS)
    wait_until(page, f"window.__applied >= {commands}", f"the {commands} scene commands")
    return page


def screenshot(page, viewer_frame=None) -> np.ndarray:
    """The page once the viewer (in ``viewer_frame``, by default the page's) has rendered
    every change it has applied and the frame has been composited, as an RGB array."""
    from PIL import Image

    target = page if viewer_frame is None else viewer_frame
    wait_until(target, "window.viewer !== undefined && !window.viewer.needs_render", "a render")
    target.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=float)


def _arm_region(image: np.ndarray) -> np.ndarray:
    height, width = image.shape[:2]
    return image[height // 5 : height // 2, 2 * width // 5 : 3 * width // 5]


def _light_grey(image: np.ndarray) -> int:
    """Pixels of the robot's light-grey links (background, table and pad are coloured)."""
    return int((image.min(axis=2) > 200).sum())


def test_live_page_draws_the_robot(browser, scene):
    _, setup, viewer = scene
    viewer.show(setup.model.home, np.array([0.35, 0.0, 0.3]), np.zeros(3), 0)
    page = open_scene(browser, viewer.url(), scene_commands(viewer.static_html()))
    with_robot = screenshot(page)
    viewer.viewer["unified_ic/robot"].set_property("visible", False)
    robot = "viewer.scene_tree.find(['meshcat', 'unified_ic', 'robot']).object"
    wait_until(page, f"{robot}.visible === false", "the robot to be hidden")
    without_robot = screenshot(page)
    viewer.viewer["unified_ic/robot"].set_property("visible", True)
    page.close()
    # where the arm stands, the picture changes when the robot is hidden
    difference = np.abs(_arm_region(with_robot) - _arm_region(without_robot)).mean()
    assert difference > 10.0
    # and the robot is light grey against the blue background there
    assert (
        _light_grey(_arm_region(with_robot)) > 1000 > 10 > _light_grey(_arm_region(without_robot))
    )


def _swing_log(home: np.ndarray, amplitude: float) -> dict[str, np.ndarray]:
    """4 s at 1 kHz in which joint 1 swings by +-amplitude [rad] (period 4 s)."""
    samples = 4001
    t = np.arange(samples) * 1e-3
    q = np.tile(home, (samples, 1))
    q[:, 0] += amplitude * np.sin(2 * np.pi * t / 4.0)
    return {"t": t, "q": q, "x0": np.tile([0.35, 0.0, 0.3], (samples, 1)),
            "f_contact": np.zeros((samples, 3)), "mode": np.zeros(samples)}  # fmt: skip


@pytest.mark.parametrize(
    ("amplitude", "moves"),
    [(0.8, True), (0.0, False)],  # the second is the negative control: a replay that stands
    ids=["swinging", "constant"],
)
def test_saved_html_replay_shows_the_log_at_the_animation_time(
    browser, scene, tmp_path, amplitude, moves
):
    """The saved page, seeked to t = 1 s and 3 s (joint 1 at +amplitude and -amplitude),
    shows the arm in two places, unless the log stands still."""
    spec, setup, _ = scene
    path = tmp_path / "replay.html"
    with ScenarioViewer(spec, setup.model) as viewer:  # its own: the animation stays in it
        assert viewer.animate(_swing_log(setup.model.home, amplitude)) == 122  # 1 in 33
        viewer.save_html(path)
    page_html = path.read_text()
    assert path.stat().st_size > 1e6 and "<script src" not in page_html
    page = open_scene(browser, path.as_uri(), scene_commands(page_html))
    # 122 frames, one every 33 samples, played at the speed of the simulated time
    duration = page.evaluate("viewer.animator.duration")
    assert duration == pytest.approx(121 * 0.033, abs=1e-5)
    images = {}
    for time_s in (1.0, 3.0):
        page.evaluate("t => { viewer.animator.pause(); viewer.animator.seek(t); }", time_s)
        images[time_s] = _arm_region(screenshot(page))
    page.close()
    assert all(_light_grey(image) > 500 for image in images.values())  # the arm is drawn
    difference = np.abs(images[1.0] - images[3.0]).mean()
    if moves:
        assert difference > 5.0  # measured 19.9
    else:
        assert difference < 0.1  # measured 0.0


def test_notebook_view_keeps_working_after_the_viewer_is_closed(browser, scene):
    """render_static embeds the page itself (iframe srcdoc), not a link to the server."""
    spec, setup, _ = scene
    with ScenarioViewer(spec, setup.model) as viewer:
        viewer.show(setup.model.home, np.array([0.35, 0.0, 0.3]), np.zeros(3), 0)
        page_html, url = viewer.static_html(), viewer.url()
        view = viewer.render_static(height=400)._repr_html_()
    assert "<iframe srcdoc=" in view and "height: 400px" in view and url not in view
    srcdoc = view.split('srcdoc="', 1)[1].split('"', 1)[0]
    assert html.unescape(srcdoc) == page_html
    page = browser.new_page(viewport=VIEWPORT)
    page.add_init_script(COUNT_COMMANDS)  # also runs in the iframe
    page.set_content(f"<body style='margin: 0'>{view}</body>", timeout=TIMEOUT_MS)
    (frame,) = page.main_frame.child_frames
    commands = scene_commands(page_html)
    wait_until(frame, f"window.__applied >= {commands}", f"the {commands} embedded commands")
    image = screenshot(page, frame)
    page.close()
    assert _light_grey(image[:400]) > 1000  # the robot, drawn with no server running


def test_a_meshcat_server_that_cannot_start_is_a_clear_error(monkeypatch, tmp_path, capsys):
    import meshcat

    from unified_ic.cli import main

    def broken(*args, **kwargs):
        raise OSError("address already in use")

    monkeypatch.setattr(meshcat, "Visualizer", broken)
    spec = load_scenario("soft_pad")
    with pytest.raises(ViewerError, match="Meshcat server"):
        ScenarioViewer(spec, build_scenario(spec).model)
    out = tmp_path / "run"
    assert main(["run", "soft_pad", "--meshcat", "--quiet", "--out", str(out)]) == 2
    assert "--meshcat-fallback" in capsys.readouterr().err and not out.exists()
    assert main(["run", "soft_pad", "--meshcat", "--meshcat-fallback", "--quiet", "--json",
                 "--set", "duration=0.3", "--set", "metrics.free_window=[0.1, 0.2]",
                 "--set", "metrics.contact_window=[0.2, 0.3]", "--out", str(out)]) == 0  # fmt: skip
    captured = capsys.readouterr()
    assert "running headless" in captured.err and (out / "log.npz").is_file()


def _green(image: np.ndarray) -> int:
    return int(((image[:, :, 1] > 120) & (image[:, :, 0] < 60) & (image[:, :, 2] < 80)).sum())


def test_force_arrow_scales_with_the_force_also_for_late_clients(browser, scene):
    """The arrow's length is part of its transform, which the server keeps for pages that
    connect later (a scale property alone would be lost and show a 1 m arrow)."""
    _, setup, viewer = scene
    x0 = np.array([0.35, 0.0, 0.3])
    viewer.show(setup.model.home, x0, np.array([0.0, 0.0, 10.0]), 0)
    page = open_scene(browser, viewer.url(), scene_commands(viewer.static_html()))
    arrow = "viewer.scene_tree.find(['meshcat', 'unified_ic', 'force']).object.scale.y"
    lengths = {}
    for force in (10.0, 30.0, 0.0):
        viewer.show(setup.model.home, x0, np.array([0.0, 0.0, force]), 0)
        length = max(force * 0.01, 1e-6)  # FORCE_SCALE [m/N]
        wait_until(page, f"Math.abs({arrow} - {length}) < 1e-7", f"a {length} m arrow")
        lengths[force] = _green(screenshot(page))
    page.close()
    assert lengths[0.0] < 5 < lengths[10.0] < lengths[30.0]
    assert 1.5 < lengths[30.0] / lengths[10.0] < 4.0


# -- without a browser ----------------------------------------------------------------------
class FakeClock:
    """time.monotonic and time.sleep of the viewer module, with the run's compute time."""

    def __init__(self, step_s: float) -> None:
        self.now, self.step_s, self.slept = 100.0, step_s, 0.0

    def monotonic(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        assert seconds > 0
        self.now += seconds
        self.slept += seconds


@pytest.mark.parametrize("realtime", [False, True])
def test_live_view_never_waits_by_default_and_keeps_to_real_time_if_asked(
    scene, monkeypatch, realtime
):
    """A run that computes a 1 ms sample in 0.1 ms (10x real time), observed for 1 s of
    simulated time: by default 30 frames per second of wall time and no waiting; with
    ``realtime``, 30 frames per second of simulated time, drawn when the wall clock has
    caught up with them."""
    import unified_ic.viewer as module

    spec, _, viewer = scene
    assert spec.dt == 1e-3
    clock = FakeClock(1e-4)
    monkeypatch.setattr(module, "time", clock)
    drawn: list[tuple[float, float]] = []  # (wall time since the start, simulated time)
    monkeypatch.setattr(viewer, "show", lambda q, *_: drawn.append((clock.now - 100.0, q[0])))
    monkeypatch.setattr(viewer, "realtime", realtime)
    viewer.reset()
    for k in range(1000):
        viewer.observe(np.array([k * spec.dt]), np.zeros(3), np.zeros(3), 0)
        clock.now += clock.step_s
    viewer.reset()
    if not realtime:
        assert clock.slept == 0.0
        # the 1 s run took 0.1 s of wall time: 3 frames, 1/30 s of wall time apart, that
        # show the run at 10x real time
        np.testing.assert_allclose([t for _, t in drawn], [0.0, 0.334, 0.668])
        np.testing.assert_allclose([w for w, _ in drawn], [0.0, 0.0334, 0.0668])
    else:
        assert len(drawn) == 30  # frames at 0, 1/30, ... 29/30 s of simulated time
        simulated = np.array([t for _, t in drawn])
        np.testing.assert_allclose(simulated, np.ceil(np.arange(30) / 30 * 1e3 - 1e-6) * 1e-3)
        wall = np.array([w for w, _ in drawn])
        assert np.all(wall >= simulated - 1e-9)  # never ahead of the wall clock
        assert np.all(wall <= simulated + 1e-3)  # and not late either
        # the run computed 967 samples in 0.0967 s, and waited for the rest of 0.967 s
        assert clock.slept == pytest.approx(0.9 * simulated[-1])


def test_replay_log_is_checked_before_it_is_drawn():
    log = _swing_log(np.zeros(7), 0.1)
    assert check_replay_log(log, 7) == 4001
    with pytest.raises(ViewerError, match="the log has no array q, mode"):
        check_replay_log({k: v for k, v in log.items() if k not in ("q", "mode")}, 7)
    with pytest.raises(
        DimensionError, match=r"q of run has shape \(4001, 7\): expected \(4001, 9\)"
    ):
        check_replay_log(log, 9, source="run")
    with pytest.raises(DimensionError, match="x0 of the log"):
        check_replay_log({**log, "x0": log["x0"][:-1]}, 7)
    with pytest.raises(ViewerError, match="not numeric"):
        check_replay_log({**log, "mode": log["mode"].astype(str)}, 7)
    with pytest.raises(ViewerError, match="no samples"):
        check_replay_log({name: array[:0] for name, array in log.items()}, 7)
    with pytest.raises(ViewerError, match="strictly increasing"):
        check_replay_log({**log, "t": log["t"][::-1]}, 7)
    # a diverged run's last samples: replayed up to the first non-finite posture
    diverged = {name: np.array(array, dtype=float) for name, array in log.items()}
    diverged["q"][3000:, 2] = np.inf
    diverged["f_contact"][100] = np.nan  # a faulty sample is drawn without an arrow
    assert check_replay_log(diverged, 7) == 3000
    diverged["x0"][0, 0] = np.nan
    with pytest.raises(ViewerError, match="no sample with a finite posture"):
        check_replay_log(diverged, 7)


def test_the_viewer_draws_an_arm_with_continuous_joints_at_its_posture():
    """The Kinova's joint angles become Pinocchio's configuration (nq 9) for the drawing: the
    drawn probe is where the controller's model puts it."""
    import pinocchio as pin

    from unified_ic.models import load_robot

    spec = load_scenario("table_press", ['robot.name="kinova"'])
    model = load_robot("kinova")
    with ScenarioViewer(spec, model) as viewer:
        q = model.home + 0.1
        viewer.show(q, np.zeros(3), np.zeros(3), 0)
        drawn = viewer._visualizer
        assert drawn.model.nq == 9
        pin.updateFramePlacements(drawn.model, drawn.data)
        probe = drawn.data.oMf[drawn.model.getFrameId("probe")].translation
    np.testing.assert_allclose(probe, model.frame_pose(q).translation, atol=1e-12)
