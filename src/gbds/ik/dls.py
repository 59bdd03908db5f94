"""Damped least squares on the task vector: the model-based refinement of a learned answer.

:func:`dls_batch` runs every target of a batch in one numba kernel (:mod:`gbds.ik._dls_kernel`), with
the position and its Jacobian from the robot's compiled chain (:attr:`Robot.chain
<gbds.robot.model.Robot.chain>`), the joint limits respected by clamping each step.

For a task space with orientation (a pose, or a tool axis) the error of a step is not the difference of
task vectors x* - x but the geometric one: the position error and the world rotation omega from the
end-effector's orientation to the target's, the shortest one (log3(R* R^T) for a pose; for an axis task
the angle between the tool axes, about their cross product), scaled by the task space's s [m/rad] and
mapped through the frame's geometric Jacobian (J_v; s J_omega). The two agree to first order at the
target, where both vanish, but the difference of rotation vectors r* - r is not the rotation between
them away from R_ref (the error in its direction grows with |r|, and jumps at |r| = pi), and its
Jacobian, Jlog3(R R_ref^T) R_ref R^T J_omega, is singular there; omega and J_omega have neither flaw,
and need no Jlog3 per step (docs/ik.md).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray, IntArray
from gbds._validation import as_int, as_matrix, positive_float
from gbds.exceptions import ShapeError
from gbds.ik._dls_kernel import dls_kernel
from gbds.ik._dls_orientation import dls_orientation_kernel
from gbds.ik.errors import DEFAULT_ANGLE_TOL, reached
from gbds.robot.model import Robot

__all__ = ["DEFAULT_MAX_JOINT_STEP", "DLS_DAMPING", "DLSResult", "dls_batch"]

#: lambda^2 [m^2] of the damped least-squares steps: 1 cm, well below the singular values of an arm's
#: positional Jacobian (tenths of a metre) away from its singularities.
DLS_DAMPING = 1e-4

#: The largest change of one joint in one step [rad; m]: an unbounded step lands far across the joint
#: space whenever the Jacobian of the free joints is near singular (the value chosen in docs/ik.md).
DEFAULT_MAX_JOINT_STEP = 0.5


@dataclass(frozen=True)
class DLSResult:
    """What :func:`dls_batch` found; unpacks as ``Q, errors, steps``.

    Attributes:
        q: the postures (N, n) [m, rad].
        error: their position errors (N,) [m] (a position task: |FK(q) - x*| over its axes).
        steps: the steps taken per target (N,) int64 (0: the start posture already reached).
        reached: whether each counts as reached, (N,) bool.
        angle_error: their angle errors (N,) [rad] for a task space with orientation, else None.
    """

    q: FloatArray
    error: FloatArray
    steps: IntArray
    reached: NDArray[np.bool_]
    angle_error: FloatArray | None = None

    def __iter__(self) -> Iterator[Any]:
        return iter((self.q, self.error, self.steps))


def _joint_axes(robot: Robot) -> FloatArray:
    """Each chain joint's axis in its parent frame, M_j.R axis_j (J, 3), zero for prismatic joints:
    recovered from the chain's terms G[j] = [A; A K; A K^2] (A K = A skew(axis), so axis = vee(A^T A K))."""
    kinds, G = robot.chain.kinds, robot.chain.G
    A, AK = G[:, 0:3], G[:, 3:6]
    K = np.einsum("jmi,jmk->jik", A, AK)
    axes = np.stack([K[:, 2, 1], K[:, 0, 2], K[:, 1, 0]], axis=1)
    U = np.einsum("jik,jk->ji", A, axes)
    U[kinds != 0] = 0.0
    return np.ascontiguousarray(U)


