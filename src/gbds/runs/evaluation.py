"""The reaching error of a learned inverse estimate, noise off: e_i = ||FK(clip(g(x*_i))) - x*_i|| [m].

The loop measures its learning curve with it; the analysis layer's per-target reports build on it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds._validation import as_matrix
from gbds.learning.model import InverseModel
from gbds.robot.model import Robot

__all__ = ["reaching_errors"]


def reaching_errors(robot: Robot, model: InverseModel, targets: ArrayLike) -> FloatArray:
    """Per-target reaching error of ``model`` on ``targets``, noise off.

    Args:
        robot: the oracle (FK and joint limits).
        model: the inverse estimate g.
        targets: targets x* (N, k) [m].

    Returns:
        e (N,) [m]: the distance from each target to FK of g(x*) clipped to the joint limits.
    """
    X = as_matrix(targets, robot.n_task, "targets")
    Q = robot.clip(model.predict_batch(X))
    return np.asarray(np.linalg.norm(robot.fk_batch(Q) - X, axis=1))
