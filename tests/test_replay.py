"""The replay: run folders animated as standalone HTML opened in a real headless Chromium (file://), served
until Ctrl-C, and its errors; the HTML's cloud thinned to ``max_points``, its first view on the robot, and
the robot read from the run folder's own copy (the commands the page replays, read without a browser).

Chromium tests skip when chromium or chromedriver is missing, except with CI=true, where they fail.
The runs are test data: smooth random walks in joint space through the real robots' FK.
"""

from __future__ import annotations

import io
import itertools
import math
import shutil
import signal
import subprocess
import sys
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import matplotlib.image
import numpy as np
import pytest
import trimesh

from gbds import InvalidInput, Robot, RunError, ViewerError, load_robot
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_TARGET
from gbds.exploration.targets import load_targets
from gbds.robot.task_space_pose import PoseSpace
from gbds.runs.config import RunConfig, build
from gbds.runs.copies import run_files
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore
from gbds.viewer.frames import FRAMES, REACHED_FRAME, TARGET_FRAMES, TRIAD_LENGTH
from gbds.viewer.geometry import RobotGeometry
from gbds.viewer.replay import replay
from gbds.viewer.scene import CLOUD, DIRECTION, GROUND_TRUTH, HOME, ROBOT, TARGET, TARGETS, Embedding
from tests.browser import (
    chromium_for_tests,
    cloud_objects,
    cloud_points,
    open_page,
    page,
    robot_in_view,
    scene_commands,
    wait_for,
)
from tests.conftest import CTRL_C, DATA

ROOT = Path(__file__).resolve().parents[1]


