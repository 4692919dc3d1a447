"""Regenerate the README's pictures: the Panda pressing on the table, and the comparison.

    python docs/make_readme_figures.py

1. Runs `table_press` with the hybrid controller (n = 0.5), shows the posture at t = 5.5 s
   (steady contact) in Meshcat, and screenshots the page with Debian's chromium through
   Playwright: docs/arm/table_press/arm_pressing.png.
2. Runs `unified-ic compare table_press --out docs/arm/table_press` (the comparison plot and
   tables; for the other scenarios: `unified-ic compare SCENARIO --out docs/arm/SCENARIO`).

Needs chromium (`apt-get install chromium`) and the `playwright` Python package (the test
extras); never downloads a browser.
"""

from __future__ import annotations

import io
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import run_scenario
from unified_ic.viewer import ScenarioViewer

ROOT = Path(__file__).resolve().parents[1]
FLAGS = [
    "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run",
]  # fmt: skip


def screenshot_when_loaded(page: Any, path: Path, timeout: float = 60.0) -> None:
    from PIL import Image

    deadline, previous = time.monotonic() + timeout, None
    while time.monotonic() < deadline:
        image = page.screenshot()
        pixels = np.asarray(Image.open(io.BytesIO(image)).convert("RGB"), dtype=float)
        if previous is not None and np.abs(pixels - previous).mean() < 0.05:
            break
        previous = pixels
        time.sleep(1.0)
    path.write_bytes(image)


def arm_picture(path: Path) -> None:
    from playwright.sync_api import sync_playwright

    spec = load_scenario("table_press", ["controller.n=0.5"])
    setup = build_scenario(spec)
    log = run_scenario(spec, setup=setup).log
    k = int(np.searchsorted(log["t"], 5.5))
    viewer = ScenarioViewer(spec, setup.model)
    viewer.show(log["q"][k], log["x0"][k], log["f_contact"][k], int(log["mode"][k]))
    chromium = shutil.which("chromium") or "/usr/bin/chromium"
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=FLAGS)
        page = browser.new_page(viewport={"width": 960, "height": 600})
        page.goto(viewer.url())
        screenshot_when_loaded(page, path)
        browser.close()
    viewer.close()


def main() -> None:
    folder = ROOT / "docs" / "arm" / "table_press"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "unified_ic",
            "compare",
            "table_press",
            "--quiet",
            "--out",
            str(folder),
        ],
        check=True,
    )
    arm_picture(folder / "arm_pressing.png")
    print(f"wrote {folder / 'arm_pressing.png'} and {folder / 'comparison.png'}")


if __name__ == "__main__":
    main()