def dls_batch(
    robot: Robot,
    X: ArrayLike,
    Q0: ArrayLike,
    tol: float = 1e-4,
    max_steps: int = 100,
    damping: float = DLS_DAMPING,
    max_joint_step: float = DEFAULT_MAX_JOINT_STEP,
    angle_tol: float = DEFAULT_ANGLE_TOL,
) -> DLSResult:
    """Damped least squares from each start posture towards its target.

    Each step: the error e (x* - FK(q) for a position task; see the module for orientation), then
    dq = J_f^T (J_f J_f^T + damping I)^-1 e over the joints f not held at a limit that dq would push
    further out (the others are frozen for the step), scaled down to at most ``max_joint_step`` on every
    joint, q <- clip(q + dq); a target stops once reached (its position within ``tol``, its orientation,
    if any, within ``angle_tol``). Otherwise the closest posture seen (in |e|) is returned, so an
    unreachable target ends as near as the steps got it.

    Args:
        robot: the robot (its compiled chain, limits and task space).
        X: targets (N, k): task vectors [m] (``robot.task_space``).
        Q0: start postures (N, n) [m, rad] (clipped to the limits first).
        tol: the position error [m] that counts as reached, > 0.
        max_steps: the most steps per target, >= 0.
        damping: lambda^2 [m^2] added to the diagonal of J J^T, > 0.
        max_joint_step: the largest change of one joint in one step [rad; m for prismatic joints], > 0.
        angle_tol: the angle error [rad] that counts as reached, > 0 (orientation tasks only).

    Returns:
        The postures (N, n) [m, rad], their position errors (N,) [m], the steps taken per target (N,),
        whether each is reached, and for orientation tasks their angle errors (N,) [rad].
    """
    Xv = np.ascontiguousarray(as_matrix(X, robot.n_task, "X"))
    Qv = np.ascontiguousarray(as_matrix(Q0, robot.n_joints, "Q0"))
    if len(Qv) != len(Xv):
        raise ShapeError(f"Q0 must have one start posture per target: {len(Qv)} rows for {len(Xv)} targets")
    tol = positive_float(tol, "tol", "m")
    max_steps = as_int(max_steps, "max_steps", minimum=0)
    damping = positive_float(damping, "damping", "m^2")
    max_joint_step = positive_float(max_joint_step, "max_joint_step", "rad")
    angle_tol = positive_float(angle_tol, "angle_tol", "rad")
    space = robot.task_space
    if not space.uses_rotation:
        Q = np.empty_like(Qv)
        errors = np.empty(len(Xv))
        steps = np.empty(len(Xv), dtype=np.int64)
        dls_kernel(
            Xv,
            Qv,
            robot.lower,
            robot.upper,
            space.position_index,
            robot.chain,
            tol,
            max_steps,
            damping,
            max_joint_step,
            Q,
            errors,
            steps,
        )
        return DLSResult(Q, errors, steps, reached(errors, None, tol, angle_tol))
    return _dls_orientation(robot, Xv, Qv, (tol, angle_tol), max_steps, damping, max_joint_step)


def _dls_orientation(
    robot: Robot,
    Xv: FloatArray,
    Qv: FloatArray,
    tols: tuple[float, float],
    max_steps: int,
    damping: float,
    max_joint_step: float,
) -> DLSResult:
    """:func:`dls_batch` for a task space with orientation, its arguments checked: the geometric error
    through the frame's rotation rows (:mod:`gbds.ik._dls_orientation`)."""
    space = robot.task_space
    tol, angle_tol = tols
    Q = np.empty_like(Qv)
    errors = np.empty(len(Xv))
    steps = np.empty(len(Xv), dtype=np.int64)
    space.check(Xv, "X")
    angles = np.empty(len(Xv))
    dls_orientation_kernel(
        Xv,
        Qv,
        robot.lower,
        robot.upper,
        robot.chain,
        (_joint_axes(robot), robot.tip_rotation, np.ascontiguousarray(space.reference)),
        (space.kind, space.tool_axis, space.scale),
        (tol, angle_tol),
        max_steps,
        damping,
        max_joint_step,
        Q,
        (errors, angles),
        steps,
    )
    return DLSResult(Q, errors, steps, reached(errors, angles, tol, angle_tol), angles)
