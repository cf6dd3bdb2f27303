"""analogy view in a real headless browser: Debian's chromium, driven by Playwright.

The page must draw the scene (a screenshot with enough non-background pixels)
and a click on an object must make it the target on the server. WebGL runs on
SwiftShader (software), as /work/shared/notes/browser.md describes. Skipped,
saying why, only where no chromium is installed (``.ci/run`` installs it).
"""

from __future__ import annotations

import io
import shutil
import socket
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser", reason="the viewer needs viser: pip install -e '.[view]'")
sync_api = pytest.importorskip("playwright.sync_api", reason="browser tests need playwright: pip install -e '.[test]'")

from pipeline import load_problem  # noqa: E402
from tests.conftest import SCENES  # noqa: E402
from viewer.state import Session  # noqa: E402
from viewer.web import ViewerServer  # noqa: E402

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-sandbox",
         "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-quic"]
VIEWPORT = {"width": 800, "height": 600}
#: Bounded waits (s): the page to connect, the scene to be drawn, a click to reach the server.
CONNECT_S, DRAWN_S, CLICK_S = 30.0, 30.0, 30.0

if not Path(CHROMIUM).exists():
    pytest.skip("no chromium on this machine (apt-get install chromium; .ci/run does)", allow_module_level=True)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def drawn_fraction(png: bytes) -> float:
    """Share of the 3D view's pixels (left of the control panel) that are not the white background."""
    from PIL import Image

    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int64)
    view = image[160:, : int(image.shape[1] * 0.55)]  # below the notification, left of the panel
    return float((np.abs(view - 255).sum(axis=-1) > 60).mean())


@pytest.fixture(scope="module")
def viewer():
    session = Session(load_problem(SCENES / "books-shelf-2.toml"))
    server = ViewerServer(session, port=free_port())
    yield server
    server.close()


@pytest.fixture(scope="module")
def page():
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS, timeout=30_000)
        try:
            yield browser.new_page(viewport=VIEWPORT)
        finally:
            browser.close()


def open_page(page, viewer) -> bytes:
    """Load the viewer, wait for its canvas and a connection, then until the scene is drawn; the screenshot."""
    known = set(viewer.server.get_clients())
    page.goto(viewer.url, timeout=CONNECT_S * 1000)
    page.wait_for_selector("canvas", timeout=CONNECT_S * 1000)
    deadline = time.monotonic() + CONNECT_S
    while not set(viewer.server.get_clients()) - known and time.monotonic() < deadline:  # a new client
        time.sleep(0.1)
    deadline = time.monotonic() + DRAWN_S
    shot = page.screenshot()
    while drawn_fraction(shot) < 0.2 and time.monotonic() < deadline:
        time.sleep(0.5)
        shot = page.screenshot()
    return shot


def test_the_page_draws_the_scene(page, viewer, tmp_path):
    shot = open_page(page, viewer)
    (tmp_path / "viewer.png").write_bytes(shot)
    assert drawn_fraction(shot) >= 0.2, f"the 3D view is blank (screenshot in {tmp_path})"


def test_clicking_an_object_makes_it_the_target(page, viewer):
    assert viewer.session.target == "Object.3"
    box = viewer.session.scene.object("Object.4").box
    centre = box.center * viewer.scale
    viewer.look(centre + np.array([0.0, 0.0, 0.4]), centre)  # straight from the front, nothing in between
    open_page(page, viewer)
    # The 3D view fills the page. On a loaded machine the camera may reach the page after the first
    # click, so click again (every few seconds, as a person would) until the deadline.
    deadline = time.monotonic() + CLICK_S
    while viewer.session.target != "Object.4" and time.monotonic() < deadline:
        page.mouse.click(VIEWPORT["width"] / 2, VIEWPORT["height"] / 2)
        again = time.monotonic() + 3.0
        while viewer.session.target != "Object.4" and time.monotonic() < min(again, deadline):
            time.sleep(0.1)
    # The target is set first, then solved again: wait for the new solution too.
    while getattr(viewer.session.solution, "target", None) != "Object.4" and time.monotonic() < deadline:
        time.sleep(0.1)
    assert viewer.session.target == "Object.4"
    assert viewer.session.solution.target == "Object.4"
