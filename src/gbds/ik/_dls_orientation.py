"""The damped-least-squares kernel for task spaces with orientation (a pose, or a tool axis), behind
:func:`gbds.ik.dls.dls_batch`: every target of a batch, every step, in one numba call, on the robot's
compiled chain, the steps those of :func:`gbds.ik._dls_kernel.clamped_step`.

The chain's positional pass (:func:`~gbds.robot.chain.chain_position_jacobian`) leaves the world rotation
of each chain joint's parent frame; from them come the end-effector's rotation and the angular rows of
its geometric Jacobian (a revolute joint's column is its world axis), with no second walk of the chain.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry, helper, inlined
from gbds._typing import FloatArray
from gbds.ik._dls_kernel import clamped_step, step_scratch
from gbds.robot.chain import Chain, chain_position_jacobian
from gbds.robot.task_kernels import KIND_POSE, exp3, log3, matmul3

__all__ = ["OrientationWork", "dls_orientation_kernel", "orientation_row", "orientation_work"]


@inlined
def _tip_rotation(
    q: FloatArray, chain: Chain, R: FloatArray, R_tip: FloatArray, M: FloatArray, out: FloatArray
) -> None:
    """The end-effector's world rotation (3, 3) into ``out``, from the parent frames' rotations R (J, 3, 3)
    that :func:`chain_position_jacobian` left: R[J-1] A(q) R_tip, A(q) = A + sin(q) A K + (1 - cos q) A K^2
    the last chain joint's rotation (its placement's alone for a prismatic joint); M is scratch (3, 3)."""
    cols, kinds = chain.cols, chain.kinds
    last = kinds.shape[0] - 1
    g = chain.G[last]
    s, k = 0.0, 0.0
    if kinds[last] == 0:
        s = math.sin(q[cols[last]])
        k = 1.0 - math.cos(q[cols[last]])
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for m in range(3):
                rot = g[m, b]
                if kinds[last] == 0:
                    rot += s * g[3 + m, b] + k * g[6 + m, b]
                acc += R[last, a, m] * rot
            M[a, b] = acc
    matmul3(M, R_tip, out)


@inlined
def _orientation_rows(
    chain: Chain,
    R: FloatArray,
    U: FloatArray,
    a: FloatArray,
    scale: float,
    jac: FloatArray,
) -> None:
    """Rows 3-5 of ``jac`` (6, n): s P J_omega, J_omega the world angular Jacobian (LOCAL_WORLD_ALIGNED's
    lower rows: a revolute joint's column its world axis R[j] U[j], a prismatic joint's zero) and P the
    identity (a pose: ``a`` zero) or I - a a^T (an axis task: rotations about the tool axis a are free)."""
    cols, kinds = chain.cols, chain.kinds
    for r in range(3, 6):
        for c in range(jac.shape[1]):
            jac[r, c] = 0.0
    for j in range(kinds.shape[0]):
        if kinds[j] != 0:
            continue
        w0 = R[j, 0, 0] * U[j, 0] + R[j, 0, 1] * U[j, 1] + R[j, 0, 2] * U[j, 2]
        w1 = R[j, 1, 0] * U[j, 0] + R[j, 1, 1] * U[j, 1] + R[j, 1, 2] * U[j, 2]
        w2 = R[j, 2, 0] * U[j, 0] + R[j, 2, 1] * U[j, 1] + R[j, 2, 2] * U[j, 2]
        along = a[0] * w0 + a[1] * w1 + a[2] * w2
        jac[3, cols[j]] = scale * (w0 - along * a[0])
        jac[4, cols[j]] = scale * (w1 - along * a[1])
        jac[5, cols[j]] = scale * (w2 - along * a[2])


@inlined
def _goal(
    x: FloatArray,
    kind: int,
    scale: float,
    R_ref: FloatArray,
    W: FloatArray,
    R_goal: FloatArray,
    a_goal: FloatArray,
) -> None:
    """A target's orientation from its task vector x (6,): R* = exp3(r / s) R_ref into ``R_goal`` (a pose,
    Rodrigues' formula; W scratch (3, 3)) or the unit tool axis a* = x[3:] / |x[3:]| into ``a_goal``."""
    if kind != KIND_POSE:
        norm = math.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5])
        for r in range(3):
            a_goal[r] = x[3 + r] / norm
        return
    exp3(x[3] / scale, x[4] / scale, x[5] / scale, W)
    matmul3(W, R_ref, R_goal)


