"""When an answer counts as reached: its position error [m] and, for a task space with orientation, its
angle error [rad] (:meth:`TaskSpace.errors <gbds.robot.task_space.TaskSpace.errors>`) both within their
tolerances.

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

__all__ = ["DEFAULT_ANGLE_TOL", "reached"]

#: The angle [rad] within which an orientation counts as reached: 0.1 deg, the orientation's share of the
#: default position tolerance (0.1 mm) at a lever of 6 cm, about a hand's size.
DEFAULT_ANGLE_TOL = math.radians(0.1)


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
