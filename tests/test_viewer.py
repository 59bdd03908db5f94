"""The meshcat views: replayed runs opened in a real headless Chromium (file://), the live view streaming
to it, and the servers' safety (127.0.0.1 only, no process left behind).

Chromium tests skip when chromium or chromedriver is missing, except with CI=true, where they fail.
The runs are test data: smooth random walks in joint space through the real robots' FK.
"""

from __future__ import annotations

import io
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import matplotlib.image
import numpy as np
import psutil
import pytest
import trimesh

from gbds import InvalidInput, Robot, RunError, load_robot
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_TARGET
from gbds.runs.folder import RunFolder
from gbds.viewer.meshcat_view import (
    CLOUD,
    DIRECTION,
    GROUND_TRUTH,
    HOME,
    TARGET,
    TARGETS,
    LiveView,
    MeshcatServer,
    RobotGeometry,
    ViewerError,
    replay,
)
from tests.browser import CHROMEDRIVER, CHROMIUM, headless_chromium
from tests.conftest import DATA

ROOT = Path(__file__).resolve().parents[1]


def make_run(path: Path, robot_kwargs: dict[str, Any], n: int, seed: int = 0, method: str = "gb") -> Robot:
    """Test data: a run folder of n samples from a smooth random walk in joint space (the real FK)."""
    robot = load_robot(**robot_kwargs)
    rng = np.random.default_rng(seed)
    steps = rng.normal(0.0, 0.03, (n, robot.n_joints)) * (robot.upper - robot.lower)
    Q = np.empty((n, robot.n_joints))
    q = robot.home.copy()
    for i in range(n):
        q = robot.clip(q + steps[i])
        Q[i] = q
    X = robot.fk_batch(Q)
    event = np.zeros(n, np.uint8)
    event[::100], event[50::100] = EVENT_HOME, EVENT_NEW_TARGET
    targets = robot.home_position + rng.normal(0.0, 0.15, (12, robot.n_task))
    run = RunFolder.create(
        path, {"robot": robot_kwargs, "method": method, "explorer": {"targets": targets.tolist()}}
    )
    for part in np.array_split(np.arange(n), 3):
        samples: dict[str, np.ndarray] = {
            "q": Q[part].astype(np.float32),
            "x": X[part].astype(np.float32),
            "x_star": (X[part] + rng.normal(0.0, 0.01, X[part].shape)).astype(np.float32),
            "weight": np.ones(len(part), np.float32),
            "event": event[part],
        }
        run.commit(samples, None)
    return robot


# -- the browser ----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """A headless Chromium (real WebGL through SwiftShader), 800 x 600."""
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


def screenshot(driver: Any) -> np.ndarray:
    """The page's pixels (H, W, 3) in [0, 1], after the frame drawn now reached the screen."""
    driver.execute_async_script(
        "const done = arguments[0]; requestAnimationFrame(() => requestAnimationFrame(done));"
    )
    return np.asarray(matplotlib.image.imread(io.BytesIO(driver.get_screenshot_as_png())))[..., :3]


def seek(driver: Any, time_s: float) -> None:
    page(driver, "viewer.animator.pause(); viewer.animator.seek(arguments[0]); viewer.render();", time_s)


def screen_box(driver: Any, paths: list[list[str]]) -> tuple[int, int, int, int]:
    """Pixel box (x0, y0, x1, y1) around the world origins of these nodes as the camera sees them."""
    xs, ys = zip(
        *page(
            driver,
            """
            const V = viewer.camera.position.constructor, c = viewer.renderer.domElement;
            viewer.scene.updateMatrixWorld(true);
            return arguments[0].map((p) => {
                const v = node(p).object.getWorldPosition(new V()).project(viewer.camera);
                return [(v.x + 1) / 2 * c.clientWidth, (1 - v.y) / 2 * c.clientHeight];
            });
            """,
            paths,
        ),
        strict=True,
    )
    return int(min(xs)), int(min(ys)), int(max(xs)) + 1, int(max(ys)) + 1