#: The scratch arrays of :func:`orientation_row` (:func:`orientation_work`).
OrientationWork = tuple[
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    NDArray[np.int64],
    tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]],
]


@helper
def orientation_work(n: int, joints: int) -> OrientationWork:
    """The scratch arrays of :func:`orientation_row`.

    Args:
        n: the number of joints.
        joints: the chain's joints (J).

    Returns:
        R_goal (3, 3), a_goal (3,), R (J, 3, 3), Rt, M (3, 3), pos (3,), jac (6, n), a (3,), q (n,), e (6,),
        rows (6,) and :func:`step_scratch`'s arrays.
    """
    return (
        np.empty((3, 3)),
        np.empty(3),
        np.empty((joints, 3, 3)),
        np.empty((3, 3)),
        np.empty((3, 3)),
        np.empty(3),
        np.empty((6, n)),
        np.zeros(3),
        np.empty(n),
        np.empty(6),
        np.arange(6),
        step_scratch(6, n),
    )


@helper
def orientation_row(
    x: FloatArray,
    q0: FloatArray,
    limits: tuple[FloatArray, FloatArray],
    chain: Chain,
    frames: tuple[FloatArray, FloatArray, FloatArray],
    task: tuple[int, int, float],
    tolerances: tuple[float, float],
    steps: tuple[int, float, float],
    q_out: FloatArray,
    work: OrientationWork,
) -> tuple[float, float, int]:
    """Damped least squares on position and orientation from q0 towards x: one row of
    :func:`dls_orientation_kernel`.

    Args:
        x: the target's task vector (6,).
        q0: the start posture (n,) [m, rad] (clipped to the limits first).
        limits: the joint limits' lower and upper ends, (n,) each.
        chain: the robot's compiled chain.
        frames: U (J, 3), the end-effector frame's rotation in its joint's frame, R_ref (as the kernel's).
        task: (kind, tool axis, s [m/rad]).
        tolerances: the position [m] and the angle [rad] at which it stops.
        steps: max_steps, damping lambda^2 [m^2] and max_joint_step [rad; m].
        q_out: written with the kept posture (n,).
        work: :func:`orientation_work`'s arrays.

    Returns:
        The kept posture's position error |p* - p| [m], its angle error |omega| [rad], the steps taken.
    """
    U, R_tip, R_ref = frames
    lower, upper = limits
    R_goal, a_goal, R, Rt, M, pos, jac, a, q, e, rows, scratch = work
    kind, tool_axis, scale = task
    tol, angle_tol = tolerances
    max_steps, damping, max_joint_step = steps
    for c in range(q.shape[0]):
        q[c] = min(max(q0[c], lower[c]), upper[c])
    _goal(x, kind, scale, R_ref, M, R_goal, a_goal)
    best = np.inf
    taken = 0
    kept_position, kept_angle = np.inf, np.inf
    for step in range(max_steps + 1):
        chain_position_jacobian(q, chain, R, pos, jac)
        _tip_rotation(q, chain, R, R_tip, M, Rt)
        perr2 = 0.0
        for r in range(3):
            e[r] = x[r] - pos[r]
            perr2 += e[r] * e[r]
        if kind == KIND_POSE:
            for r in range(3):
                for c in range(3):
                    M[r, c] = R_goal[r, 0] * Rt[c, 0] + R_goal[r, 1] * Rt[c, 1] + R_goal[r, 2] * Rt[c, 2]
            log3(M, e, 3, 1.0)
            angle = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
            for r in range(3, 6):
                e[r] *= scale
        else:
            for r in range(3):
                a[r] = Rt[r, tool_axis]
            c0 = a[1] * a_goal[2] - a[2] * a_goal[1]
            c1 = a[2] * a_goal[0] - a[0] * a_goal[2]
            c2 = a[0] * a_goal[1] - a[1] * a_goal[0]
            sn = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            # atan2 of |a x a*| and a . a* is accurate at small angles, where acos(a . a*) is not.
            angle = math.atan2(sn, a[0] * a_goal[0] + a[1] * a_goal[1] + a[2] * a_goal[2])
            g = scale * angle / sn if sn > 0.0 else 0.0
            e[3], e[4], e[5] = g * c0, g * c1, g * c2
        perr = math.sqrt(perr2)
        merit = math.sqrt(perr2 + e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
        reached = perr <= tol and angle <= angle_tol
        # a reached posture is kept even where an unreached one came closer in |e|
        if reached or merit < best:
            best = merit
            q_out[:] = q
            kept_position = perr
            kept_angle = angle
        taken = step
        if reached or step == max_steps:
            break
        _orientation_rows(chain, R, U, a, scale, jac)
        clamped_step(jac, rows, e, q, (lower, upper), damping, max_joint_step, scratch)
    return kept_position, kept_angle, taken


@entry
def dls_orientation_kernel(
    X: FloatArray,
    Q0: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    chain: Chain,
    frames: tuple[FloatArray, FloatArray, FloatArray],
    task: tuple[int, int, float],
    tolerances: tuple[float, float],
    max_steps: int,
    damping: float,
    max_joint_step: float,
    Q: FloatArray,
    errors: tuple[FloatArray, FloatArray],
    steps: NDArray[np.int64],
) -> None:
    """Damped least squares on position and orientation, from Q0[i] towards target i, for each row i
    (:func:`orientation_row`).

    Each step: the error e = (p* - p, s omega) with omega the world rotation from the end-effector's
    orientation to the target's, the shortest one (a pose: log3(R* R^T); an axis task: the angle between
    the tool axes a and a* about a x a*), then :func:`clamped_step` with the rows (J_v; s P J_omega) of the
    frame's geometric Jacobian. A row stops when |p* - p| <= the position tolerance and |omega| <= the angle
    tolerance (at that posture), or after ``max_steps`` steps with the posture closest in |e|.

    Args:
        X: the targets' task vectors (N, 6) (:class:`~gbds.robot.task_space.TaskSpace`).
        Q0: start postures (N, n) [m, rad].
        lower: the joint limits' lower ends (n,).
        upper: their upper ends (n,).
        chain: the robot's compiled chain.
        frames: U (J, 3), each chain joint's axis in its parent frame (zero for prismatic joints), the
            end-effector frame's rotation in its joint's frame (3, 3), and the task space's R_ref (3, 3).
        task: (kind, tool axis, s [m/rad]): KIND_POSE or KIND_AXIS, the end-effector axis of an axis task.
        tolerances: the position [m] and the angle [rad] at which a row stops.
        max_steps: the most steps per row.
        damping: lambda^2 [m^2] added to J J^T's diagonal, > 0.
        max_joint_step: the largest change of one joint in a step [rad; m].
        Q: written with each row's posture (N, n).
        errors: written with its position error |p* - p| [m] and its angle error |omega| [rad], (N,) each.
        steps: written with the steps each row took (N,).
    """
    position_errors, angle_errors = errors
    work = orientation_work(Q0.shape[1], chain.kinds.shape[0])
    for i in range(Q0.shape[0]):
        position_errors[i], angle_errors[i], steps[i] = orientation_row(
            X[i],
            Q0[i],
            (lower, upper),
            chain,
            frames,
            task,
            tolerances,
            (max_steps, damping, max_joint_step),
            Q[i],
            work,
        )
