"""Headless Chromium for the tests: load a page, collect its console errors and its images.

Chromium and ChromeDriver are Debian's (``apt-get install chromium chromium-driver``; `.ci/run`
installs them), driven through Selenium with the flags this machine's closed network needs.
`available` says whether they are here; the tests that need them skip when they are not.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
# no first-run, sync, component-update or background connections: the network is closed, and
# each refused connection would be a console line
FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--window-size=1280,1600")  # fmt: skip


def available() -> str | None:
    """None when the browser can be driven here, else why not."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed"
    for path in (CHROMIUM, CHROMEDRIVER):
        if not os.access(path, os.X_OK):
            return f"{path} is not installed (apt-get install chromium chromium-driver)"
    return None


@dataclass(frozen=True)
class PageLoad:
    """What the browser saw: console errors, images (src start, complete, decoded width)."""

    title: str
    console_errors: list[str]
    images: list[tuple[str, bool, int]]
    text: str

    @property
    def broken_images(self) -> list[str]:
        return [src for src, complete, width in self.images if not (complete and width > 0)]


def load(page: Path, screenshot: Path | None = None) -> PageLoad:
    """Open ``page`` (a local file) in headless Chromium and report what loaded."""
    os.environ.setdefault("SE_OFFLINE", "true")  # Selenium Manager must not look for drivers
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    profile = tempfile.mkdtemp(prefix="lander-chromium-")
    for flag in (*FLAGS, f"--user-data-dir={profile}"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    try:
        driver.get(Path(page).resolve().as_uri())
        images = driver.execute_script(
            "return Array.from(document.images).map("
            "i => [i.src.slice(0, 40), i.complete, i.naturalWidth])"
        )
        errors = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        text = driver.execute_script("return document.body.innerText")
        if screenshot is not None:
            height = driver.execute_script("return document.body.scrollHeight")
            driver.set_window_size(1280, min(int(height), 12000))
            driver.save_screenshot(str(screenshot))
        return PageLoad(driver.title, errors, [tuple(i) for i in images], text)
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def evaluate(page: Path, script: str, window: tuple[int, int] = (1280, 1600)):
    """Open ``page`` in a ``window`` (width, height) [px] and return what ``script``
    (a function body ending in ``return ...``) returns."""
    os.environ.setdefault("SE_OFFLINE", "true")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    profile = tempfile.mkdtemp(prefix="lander-chromium-")
    flags = [f for f in FLAGS if not f.startswith("--window-size")]
    for flag in (*flags, f"--window-size={window[0]},{window[1]}", f"--user-data-dir={profile}"):
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    try:
        driver.set_window_size(*window)
        driver.get(Path(page).resolve().as_uri())
        return driver.execute_script(script)
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
