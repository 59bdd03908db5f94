"""Pose targets: pose files read through the task space, bad ones refused, the named pose sets measured,
paths that turn the orientation on SO(3) (slerp), Goal Babbling following them."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from gbds import InvalidInput, NonFiniteError, ShapeError, TargetSetNotFound, load_robot
from gbds.exploration.goal_babbling import GoalBabbling
from gbds.exploration.pose_targets import REACHABLE_RADIUS, is_pose_set, poses81
from gbds.exploration.targets import is_named_set, load_targets, path
from gbds.robot.model import Robot
from gbds.robot.task_space_axis import AxisSpace
from gbds.robot.task_space_pose import PoseSpace
from tests.reference_explorers import GoalBabbling as GoalBabblingPython


@pytest.fixture(scope="module")
def panda_pose() -> Robot:
    return load_robot("panda", task_axes="pose")


@pytest.fixture(scope="module")
def panda_axis() -> Robot:
    return load_robot("panda", task_axes="xyz+z")


def _world_poses(robot: Robot, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions (n, 3) [m] and world rotations (n, 3, 3) of random postures near home."""
    rng = np.random.default_rng(seed)
    Q = robot.clip(robot.home + rng.uniform(-0.5, 0.5, (n, robot.n_joints)))
    placements = [robot.placement(q) for q in Q]
    return np.array([m.translation for m in placements]), np.array([m.rotation for m in placements])


def test_pose_files_round_trip(tmp_path: Path, panda_pose: Robot, panda_axis: Robot) -> None:
    P, Rs = _world_poses(panda_pose, 6, 0)
    rows = np.hstack([P, [pin.log3(R) for R in Rs]])
    np.save(tmp_path / "poses.npy", rows)
    (tmp_path / "poses.csv").write_text(
        "x,y,z,rx,ry,rz\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows)
    )
    for robot in (panda_pose, panda_axis):
        want = robot.task_space.vectors(P, Rs)
        for name in ("poses.npy", "poses.csv"):
            got = load_targets(tmp_path / name, robot)
            assert got.shape == (6, 6)
            assert np.allclose(got, want, atol=1e-12), (robot.task_axes, name)
    # the file's poses are the robot's own: FK at their postures gives the same task vectors
    Q = panda_pose.clip(panda_pose.home + np.random.default_rng(0).uniform(-0.5, 0.5, (6, 7)))
    assert np.allclose(load_targets(tmp_path / "poses.npy", panda_pose), panda_pose.fk_batch(Q), atol=1e-9)


def test_bad_pose_files_refused(tmp_path: Path, panda_pose: Robot) -> None:
    (tmp_path / "three.csv").write_text("0.3,0,0.5\n0.3,0.1,0.5\n")
    with pytest.raises(ShapeError, match=r"3 columns.*pose.*6 columns: x, y, z, rx, ry, rz"):
        load_targets(tmp_path / "three.csv", panda_pose)
    (tmp_path / "nan.csv").write_text("0.3,0,0.5,0,0,0\n0.3,0,0.5,0,nan,0\n")
    with pytest.raises(NonFiniteError, match="line 2, column 5 holds NaN"):
        load_targets(tmp_path / "nan.csv", panda_pose)
    np.save(tmp_path / "inf.npy", np.array([[0.3, 0, 0.5, 0, 0, 0], [0.3, 0, 0.5, np.inf, 0, 0]]))
    with pytest.raises(NonFiniteError, match="row 2"):
        load_targets(tmp_path / "inf.npy", panda_pose)
    (tmp_path / "degrees.csv").write_text("0.3,0,0.5,0,0,0\n0.3,0,0.5,0,20,0\n")
    with pytest.raises(InvalidInput, match=r"row 2.*angle 20 rad, beyond pi.*degrees"):
        load_targets(tmp_path / "degrees.csv", panda_pose)
    # exactly pi is a rotation vector log3 can write
    (tmp_path / "pi.csv").write_text(f"0.3,0,0.5,0,{math.pi},0\n")
    assert load_targets(tmp_path / "pi.csv", panda_pose).shape == (1, 6)
    with pytest.raises(InvalidInput, match="pose set poses81 is built from the robot"):
        load_targets("poses81", panda_pose.home_position, 6)
    with pytest.raises(TargetSetNotFound, match="poses81"):
        load_targets("poses18", panda_pose)