# -- replay in the browser ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("spec", "overlay"),
    [("coman", "mesh"), ("ur5", "points")],
    ids=["coman-primitives", "ur5-dae-meshes"],
)
def test_replay_html_in_chromium(browser: Any, tmp_path: Path, spec: str, overlay: str) -> None:
    n, every, fps = 1500, 25, 30.0
    robot = make_run(tmp_path / "run", {"spec": spec}, n)
    home = robot.home_position
    if overlay == "mesh":
        ground_truth: Any = trimesh.creation.icosphere(subdivisions=2, radius=0.4).apply_translation(home)
    else:
        ground_truth = home + np.random.default_rng(1).normal(0.0, 0.3, (500, 3))
    html = replay(tmp_path / "run", html=tmp_path / "replay.html", every=every, ground_truth=ground_truth)
    assert html == tmp_path / "replay.html"
    text = html.read_text(encoding="utf-8")
    assert "<script src" not in text and "<link" not in text  # everything inline: works offline

    geometry = RobotGeometry(robot)
    names = geometry.node_names
    paths = [["meshcat", *name.split("/")] for name in names]
    browser.get(html.as_uri())
    # the page builds its scene asynchronously after the load event: wait for every robot link and chunk
    wait_for(
        browser,
        """
        const n = cloudNodes();
        return arguments[0].every(loaded) && n.length > 1 && n.every((c) => c.children["<object>"])
            && viewer.animator.actions.length > 0;
        """,
        paths,
    )
    frames = [*range(0, n, every), *([] if (n - 1) % every == 0 else [n - 1])]
    assert page(browser, "return viewer.animator.duration;") == pytest.approx((len(frames) - 1) / fps)
    kind = page(browser, "return content(['meshcat', arguments[0]]).type;", GROUND_TRUTH)
    assert kind == ("Mesh" if overlay == "mesh" else "Points")
    n_targets = page(
        browser, "return content(['meshcat', arguments[0]]).geometry.attributes.position.count;", TARGETS
    )
    assert n_targets == 12
    for marker in (HOME, TARGET, DIRECTION):
        assert page(browser, "return loaded(['meshcat', arguments[0]]);", marker)

    samples = RunFolder.open(tmp_path / "run").samples()
    state = (
        "return [arguments[0].map((p) => node(p).object.position.toArray()), points(true), points(false)];"
    )
    seek(browser, 0.0)
    start_pos, start_shown, total = page(browser, state, paths)
    start_box = screen_box(browser, paths)
    start_img = screenshot(browser)
    seek(browser, 1e6)  # clamped to the end
    end_pos, end_shown, _ = page(browser, state, paths)
    end_box = screen_box(browser, paths)
    end_img = screenshot(browser)

    # the page shows the run's first and last postures
    for q, shown in ((samples["q"][0], start_pos), (samples["q"][-1], end_pos)):
        expected = [p for p, _ in geometry.poses(robot.to_pinocchio(np.asarray(q, dtype=np.float64)))]
        np.testing.assert_allclose(shown, expected, atol=1e-5)
    assert np.abs(np.array(end_pos) - np.array(start_pos)).max() > 0.05
    # the cloud grew from the first sample to all of them
    assert (start_shown, end_shown, total) == (1, n, n)
    # and the rendered pixels changed where the robot is
    x0, y0 = np.maximum(np.minimum(start_box[:2], end_box[:2]) - 20, 0)
    x1, y1 = np.maximum(start_box[2:], end_box[2:]) + 20
    region = np.abs(end_img[y0:y1, x0:x1] - start_img[y0:y1, x0:x1]).max(axis=-1)
    assert region.size > 0 and (region > 0.1).mean() > 0.02


# -- the live view ------------------------------------------------------------------------------------------
def walk_blocks(
    robot: Robot, n_blocks: int, size: int, seed: int
) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
    """(t, block) as the exploration loop hands them to observers: test data from a random walk."""
    rng = np.random.default_rng(seed)
    q = robot.home.copy()
    for b in range(n_blocks):
        Q = np.empty((size, robot.n_joints))
        for i in range(size):
            q = robot.clip(q + rng.normal(0.0, 0.02, robot.n_joints) * (robot.upper - robot.lower))
            Q[i] = q
        X = robot.fk_batch(Q)
        yield (
            (b + 1) * size,
            {"q": Q, "x": X, "x_star": X + 0.01, "weight": np.ones(size), "event": np.zeros(size)},
        )


