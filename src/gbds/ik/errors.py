"""How far an answer is from its target: the position error [m] and, for a task space with orientation,
the angle error [rad]; and when an answer counts as reached (both within their tolerances).

A pose target is reached when the end-effector's position lies within the solver's tolerance ``tol`` [m]
of the target's and its orientation within ``angle_tol`` [rad] (:data:`DEFAULT_ANGLE_TOL`, 0.1 deg) of
the target's: the angle of R R*^T for a pose task, the angle between the tool axes for an axis task
(:meth:`TaskSpace.angle_errors <gbds.robot.task_space.TaskSpace.angle_errors>`). A position task has
no angle error, and its position error is |FK(q) - x*| over its task axes, as it always was.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray
from gbds.robot.task_space import TaskSpace

__all__ = ["DEFAULT_ANGLE_TOL", "reached", "task_errors"]

#: The angle [rad] within which an orientation counts as reached: 0.1 deg, the orientation's share of the
#: default position tolerance (0.1 mm) at a lever of 6 cm, about a hand's size.
DEFAULT_ANGLE_TOL = math.radians(0.1)


def task_errors(task_space: TaskSpace, x: FloatArray, X: FloatArray) -> tuple[FloatArray, FloatArray | None]:
    """The errors of reached task vectors against their targets.

    Args:
        task_space: the robot's task space.
        x: the task vectors reached, FK(q) (N, k).
        X: the targets (N, k).

    Returns:
        The position errors (N,) [m] and the angle errors (N,) [rad] (None for a position task).
    """
    if not task_space.has_orientation:
        return np.linalg.norm(x - X, axis=1), None
    return task_space.position_errors(x, X), task_space.angle_errors(x, X)


def reached(
    position_error: FloatArray, angle_error: FloatArray | None, tol: float, angle_tol: float
) -> NDArray[np.bool_]:
    """Whether each answer counts as reached.

    Args:
        position_error: (N,) [m].
        angle_error: (N,) [rad], or None (a position task).
        tol: the position tolerance [m].
        angle_tol: the angle tolerance [rad] (unused without angle errors).

    Returns:
        (N,) bool: the position error within ``tol`` and the angle error, if any, within ``angle_tol``.
    """
    ok: NDArray[np.bool_] = position_error <= tol
    if angle_error is not None:
        ok &= angle_error <= angle_tol
    return ok
