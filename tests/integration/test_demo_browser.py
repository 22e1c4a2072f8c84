"""The demo page in a real browser: Debian's headless chromium loads it, submits a specification
and finds the result. Skipped, with the reason, where gradio, playwright or chromium is missing
(install: apt-get install -y chromium; pip install -e ".[demo,browser]").

Set WEAKLFD_DEMO_SCREENSHOT=path.png to keep the screenshot of the page with its result.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import socket
import sys
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(importlib.util.find_spec("gradio") is None, reason="gradio (the demo extra) is not installed"),
    pytest.mark.skipif(importlib.util.find_spec("playwright") is None, reason="playwright (the browser extra) is not installed"),
    pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason="Debian's chromium is not installed (apt-get install -y chromium)"),
]
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def served(smoke_ckpt, dataset_dir, tmp_path_factory):
    from exports import export_once

    from weaklfd.demo import DemoSession, build_app

    export = export_once(smoke_ckpt, dataset_dir, tmp_path_factory.mktemp("browser-exports"), "float32")
    session = DemoSession.from_folder(export, out_dir=tmp_path_factory.mktemp("browser-out"))
    app = build_app(session)
    app.queue()
    port = _free_port()
    app.launch(server_name="127.0.0.1", server_port=port, prevent_thread_lock=True, quiet=True, ssr_mode=False,
               allowed_paths=[str(session.out_dir)], footer_links=[])
    yield f"http://127.0.0.1:{port}/"
    app.close()


@pytest.fixture(scope="module")
def page(served, tmp_path_factory):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),  # a fresh --user-data-dir
            executable_path=CHROMIUM, headless=True, viewport={"width": 1400, "height": 1100},
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--no-first-run"],
        )
        page = browser.new_page()
        page.goto(served, wait_until="domcontentloaded")
        page.wait_for_selector("#spec textarea", timeout=60_000)
        yield page
        browser.close()


def _status(page, text: str) -> str:
    page.wait_for_function(f"(document.querySelector('#status') || {{}}).innerText?.includes({text!r})", timeout=120_000)
    return page.inner_text("#status")


def test_a_specification_gives_the_figure_the_verdicts_and_the_json(page, tmp_path):
    page.fill("#spec textarea", "press hard and slowly left of the cube")
    page.click("#generate")
    status = _status(page, "Read as")
    assert "lateral = left, force = hard, speed = slow" in status
    page.wait_for_selector("#figure img", timeout=60_000)
    assert page.eval_on_selector("#figure img", "img => img.complete && img.naturalWidth") == 1600
    table = page.inner_text("#verdicts")
    assert "speed (heuristic)" in table and table.count("✓") + table.count("✗") == 5 * 3
    first_column = page.eval_on_selector_all("#verdicts [aria-colindex='1']:not([role=columnheader])", "cells => cells.map(c => c.innerText.trim())")
    assert first_column == ["1", "2", "3", "4", "5"]  # numbered as the figure's marks and the CLI's verdict line
    # the figure spans the page (less its margins), not a column beside the controls
    shown = page.eval_on_selector("#figure img", "img => img.getBoundingClientRect().width")
    page_width = page.eval_on_selector("#spec", "el => el.closest('.main, .contain, body').getBoundingClientRect().width")
    assert shown >= 0.85 * page_width, (shown, page_width)
    assert ".json" in page.inner_text("#download")
    shot = tmp_path / "demo.png"
    page.screenshot(path=str(shot), full_page=True)
    if os.environ.get("WEAKLFD_DEMO_SCREENSHOT"):
        shutil.copyfile(shot, os.environ["WEAKLFD_DEMO_SCREENSHOT"])
    assert shot.stat().st_size > 50_000


def test_a_bad_specification_shows_one_error_line(page):
    page.fill("#spec textarea", "press hard softly")
    page.click("#generate")
    assert "'hard' and 'softly' are both force labels" in _status(page, "error:")
