"""feedback_refine on task spaces with orientation (the robot as a black box reporting 6-D task vectors),
its re-probing and its further starts (the position cases through LearnedIK run in tests/test_solver.py)."""

from __future__ import annotations

import numpy as np
import pytest

from gbds import load_robot
from gbds.ik.dls import DEFAULT_MAX_JOINT_STEP, DLS_DAMPING
from gbds.ik.errors import DEFAULT_ANGLE_TOL, reached
from gbds.ik.feedback import feedback_refine


@pytest.mark.parametrize("task_axes", ["pose", "xyz+z"])
def test_feedback_reaches_poses_from_nearby_starts(task_axes: str) -> None:
    robot = load_robot("panda", task_axes=task_axes)
    rng = np.random.default_rng(3)
    q_target = robot.clip(robot.home + rng.uniform(-0.3, 0.3, (80, robot.n_joints)))
    X = robot.fk_batch(q_target)
    Q0 = robot.clip(q_target + rng.uniform(-0.1, 0.1, q_target.shape))  # a map's answer some cm off
    Q, steps = feedback_refine(robot, X, Q0, 1e-4, 20, DLS_DAMPING, DEFAULT_MAX_JOINT_STEP, DEFAULT_ANGLE_TOL)
    position, angle = robot.task_space.errors(robot.fk_batch(Q), X)
    assert angle is not None
    # measured on 500 such starts: all reached, median 10 robot steps (7 of them probes)
    assert reached(position, angle, 1e-4, DEFAULT_ANGLE_TOL).mean() >= 0.95
    assert (steps <= 20).all() and (steps >= robot.n_joints).all()
    # no target ends further than it started, in feedback's distance: the geometric one for a pose
    p0, a0 = robot.task_space.errors(robot.fk_batch(Q0), X)
    s = robot.orientation_scale
    if task_axes == "pose":
        assert a0 is not None
        assert (np.hypot(position, s * angle) <= np.hypot(p0, s * a0) + 1e-12).all()
    else:
        start = np.linalg.norm(robot.fk_batch(Q0) - X, axis=1)
        assert (np.linalg.norm(robot.fk_batch(Q) - X, axis=1) <= start).all()
    assert ((robot.lower <= Q) & (robot.upper >= Q)).all()


def test_a_looser_angle_tolerance_stops_earlier() -> None:
    robot = load_robot("panda", task_axes="pose")
    rng = np.random.default_rng(4)
    q_target = robot.clip(robot.home + rng.uniform(-0.3, 0.3, (40, robot.n_joints)))
    X = robot.fk_batch(q_target)
    Q0 = robot.clip(q_target + rng.uniform(-0.1, 0.1, q_target.shape))
    _, tight = feedback_refine(robot, X, Q0, 1e-2, 20, DLS_DAMPING, DEFAULT_MAX_JOINT_STEP, 1e-5)
    _, loose = feedback_refine(robot, X, Q0, 1e-2, 20, DLS_DAMPING, DEFAULT_MAX_JOINT_STEP, 0.2)
    assert loose.sum() < tight.sum()


def test_further_starts_reach_what_a_far_start_does_not() -> None:
    """From random postures far from the answers, a single start stalls where the map's neighbouring
    answers (here: postures near the targets', the map a black box too) reach; every robot step counted."""
    robot = load_robot("panda", task_axes="pose")
    rng = np.random.default_rng(5)
    q_target = robot.clip(robot.home + rng.uniform(-0.3, 0.3, (60, robot.n_joints)))
    X = robot.fk_batch(q_target)
    Q0 = robot.sample(60, 9)
    calls = []

    def predict(Xs: np.ndarray) -> np.ndarray:
        # a table as the map: the posture of the nearest target, 0.05 rad off on every joint
        calls.append(len(Xs))
        rows = q_target[np.linalg.norm(Xs[:, None, :] - X[None], axis=2).argmin(axis=1)]
        return robot.clip(rows + np.random.default_rng(len(calls)).uniform(-0.05, 0.05, rows.shape))

    args = (1e-4, 300, DLS_DAMPING, DEFAULT_MAX_JOINT_STEP, DEFAULT_ANGLE_TOL)
    alone, steps_alone = feedback_refine(robot, X, Q0, *args)
    more, steps = feedback_refine(robot, X, Q0, *args, predict=predict)
    ok_alone = reached(*robot.task_space.errors(robot.fk_batch(alone), X), 1e-4, DEFAULT_ANGLE_TOL)
    ok = reached(*robot.task_space.errors(robot.fk_batch(more), X), 1e-4, DEFAULT_ANGLE_TOL)
    assert ok.mean() >= 0.95 and ok.sum() > ok_alone.sum() and (ok >= ok_alone).all()
    assert (steps <= 300).all() and (steps_alone <= robot.n_joints + 40).all()
    assert len(calls) == 1  # the map asked once, for the targets the first start left
    np.testing.assert_array_equal(more[ok_alone], alone[ok_alone])  # a reached target keeps its answer
