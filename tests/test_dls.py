"""dls_batch: damped least squares on the task vector (a position, a pose or a tool axis), in one kernel for
the whole batch."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gbds import Robot, load_robot
from gbds.exceptions import InvalidInput, NonFiniteError, ShapeError
from gbds.ik.dls import dls_batch
from gbds.ik.errors import DEFAULT_ANGLE_TOL


@pytest.fixture(scope="module")
def panda() -> Robot:
    return load_robot("panda")


def within_limits(robot: Robot, Q: np.ndarray) -> bool:
    return bool(((robot.lower <= Q) & (robot.upper >= Q)).all())


def test_reaches_fk_targets_from_home_on_panda(panda: Robot) -> None:
    X = panda.fk_batch(panda.sample(300, 11))
    Q0 = np.tile(panda.home, (len(X), 1))
    Q, errors, steps = dls_batch(panda, X, Q0, tol=1e-4, max_steps=100)
    reached = errors <= 1e-4
    # measured on 10^4 such targets: 100% (clipping at the limits without clamping them: 99.0%)
    assert reached.mean() >= 0.99
    assert within_limits(panda, Q)
    assert steps.dtype == np.int64 and (steps >= 1).all() and (steps <= 100).all()
    assert (steps[~reached] == 100).all()
    # the errors are those of the returned postures
    assert np.abs(np.linalg.norm(panda.fk_batch(Q) - X, axis=1) - errors).max() < 1e-12


def test_one_step_moves_no_joint_further_than_the_bound(coman: Robot) -> None:
    X = coman.fk_batch(coman.sample(200, 3))
    Q0 = np.tile(coman.home, (len(X), 1))
    Q, _, steps = dls_batch(coman, X, Q0, max_steps=1, max_joint_step=0.05)
    moved = steps == 1
    assert moved.any()
    assert np.abs(Q[moved] - Q0[moved]).max() <= 0.05 + 1e-12
    # the bound binds: an unbounded first step moves further
    Q_free, _, _ = dls_batch(coman, X, Q0, max_steps=1, max_joint_step=100.0)
    assert np.abs(Q_free - Q0).max() > 0.05


def test_clamped_joints_leave_the_step_to_the_others(coman: Robot) -> None:
    # start with every joint at a limit: a target needing motion beyond those limits is still reached
    # by the joints that can move (clipping alone loses the clamped joints' share at every step)
    q_target = coman.sample(50, 9)
    X = coman.fk_batch(q_target)
    Q0 = np.where(q_target > 0.5 * (coman.lower + coman.upper), coman.lower, coman.upper)
    _, errors, _ = dls_batch(coman, X, Q0, max_steps=100)
    assert (errors <= 1e-4).mean() >= 0.9


def test_planar_task_axes(planar20: Robot) -> None:
    X = planar20.fk_batch(planar20.sample(200, 2))
    Q0 = np.tile(planar20.clip(planar20.home + 0.3), (len(X), 1))
    Q, errors, _ = dls_batch(planar20, X, Q0)
    assert (errors <= 1e-4).mean() >= 0.9
    assert within_limits(planar20, Q)


def test_limits_respected_when_targets_pull_outside(coman: Robot) -> None:
    # targets far out pull the joints to their limits; the clip keeps them there
    X = coman.home_position + np.array([[10.0, 0.0, 0.0], [0.0, -10.0, 0.0], [0.0, 0.0, 10.0]])
    Q, errors, steps = dls_batch(coman, X, np.tile(coman.home, (3, 1)), max_steps=50)
    assert within_limits(coman, Q)
    assert (errors > 7.0).all() and (steps == 50).all()
    assert np.isfinite(Q).all()


def test_start_at_target_takes_no_step_and_start_is_clipped(coman: Robot) -> None:
    q = coman.sample(1, 5)
    Q, errors, steps = dls_batch(coman, coman.fk_batch(q), q)
    assert steps.tolist() == [0] and errors[0] == 0.0 and np.array_equal(Q, q)
    outside = coman.upper + 1.0
    Q, _, steps = dls_batch(coman, coman.fk_batch(q), outside[None, :], max_steps=0)
    assert steps.tolist() == [0] and np.array_equal(Q[0], coman.upper)


def test_never_worse_than_the_start(coman: Robot) -> None:
    Q0 = coman.sample(200, 8)
    X = coman.fk_batch(coman.sample(200, 9))
    _, errors, _ = dls_batch(coman, X, Q0, max_steps=3)
    assert (errors <= np.linalg.norm(coman.fk_batch(Q0) - X, axis=1)).all()


def test_bad_input_names_the_argument(coman: Robot) -> None:
    X = coman.fk_batch(coman.sample(3, 0))
    Q0 = np.tile(coman.home, (3, 1))
    with pytest.raises(NonFiniteError, match="X"):
        dls_batch(coman, np.where(np.eye(3, dtype=bool), np.nan, X), Q0)
    with pytest.raises(ShapeError, match="X"):
        dls_batch(coman, X[:, :2], Q0)
    with pytest.raises(ShapeError, match="Q0"):
        dls_batch(coman, X, Q0[:2])
    with pytest.raises(ShapeError, match="Q0"):
        dls_batch(coman, X, Q0[:, :4])
    with pytest.raises(InvalidInput, match="tol"):
        dls_batch(coman, X, Q0, tol=0.0)
    with pytest.raises(InvalidInput, match="max_steps"):
        dls_batch(coman, X, Q0, max_steps=-1)
    with pytest.raises(InvalidInput, match="damping"):
        dls_batch(coman, X, Q0, damping=-1e-4)
    with pytest.raises(InvalidInput, match="max_joint_step"):
        dls_batch(coman, X, Q0, max_joint_step=0.0)


# -- task spaces with orientation ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def panda_pose() -> Robot:
    return load_robot("panda", task_axes="pose")


def near_home(robot: Robot, count: int, seed: int) -> np.ndarray:
    """Postures within 0.3 rad of q_home on every joint: their FK is reachable by construction."""
    offsets = np.random.default_rng(seed).uniform(-0.3, 0.3, (count, robot.n_joints))
    return robot.clip(robot.home + offsets)


def test_pose_targets_converge_in_position_and_angle(panda_pose: Robot) -> None:
    q_target = near_home(panda_pose, 60, 4)
    X = panda_pose.fk_batch(q_target)
    found = dls_batch(panda_pose, X, np.tile(panda_pose.home, (len(X), 1)))
    # measured on 1000 such targets: all reached, median 3 steps (docs/ik.md)
    assert found.reached.all() and within_limits(panda_pose, found.q)
    assert found.angle_error is not None
    assert (found.error <= 1e-4).all() and (found.angle_error <= DEFAULT_ANGLE_TOL).all()
    # both errors are the returned postures', measured by Pinocchio against the targets' own placements
    for q, qt, error, angle in zip(found.q, q_target, found.error, found.angle_error, strict=True):
        reached, target = panda_pose.placement(q), panda_pose.placement(qt)
        assert abs(np.linalg.norm(reached.translation - target.translation) - error) < 1e-12
        assert abs(np.linalg.norm(pin.log3(reached.rotation @ target.rotation.T)) - angle) < 1e-9
    # the orientation counts: the position alone is reached in fewer steps, its orientation not
    position_only = load_robot("panda")
    loose = dls_batch(position_only, X[:, :3], np.tile(panda_pose.home, (len(X), 1)))
    angles = panda_pose.task_space.angle_errors(panda_pose.fk_batch(loose.q), X)
    assert loose.reached.all() and np.median(angles) > 100 * DEFAULT_ANGLE_TOL


def test_a_tighter_angle_tolerance_takes_more_steps(panda_pose: Robot) -> None:
    X = panda_pose.fk_batch(near_home(panda_pose, 40, 5))
    Q0 = np.tile(panda_pose.home, (len(X), 1))
    coarse = dls_batch(panda_pose, X, Q0, tol=1e-2, angle_tol=0.05)
    fine = dls_batch(panda_pose, X, Q0, tol=1e-2, angle_tol=1e-6)
    assert coarse.reached.all() and fine.reached.all()
    assert coarse.angle_error is not None and fine.angle_error is not None
    assert (fine.angle_error <= 1e-6).all() and (coarse.angle_error <= 0.05).all()
    assert fine.steps.sum() > coarse.steps.sum()


def test_tool_axis_targets_converge() -> None:
    axis = load_robot("panda", task_axes="xyz+z")
    q_target = near_home(axis, 60, 6)
    X = axis.fk_batch(q_target)
    found = dls_batch(axis, X, np.tile(axis.home, (len(X), 1)))
    assert found.reached.all() and found.angle_error is not None
    for q, qt, angle in zip(found.q, q_target, found.angle_error, strict=True):
        a, b = axis.placement(q).rotation[:, 2], axis.placement(qt).rotation[:, 2]
        assert abs(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b) - angle) < 1e-9
    # the rotation about the tool axis is free: the reached frames need not match the targets' about z
    turns = [
        pin.log3(axis.placement(q).rotation @ axis.placement(qt).rotation.T)
        for q, qt in zip(found.q, q_target, strict=True)
    ]
    assert max(np.linalg.norm(t) for t in turns) > 10 * DEFAULT_ANGLE_TOL


def test_pose_start_at_target_takes_no_step(panda_pose: Robot) -> None:
    q = near_home(panda_pose, 3, 7)
    found = dls_batch(panda_pose, panda_pose.fk_batch(q), q)
    assert found.steps.tolist() == [0, 0, 0] and np.array_equal(found.q, q)
    assert found.angle_error is not None and (found.angle_error < 1e-7).all()


def test_bad_pose_targets_are_refused(panda_pose: Robot) -> None:
    X = panda_pose.fk_batch(near_home(panda_pose, 3, 8))
    Q0 = np.tile(panda_pose.home, (3, 1))
    with pytest.raises(ShapeError, match=r"X.*6"):
        dls_batch(panda_pose, X[:, :3], Q0)  # a position where a pose is needed
    with pytest.raises(NonFiniteError, match="X"):
        dls_batch(panda_pose, np.where(np.eye(3, 6, 3, dtype=bool), np.inf, X), Q0)
    with pytest.raises(InvalidInput, match="angle_tol"):
        dls_batch(panda_pose, X, Q0, angle_tol=0.0)
    axis = load_robot("panda", task_axes="xyz+z")
    bad = axis.fk_batch(near_home(axis, 3, 9))
    bad[1, 3:] = 0.0
    with pytest.raises(InvalidInput, match="X row 1 has no tool axis"):
        dls_batch(axis, bad, Q0)
