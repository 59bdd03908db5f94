"""Damped least squares on the task position: the model-based refinement of a learned answer.

:func:`dls_batch` runs every target of a batch in one numba kernel (:mod:`gbds.ik._dls_kernel`), with
the position and its Jacobian from the robot's compiled chain (:attr:`Robot.chain
<gbds.robot.model.Robot.chain>`), the joint limits respected by clipping after each step.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from gbds._typing import FloatArray, IntArray
from gbds._validation import as_int, as_matrix, positive_float
from gbds.exceptions import ShapeError
from gbds.ik._dls_kernel import dls_kernel
from gbds.robot.model import AXIS_INDEX, Robot

__all__ = ["DEFAULT_MAX_JOINT_STEP", "DLS_DAMPING", "dls_batch"]

#: lambda^2 [m^2] of the damped least-squares steps: 1 cm, well below the singular values of an arm's
#: positional Jacobian (tenths of a metre) away from its singularities.
DLS_DAMPING = 1e-4

#: The largest change of one joint in one step [rad; m]: 0.5 measured best of 0.2, 0.5 and none on
#: COMAN, panda and xarm7 from home (docs/ik.md), where an unbounded step lands far across the joint
#: space whenever the Jacobian of the free joints is near singular.
DEFAULT_MAX_JOINT_STEP = 0.5


def dls_batch(
    robot: Robot,
    X: ArrayLike,
    Q0: ArrayLike,
    tol: float = 1e-4,
    max_steps: int = 100,
    damping: float = DLS_DAMPING,
    max_joint_step: float = DEFAULT_MAX_JOINT_STEP,
) -> tuple[FloatArray, FloatArray, IntArray]:
    """Damped least squares from each start posture towards its target.

    Each step: e = x - FK(q), dq = J_f^T (J_f J_f^T + damping I)^-1 e over the joints f not held at a
    limit that dq would push further out (the others are frozen for the step), scaled down to at most
    ``max_joint_step`` on every joint, q <- clip(q + dq); a target stops when |FK(q) - x| <= tol. The
    closest posture seen is returned, so an unreachable target ends as near as the steps got it.

    Args:
        robot: the robot (its compiled chain and limits).
        X: targets (N, k) [m].
        Q0: start postures (N, n) [m, rad] (clipped to the limits first).
        tol: the error [m] that counts as reached, > 0.
        max_steps: the most steps per target, >= 0.
        damping: lambda^2 [m^2] added to the diagonal of J J^T, > 0.
        max_joint_step: the largest change of one joint in one step [rad; m for prismatic joints], > 0.

    Returns:
        (Q, errors, steps): the postures (N, n) [m, rad], their errors |FK(q) - x| (N,) [m], and the
        steps taken per target (N,) int64 (0: the start posture already within tol).
    """
    Xv = np.ascontiguousarray(as_matrix(X, robot.n_task, "X"))
    Qv = np.ascontiguousarray(as_matrix(Q0, robot.n_joints, "Q0"))
    if len(Qv) != len(Xv):
        raise ShapeError(f"Q0 must have one start posture per target: {len(Qv)} rows for {len(Xv)} targets")
    tol = positive_float(tol, "tol", "m")
    max_steps = as_int(max_steps, "max_steps", minimum=0)
    damping = positive_float(damping, "damping", "m^2")
    max_joint_step = positive_float(max_joint_step, "max_joint_step", "rad")
    axes = np.array([AXIS_INDEX[a] for a in robot.task_axes], dtype=np.int64)
    Q = np.empty_like(Qv)
    errors = np.empty(len(Xv))
    steps = np.empty(len(Xv), dtype=np.int64)
    dls_kernel(
        Xv,
        Qv,
        robot.lower,
        robot.upper,
        axes,
        robot.chain,
        tol,
        max_steps,
        damping,
        max_joint_step,
        Q,
        errors,
        steps,
    )
    return Q, errors, steps
