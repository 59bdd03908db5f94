"""A headless Chromium driven by selenium, for looking at gbds' pages as a person would (tests, benchmarks),
helpers that read a meshcat page's scene through its ``viewer`` object, and helpers that read the
commands a standalone page replays without a browser.

Needs Debian's ``chromium`` and ``chromium-driver`` and the ``selenium`` package (the ``dev`` extra).
The flags render WebGL through SwiftShader on a machine without a GPU and keep Chromium off the network.
"""

from __future__ import annotations

import base64
import gzip
import os
import re
import struct
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import umsgpack

from gbds.viewer.scene import CAMERA_FOV, CLOUD

__all__ = [
    "CHROMEDRIVER",
    "CHROMIUM",
    "camera",
    "chromium_for_tests",
    "cloud_objects",
    "cloud_points",
    "headless_chromium",
    "open_page",
    "page",
    "robot_in_view",
    "scene_commands",
    "transforms",
    "view_angles",
    "wait_for",
]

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
const shown = (path) => {  // the node and all its parents visible
    for (let o = node(path).object; o; o = o.parent) if (!o.visible) return false;
    return true;
};
const ndc = (paths) => {  // normalized device coordinates of the nodes' world origins (in view: all in -1..1)
    const V = viewer.camera.position.constructor;
    viewer.scene.updateMatrixWorld(true);
    viewer.camera.updateMatrixWorld(true);
    return paths.map((p) => node(p).object.getWorldPosition(new V()).project(viewer.camera).toArray());
};
""".replace("CLOUD", CLOUD)


def page(driver: Any, body: str, *args: Any) -> Any:
    """Run ``body`` on the page after the helpers of :data:`JS`; return what it returns."""
    return driver.execute_script(JS + body, *args)


def open_page(driver: Any, html: Path, timeout: float = 60.0) -> None:
    """Open a standalone page (file://) and wait until it has run its scene's commands."""
    driver.get(html.as_uri())
    wait_for(driver, "return window.gbdsSceneLoaded === true;", timeout=timeout)


def wait_for(driver: Any, body: str, *args: Any, timeout: float = 60.0) -> Any:
    """Poll the page until ``body`` returns something truthy; return it."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = page(driver, body, *args)
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"the page never satisfied: {body.strip()[:200]}")


# -- a standalone page's commands, without a browser ------------------------------------------------------
def scene_commands(html: str) -> list[dict[str, Any]]:
    """The meshcat commands a standalone page (``MeshcatServer.static_html``) runs, decoded, in order."""
    (scene,) = re.findall(r'<script id="gbds-scene" type="application/octet-stream">([^<]*)</script>', html)
    packed = gzip.decompress(base64.b64decode(scene))
    commands, i = [], 0
    while i < len(packed):
        (n,) = struct.unpack_from("<I", packed, i)
        commands.append(umsgpack.unpackb(packed[i + 4 : i + 4 + n]))
        i += 4 + n
    return commands


def transforms(commands: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """The last transform (4, 4) set at each scene path."""
    return {
        c["path"]: np.array(c["matrix"], dtype=np.float64).reshape(4, 4).T
        for c in commands
        if c["type"] == "set_transform"
    }


def cloud_objects(commands: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The set_object commands of the point cloud's chunks, by scene path."""
    found = [c for c in commands if c["type"] == "set_object" and c["path"].startswith(f"/meshcat/{CLOUD}/")]
    return sorted(found, key=lambda c: c["path"])


def cloud_points(commands: list[dict[str, Any]]) -> np.ndarray:
    """The cloud's points (N, 3) [m] in the world, chunk after chunk, as the page places them."""
    placed = transforms(commands)
    out = [np.zeros((0, 3))]
    for c in cloud_objects(commands):
        position = c["object"]["geometries"][0]["data"]["attributes"]["position"]
        assert position["type"] == "Uint16Array"
        grid = np.frombuffer(position["array"].data, dtype=np.uint16).reshape(-1, 3).astype(np.float64)
        T = placed[c["path"]]
        out.append(grid @ T[:3, :3].T + T[:3, 3])
    return np.vstack(out)


def camera(commands: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Where the first view looks at and from: the point (3,) [m] of the world at the screen's centre
    (meshcat's camera turns about the origin of the shifted scene) and the camera's position (3,) [m]."""
    placed = transforms(commands)
    shift = placed["/meshcat"]
    np.testing.assert_allclose(shift[:3, :3], np.eye(3))
    for path in ("/Grid", "/Axes"):  # the floor and the axes move with the scene
        np.testing.assert_allclose(placed[path], shift)
    np.testing.assert_allclose(placed.get("/Cameras/default", np.eye(4)), np.eye(4))
    positions = [
        c["value"]
        for c in commands
        if c["type"] == "set_property"
        and c["path"] == "/Cameras/default/rotated/<object>"
        and c["property"] == "position"
    ]
    x, y, z = positions[-1]
    target = -shift[:3, 3]
    return target, target + np.array([x, -z, y])  # meshcat's camera frame is y-up


def view_angles(target: np.ndarray, eye: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The angles [deg] (N,) between the camera's axis and the rays to points (N, 3) [m]: those under
    half the vertical field of view, ``CAMERA_FOV / 2``, are in the picture (the page's wider horizontal
    view holds more)."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    rays = points - eye
    cos = np.clip(rays @ forward / np.linalg.norm(rays, axis=1), -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def robot_in_view(commands: list[dict[str, Any]], corners: np.ndarray) -> float:
    """The widest angle [deg] from the first view's axis to the corners (N, 3) [m] of the robot's box,
    checked to be in the picture."""
    angles = view_angles(*camera(commands), corners)
    assert angles.max() < CAMERA_FOV / 2, f"the robot's box reaches {angles.max():.1f} deg off the axis"
    return float(angles.max())
