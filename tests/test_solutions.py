"""The view of IK answers: a target line's answers as a standalone page opened in a real headless
Chromium (the robot in each answer's posture, frame by frame), the same through ``gbds ik --html``, and
its errors; for a pose task the targets' and the reached frames as triads. Chromium tests skip when
chromium or chromedriver is missing, except with CI=true."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from gbds.cli.main import main
from gbds.exceptions import InvalidInput, ShapeError
from gbds.ik.solution import IKSolution
from gbds.ik.solver import LearnedIK
from gbds.robot.task_space_pose import PoseSpace
from gbds.runs.config import RunConfig
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore
from gbds.viewer.frames import FRAMES, REACHED_FRAME, TARGET_FRAMES, TRIAD_LENGTH
from gbds.viewer.geometry import RobotGeometry
from gbds.viewer.scene import TARGET, TARGETS
from gbds.viewer.solutions import show_solutions
from tests.browser import chromium_for_tests, open_page, page, scene_commands, wait_for
from tests.pose_ik import near_home, pose_ik

FPS = 10.0


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("solutions") / "run"
    explore(RunConfig(samples=3000, eval_every=3000, checkpoint_every=3000), out=out)
    return out


@pytest.fixture(scope="module")
def line(run_dir: Path) -> np.ndarray:
    """24 targets on a 12 cm line from a visited position, and one far out of reach at its end."""
    with RunFolder.open(run_dir) as run:
        start = np.asarray(run.samples()["x"][-1], dtype=np.float64)
    points = start + np.linspace(0.0, 0.12, 24)[:, None] * np.array([0.0, 1.0, 0.0])
    return np.vstack([points, start + 5.0])


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    with chromium_for_tests() as driver:
        yield driver


def test_answers_in_chromium(browser: Any, run_dir: Path, line: np.ndarray, tmp_path: Path) -> None:
    ik = LearnedIK.from_run(run_dir)
    sol = ik.solve(line, refine="jacobian")
    assert sol.reached[:-1].any() and not sol.reached[-1]
    html = show_solutions(ik.robot, line, sol, html=tmp_path / "ik.html", fps=FPS)
    assert html == tmp_path / "ik.html"
    geometry = RobotGeometry(ik.robot)
    paths = [["meshcat", *name.split("/")] for name in geometry.node_names]
    open_page(browser, html)
    wait_for(browser, "return arguments[0].every(loaded) && viewer.animator.actions.length > 0;", paths)
    assert page(browser, "return viewer.animator.duration;") == pytest.approx((len(line) - 1) / FPS)
    count = "return content(['meshcat', arguments[0]]).geometry.attributes.position.count;"
    assert page(browser, count, TARGETS) == len(line)
    state = (
        "return [arguments[0].map((p) => node(p).object.position.toArray()),"
        " node(arguments[1]).object.position.toArray()];"
    )
    for f in (0, 7, len(line) - 1):  # the robot stands in the answer of frame f, x* on its target
        page(
            browser, "viewer.animator.pause(); viewer.animator.seek(arguments[0]); viewer.render();", f / FPS
        )
        shown, marker = page(browser, state, paths, ["meshcat", TARGET])
        expected = [p for p, _ in geometry.poses(ik.robot.to_pinocchio(sol.q[f]))]
        np.testing.assert_allclose(shown, expected, atol=1e-5)
        np.testing.assert_allclose(marker, line[f], atol=1e-5)


def test_reached_targets_are_green_the_others_red(run_dir: Path, line: np.ndarray, tmp_path: Path) -> None:
    ik = LearnedIK.from_run(run_dir)
    sol = ik.solve(line, refine="jacobian")
    html = show_solutions(ik.robot, line, sol, html=tmp_path / "ik.html")
    assert html is not None
    (drawn,) = [
        c
        for c in scene_commands(html.read_text(encoding="utf-8"))
        if c["type"] == "set_object" and c["path"] == f"/meshcat/{TARGETS}"
    ]
    color = drawn["object"]["geometries"][0]["data"]["attributes"]["color"]["array"]
    colors = np.frombuffer(color.data, dtype=np.uint8).reshape(-1, 3)
    assert len(colors) == len(line)
    green = colors[:, 1] > colors[:, 0]
    assert np.array_equal(green, sol.reached)


def test_gbds_ik_html(
    run_dir: Path, line: np.ndarray, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    targets = tmp_path / "line.csv"
    np.savetxt(targets, line, delimiter=",", header="x,y,z", comments="")
    page_path = tmp_path / "answers.html"
    code = main(
        ["ik", str(run_dir), "--targets", str(targets), "--refine", "jacobian", "--html", str(page_path)]
    )
    assert code == 0
    out, err = capsys.readouterr()
    assert out.strip().endswith(f"wrote {page_path}") and "outside the region the run explored" in err
    assert page_path.stat().st_size > 10_000 and "<script src" not in page_path.read_text(encoding="utf-8")


def test_bad_arguments(run_dir: Path, line: np.ndarray, tmp_path: Path) -> None:
    ik = LearnedIK.from_run(run_dir)
    sol = ik.solve(line)
    short = IKSolution(
        sol.q[:3], sol.position[:3], sol.error[:3], sol.reached[:3], sol.explored[:3], sol.steps[:3]
    )
    with pytest.raises(ShapeError, match="one posture per target"):
        show_solutions(ik.robot, line, short, html=tmp_path / "x.html")
    with pytest.raises(InvalidInput, match="fps"):
        show_solutions(ik.robot, line, sol, html=tmp_path / "x.html", fps=0.0)
    with pytest.raises(ShapeError):
        show_solutions(ik.robot, line[:, :2], sol, html=tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()


# -- a task space with orientation: the frames as triads ----------------------------------------------------
@pytest.fixture(scope="module")
def pose() -> tuple[LearnedIK, np.ndarray, IKSolution]:
    ik = pose_ik(samples=300)
    X = ik.robot.fk_batch(near_home(ik.robot, 6, 7))
    return ik, X, ik.solve(X, refine="jacobian")


def test_pose_frames_are_triads_in_chromium(
    browser: Any, pose: tuple[LearnedIK, np.ndarray, IKSolution], tmp_path: Path
) -> None:
    ik, X, sol = pose
    # panda's collision meshes: the page loads several times faster than with its visuals
    html = show_solutions(ik.robot, X, sol, html=tmp_path / "pose.html", fps=FPS, geometry="collision")
    assert html is not None
    (drawn,) = [
        c
        for c in scene_commands(html.read_text(encoding="utf-8"))
        if c["type"] == "set_object" and c["path"] == f"/meshcat/{TARGET_FRAMES}"
    ]
    assert drawn["object"]["object"]["type"] == "LineSegments"
    open_page(browser, html)
    targets, reached = ["meshcat", *TARGET_FRAMES.split("/")], ["meshcat", *REACHED_FRAME.split("/")]
    wait_for(browser, "return loaded(arguments[0]) && viewer.animator.actions.length > 0;", reached)
    attributes = "const g = content(arguments[0]).geometry.attributes;"
    read = "return [Array.from(g.position.array), Array.from(g.color.array)];"
    vertices, colors = page(browser, attributes + read, targets)
    vertices, colors = np.reshape(vertices, (-1, 3)), np.reshape(colors, (-1, 3))
    # per target three 3 cm segments from its position along its rotation's x (red), y (green), z (blue)
    assert len(vertices) == 6 * len(X)
    assert isinstance(ik.robot.task_space, PoseSpace)
    rotations = ik.robot.task_space.rotations(X)
    for i in range(len(X)):
        for axis in range(3):
            start, end = vertices[6 * i + 2 * axis], vertices[6 * i + 2 * axis + 1]
            np.testing.assert_allclose(start, X[i, :3], atol=1e-6)
            np.testing.assert_allclose(end - start, TRIAD_LENGTH * rotations[i][:, axis], atol=1e-6)
            np.testing.assert_array_equal(colors[6 * i + 2 * axis], np.eye(3)[axis])
    pose_of = "const o = node(arguments[0]).object; return [o.position.toArray(), o.quaternion.toArray()];"
    for f in (1, len(X) - 1):  # the reached frame is the answer's end-effector placement, FK(q)
        page(
            browser, "viewer.animator.pause(); viewer.animator.seek(arguments[0]); viewer.render();", f / FPS
        )
        position, quaternion = page(browser, pose_of, reached)
        placement = ik.robot.placement(sol.q[f])
        np.testing.assert_allclose(position, placement.translation, atol=1e-6)
        shown = pin.Quaternion(np.array(quaternion)).toRotationMatrix()  # (x, y, z, w), three.js' order too
        np.testing.assert_allclose(shown, placement.rotation, atol=1e-5)
        # reached: within 0.1 deg of the target's frame
        assert np.linalg.norm(pin.log3(shown @ rotations[f].T)) < np.radians(0.1) + 1e-5


def test_frames_can_be_left_out(pose: tuple[LearnedIK, np.ndarray, IKSolution], tmp_path: Path) -> None:
    ik, X, sol = pose
    html = show_solutions(
        ik.robot, X, sol, html=tmp_path / "bare.html", show_frames=False, geometry="collision"
    )
    assert html is not None
    paths = {c.get("path", "") for c in scene_commands(html.read_text(encoding="utf-8"))}
    assert not [p for p in paths if p.startswith(f"/meshcat/{FRAMES}")]
    assert f"/meshcat/{TARGETS}" in paths
