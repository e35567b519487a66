"""The live viewer in a real browser: ``formation-sim --view`` serves Rerun's web viewer,
the system's Chromium (``/usr/bin/chromium``, installed by ``.ci/run``; never a browser
Playwright downloads) opens it, and a screenshot shows the scene.

"Shows the scene" is counted in pixels of the scene's own colours: the ground mesh, the
target and the drawn camera images. The same server's page without a recording (the
viewer's start page, drawn by the same code) is the baseline: it must have next to none
of them, the run's page many.
"""

import os
import signal
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest
from playwright.sync_api import sync_playwright

from formation_follower.paths import config_dir
from formation_follower.viewer.camera_view import BACKGROUND
from formation_follower.viewer.rerun_scene import TARGET_COLOUR
from formation_follower.viewer.serve import free_port

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
#: Bounds for a busy 2-core machine with a software renderer, not timings: the web
#: viewer's start, and the drawing of the scene.
START_S, DRAW_S = 300.0, 300.0
#: Pixels of a colour class the run's page must show at least.
ENOUGH = {"ground": 3000, "target": 20, "camera images": 3000}


def colour_counts(png: bytes) -> dict[str, int]:
    """Pixels of the scene's colours in a screenshot."""
    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)[..., ::-1].astype(int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    near = lambda rgb, tol: np.all(np.abs(img - np.array(rgb)) <= tol, axis=2)  # noqa: E731
    return {"ground": int(((g > r + 15) & (g > b + 15)).sum()),
            "target": int(near(TARGET_COLOUR, 45).sum()),
            "camera images": int(near(BACKGROUND, 6).sum())}


def _served_url(proc: subprocess.Popen) -> str:
    t0 = time.time()
    lines = []
    while time.time() - t0 < START_S:
        line = proc.stdout.readline()
        if not line:
            if proc.poll() is not None:
                break
            continue
        lines.append(line)
        if "serving the viewer at " in line:
            return line.split("serving the viewer at ", 1)[1].split()[0]
    raise AssertionError("formation-sim --view did not serve: " + "".join(lines))


def _poll(page, done, tmp_path, name: str) -> tuple[dict, bytes]:
    """Screenshots every few seconds until ``done(counts, previous)`` or DRAW_S."""
    t0, prev = time.time(), None
    while True:
        time.sleep(3.0)
        png = page.screenshot(timeout=DRAW_S * 1000)
        counts = colour_counts(png)
        if done(counts, prev) or time.time() - t0 > DRAW_S:
            (tmp_path / f"{name}.png").write_bytes(png)
            return counts, png
        prev = counts


@pytest.fixture
def viewed_run(tmp_path):
    port = free_port()
    env = dict(os.environ, PYTHONPATH=str(config_dir().parent))
    proc = subprocess.Popen(
        [sys.executable, "-m", "formation_follower.tools.formation_sim",
         str(config_dir() / "scenarios" / "default.yaml"), "--out", str(tmp_path / "run"),
         "--no-plots", "--set", "duration=3", "--view", "--port", str(port),
         "--view-speed", "0"], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True)
    try:
        yield port, _served_url(proc), proc
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_a_browser_shows_the_scene_of_the_live_viewer(viewed_run, tmp_path):
    port, url, proc = viewed_run
    assert url.startswith(f"http://127.0.0.1:{port}/")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(tmp_path / "profile"), executable_path=CHROMIUM, headless=True, args=ARGS,
            viewport={"width": 1280, "height": 800})
        try:
            page = ctx.new_page()
            page.goto(f"http://127.0.0.1:{port}/", wait_until="commit")
            # the start page is drawn once two screenshots in a row agree
            empty, _ = _poll(page, lambda c, prev: c == prev, tmp_path, "no_data")
            page.goto(url, wait_until="commit")
            scene, _ = _poll(page, lambda c, prev: all(c[k] >= n for k, n in ENOUGH.items()),
                             tmp_path, "scene")
        finally:
            ctx.close()
    for kind, n in ENOUGH.items():
        assert scene[kind] >= n, (f"{kind}: {scene[kind]} pixels on the run's page (at least "
                                  f"{n} expected), {empty[kind]} without data; "
                                  f"screenshot {tmp_path / 'scene.png'}")
        assert empty[kind] * 10 <= scene[kind], (kind, empty, scene)
    assert proc.poll() is None, "the viewer stopped serving"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 0
