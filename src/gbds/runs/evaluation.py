"""The reaching error of a learned inverse estimate, noise off: e_i = ||FK(clip(g(x*_i))) - x*_i|| [m],
of the position part of the task vectors; for a task space with orientation also the angle [rad] between
the reached and the target orientation (:meth:`~gbds.robot.task_space.TaskSpace.angle_errors`).

The loop measures its learning curve with it; the analysis layer's per-target reports build on it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds._validation import as_matrix
from gbds.learning.model import InverseModel
from gbds.robot.model import Robot

__all__ = ["error_summary", "reaching_errors", "reaching_errors_and_angles"]


def reaching_errors(robot: Robot, model: InverseModel, targets: ArrayLike) -> FloatArray:
    """Per-target reaching error of ``model`` on ``targets``, noise off.

    Args:
        robot: the oracle (FK and joint limits).
        model: the inverse estimate g.
        targets: targets x* (N, k) [m].

    Returns:
        e (N,) [m]: the distance from each target's position to that of FK of g(x*) clipped to the joint
        limits.
    """
    return reaching_errors_and_angles(robot, model, targets)[0]


def reaching_errors_and_angles(
    robot: Robot, model: InverseModel, targets: ArrayLike
) -> tuple[FloatArray, FloatArray | None]:
    """Per-target position and orientation errors of ``model`` on ``targets``, noise off.

    Args:
        robot: the oracle (FK and joint limits).
        model: the inverse estimate g.
        targets: targets x* (N, k).

    Returns:
        e (N,) [m] as :func:`reaching_errors`, and the angle errors (N,) [rad] between the orientations
        reached and the targets' (None for a task space without orientation).
    """
    X = as_matrix(targets, robot.n_task, "targets")
    return robot.task_space.errors(robot.fk_batch(robot.clip(model.predict_batch(X))), X)


def error_summary(errors: FloatArray, angles: FloatArray | None, prefix: str = "") -> dict[str, Any]:
    """The mean, median and max of reaching errors, as the learning curve and the reports record them.

    Args:
        errors: e (N,) [m].
        angles: the angle errors (N,) [rad], or None.
        prefix: put before every key (a further target set's ``NAME.``).

    Returns:
        ``mean_error_m``, ``median_error_m``, ``max_error_m`` [m] and, with angles,
        ``mean_angle_error_deg``, ``median_angle_error_deg``, ``max_angle_error_deg`` [deg].
    """
    out = {
        f"{prefix}mean_error_m": float(errors.mean()),
        f"{prefix}median_error_m": float(np.median(errors)),
        f"{prefix}max_error_m": float(errors.max()),
    }
    if angles is not None:
        deg = np.degrees(angles)
        out[f"{prefix}mean_angle_error_deg"] = float(deg.mean())
        out[f"{prefix}median_angle_error_deg"] = float(np.median(deg))
        out[f"{prefix}max_angle_error_deg"] = float(deg.max())
    return out
