"""A learned inverse of panda's pose, for the tests of the solver, its model file, its CLI and its view:
a local linear map trained directly on FK samples near the home posture (reachable by construction),
without a run, so that each test module builds one in seconds."""

from __future__ import annotations

import numpy as np

from gbds.ik.region import ExploredRegion
from gbds.ik.solver import LearnedIK
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot

__all__ = ["near_home", "pose_ik"]


def near_home(robot: Robot, count: int, seed: int) -> np.ndarray:
    """Postures (count, n) drawn within 0.3 rad of q_home on every joint, clipped to the limits."""
    offsets = np.random.default_rng(seed).uniform(-0.3, 0.3, (count, robot.n_joints))
    return robot.clip(robot.home + offsets)


def pose_ik(task_axes: str = "pose", samples: int = 800) -> LearnedIK:
    """panda's learned inverse on ``task_axes``: the map trained on the FK of ``samples`` postures near
    home (radius 0.05), its explored region their positions' voxels."""
    robot = load_robot("panda", task_axes=task_axes)
    learner = LocalLinearMap(robot.home, robot.n_task, radius=0.05)
    Q = near_home(robot, samples, 0)
    X = robot.fk_batch(Q)
    for x, q in zip(X, Q, strict=True):
        learner.update(x, q, 1.0)
    return LearnedIK(robot, learner, ExploredRegion.from_points(X[:, :3]))
