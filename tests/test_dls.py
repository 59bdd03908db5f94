"""dls_batch: damped least squares on the task position, in one kernel for the whole batch."""

from __future__ import annotations

import numpy as np
import pytest

from gbds import Robot, load_robot
from gbds.exceptions import InvalidInput, NonFiniteError, ShapeError
from gbds.ik.dls import dls_batch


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