def test_position_robots_keep_their_formats(tmp_path: Path) -> None:
    robot = load_robot("panda")
    np.save(tmp_path / "six.npy", np.zeros((2, 6)))
    with pytest.raises(ShapeError, match="6 columns; the robot's task axes xyz need 3"):
        load_targets(tmp_path / "six.npy", robot)
    with pytest.raises(InvalidInput, match="poses81 is a set of poses.*cube27"):
        load_targets("poses81", robot)
    assert np.array_equal(load_targets("cube27", robot), load_targets("cube27", robot.home_position, 3))
    assert load_targets("reachable27", robot).shape == (27, 3)


def test_poses81_grid_and_pitches(panda_pose: Robot) -> None:
    X = load_targets("poses81", panda_pose)
    assert X.shape == (81, 6)
    P = X[:, :3]
    home = panda_pose.home_position
    assert len(np.unique(np.round(P, 9), axis=0)) == 27
    for j in range(3):
        assert np.allclose(np.unique(np.round(P[:, j] - home[j], 9)), [-0.1, 0.0, 0.1])
    # three orientations per position: home, and home pitched by -/+20 deg about the world's y axis
    s = panda_pose.orientation_scale
    home_pose = np.repeat(home[None], 81, axis=0)
    angles = np.degrees(panda_pose.task_space.angle_errors(X, home_pose))
    assert np.allclose(angles, np.tile([20.0, 0.0, 20.0], 27), atol=1e-9)
    a = s * math.radians(20)
    assert np.allclose(X[:, 3:], np.tile([[0, -a, 0], [0, 0, 0], [0, a, 0]], (27, 1)))
    apart = np.degrees(panda_pose.task_space.angle_errors(X[0::3], X[2::3]))
    assert np.allclose(apart, 40.0)
    # the world rotations: R = R_y(a) R_home
    assert isinstance(panda_pose.task_space, PoseSpace)
    R = panda_pose.task_space.rotations(X[:3])
    R_home = panda_pose.placement(panda_pose.home).rotation
    assert np.allclose(pin.log3(R[2] @ R_home.T), [0.0, math.radians(20), 0.0])


def test_poses81_for_an_axis_task(panda_axis: Robot) -> None:
    X = load_targets("poses81", panda_axis)
    assert X.shape == (81, 6)
    home = np.repeat(panda_axis.home_position[None], 81, axis=0)
    assert np.allclose(np.degrees(panda_axis.task_space.angle_errors(X, home)), np.tile([20, 0, 20], 27))
    # a tool axis along the world's y at home: the three pitches would be one
    space = AxisSpace("xyz+y", 0.3)
    with pytest.raises(InvalidInput, match="would be one"):
        poses81(np.zeros(3), np.eye(3), space)


def test_reachable_sets(coman: Robot, panda_pose: Robot) -> None:
    assert is_pose_set("reachable45") and is_named_set("reachable7") and not is_pose_set("reachable0")
    X45 = load_targets("reachable45", panda_pose)
    assert X45.shape == (45, 6)
    assert np.array_equal(load_targets("reachable27", panda_pose), X45[:27])
    assert np.array_equal(load_targets("reachable45", panda_pose), X45)
    # within 0.3 rad of home on each of 7 joints: at most 0.3 * sqrt(7) rad from home's orientation
    home = np.repeat(panda_pose.home_position[None], 45, axis=0)
    angles = panda_pose.task_space.angle_errors(X45, home)
    assert angles.max() < REACHABLE_RADIUS * math.sqrt(7) and angles.max() > 0.05
    assert 0.01 < np.linalg.norm(X45[:, :3] - home[:, :3], axis=1).max() < 0.5
    C = load_targets("reachable45", coman)
    assert C.shape == (45, coman.n_task)