def test_live_view_streams_to_chromium(browser: Any, coman: Robot) -> None:
    with LiveView(
        coman, total=20_000, targets=coman.home_position + np.zeros((3, 3)), announce=False
    ) as view:
        browser.get(view.url)
        geometry = RobotGeometry(coman)
        paths = [["meshcat", *name.split("/")] for name in geometry.node_names]
        wait_for(browser, "return arguments[0].every(loaded);", paths)
        poses = []
        for t, block in walk_blocks(coman, 40, 250, seed=3):
            view.update(t, block)
            time.sleep(0.01)
            if t % 5000 == 0:
                poses.append(
                    page(browser, "return arguments[0].map((p) => node(p).object.position.toArray());", paths)
                )
        time.sleep(2 * view.period)
        view.update(t + 1, {c: v[-1:] for c, v in block.items()})  # sends everything still pending
        assert view.n_points == 10_001
        wait_for(browser, "return points(true) === arguments[0];", view.n_points, timeout=20)
        # the marker of x* follows the last sample (its transform comes after the points: poll)
        wait_for(
            browser,
            """
            const p = node(["meshcat", arguments[0]]).object.position.toArray();
            return p.every((v, i) => Math.abs(v - arguments[1][i]) < 1e-5);
            """,
            TARGET,
            block["x_star"][-1].tolist(),
            timeout=20,
        )
        # merged increments: far fewer objects than updates
        assert 1 <= page(browser, "return cloudNodes().length;") <= 40
        assert np.abs(np.diff(np.array(poses), axis=0)).max() > 0.01  # the robot moved
    assert gone(view.pid)
    assert refused("127.0.0.1", view.port)


def gone(pid: int, timeout: float = 10.0) -> bool:
    """Whether process pid ends within timeout [s] (a zombie counts as ended: PID 1 may not reap it)."""
    end = time.monotonic() + timeout
    while True:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        if time.monotonic() > end:
            return False
        time.sleep(0.05)


def listening(pid: int) -> list[tuple[str, int]]:
    """(address, port) of the TCP sockets process pid listens on, sorted (psutil's order is not fixed)."""
    return sorted(
        (c.laddr.ip, c.laddr.port)
        for c in psutil.Process(pid).net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN
    )


def external_addresses() -> list[str]:
    """The machine's IPv4 addresses other than loopback."""
    return [
        a.address
        for addrs in psutil.net_if_addrs().values()
        for a in addrs
        if a.family == socket.AF_INET and not a.address.startswith("127.")
    ]


