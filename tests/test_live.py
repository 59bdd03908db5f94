"""The live view: streaming to a real headless Chromium, listening on 127.0.0.1 only, its process ending
with its owner's, its first view on the robot, and its errors.

Chromium tests skip when chromium or chromedriver is missing, except with CI=true, where they fail.
The streamed samples are test data: random walks in joint space through the real robots' FK.
"""

from __future__ import annotations

import itertools
import json
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import psutil
import pytest

from gbds import InvalidInput, Robot
from gbds.viewer.geometry import RobotGeometry
from gbds.viewer.live import LiveView
from gbds.viewer.live_child import LiveScene
from gbds.viewer.scene import TARGET
from gbds.viewer.server import MeshcatServer
from tests.browser import (
    chromium_for_tests,
    cloud_objects,
    cloud_points,
    page,
    robot_in_view,
    scene_commands,
    wait_for,
)
from tests.conftest import CTRL_C, DATA
from tests.test_server import external_addresses, listening, refused

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """A headless Chromium (real WebGL through SwiftShader), 800 x 600."""
    with chromium_for_tests() as driver:
        yield driver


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
        # the first view shows the robot: every link in front of the camera, inside the picture, shown
        assert page(browser, "return arguments[0].every(shown);", paths)
        assert np.abs(np.array(page(browser, "return ndc(arguments[0]);", paths))).max() < 1.0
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


def test_live_scene_opens_with_the_robot_in_view(coman: Robot) -> None:
    """The camera looks at the robot at home, all of it in the picture; the streamed points are drawn
    under the robot, where they are."""
    with MeshcatServer(port=0) as server:
        scene = LiveScene(
            server.visualizer(), {"robot": coman, "targets": None, "total": 1000, "point_size": 0.01}
        )
        _, block = next(walk_blocks(coman, 1, 40, seed=1))
        runs = [(0, 40)]
        scene.update(
            {"x": block["x"], "runs": runs, "stride": 1, "q_pin": coman.to_pinocchio(block["q"][-1])}
            | {"x_prev": block["x"][-2], "x_star": block["x_star"][-1]}
        )
        commands = scene_commands(server.static_html())
    lo, hi = RobotGeometry(coman).bounds(coman.to_pinocchio(coman.home))
    corners = np.array(list(itertools.product(*zip(lo, hi, strict=True))))
    assert robot_in_view(commands, corners) > 12.0  # in the picture, and not a speck in it
    (chunk,) = cloud_objects(commands)
    assert chunk["object"]["object"]["renderOrder"] == -1
    np.testing.assert_allclose(cloud_points(commands), block["x"], atol=1e-4)


def gone(pid: int, timeout: float = 60.0) -> bool:
    """Whether process pid ends within timeout [s] (a zombie counts as ended: PID 1 may not reap it);
    generous: on a loaded machine a view's process took more than 10 s to see its owner gone."""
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


def assert_loopback_only(pid: int, port: int) -> None:
    sockets = listening(pid)
    assert (("127.0.0.1", port) in sockets) and len(sockets) == 2  # web page and ZMQ
    assert all(address == "127.0.0.1" for address, _ in sockets), sockets
    assert not refused("127.0.0.1", port)
    for address in external_addresses():
        assert refused(address, port), f"the view answers on {address}:{port}"


OWNER = (
    CTRL_C
    + """
import json, sys, time
import numpy as np
from gbds import load_robot
from gbds.viewer import LiveView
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
)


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
            owner.wait(timeout=60)  # generous: a loaded machine, not a hang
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


def test_bad_arguments(planar20: Robot) -> None:
    with pytest.raises(InvalidInput):
        LiveView(planar20, max_rate=0)