def test_path_midpoint_of_170_degrees_is_85_about_the_same_axis() -> None:
    space = PoseSpace("pose", 0.3, pin.utils.rpyToMatrix(0.1, -0.4, 0.7))
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    start = np.zeros(6)
    end = np.r_[0.2, 0.0, -0.4, 0.3 * math.radians(170) * axis]
    mid = path(start, end, 2, space)[0]
    assert np.allclose(mid[:3], [0.1, 0.0, -0.2])
    assert np.linalg.norm(mid[3:]) / 0.3 == pytest.approx(math.radians(85), abs=1e-12)
    assert np.allclose(mid[3:] / np.linalg.norm(mid[3:]), axis)
    # from a start that is not the reference: 0 -> 170 deg about the same axis
    ra = pin.exp3(np.array([0.3, 0.2, -0.1]))
    rb = pin.exp3(math.radians(170) * axis) @ ra
    xa, xb = space.vectors(np.zeros((2, 3)), np.array([ra, rb]) @ space.reference)
    mid = path(xa, xb, 2, space)[:1]
    Rm = space.rotations(mid)[0] @ space.reference.T
    assert np.allclose(pin.log3(Rm @ ra.T), math.radians(85) * axis)


def test_path_turns_on_the_geodesic_not_component_wise() -> None:
    space = PoseSpace("pose", 0.5)
    xa = np.r_[0.0, 0.0, 0.0, 0.5 * np.array([1.2, 0.0, 0.0])]
    xb = np.r_[1.0, 1.0, 1.0, 0.5 * np.array([0.0, 1.5, 0.3])]
    P = path(xa, xb, 4, space)
    assert np.array_equal(P[-1], xb)
    total = space.angle_errors(xa[None], xb[None])[0]
    from_a = space.angle_errors(P, np.repeat(xa[None], 4, axis=0))
    to_b = space.angle_errors(P, np.repeat(xb[None], 4, axis=0))
    assert np.allclose(from_a, total * np.arange(1, 5) / 4)
    assert np.allclose(to_b, total * np.arange(3, -1, -1) / 4)
    linear = path(xa, xb, 4)
    assert np.allclose(linear[:, :3], P[:, :3])
    assert not np.allclose(space.angle_errors(linear[1:2], xa[None])[0], total / 2, atol=1e-3)


def test_axis_path_on_the_great_circle() -> None:
    space = AxisSpace("xyz+z", 0.3)
    xa, xb = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.3], np.r_[0.0, 0.0, 0.0, 0.3, 0.0, 0.0]
    P = path(xa, xb, 3, space)
    assert np.allclose(np.linalg.norm(P[:, 3:], axis=1), 0.3)
    assert np.allclose(np.degrees(space.angle_errors(P, np.repeat(xa[None], 3, axis=0))), [30, 60, 90])
    opposite = path(xa, np.r_[0.0, 0.0, 0.0, 0.0, 0.0, -0.3], 2, space)[0]
    assert np.linalg.norm(opposite[3:]) == pytest.approx(0.3) and abs(opposite[5]) < 1e-12


def test_goal_babbling_on_poses_follows_the_slerp_paths(panda_pose: Robot) -> None:
    targets = load_targets("poses81", panda_pose)
    gb = GoalBabbling(targets, steps=4, p_home=0.2, task_space=panda_pose.task_space)
    gb.start(panda_pose.home_position.copy(), np.random.default_rng(3))
    props = np.array([gb.propose().x_star for _ in range(40)])
    for i in range(0, 40, 4):
        start = panda_pose.home_position if i == 0 else props[i - 1]
        assert np.array_equal(props[i : i + 4], path(start, props[i + 3], 4, panda_pose.task_space))
    with pytest.raises(InvalidInput, match="task space"):
        GoalBabbling(targets[:, :3], task_space=panda_pose.task_space)


@pytest.mark.parametrize("fixture", ["panda_pose", "panda_axis"])
def test_goal_babbling_kernels_turn_the_references_bits(request: pytest.FixtureRequest, fixture: str) -> None:
    robot: Robot = request.getfixturevalue(fixture)
    targets = load_targets("poses81", robot)
    reference = GoalBabblingPython(targets, steps=5, p_home=0.3, task_space=robot.task_space)
    kernels = GoalBabbling(targets, steps=5, p_home=0.3, task_space=robot.task_space)
    reference.start(robot.home_position.copy(), np.random.default_rng(5))
    kernels.start(robot.home_position.copy(), np.random.default_rng(5))
    want = np.array([reference.propose().x_star for _ in range(60)])
    got = np.array([kernels.propose().x_star for _ in range(60)])
    assert np.array_equal(got, want)
