"""A headless Chromium driven by selenium, for looking at gbds' pages as a person would (tests, benchmarks),
and helpers that read a meshcat page's scene through its ``viewer`` object.

Needs Debian's ``chromium`` and ``chromium-driver`` and the ``selenium`` package (the ``dev`` extra).
The flags render WebGL through SwiftShader on a machine without a GPU and keep Chromium off the network.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from gbds.viewer.scene import CLOUD

__all__ = ["CHROMEDRIVER", "CHROMIUM", "chromium_for_tests", "headless_chromium", "page", "wait_for"]

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",  # WebGL in software; --use-gl=swiftshader renders nothing here
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
)


@contextmanager
def headless_chromium(width: int = 800, height: int = 600) -> Iterator[Any]:
    """A selenium WebDriver on a fresh headless Chromium profile, quit on exit."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    for flag in (*_FLAGS, f"--window-size={width},{height}"):
        options.add_argument(flag)
    with tempfile.TemporaryDirectory() as profile:
        options.add_argument(f"--user-data-dir={profile}")
        options.binary_location = str(CHROMIUM)
        driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
        try:
            yield driver
        finally:
            driver.quit()


@contextmanager
def chromium_for_tests() -> Iterator[Any]:
    """A headless Chromium (real WebGL through SwiftShader), 800 x 600, for a test module's fixture.

    The test skips when chromium or chromedriver is missing, except with CI=true, where it fails.
    """
    import pytest

    if not (CHROMIUM.is_file() and CHROMEDRIVER.is_file()):
        message = f"needs {CHROMIUM} and {CHROMEDRIVER} (Debian packages chromium, chromium-driver)"
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true: {message}")
        pytest.skip(message)
    with headless_chromium(800, 600) as driver:
        driver.set_script_timeout(30)
        yield driver


#: Page helpers: a scene node by path without creating it (scene_tree.find would), points shown.
JS = """
const node = (path) => {
    let n = viewer.scene_tree;
    for (const p of path) { n = n.children[p]; if (!n) return null; }
    return n;
};
const loaded = (path) => { const n = node(path); return !!(n && n.children["<object>"]); };
const content = (path) => node(path).children["<object>"].object;
const cloudNodes = () => Object.values((node(["meshcat", "CLOUD"]) || {children: {}}).children);
const points = (visibleOnly) => cloudNodes().reduce((sum, n) => {
    const o = n.children["<object>"];
    if (!o || !o.object.isPoints || (visibleOnly && !(n.object.visible && o.object.visible))) return sum;
    return sum + o.object.geometry.attributes.position.count;
}, 0);
const robotPaths = (names) => names.map((name) => ["meshcat", ...name.split("/")]);
""".replace("CLOUD", CLOUD)


def page(driver: Any, body: str, *args: Any) -> Any:
    """Run ``body`` on the page after the helpers of :data:`JS`; return what it returns."""
    return driver.execute_script(JS + body, *args)


def wait_for(driver: Any, body: str, *args: Any, timeout: float = 60.0) -> Any:
    """Poll the page until ``body`` returns something truthy; return it."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = page(driver, body, *args)
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"the page never satisfied: {body.strip()[:200]}")
