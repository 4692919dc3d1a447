"""Meshcat views, checked in a real browser (Debian's chromium driven by Playwright).

Without chromium the browser tests are skipped, unless UNIFIED_IC_REQUIRE_BROWSER=1 (set by
.ci/run, which installs chromium), where they fail instead.
"""

from __future__ import annotations

import io
import os
import shutil
import time

import numpy as np
import pytest

from unified_ic.cli import main
from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario
from unified_ic.viewer import ScenarioViewer, ViewerError

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run",
]  # fmt: skip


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


def screenshot(page, *, settle: float = 1.0, timeout: float = 45.0) -> np.ndarray:
    """The page once two screenshots ``settle`` seconds apart agree (the scene has loaded)."""
    from PIL import Image

    deadline = time.monotonic() + timeout
    previous = None
    while True:
        image = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=float)
        if previous is not None and np.abs(image - previous).mean() < 0.05:
            return image
        if time.monotonic() > deadline:
            return image
        previous = image
        time.sleep(settle)


@pytest.fixture(scope="module")
def scene():
    spec = load_scenario("soft_pad")
    setup = build_scenario(spec)
    viewer = ScenarioViewer(spec, setup.model)
    yield spec, setup, viewer
    viewer.close()


def wait_for_robot(page, timeout: float = 45.0) -> np.ndarray:
    """Screenshots until the robot's light-grey links show (background, table and pad are
    coloured): the scene has loaded."""
    from PIL import Image

    deadline = time.monotonic() + timeout
    while True:
        image = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=float)
        if (image.min(axis=2) > 200).sum() > 500 or time.monotonic() > deadline:
            return image
        time.sleep(0.5)


def _arm_region(image: np.ndarray) -> np.ndarray:
    height, width = image.shape[:2]
    return image[height // 5 : height // 2, 2 * width // 5 : 3 * width // 5]


def test_live_page_draws_the_robot(browser, scene):
    _, setup, viewer = scene
    viewer.show(setup.model.home, np.array([0.35, 0.0, 0.3]), np.zeros(3), 0)
    page = browser.new_page(viewport={"width": 900, "height": 700})
    page.goto(viewer.url())
    with_robot = screenshot(page)
    viewer.viewer["unified_ic/robot"].set_property("visible", False)
    without_robot = screenshot(page)
    viewer.viewer["unified_ic/robot"].set_property("visible", True)
    page.close()
    # where the arm stands, the picture changes when the robot is hidden
    difference = np.abs(_arm_region(with_robot) - _arm_region(without_robot)).mean()
    assert difference > 10.0
    # and the robot is light grey against the blue background there
    assert (
        _arm_region(with_robot).min(axis=2).mean() > _arm_region(without_robot).min(axis=2).mean()
    )


def test_saved_html_replay_moves_between_two_moments(browser, scene, tmp_path):
    spec, setup, _ = scene
    viewer = ScenarioViewer(spec, setup.model)  # its own: the animation keeps playing
    home = setup.model.home
    samples = 4001
    t = np.arange(samples) * 1e-3
    swing = np.sin(2 * np.pi * t / 4.0)  # joint 1 swings by +-0.8 rad over 4 s
    q = np.tile(home, (samples, 1))
    q[:, 0] += 0.8 * swing
    log = {"t": t, "q": q, "x0": np.tile([0.35, 0.0, 0.3], (samples, 1)),
           "f_contact": np.zeros((samples, 3)), "mode": (t % 0.02 > 0.01).astype(int)}  # fmt: skip
    assert viewer.animate(log) == len(range(0, samples, 33))  # 30 frames per second
    path = tmp_path / "replay.html"
    viewer.save_html(path)
    assert path.stat().st_size > 1e6
    viewer.close()
    page = browser.new_page(viewport={"width": 900, "height": 700})
    page.goto(path.as_uri())
    first = wait_for_robot(page)  # loaded; the animation is already playing
    time.sleep(1.0)
    second = wait_for_robot(page)
    page.close()
    assert np.abs(first - second).mean() > 0.5


def test_a_meshcat_server_that_cannot_start_is_a_clear_error(monkeypatch, tmp_path, capsys):
    import meshcat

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
                 "--out", str(out)]) == 0  # fmt: skip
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
    page = browser.new_page(viewport={"width": 900, "height": 700})
    page.goto(viewer.url())
    ten = _green(screenshot(page))
    viewer.show(setup.model.home, x0, np.array([0.0, 0.0, 30.0]), 0)
    thirty = _green(screenshot(page))
    viewer.show(setup.model.home, x0, np.zeros(3), 0)
    none = _green(screenshot(page))
    page.close()
    assert none < 5 < ten < thirty
    assert 1.5 < thirty / ten < 4.0
