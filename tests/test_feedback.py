"""feedback_refine on task spaces with orientation: the robot as a black box reporting 6-D task vectors
(the position cases run through LearnedIK, tests/test_solver.py)."""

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
    # no target ends further from its task vector than it started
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