def refused(address: str, port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(2.0)
        return s.connect_ex((address, port)) != 0


def assert_loopback_only(pid: int, port: int) -> None:
    sockets = listening(pid)
    assert (("127.0.0.1", port) in sockets) and len(sockets) == 2  # web page and ZMQ
    assert all(address == "127.0.0.1" for address, _ in sockets), sockets
    assert not refused("127.0.0.1", port)
    for address in external_addresses():
        assert refused(address, port), f"the view answers on {address}:{port}"


OWNER = """
import json, sys, time
import numpy as np
from gbds import load_robot
from gbds.viewer.meshcat_view import LiveView
robot = load_robot(sys.argv[1], task_axes="xy")
with LiveView(robot, announce=False) as view:
    print(json.dumps({"pid": view.pid, "port": view.port}), flush=True)
    t = 0
    while True:
        q = robot.sample(50, t)
        t += 50
        x = robot.fk_batch(q)
        view.update(t, {"q": q, "x": x, "x_star": x, "weight": np.ones(50), "event": np.zeros(50)})
        time.sleep(0.01)
"""


def test_live_view_listens_on_loopback_only_and_ends_with_its_owner() -> None:
    """Two exploring processes with a live view each, streaming; one gets Ctrl-C (SIGINT: it closes its
    view), the other SIGKILL (its view's process sees its command pipe end). No view process survives."""
    owners = {
        sig: subprocess.Popen(
            [sys.executable, "-c", OWNER, str(DATA / "planar20.urdf")],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        for sig in (signal.SIGINT, signal.SIGKILL)
    }
    try:
        started = {sig: json.loads(owner.stdout.readline()) for sig, owner in owners.items()}  # type: ignore[union-attr]
        for sig, owner in owners.items():
            assert psutil.Process(started[sig]["pid"]).ppid() == owner.pid
            assert_loopback_only(started[sig]["pid"], started[sig]["port"])
        time.sleep(0.3)  # streaming
        for sig, owner in owners.items():
            owner.send_signal(sig)
        for sig, owner in owners.items():
            owner.wait(timeout=20)
            assert gone(started[sig]["pid"]), f"the view's process outlived its owner ({sig.name})"
            assert refused("127.0.0.1", started[sig]["port"])
            # the view's process, which shares its owner's stderr, left quietly (the owner's own
            # KeyboardInterrupt traceback aside)
            _, err = owner.communicate(timeout=10)
            assert "BrokenPipe" not in err and "Unpickling" not in err, err
            if sig == signal.SIGKILL:
                assert "Traceback" not in err, err
    finally:
        for owner in owners.values():
            if owner.poll() is None:
                owner.kill()
                owner.wait()


def test_in_process_server_loopback_and_close() -> None:
    with MeshcatServer() as server:
        mine = listening(os.getpid())
        assert ("127.0.0.1", server.port) in mine
        assert all(address == "127.0.0.1" for address, port in mine if port == server.port)
        for address in external_addresses():
            assert refused(address, server.port)
        with pytest.raises(ViewerError, match="in use|cannot start"):
            MeshcatServer(port=server.port)
        # The refused server leaves no socket behind. ZeroMQ closes its listener in its own I/O thread,
        # a moment after close() returns: wait for that (other tests' sockets may come and go too).
        deadline = time.monotonic() + 5.0
        while set(listening(os.getpid())) - set(mine) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert set(listening(os.getpid())) - set(mine) == set()
    assert refused("127.0.0.1", server.port)
    assert server.port not in [p for _, p in listening(os.getpid())]


REPLAY = """
import sys
from gbds.viewer.meshcat_view import replay
print("returned", replay(sys.argv[1]), flush=True)
"""


def test_replay_serves_until_ctrl_c(tmp_path: Path) -> None:
    make_run(tmp_path / "run", {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}, 300)
    proc = subprocess.Popen(
        [sys.executable, "-c", REPLAY, str(tmp_path / "run")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    try:
        line = ""
        while "Ctrl-C" not in line:  # after any warnings
            line = proc.stderr.readline()  # type: ignore[union-attr]
            assert line, "replay exited before serving"
        assert "http://127.0.0.1:" in line
        url = line.split(" at ")[1].split()[0]
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200 and b"MeshCat" in response.read()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
        assert proc.returncode == 0 and "returned None" in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


# -- geometry and errors ----------------------------------------------------------------------------------
@pytest.mark.parametrize(("spec", "ext"), [("panda", ".dae"), ("so100", ".stl")])
def test_example_robot_data_meshes_resolve(spec: str, ext: str) -> None:
    robot = load_robot(spec)
    geometry = RobotGeometry(robot)
    objects = list(geometry.visual_model.geometryObjects)
    assert objects and all(Path(o.meshPath).is_file() and o.meshPath.endswith(ext) for o in objects)
    # the geometry follows the learned joints: the links move with q
    q0, q1 = robot.to_pinocchio(robot.home), robot.to_pinocchio(robot.sample(1, 0)[0])
    moved = [
        np.linalg.norm(np.subtract(a[0], b[0]))
        for a, b in zip(geometry.poses(q0), geometry.poses(q1), strict=True)
    ]
    assert max(moved) > 0.01


def test_stick_figure_for_a_urdf_without_visuals() -> None:
    robot = load_robot(DATA / "branchy.urdf", end_effector="tip_a", planar_base=((-1, 1), (-0.5, 0.5)))
    geometry = RobotGeometry(robot)
    names = [o.name for o in geometry.visual_model.geometryObjects]
    assert "end_effector" in names and sum(n.startswith("joint_") for n in names) == robot.n_joints
    q = robot.sample(1, 2)[0]
    tip = geometry.poses(robot.to_pinocchio(q))[names.index("end_effector")][0]
    np.testing.assert_allclose(tip, robot.fk(q), atol=1e-9)


def test_bad_arguments(tmp_path: Path, planar20: Robot) -> None:
    with pytest.raises(RunError):
        replay(tmp_path / "nowhere", html=tmp_path / "x.html")
    make_run(tmp_path / "run", {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}, 50)
    with pytest.raises(InvalidInput):
        replay(tmp_path / "run", html=tmp_path / "x.html", every=0)
    with pytest.raises(ViewerError, match="cannot write"):
        replay(tmp_path / "run", html=tmp_path / "no" / "such" / "dir" / "x.html")
    with pytest.raises(InvalidInput):
        LiveView(planar20, max_rate=0)


def test_replay_of_a_single_sample(tmp_path: Path) -> None:
    make_run(tmp_path / "run", {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}, 1)
    html = replay(tmp_path / "run", html=tmp_path / "one.html")
    assert html is not None and html.stat().st_size > 100_000  # a still scene, no animation
