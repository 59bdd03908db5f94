"""Model-free refinement: the robot as a black box (command q, observe x), from the learned answer.

The setting Goal Babbling exists for: a robot without an accurate kinematic model. From q_0 = clip(g(x*))
the refinement probes each joint once by a small step h (n robot steps: the columns of a forward
Jacobian estimate, J[:, c] = (x(q_0 + h e_c) - x_0) / h), then takes damped least-squares steps on that
estimate with the joint limits clamped (:func:`gbds.ik._dls_kernel.clamped_step`) and corrects it after
every step from the motion it observed (Broyden's update, J += (dx - J dq) dq^T / |dq|^2). A step that
does not bring a target closer is not kept and raises that target's damping (Levenberg-Marquardt), so no
error grows. Every command counts as a robot step, the probes included.

A task space with orientation (k = 6) is refined the same way on the task vectors the robot reports:
the black box observes x, so the error is x* - x and "closer" is |x* - x| in the scaled task space; a
target stops once reached in both position and angle (:mod:`gbds.ik.errors`). Near the target the
difference of task vectors is the geometric error to first order, so the fixed point is the target's
pose; pose targets beyond pi from R_ref, where the rotation vector jumps, are out of its reach.

The map's own slopes were tried first as the Jacobian estimate (no probes): the responsibility-weighted
blend of the prototypes' W_p / d is a poor estimate of dg/dx where the map is least accurate, exactly
where refinement is needed (docs/ik.md has the figures).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray, IntArray
from gbds.ik._dls_kernel import dls_steps_kernel
from gbds.ik.errors import reached
from gbds.robot.model import Robot
from gbds.robot.task_space import TaskSpace

__all__ = ["DEFAULT_PROBE", "feedback_refine"]

#: The probing step h [rad; m for prismatic joints]: large enough for a real robot's position sensing
#: (about 5 mm of hand motion on COMAN), small enough for a local estimate.
DEFAULT_PROBE = 1e-2


def feedback_refine(
    robot: Robot,
    X: FloatArray,
    Q0: FloatArray,
    tol: float,
    max_steps: int,
    damping: float,
    max_joint_step: float,
    angle_tol: float,
    probe: float = DEFAULT_PROBE,
) -> tuple[FloatArray, IntArray]:
    """Refine start postures towards their targets with the robot as a black box.

    Args:
        robot: the robot, used only through ``fk_batch`` (the commanded postures' observed positions)
            and its joint limits.
        X: targets (N, k), task vectors, finite.
        Q0: start postures (N, n) [m, rad], within the limits.
        tol: the position error [m] at which a target stops (with its angle error within
            ``angle_tol``), > 0.
        max_steps: the most robot steps per target (probes included); fewer than n + 1 leaves the
            start postures as they are.
        damping: the starting lambda^2 [m^2] of the least-squares steps.
        max_joint_step: the largest change of one joint in a step [rad; m].
        angle_tol: the angle error [rad] at which a target stops (orientation tasks).
        probe: the probing step h [rad; m].

    Returns:
        (Q, steps): the closest posture of each target (N, n) and the robot steps taken (N,).
    """
    n = robot.n_joints
    space = robot.task_space
    best_q = Q0.copy()
    best_x = robot.fk_batch(best_q)
    best = np.linalg.norm(best_x - X, axis=1)
    steps = np.zeros(len(X), dtype=np.int64)
    todo = _unreached(space, best_x, X, (tol, angle_tol))
    rows = np.flatnonzero(todo)
    if rows.size == 0 or max_steps < n + 1:
        return best_q, steps
    J = _probe(robot, best_q[rows], best_x[rows], probe)
    steps[rows] = n
    lam = np.full(rows.size, damping)
    out = np.empty((rows.size, n))
    for _ in range(max_steps - n):
        live = todo[rows]
        if not live.any():
            break
        r, Jr, lr = rows[live], J[live], lam[live]
        q = out[: r.size]
        dls_steps_kernel(Jr, X[r] - best_x[r], best_q[r], robot.lower, robot.upper, lr, max_joint_step, q)
        x = robot.fk_batch(q)
        err = np.linalg.norm(x - X[r], axis=1)
        steps[r] += 1
        dq, dx = q - best_q[r], x - best_x[r]
        dd = np.einsum("ri,ri->r", dq, dq)
        moved = dd > 0.0
        res = dx - np.einsum("rij,rj->ri", Jr, dq)
        Jr[moved] += np.einsum("ri,rj->rij", res[moved], dq[moved]) / dd[moved, None, None]
        better = err < best[r]
        lr = np.where(better, np.maximum(0.5 * lr, damping), 4.0 * lr)
        J[live], lam[live] = Jr, lr
        kept = r[better]
        best_q[kept], best_x[kept], best[kept] = q[better], x[better], err[better]
        todo[kept] = _unreached(space, best_x[kept], X[kept], (tol, angle_tol))
    return best_q, steps


def _unreached(
    space: TaskSpace, x: FloatArray, X: FloatArray, tolerances: tuple[float, float]
) -> NDArray[np.bool_]:
    """Which observed task vectors x (N, k) are not yet reached: the position or the angle error (the
    space's) beyond its tolerance (``tolerances``: [m], [rad])."""
    return ~reached(*space.errors(x, X), *tolerances)


def _probe(robot: Robot, Q: FloatArray, x0: FloatArray, h: float) -> FloatArray:
    """Forward-difference Jacobians (N, k, n) from one probe per joint, stepping inwards at an upper limit."""
    N, n = Q.shape
    H = np.where(Q + h <= robot.upper, h, -h)
    probes = np.repeat(Q[:, None, :], n, axis=1)
    idx = np.arange(n)
    probes[:, idx, idx] += H
    dx = robot.fk_batch(probes.reshape(N * n, n)).reshape(N, n, -1) - x0[:, None, :]
    return np.ascontiguousarray(np.transpose(dx / H[:, :, None], (0, 2, 1)))