def make_run(
    path: Path,
    robot_kwargs: dict[str, Any],
    n: int,
    seed: int = 0,
    method: str = "gb",
    positions: np.ndarray | None = None,
) -> Robot:
    """Test data: a run folder of n samples from a smooth random walk in joint space (the real FK), or
    with these end-effector positions (n, k) [m]."""
    robot = load_robot(**robot_kwargs)
    rng = np.random.default_rng(seed)
    steps = rng.normal(0.0, 0.03, (n, robot.n_joints)) * (robot.upper - robot.lower)
    Q = np.empty((n, robot.n_joints))
    q = robot.home.copy()
    for i in range(n):
        q = robot.clip(q + steps[i])
        Q[i] = q
    X = robot.fk_batch(Q) if positions is None else np.asarray(positions, dtype=np.float64)
    event = np.zeros(n, np.uint8)
    event[::100], event[50::100] = EVENT_HOME, EVENT_NEW_TARGET
    targets = robot.home_position + rng.normal(0.0, 0.15, (12, robot.n_task))
    # the robot's copy and record as a run writes them: a reader loads no robot file a folder names
    built = RunConfig(robot=robot_kwargs)
    files, resolved = run_files(built, build(built, robot=robot))
    config = {
        "robot": robot_kwargs,
        "method": method,
        "explorer": {"targets": targets.tolist()},
        "resolved": resolved,
    }
    with RunFolder.create(path, config, files) as run:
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
    with chromium_for_tests() as driver:
        yield driver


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
    open_page(browser, html)
    # the page builds its scene asynchronously after the load event: wait for every robot link and point
    wait_for(
        browser,
        "return arguments[0].every(loaded) && points(false) === arguments[1]"
        " && viewer.animator.actions.length > 0;",
        paths,
        n,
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

    # the first view shows the robot: every link in front of the camera, inside the picture, shown
    seek(browser, 0.0)
    assert page(browser, "return arguments[0].every(shown);", paths)
    assert np.abs(np.array(page(browser, "return ndc(arguments[0]);", paths))).max() < 1.0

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


def test_robot_stays_in_sight_inside_a_dense_cloud(browser: Any, tmp_path: Path) -> None:
    """A ball of 20 000 points around the arm: the robot's pixels are the same with the cloud and
    without it (depth-tested points in front of it would change about half of them)."""
    robot = load_robot("ur5")
    centre = np.mean(RobotGeometry(robot).bounds(robot.to_pinocchio(robot.home)), axis=0)
    rng = np.random.default_rng(2)
    ball = rng.normal(size=(20_000, 3))
    ball *= 0.9 * rng.random((20_000, 1)) ** (1 / 3) / np.linalg.norm(ball, axis=1, keepdims=True)
    make_run(tmp_path / "run", {"spec": "ur5"}, 20_000, positions=centre + ball)
    html = replay(tmp_path / "run", html=tmp_path / "replay.html")
    assert html is not None
    open_page(browser, html)
    wait_for(browser, "return points(false) === 20000 && viewer.animator.actions.length > 0;")
    seek(browser, 1e6)
    assert page(browser, "return points(true);") == 20_000
    robot_px, changed = cloud_over_robot(browser)
    assert robot_px > 300 and changed < 0.002


def cloud_over_robot(driver: Any) -> tuple[int, float]:
    """The robot's pixels (those that change when it is hidden, less a 2-pixel rim), and the share of
    them that the cloud changes."""
    show = "node(['meshcat', arguments[0]]).object.visible = arguments[1]; viewer.set_dirty();"
    page(driver, show, CLOUD, False)
    robot_only = screenshot(driver)
    page(driver, show, ROBOT, False)
    neither = screenshot(driver)
    page(driver, show, ROBOT, True)
    page(driver, show, CLOUD, True)
    both = screenshot(driver)
    mask = np.abs(robot_only - neither).max(axis=-1) > 0.05
    for _ in range(2):  # antialiased edges blend with what is behind: leave them out
        mask[1:-1, 1:-1] &= mask[:-2, 1:-1] & mask[2:, 1:-1] & mask[1:-1, :-2] & mask[1:-1, 2:]
    changed = np.abs(both - robot_only).max(axis=-1) > 0.1
    return int(mask.sum()), float(changed[mask].mean()) if mask.any() else 1.0


# -- the HTML's cloud, its first view, the run's own robot ---------------------------------------------------
@pytest.mark.parametrize(("n", "max_points"), [(200_001, None), (5001, 1000), (5000, 1000), (700, 1000)])
def test_replay_html_holds_at_most_max_points(tmp_path: Path, n: int, max_points: int | None) -> None:
    """Every m-th sample (m = ceil(n / cap)) of the whole run, as the page places them; the default cap
    is 2e5."""
    robot = make_run(tmp_path / "run", {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}, n)
    if max_points is None:  # the default cap
        html = replay(tmp_path / "run", html=tmp_path / "r.html")
    else:
        html = replay(tmp_path / "run", html=tmp_path / "r.html", max_points=max_points)
    assert html is not None
    points = cloud_points(scene_commands(html.read_text(encoding="utf-8")))
    cap = max_points or 200_000
    m = math.ceil(n / cap)
    assert len(points) == len(range(0, n, m)) <= cap
    x = Embedding(robot)(RunFolder.open(tmp_path / "run").samples()["x"])
    # 16-bit coordinates on each chunk's box: within half a step of the box's size / 65535
    np.testing.assert_allclose(points, x[::m], atol=float(np.ptp(x, axis=0).max()) / 65535)


@pytest.mark.parametrize("spec", ["coman", "ur5"])
def test_replay_opens_with_the_robot_in_view(tmp_path: Path, spec: str) -> None:
    """The camera looks at the robot at home (the whole of it in the picture, not a speck) and the cloud
    is drawn first, writing no depth, so that the robot is drawn over it."""
    robot = make_run(tmp_path / "run", {"spec": spec}, 1500)
    html = replay(tmp_path / "run", html=tmp_path / "r.html")
    assert html is not None
    commands = scene_commands(html.read_text(encoding="utf-8"))
    lo, hi = RobotGeometry(robot).bounds(robot.to_pinocchio(robot.home))
    corners = np.array(list(itertools.product(*zip(lo, hi, strict=True))))
    assert robot_in_view(commands, corners) > 12.0  # in the picture, and not a speck in it
    chunks = cloud_objects(commands)
    assert chunks and all(
        c["object"]["object"]["renderOrder"] == -1 and c["object"]["materials"][0]["depthWrite"] is False
        for c in chunks
    )


def test_replay_of_a_moved_run_reads_its_own_copies(tmp_path: Path) -> None:
    """A run folder moved elsewhere, its robot and targets files deleted: the replay draws the run's
    robot and Goal Babbling's targets from the folder's copies."""
    shutil.copy(DATA / "planar20.urdf", tmp_path / "arm.urdf")
    (tmp_path / "targets.csv").write_text("0.5,0.5\n0.3,-0.4\n-0.2,0.6\n", encoding="utf-8")
    config = RunConfig(
        robot={"spec": str(tmp_path / "arm.urdf"), "task_axes": "xy"},
        method="gb",
        samples=400,
        targets=str(tmp_path / "targets.csv"),
        eval_every=200,
        checkpoint_every=200,
    )
    explore(config, out=tmp_path / "run")
    robot = load_robot(tmp_path / "arm.urdf", task_axes="xy")
    shutil.move(tmp_path / "run", tmp_path / "moved")
    (tmp_path / "arm.urdf").unlink()
    (tmp_path / "targets.csv").unlink()
    html = replay(tmp_path / "moved", html=tmp_path / "r.html")
    assert html is not None
    commands = scene_commands(html.read_text(encoding="utf-8"))
    drawn = {c["path"] for c in commands if c["type"] == "set_object"}
    assert {f"/meshcat/{name}" for name in RobotGeometry(robot).node_names} <= drawn
    (targets,) = [c for c in commands if c["type"] == "set_object" and c["path"] == f"/meshcat/{TARGETS}"]
    position = targets["object"]["geometries"][0]["data"]["attributes"]["position"]
    assert len(position["array"].data) == 3 * 3 * 4  # three targets, float32 (x, y, z)
    assert len(cloud_points(commands)) == 400


def test_replay_of_a_pose_run_draws_target_and_reached_frames(tmp_path: Path) -> None:
    """A Goal Babbling run on poses: the 81 targets' frames as triads (3 segments each, from the target's
    position along its rotation's columns), the reached frame animated; none with show_frames=False."""
    config = RunConfig(
        robot={"spec": "panda", "task_axes": "pose"},
        method="gb",
        samples=600,
        targets="poses81",
        eval_every=300,
    )
    explore(config, out=tmp_path / "run")
    robot = load_robot("panda", task_axes="pose")
    html = replay(tmp_path / "run", html=tmp_path / "r.html")
    assert html is not None
    objects = {
        c["path"]: c for c in scene_commands(html.read_text(encoding="utf-8")) if c["type"] == "set_object"
    }
    assert f"/meshcat/{REACHED_FRAME}" in objects
    position = objects[f"/meshcat/{TARGET_FRAMES}"]["object"]["geometries"][0]["data"]["attributes"][
        "position"
    ]
    vertices = np.frombuffer(position["array"].data, dtype=np.float32).reshape(81, 3, 2, 3)
    targets = load_targets("poses81", robot)
    assert isinstance(robot.task_space, PoseSpace)
    rotations = robot.task_space.rotations(targets)
    assert np.allclose(vertices[:, :, 0], targets[:, None, :3], atol=1e-6)  # every segment starts there
    ends = targets[:, None, :3] + TRIAD_LENGTH * np.transpose(rotations, (0, 2, 1))
    assert np.allclose(vertices[:, :, 1], ends, atol=1e-6)
    bare = replay(tmp_path / "run", html=tmp_path / "bare.html", show_frames=False)
    assert bare is not None
    drawn = {c["path"] for c in scene_commands(bare.read_text(encoding="utf-8")) if c["type"] == "set_object"}
    assert not any(path.startswith(f"/meshcat/{FRAMES}") for path in drawn)


# -- serving and errors ------------------------------------------------------------------------------------
REPLAY = (
    CTRL_C
    + """
import sys
from gbds.viewer import replay
print("returned", replay(sys.argv[1]), flush=True)
"""
)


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
        out, _ = proc.communicate(timeout=60)  # generous: a loaded machine, not a hang
        assert proc.returncode == 0 and "returned None" in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(RunError):
        replay(tmp_path / "nowhere", html=tmp_path / "x.html")
    make_run(tmp_path / "run", {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}, 50)
    with pytest.raises(InvalidInput):
        replay(tmp_path / "run", html=tmp_path / "x.html", every=0)
    with pytest.raises(ViewerError, match="cannot write"):
        replay(tmp_path / "run", html=tmp_path / "no" / "such" / "dir" / "x.html")


def test_replay_of_a_single_sample(tmp_path: Path) -> None:
    make_run(tmp_path / "run", {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}, 1)
    html = replay(tmp_path / "run", html=tmp_path / "one.html")
    assert html is not None and html.stat().st_size > 100_000  # a still scene, no animation


def test_replay_marks_cut_samples_and_draws_the_runs_obstacles(tmp_path: Path) -> None:
    """A run with collisions "all" (the two-link arm pressed against a wall): its cut-short samples red,
    the others in time colours, and the wall of the run's copy drawn without --obstacles."""
    from gbds.exploration.explorer import EVENT_CUT
    from gbds.viewer.obstacles import OBSTACLES
    from gbds.viewer.replay import CUT_COLOR

    config = RunConfig(
        robot={"spec": str(DATA / "two_link_arm.urdf"), "task_axes": "xy", "home": [0.0, 0.0]},
        samples=400,
        collisions="all",
        obstacles=str(DATA / "obstacles_wall.json"),
        eval_targets=[],
    )
    explore(config, out=tmp_path / "run")
    cut = (RunFolder.open(tmp_path / "run").samples()["event"] & EVENT_CUT) != 0
    assert 0 < cut.sum() < len(cut)
    html = replay(tmp_path / "run", html=tmp_path / "r.html")
    assert html is not None
    commands = scene_commands(html.read_text(encoding="utf-8"))
    colors = [
        np.frombuffer(c["object"]["geometries"][0]["data"]["attributes"]["color"]["array"].data, np.uint8)
        for c in cloud_objects(commands)
    ]
    rgb = np.vstack([c.reshape(-1, 3) for c in colors])
    red = np.all(rgb == np.round(np.array(CUT_COLOR) * 255).astype(np.uint8), axis=1)
    assert np.array_equal(red, cut)
    assert any(c.get("path", "").endswith(f"{OBSTACLES}/wall") for c in commands)
