"""The named pose sets: target sets of positions and orientations, written in the robot's task space.

(Pose target files, six columns x, y, z [m] then rx, ry, rz [rad], are read by the task space:
:meth:`OrientationSpace.targets <gbds.robot.task_space_orientation.OrientationSpace.targets>`.)

The named pose sets are placed around the end-effector's home pose (p_home, R_home) = FK(q_home):

- ``poses81``: the 27 positions of ``cube27`` (3 x 3 x 3, 10 cm apart around p_home), each with three
  orientations 20 deg apart: R_home pitched by -20, 0, +20 deg about the world's lateral axis y,
  R = R_y(a) R_home (with +x the robot's forward direction, the hand tilts forward and back). A pose task
  sees the rotation parts (0, s a, 0); an axis task sees three distinct tool axes unless its axis is
  the world y at home (refused: the set would repeat its targets).
- ``reachableN`` (``reachable45``, ``reachable27``, any N from 1 to 100000): the task vectors FK(q) of N
  postures drawn uniformly within 0.3 of q_home on every joint (0.3 rad on revolute joints, 0.3 m on
  prismatic ones, a planar base's included), clipped to the joint limits, from a fixed seed: reachable
  by construction, on any task space; the first N of a larger set are the smaller set.
"""

from __future__ import annotations

import math
import re

import numpy as np
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput
from gbds.robot.model import Robot
from gbds.robot.task_space import TaskSpace

__all__ = [
    "POSE_SETS",
    "REACHABLE_RADIUS",
    "REACHABLE_SEED",
    "is_pose_set",
    "pose_set",
    "poses81",
    "reachable",
]

#: The named pose sets by example (any ``reachableN`` is one).
POSE_SETS = ("poses81", "reachable45", "reachable27")
#: How far from q_home a ``reachableN`` posture is drawn on each joint [rad] or [m].
REACHABLE_RADIUS = 0.3
#: The seed of the ``reachableN`` postures.
REACHABLE_SEED = 17
_REACHABLE = re.compile(r"reachable([1-9][0-9]{0,5})")
_MAX_REACHABLE = 100_000
#: poses81's orientations: R_home rotated by these angles [rad] about the world's y axis.
_PITCHES = np.radians([-20.0, 0.0, 20.0])


def is_pose_set(name: str) -> bool:
    """Whether ``name`` is a named pose set.

    Args:
        name: a target set's name.

    Returns:
        True for ``poses81`` and ``reachableN``, 1 <= N <= 100000.
    """
    if name == "poses81":
        return True
    m = _REACHABLE.fullmatch(name)
    return m is not None and int(m.group(1)) <= _MAX_REACHABLE


def pose_set(name: str, robot: Robot) -> FloatArray:
    """A named pose set of a robot (see the module's list).

    Args:
        name: ``poses81`` or ``reachableN`` (:func:`is_pose_set`).
        robot: the robot: its home pose, task space and FK.

    Returns:
        The targets x* (N, k) in the robot's task space.
    """
    if name == "poses81":
        if not robot.task_space.uses_rotation:
            raise InvalidInput(
                f"poses81 is a set of poses; the task axes {robot.task_axes!r} hold no orientation "
                "(cube27 is its positions)"
            )
        home = robot.placement(robot.home)
        return poses81(home.translation, home.rotation, robot.task_space)
    m = _REACHABLE.fullmatch(name)
    if m is None or int(m.group(1)) > _MAX_REACHABLE:
        raise InvalidInput(f"{name!r} is not a named pose set (poses81, reachableN with N <= 100000)")
    return reachable(robot, int(m.group(1)))


def poses81(position: ArrayLike, rotation: ArrayLike, task_space: TaskSpace) -> FloatArray:
    """The ``poses81`` set around a home pose: 27 positions x 3 orientations (see the module).

    Args:
        position: p_home (3,) [m].
        rotation: R_home (3, 3).
        task_space: the task space the targets are written in (one that reads the rotation).

    Returns:
        x* (81, k): position by position in ``cube27``'s order, the pitches -20, 0, +20 deg in turn.
    """
    p = np.asarray(position, dtype=np.float64)
    R = np.asarray(rotation, dtype=np.float64)
    axes = np.arange(-1, 2) * 0.1
    P = np.stack(np.meshgrid(axes, axes, axes, indexing="ij"), axis=-1).reshape(-1, 3) + p
    Rs = np.array([_pitch(a) @ R for a in _PITCHES])
    X = task_space.vectors(np.repeat(P, 3, axis=0), np.tile(Rs, (len(P), 1, 1)))
    if np.allclose(X[0], X[1], atol=1e-9):  # the same position, pitched: the task space does not see it
        raise InvalidInput(
            f"poses81 pitches the hand about the world's y axis, and the task space {task_space.task_axes} "
            "does not see that turn at home (its tool axis is that axis): its three orientations would be "
            "one (write a pose targets file)"
        )
    return X


def _pitch(angle: float) -> FloatArray:
    """R_y(angle), the rotation about the world's y axis [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def reachable(robot: Robot, count: int, seed: int = REACHABLE_SEED) -> FloatArray:
    """Targets reachable by construction: FK of postures near q_home (see the module's ``reachableN``).

    Args:
        robot: the robot.
        count: N >= 1.
        seed: the generator's seed.

    Returns:
        x* = FK(clip(q_home + u)), u ~ U(-0.3, 0.3) per joint, (N, k).
    """
    rng = np.random.default_rng(seed)
    offsets = rng.uniform(-REACHABLE_RADIUS, REACHABLE_RADIUS, size=(count, robot.n_joints))
    return robot.fk_batch(robot.clip(robot.home + offsets))
