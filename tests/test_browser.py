"""index.html in a real browser: headless Chromium driven by ChromeDriver (W3C WebDriver).

The page must load with no console message of level SEVERE (errors, failed loads), make
no network request, have every figure drawn with a non-zero size, not overflow the window
sideways, and show every section. A screenshot of the synchronizer's report is saved in
the test's temporary directory, and to ``$HYBRID_REPORT_SCREENSHOT`` when that is set:

    HYBRID_REPORT_SCREENSHOT=docs/report-screenshot.png python -m pytest tests/test_browser.py

Needs Debian's ``chromium`` and ``chromium-driver`` (``apt-get install -y chromium
chromium-driver``); skipped with that reason when they are missing, failed instead when
``HYBRID_REQUIRE_BROWSER`` is set (CI). The WebDriver client is a few lines of
``urllib``: no selenium.
"""
from __future__ import annotations

import base64
import json
import os
import shutil
import socket
import subprocess
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from reports.report import render_report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")

MISSING = ("headless Chromium tests need Debian's chromium and chromium-driver "
           "(apt-get install -y chromium chromium-driver)")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--window-size=1280,1500"]

SECTIONS = ("summary", "model", "findings", "reach", "default-run", "analyses", "crosscheck")


class WebDriver:
    """The few W3C WebDriver commands the test needs, over HTTP."""

    def __init__(self, port: int, profile: Path):
        self.base = f"http://127.0.0.1:{port}"
        caps = {"browserName": "chrome",
                "goog:loggingPrefs": {"browser": "ALL", "performance": "ALL"},
                "goog:chromeOptions": {"binary": CHROMIUM,
                                       "args": FLAGS + [f"--user-data-dir={profile}"]}}
        value = self.call("POST", "/session", {"capabilities": {"alwaysMatch": caps}})
        self.session = value["sessionId"]

    def call(self, method: str, path: str, body: dict | None = None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.base + path, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=120) as resp:
                return json.loads(resp.read())["value"]
        except urllib.error.HTTPError as exc:
            raise AssertionError(f"WebDriver {method} {path}: {exc.read()[:500]!r}") from None

    def session_call(self, method: str, path: str, body: dict | None = None):
        return self.call(method, f"/session/{self.session}{path}", body)

    def script(self, source: str):
        return self.session_call("POST", "/execute/sync", {"script": source, "args": []})

    def log(self, kind: str = "browser") -> list[dict]:
        return self.session_call("POST", "/se/log", {"type": kind})

    def requests(self) -> list[str]:
        """URLs the page asked for since the last call (DevTools Network events)."""
        out = []
        for entry in self.log("performance"):
            message = json.loads(entry["message"])["message"]
            if message["method"] == "Network.requestWillBeSent":
                out.append(message["params"]["request"]["url"])
        return out

    def quit(self) -> None:
        self.session_call("DELETE", "")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    if CHROMIUM is None or DRIVER is None:
        if os.environ.get("HYBRID_REQUIRE_BROWSER"):  # CI: a missing browser is a failure
            pytest.fail(MISSING)
        pytest.skip(MISSING)
    port = _free_port()
    proc = subprocess.Popen([DRIVER, f"--port={port}"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/status", timeout=2)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        driver = WebDriver(port, tmp_path_factory.mktemp("chromium-profile"))
        yield driver
        driver.quit()
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def _open(browser: WebDriver, page: Path) -> dict:
    browser.log()  # drop earlier messages
    browser.requests()
    browser.session_call("POST", "/url", {"url": page.resolve().as_uri()})
    info = browser.script("""
        const figs = Array.from(document.querySelectorAll('figure')).map(f => {
            const svg = f.querySelector('svg'); const r = svg.getBoundingClientRect();
            return {id: f.id, width: r.width, height: r.height}; });
        return {figures: figs, ready: document.readyState,
                sections: Array.from(document.querySelectorAll('section')).map(s => s.id),
                overflow: document.documentElement.scrollWidth - window.innerWidth,
                scripts: document.scripts.length};""")
    info["overflow_open"] = browser.script("""
        document.querySelectorAll('details').forEach(d => { d.open = true; });
        return document.documentElement.scrollWidth - window.innerWidth;""")
    info["requests"] = [u for u in browser.requests()  # embedded data: images are no requests
                        if u != page.resolve().as_uri() and not u.startswith("data:")]
    return info


def _check_page(browser: WebDriver, page: Path, figures: set[str]) -> dict:
    info = _open(browser, page)
    errors = [m for m in browser.log() if m.get("level") == "SEVERE"]
    assert errors == []
    assert info["ready"] == "complete"
    assert info["requests"] == [] and info["scripts"] == 0
    assert tuple(info["sections"]) == SECTIONS
    assert {f["id"] for f in info["figures"]} == {f"fig-{name}" for name in figures}
    assert all(f["width"] > 50 and f["height"] > 50 for f in info["figures"]), info["figures"]
    assert info["overflow"] <= 0, "the page is wider than the window"
    assert info["overflow_open"] <= 0, "an unfolded <details> is wider than the window"
    return info


def test_bouncing_ball_report_loads_cleanly_with_every_figure_drawn(browser, tmp_path):
    render_report("bouncing_ball", tmp_path / "ball", progress=False, workers=1)
    _check_page(browser, tmp_path / "ball" / "index.html",
                {"mode_graph", "trajectory", "coverage"})


@pytest.mark.slow
def test_synchronizer_report_loads_cleanly_and_gives_the_screenshot(browser, tmp_path,
                                                                    synchronizer_report):
    out, _ = synchronizer_report
    _check_page(browser, out / "index.html",
                {"mode_graph", "trajectory", "analysis-dtheta_sweep",
                 "analysis-force_sweep", "coverage"})
    png = base64.b64decode(browser.session_call("GET", "/screenshot"))
    assert png.startswith(b"\x89PNG")
    (tmp_path / "report-screenshot.png").write_bytes(png)
    target = os.environ.get("HYBRID_REPORT_SCREENSHOT")
    if target:
        Path(target).write_bytes(png)


def test_the_checks_see_a_script_error_a_request_and_an_empty_figure(browser, tmp_path):
    page = tmp_path / "broken.html"
    page.write_text('<!DOCTYPE html><html><head><meta charset="utf-8"></head><body>'
                    '<section id="summary"><figure id="fig-x"><svg width="0" height="0">'
                    '</svg></figure></section><img src="missing.png"><img src="present.svg">'
                    '<script>throw new Error("boom")</script></body></html>')
    (tmp_path / "present.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg"/>')
    info = _open(browser, page)
    messages = browser.log()
    assert any("boom" in m["message"] and m["level"] == "SEVERE" for m in messages)
    assert any("missing.png" in m["message"] for m in messages)
    assert info["scripts"] == 1 and any("present.svg" in r for r in info["requests"])
    assert info["figures"] == [{"id": "fig-x", "width": 0, "height": 0}]


def test_the_overflow_check_sees_a_wide_folded_table(browser, tmp_path):
    page = tmp_path / "wide.html"
    page.write_text('<!DOCTYPE html><html><head><meta charset="utf-8"></head><body>'
                    f'<details><summary>x</summary><code>{"9" * 3000}</code></details>'
                    '</body></html>')
    info = _open(browser, page)
    assert info["overflow"] <= 0 < info["overflow_open"]
